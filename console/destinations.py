"""Warnings about a task's destination before it is sent: another robot is parked at the station,
or the robot cannot get there through the free space of the map (ours; the planner has the last
word, this only catches the plain cases early)."""

from __future__ import annotations

import math
from collections.abc import Iterable

import numpy as np
from scipy import ndimage

from console.robot_footprint import footprint_of
from fsm.config.fleet_config import Station
from fsm.robot_states import RobotState
from sim.contract.snapshot import RobotSnapshot
from sim.maps.occupancy_grid import OccupancyGrid
from sim.world.world_info import WorldInfo

PARKED_STATES = frozenset({RobotState.WAIT_FOR_GOAL, RobotState.PAUSED})
"""States of a robot that stands where it is until told otherwise."""
PARKED_CLEARANCE_M = 0.3
"""A robot this close to a station beyond its own footprint is parked on it [m]."""
STATION_SNAP_M = 0.5
"""A station this close to free space counts as reachable through it [m]."""


class DestinationCheck:
    """Knows the map's free space; `warning()` says what is wrong with a destination, if anything."""

    def __init__(self) -> None:
        self._clearance_m: np.ndarray | None = None  # distance to the nearest wall, per cell [m]
        self._grid: OccupancyGrid | None = None
        self._components: dict[float, np.ndarray] = {}
        self._stations: dict[str, Station] = {}

    def set_world(self, world: WorldInfo) -> None:
        grid = world.grid
        self._grid = grid
        self._clearance_m = ndimage.distance_transform_edt(~np.asarray(grid.occupied, dtype=bool)) * grid.resolution_m
        self._components.clear()
        self._stations = dict(world.stations)

    def warning(self, robot: str | None, station: str, robots: Iterable[RobotSnapshot]) -> str | None:
        """One sentence for the operator, or None when the destination looks fine."""
        st = self._stations.get(station)
        if st is None:
            return None
        robots = list(robots)
        for r in robots:
            if r.name == robot or r.state not in PARKED_STATES:
                continue
            reach_m = footprint_of(r.footprint).inscribed_radius_m + PARKED_CLEARANCE_M
            if math.hypot(r.x_m - st.x_m, r.y_m - st.y_m) <= reach_m:
                return f"{r.name} is parked at {station}"
        me = next((r for r in robots if r.name == robot), None)
        if me is not None and not self.reachable(me, st.x_m, st.y_m):
            return f"{robot} cannot reach {station}: no way through the map wide enough for it"
        return None

    def reachable(self, robot: RobotSnapshot, x_m: float, y_m: float) -> bool:
        """Whether free space wide enough for the robot's inscribed disc joins it to (x, y)."""
        if self._clearance_m is None:
            return True
        radius = round(footprint_of(robot.footprint).inscribed_radius_m, 2)
        labels = self._components.get(radius)
        if labels is None:
            labels, _ = ndimage.label(self._clearance_m > radius)
            self._components[radius] = labels
        start = self._labels_near(labels, robot.x_m, robot.y_m, STATION_SNAP_M)
        goal = self._labels_near(labels, x_m, y_m, STATION_SNAP_M)
        return not start or bool(start & goal)  # a robot wedged against a wall: leave it to the planner

    def _labels_near(self, labels: np.ndarray, x_m: float, y_m: float, within_m: float) -> set[int]:
        g = self._grid
        if g is None:
            return set()
        ix = int((x_m - g.origin_x_m) / g.resolution_m)
        iy = int((y_m - g.origin_y_m) / g.resolution_m)
        n = max(1, int(within_m / g.resolution_m))
        window = labels[max(0, iy - n):iy + n + 1, max(0, ix - n):ix + n + 1]
        return set(np.unique(window[window > 0]).tolist())
