"""What the fleet is made of: stations, robots and task types, and their YAML loaders.

File formats (each file's top level is either the list itself or a mapping with one key):

```yaml
stations:                 # x, y in metres in the map frame; yaw in radians (optional)
  - {id: pharmacy, x: 3.5, y: 12.0, yaw: 1.57, name: Pharmacy}
  - {id: '101', x: 20.0, y: 4.0}        # ids are strings: quote a room number; name defaults to id
robots:
  - {name: tiago_1, model: tiago_base, start: pharmacy}             # start at a station
  - {name: ridgeback, model: ridgeback, start: {x: 1.0, y: 2.0, yaw: 0.0}}
task_types: [delivery, pickup, {name: medication, secure: true}]   # secure: chain of custody (fsm.custody)
```

Every mistake raises `ConfigError` naming the file, the line and the field (`stations[2].x`,
0-based index) and the problem. Unknown keys are refused; booleans are not numbers; numbers are not
ids (`id: 5` is refused: a station `5` and a task's `goal: '5'` would silently differ); lists are
bounded (`fsm.config.limits`).
"""

from __future__ import annotations

import importlib.resources
import os
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any, TypeVar

from fsm.config.errors import clip, field_path
from fsm.config.limits import MAX_SCENARIO_ROBOTS, MAX_STATIONS
from fsm.config.yaml_fields import (
    config_error,
    describe,
    expect_list,
    expect_mapping,
    line_of,
    optional_number,
    optional_str,
    reject_unknown_keys,
    require,
    require_number,
    require_str,
)
from fsm.config.yaml_source import load_yaml

__all__ = [
    "Station",
    "StartPose",
    "RobotSpec",
    "FleetConfig",
    "parse_stations",
    "parse_robots",
    "parse_task_types",
    "load_stations",
    "load_robots",
    "load_task_types",
    "load_fleet_config",
    "bundled_task_types",
    "parse_secure_task_types",
    "load_secure_task_types",
    "bundled_secure_task_types",
    "BUNDLED_TASK_TYPES_RESOURCE",
]

PathLike = str | os.PathLike[str]
_T = TypeVar("_T")

BUNDLED_TASK_TYPES_RESOURCE = ("resources.fleet", "task_types.yaml")


@dataclass(frozen=True)
class Station:
    """A place a task can send a robot to (paper `goalId`)."""

    id: str  # unique station identifier
    x_m: float  # position in the map frame [m]
    y_m: float  # position in the map frame [m]
    yaw_rad: float | None  # heading to take on arrival [rad]; None: any heading
    name: str  # human-readable name; defaults to the id


@dataclass(frozen=True)
class StartPose:
    """A robot's start pose given as coordinates."""

    x_m: float  # [m]
    y_m: float  # [m]
    yaw_rad: float = 0.0  # [rad]


@dataclass(frozen=True)
class RobotSpec:
    """One robot of the fleet."""

    name: str  # unique robot name (paper `robotName`)
    model: str  # robot model name, e.g. a file stem under resources/robots/
    start: StartPose | str  # a pose, or a station id to start at
    home: str | None = None  # a parking spot or station id where it waits when idle (None: the map's choice)


@dataclass(frozen=True)
class FleetConfig:
    """Stations, robots and task types the task manager accepts. Dicts keep file order."""

    stations: dict[str, Station]
    robots: dict[str, RobotSpec]
    task_types: tuple[str, ...]
    secure_task_types: frozenset[str] = frozenset()  # their tasks need a recipient PIN (fsm.custody)

    def start_pose(self, robot: str) -> StartPose:
        """The robot's start as a pose (a station start takes the station's position and yaw)."""
        start = self.robots[robot].start
        if isinstance(start, StartPose):
            return start
        station = self.stations[start]
        return StartPose(station.x_m, station.y_m, station.yaw_rad or 0.0)


# --------------------------------------------------------------------------- parsing


# Top-level keys a file may hold beside its list, read by someone else: a map's stations.yaml
# holds the map's parking spots too (read by sim.maps.map_loader).
_ALSO_ALLOWED = {"stations": ("parking",)}


def _top_list(data: Any, key: str, file: PathLike | None) -> Any:
    """Accept `[...]` or `{key: [...]}` at the top of a file."""
    if data is None:
        raise config_error(f"file is empty; expected a list of {key} or a '{key}:' mapping",
                           file=file)
    if isinstance(data, Mapping):
        reject_unknown_keys(data, (key, *_ALSO_ALLOWED.get(key, ())), file)
        if key not in data:
            raise config_error("missing required field", file=file, field=key, container=data)
        return expect_list(data[key], file=file, field=key, line=line_of(data, key))
    if not isinstance(data, list):
        raise config_error(f"expected a list of {key} or a '{key}:' mapping, got {describe(data)}",
                           file=file, line=line_of(data))
    return data


def _items(data: Any, key: str, file: PathLike | None, what: str,
           limit: int) -> list[tuple[str, Any, int | None]]:
    """(field path, item, line) for each item of a non-empty list of at most `limit` items."""
    items = data if isinstance(data, list) else _top_list(data, key, file)
    if not items:
        raise config_error(f"must list at least one {what}", file=file, field=key,
                           line=line_of(items))
    if len(items) > limit:
        raise config_error(f"lists {len(items)} {what}s; at most {limit} are allowed", file=file,
                           field=key, line=line_of(items))
    return [(field_path(key, i), item, line_of(items, i)) for i, item in enumerate(items)]


def _identifier(mapping: Mapping[Any, Any], key: str, file: PathLike | None, context: str) -> str:
    """A name/id: a non-empty string without surrounding spaces (a number must be quoted)."""
    given = mapping.get(key)
    if isinstance(given, (int, float)) and not isinstance(given, bool):
        raise config_error(f"must be a string, got the number {describe(given)} (quote it: "
                           f"'{clip(str(given))}')", file=file, field=field_path(context, key),
                           container=mapping, key=key)
    value: str = require(mapping, key, str, file, context)
    if not value.strip():
        raise config_error("must not be empty", file=file, field=field_path(context, key),
                           container=mapping, key=key)
    if value != value.strip():
        raise config_error(f"must not start or end with spaces, got {describe(value)}", file=file,
                           field=field_path(context, key), container=mapping, key=key)
    return value


def parse_stations(data: Any, file: PathLike | None = None) -> dict[str, Station]:
    """Stations from loaded YAML: a list of `{id, x, y, yaw?, name?}` (or `{stations: [...]}`)."""
    stations: dict[str, Station] = {}
    first_line: dict[str, int | None] = {}
    for field, item, line in _items(data, "stations", file, "station", MAX_STATIONS):
        expect_mapping(item, file=file, field=field, line=line)
        reject_unknown_keys(item, ("id", "x", "y", "yaw", "name"), file, field)
        station_id = _identifier(item, "id", file, field)
        if station_id in stations:
            raise config_error(f"duplicate station id {station_id!r} (first on line "
                               f"{first_line[station_id]})", file=file,
                               field=field_path(field, "id"), container=item, key="id")
        stations[station_id] = Station(
            id=station_id,
            x_m=require_number(item, "x", file, field),
            y_m=require_number(item, "y", file, field),
            yaw_rad=optional_number(item, "yaw", file, field),
            name=optional_str(item, "name", file, field, default=station_id),
        )
        first_line[station_id] = line_of(item, "id")
    return stations


def _start(item: Mapping[Any, Any], file: PathLike | None, field: str,
           stations: Mapping[str, Station] | None) -> StartPose | str:
    start_field = field_path(field, "start")
    value = require(item, "start", (str, int, float, dict), file, field)
    if isinstance(value, Mapping):
        reject_unknown_keys(value, ("x", "y", "yaw"), file, start_field)
        return StartPose(
            x_m=require_number(value, "x", file, start_field),
            y_m=require_number(value, "y", file, start_field),
            yaw_rad=optional_number(value, "yaw", file, start_field, default=0.0),
        )
    station_id = _identifier(item, "start", file, field)
    if stations is not None and station_id not in stations:
        known = ", ".join(stations) or "none"
        raise config_error(f"unknown station {station_id!r} (known: {known})", file=file,
                           field=start_field, container=item, key="start")
    return station_id


def parse_robots(data: Any, file: PathLike | None = None,
                 stations: Mapping[str, Station] | None = None) -> dict[str, RobotSpec]:
    """Robots from loaded YAML: a list of `{name, model, start}` (or `{robots: [...]}`).

    `start` is `{x, y, yaw?}` or a station id; with `stations` given, the id must be one of them.
    """
    robots: dict[str, RobotSpec] = {}
    first_line: dict[str, int | None] = {}
    for field, item, line in _items(data, "robots", file, "robot", MAX_SCENARIO_ROBOTS):
        expect_mapping(item, file=file, field=field, line=line)
        reject_unknown_keys(item, ("name", "model", "start", "home"), file, field)
        name = _identifier(item, "name", file, field)
        if name in robots:
            raise config_error(f"duplicate robot name {name!r} (first on line {first_line[name]})",
                               file=file, field=field_path(field, "name"), container=item,
                               key="name")
        home = item.get("home")
        if home is not None and (not isinstance(home, str) or not home):
            raise config_error(f"must be a parking spot or station id, got {clip(repr(home))}", file=file,
                               field=field_path(field, "home"), container=item, key="home")
        robots[name] = RobotSpec(name=name, model=require_str(item, "model", file, field),
                                 start=_start(item, file, field, stations), home=home)
        first_line[name] = line_of(item, "name")
    return robots


def parse_task_types(data: Any, file: PathLike | None = None) -> tuple[str, ...]:
    """Task type names from loaded YAML: a list of unique non-empty names, each a string or a
    mapping `{name: ..., secure: true}` (or `{task_types: [...]}` around the list)."""
    return tuple(name for name, _ in _task_type_entries(data, file))


def parse_secure_task_types(data: Any, file: PathLike | None = None) -> frozenset[str]:
    """The task types marked `secure: true` (see `parse_task_types`)."""
    return frozenset(name for name, secure in _task_type_entries(data, file) if secure)


def _task_type_entries(data: Any, file: PathLike | None) -> list[tuple[str, bool]]:
    items = data if isinstance(data, list) else _top_list(data, "task_types", file)
    if not items:
        raise config_error("must list at least one task type", file=file, field="task_types",
                           line=line_of(items))
    seen: dict[str, int | None] = {}
    out = []
    for i, value in enumerate(items):
        field = field_path("task_types", i)
        line = line_of(items, i)
        secure = False
        if isinstance(value, Mapping):
            reject_unknown_keys(value, ("name", "secure"), file, field)
            secure_value = value.get("secure", False)
            if not isinstance(secure_value, bool):
                raise config_error(f"must be true or false, got {describe(secure_value)}", file=file,
                                   field=field_path(field, "secure"), container=value, key="secure")
            secure = secure_value
            value = require_str(value, "name", file, field)
        if not isinstance(value, str):
            raise config_error(f"must be a string, got {describe(value)} (or {{name: ..., secure: true}})",
                               file=file, field=field, line=line)
        if not value.strip() or value != value.strip():
            raise config_error(f"must be a non-empty name without surrounding spaces, got "
                               f"{describe(value)}", file=file, field=field, line=line)
        if value in seen:
            raise config_error(f"duplicate task type {value!r} (first on line {seen[value]})",
                               file=file, field=field, line=line)
        seen[value] = line
        out.append((value, secure))
    return out


# --------------------------------------------------------------------------- files


def load_stations(path: PathLike) -> dict[str, Station]:
    """Read a stations YAML file."""
    return parse_stations(load_yaml(path), os.fspath(path))


def load_robots(path: PathLike, stations: Mapping[str, Station] | None = None) -> dict[str, RobotSpec]:
    """Read a robots YAML file; with `stations`, station starts must name one of them."""
    return parse_robots(load_yaml(path), os.fspath(path), stations)


def load_task_types(path: PathLike) -> tuple[str, ...]:
    """Read a task types YAML file."""
    return parse_task_types(load_yaml(path), os.fspath(path))


def load_secure_task_types(path: PathLike) -> frozenset[str]:
    """The secure task types of a task types YAML file."""
    return parse_secure_task_types(load_yaml(path), os.fspath(path))


def _bundled(load: Callable[[PathLike], _T]) -> _T:
    package, name = BUNDLED_TASK_TYPES_RESOURCE
    resource = importlib.resources.files(package).joinpath(name)
    with importlib.resources.as_file(resource) as path:
        return load(path)


def bundled_task_types() -> tuple[str, ...]:
    """The task types shipped in `resources/fleet/task_types.yaml`."""
    return _bundled(load_task_types)


def bundled_secure_task_types() -> frozenset[str]:
    """The secure ones of the task types shipped in `resources/fleet/task_types.yaml`."""
    return _bundled(load_secure_task_types)


def load_fleet_config(stations_path: PathLike, robots_path: PathLike,
                      task_types_path: PathLike | None = None) -> FleetConfig:
    """Stations, robots (station starts checked) and task types (None: the bundled list)."""
    stations = load_stations(stations_path)
    robots = load_robots(robots_path, stations)
    if task_types_path is None:
        return FleetConfig(stations=stations, robots=robots, task_types=bundled_task_types(),
                           secure_task_types=bundled_secure_task_types())
    return FleetConfig(stations=stations, robots=robots, task_types=load_task_types(task_types_path),
                       secure_task_types=load_secure_task_types(task_types_path))
