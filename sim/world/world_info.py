"""A scenario resolved against its map: the static world an engine runs in.

This is where the checks that need the map happen: unknown station or model, a station or a
start inside a wall or off the map (the robot's whole footprint, at its start yaw, must lie on
the map), two robots starting overlapping. Each is a one-line
`ConfigError` naming the scenario file, the field and the problem.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from fsm.config.errors import ConfigError
from fsm.config.fleet_config import (
    FleetConfig,
    RobotSpec,
    StartPose,
    Station,
    bundled_secure_task_types,
    bundled_task_types,
)
from sim.maps.map_loader import LoadedMap, load_map
from sim.maps.occupancy_grid import OccupancyGrid
from sim.robots.robot_model import RobotModel, load_robot_model
from sim.world.scenario import Scenario

# Coarse lidar (ours; docs/PERFORMANCE.md: rays, not physics, set the pace): one ray per 7.5 degrees. At
# 3 m the rays are 0.39 m apart, so a 0.54 m robot is always hit by at least one.
COARSE_LIDAR_RAD_PER_RAY = math.radians(7.5)


@dataclass(frozen=True)
class WorldInfo:
    """Static facts about a run, safe to share with another thread."""

    name: str
    grid: OccupancyGrid
    rooms: tuple[tuple[str, float, float, float, float], ...]  # (name, x0, y0, x1, y1) [m]
    stations: dict[str, Station]
    robot_models: dict[str, RobotModel]  # robot name -> its model
    start_poses: dict[str, tuple[float, float, float]]  # robot name -> (x_m, y_m, yaw_rad)
    task_types: tuple[str, ...]
    secure_task_types: frozenset[str] = frozenset()  # their tasks need a recipient PIN (fsm.custody)
    physics_dt_s: float = 0.0
    state_graph: dict[str, Any] = field(default_factory=dict)
    parking: dict[str, Station] = field(default_factory=dict)  # the map's parking spots
    homes: dict[str, tuple[float, float]] = field(default_factory=dict)  # robot -> where it waits idle [m]

    @property
    def robot_names(self) -> tuple[str, ...]:
        return tuple(self.robot_models)

    def fleet_config(self, robots: tuple[RobotSpec, ...]) -> FleetConfig:
        return FleetConfig(stations=dict(self.stations), robots={r.name: r for r in robots},
                           task_types=self.task_types, secure_task_types=self.secure_task_types)


def _rooms_of(loaded: LoadedMap) -> tuple[tuple[str, float, float, float, float], ...]:
    plan = getattr(loaded, "floor_plan", None)
    rooms = []
    for room in getattr(plan, "rooms", ()) or ():
        rooms.append((room.name, room.x0_m, room.y0_m, room.x1_m, room.y1_m))
    return tuple(rooms)


def _lidar_rays(model: RobotModel, mode: str | int) -> RobotModel:
    if mode == "full":
        return model.with_lidar_rays(model.lidar.full_rays)
    if mode == "coarse":
        return model.with_lidar_rays(max(9, round(model.lidar.fov_rad / COARSE_LIDAR_RAD_PER_RAY) + 1))
    return model.with_lidar_rays(int(mode))


def resolve_world(scenario: Scenario) -> WorldInfo:
    """Load the scenario's map and models and check everything that needs them."""
    try:
        loaded = load_map(scenario.map, scenario.base_dir)
    except ConfigError as exc:
        raise scenario.error("map", f"cannot load map {scenario.map!r}: {exc}") from None
    grid = loaded.grid
    stations: dict[str, Station] = dict(loaded.stations)
    for i, st in enumerate(scenario.stations):
        stations[st.id] = st
        if not grid.is_free(st.x_m, st.y_m):
            raise scenario.error(f"stations[{i}].x", f"station {st.id!r} at ({st.x_m:g}, {st.y_m:g}) is "
                                 f"{_where(grid, st.x_m, st.y_m)}")
    models: dict[str, RobotModel] = {}
    cache: dict[str, RobotModel] = {}
    for i, spec in enumerate(scenario.robots):
        if spec.model not in cache:
            try:
                cache[spec.model] = _lidar_rays(load_robot_model(spec.model), scenario.options.lidar_rays)
            except ConfigError as exc:
                raise scenario.error(f"robots[{i}].model",
                                     f"unknown or invalid robot model {spec.model!r} ({exc.problem})") from None
        models[spec.name] = cache[spec.model]
    starts: dict[str, tuple[float, float, float]] = {}
    for i, spec in enumerate(scenario.robots):
        start = spec.start
        if isinstance(start, str):
            if start not in stations:
                raise scenario.error(f"robots[{i}].start", f"unknown station {start!r}")
            st = stations[start]
            start = StartPose(st.x_m, st.y_m, st.yaw_rad or 0.0)
        model = models[spec.name]
        if not grid.footprint_free(start.x_m, start.y_m, model.inscribed_radius_m):
            raise scenario.error(f"robots[{i}].start", f"robot {spec.name!r} starts at ({start.x_m:g}, {start.y_m:g}), "
                                 f"{_where(grid, start.x_m, start.y_m, model.inscribed_radius_m)}")
        if not _footprint_on_map(grid, model, start):
            x0, y0, x1, y1 = grid.bounds_m
            raise scenario.error(f"robots[{i}].start", f"robot {spec.name!r} at ({start.x_m:g}, {start.y_m:g}) does "
                                 f"not fit on the map: its footprint reaches past the map's edge (the map spans "
                                 f"x {x0:g} to {x1:g} m, y {y0:g} to {y1:g} m)")
        for other, (ox, oy, _) in starts.items():
            gap = math.hypot(ox - start.x_m, oy - start.y_m)
            if gap < models[other].inscribed_radius_m + model.inscribed_radius_m:
                raise scenario.error(f"robots[{i}].start", f"robot {spec.name!r} starts overlapping robot {other!r} "
                                     f"({gap:.2f} m apart)")
        starts[spec.name] = (start.x_m, start.y_m, start.yaw_rad)
    goals = [(f"tasks[{i}].goal", t.goal) for i, t in enumerate(scenario.tasks)]
    goals += [(f"schedules[{i}].goal", s.goal) for i, s in enumerate(scenario.schedules)]
    goals += [(f"recipients[{i}].station", r.station) for i, r in enumerate(scenario.recipients)]
    for field_name, goal in goals:
        if goal not in stations:
            raise scenario.error(field_name, f"unknown station {goal!r}")
    homes = _homes(scenario, stations, loaded.parking, starts)
    return WorldInfo(name=scenario.name, grid=grid, rooms=_rooms_of(loaded), stations=stations,
                     robot_models=models, start_poses=starts, task_types=bundled_task_types(),
                     secure_task_types=bundled_secure_task_types(),
                     parking=dict(loaded.parking), homes=homes)


def _homes(scenario: Scenario, stations: dict[str, Station], parking: dict[str, Station],
           starts: dict[str, tuple[float, float, float]]) -> dict[str, tuple[float, float]]:
    """Each robot's home: the parking spot or station its `home` names, else the nearest parking
    spot no other robot has (in the scenario's order); robots left without one have none."""
    homes: dict[str, tuple[float, float]] = {}
    taken: set[str] = set()
    for i, spec in enumerate(scenario.robots):
        if spec.home is None:
            continue
        place = parking.get(spec.home) or stations.get(spec.home)
        if place is None:
            raise scenario.error(f"robots[{i}].home", f"unknown parking spot or station {spec.home!r}")
        homes[spec.name] = (place.x_m, place.y_m)
        taken.add(spec.home)
    for spec in scenario.robots:
        if spec.name in homes:
            continue
        x, y, _ = starts[spec.name]
        free = [(math.hypot(p.x_m - x, p.y_m - y), pid) for pid, p in parking.items() if pid not in taken]
        if free:
            _, pid = min(free)
            taken.add(pid)
            homes[spec.name] = (parking[pid].x_m, parking[pid].y_m)
    return homes


def _footprint_on_map(grid: OccupancyGrid, model: RobotModel, start: StartPose) -> bool:
    """Whether the robot's footprint (turned to its start yaw) lies on the map."""
    _, half_x = model.footprint.extent(-start.yaw_rad)  # reach along the world's x axis
    _, half_y = model.footprint.extent(math.pi / 2 - start.yaw_rad)  # ... and y axis
    x0, y0, x1, y1 = grid.bounds_m
    return (x0 <= start.x_m - half_x and start.x_m + half_x <= x1
            and y0 <= start.y_m - half_y and start.y_m + half_y <= y1)


def _where(grid: OccupancyGrid, x: float, y: float, radius_m: float = 0.0) -> str:
    if not grid.in_bounds(*grid.world_to_cell(x, y)):
        return "off the map"
    return "inside a wall" if radius_m == 0.0 or not grid.is_free(x, y) else f"within {radius_m:.2f} m of a wall"

