"""Idle robots make way (paper Sect. 4.2: an idle robot gives way to any busy one; ours how).

An idle robot has no task, so its state machine stays in WAIT_FOR_GOAL (the paper's YIELD is a TASK
sub-state). When it stands within a busy robot's remaining path, it moves to the nearest free spot
clear of that path instead, and says so in a `make_way` event.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np

from fsm.constants import YIELD_TRIGGER_DISTANCE_M
from fsm.robot_fsm import RobotState
from sim.contract.events import MakeWayEvent
from sim.maps.occupancy_grid import OccupancyGrid
from sim.motion.navigation import NavMode
from sim.motion.sim_robot import SimRobot
from sim.traffic.geometry import disc_clear_of, distance_to_polyline

# The free spot is this far beyond both footprints from the busy robot's path, searched in rings of
# MAKE_WAY_STEP_M up to MAKE_WAY_MAX_M away; a robot that has not got there after
# MAKE_WAY_TIMEOUT_S stays where it is.
MAKE_WAY_CLEARANCE_M = 0.2
MAKE_WAY_STEP_M = 0.25
MAKE_WAY_MAX_M = 3.0
MAKE_WAY_TIMEOUT_S = 20.0


class MakeWay:
    """Which idle robot is making way for whom, since when; moves them off busy robots' paths."""

    def __init__(self, grid: OccupancyGrid, robots: Sequence[SimRobot], emit: Callable[[MakeWayEvent], None]) -> None:
        self._grid = grid
        self._robots = list(robots)
        self._emit = emit
        self.making_way_for: dict[str, str] = {}
        self._since_s: dict[str, float] = {}

    def for_whom(self, name: str) -> str | None:
        """The busy robot `name` is making way for, if any."""
        return self.making_way_for.get(name)

    def timed_out(self, name: str, now_s: float) -> bool:
        return now_s - self._since_s.get(name, now_s) > MAKE_WAY_TIMEOUT_S

    def forget(self, name: str) -> None:
        self.making_way_for.pop(name, None)

    def update(self, poses: np.ndarray, now_s: float, fresh_poses: Callable[[], np.ndarray]) -> None:
        """Send each idle robot standing within a nearby busy robot's remaining path aside."""
        # Nothing below changes a state or a busy robot's path: the busy robots are found once.
        busy_robots = [b for b in self._robots
                       if b.machine.state == RobotState.NAVIGATE_TO_GOAL and b.nav.path is not None]
        if not busy_robots:
            return
        rows = poses.tolist()
        for r in self._robots:
            if r.machine.state != RobotState.WAIT_FOR_GOAL or r.name in self.making_way_for and \
                    r.nav.mode is NavMode.SIDESTEP:
                continue
            pose = tuple(poses[r.index])
            for busy in busy_robots:
                if busy.name == r.name:
                    continue
                bx, by = rows[busy.index][0], rows[busy.index][1]
                if math.hypot(bx - pose[0], by - pose[1]) > YIELD_TRIGGER_DISTANCE_M:
                    continue
                path = busy.nav.remaining_path(bx, by)
                need = r.nav.footprint.bounding_radius_m + busy.nav.half_width_m + MAKE_WAY_CLEARANCE_M
                if distance_to_polyline(pose[0], pose[1], path) >= need:
                    continue
                spot = self._free_spot_off(r, pose, path, need, fresh_poses())
                self.making_way_for[r.name], self._since_s[r.name] = busy.name, now_s
                self._emit(MakeWayEvent(now_s, r.name, busy.name, spot))
                if spot is not None:
                    r.nav.start_sidestep(pose, spot)
                break

    def _free_spot_off(self, robot: SimRobot, pose: tuple[float, ...], path: np.ndarray, need_m: float,
                       poses: np.ndarray) -> tuple[float, float] | None:
        """The nearest free spot (rings of MAKE_WAY_STEP_M up to MAKE_WAY_MAX_M) at least `need_m`
        from `path`, reachable in a straight line."""
        radius = robot.nav.footprint.bounding_radius_m
        grid = self._grid
        others = [(float(poses[o.index][0]), float(poses[o.index][1]), o.nav.footprint.bounding_radius_m)
                  for o in self._robots if o.name != robot.name]
        for k in range(1, int(MAKE_WAY_MAX_M / MAKE_WAY_STEP_M) + 1):
            rr = k * MAKE_WAY_STEP_M
            for j in range(16):
                a = j * math.pi / 8.0
                x, y = pose[0] + rr * math.cos(a), pose[1] + rr * math.sin(a)
                if distance_to_polyline(x, y, path) < need_m:
                    continue
                if not all(grid.footprint_free(pose[0] + f * (x - pose[0]), pose[1] + f * (y - pose[1]), radius)
                           for f in (0.5, 1.0)):
                    continue
                if disc_clear_of(x, y, radius, others):
                    return x, y
        return None
