"""Find and load a map: a bundled one by name (``hospital``) or a ROS ``map.yaml`` by path.

A bundled map is a directory under ``resources/maps/`` holding a vector ``floor_plan.yaml``
(preferred, rasterised at 0.05 m) or a ROS ``map.yaml``, plus ``stations.yaml``. A ROS map given
by path gets the stations of a ``stations.yaml`` beside it, if there is one, else none.
Every station must lie on a free cell of the map (else a `ConfigError` naming the station).

``stations.yaml`` is a list of stations, or a mapping ``{stations: [...], parking: [...]}``. The
``parking`` spots (where an idle robot waits off the corridors and doorways, one per robot of a
typical fleet) have the same fields as a station (``{id, x, y, yaw?, name?}``), ids unique among
stations and spots alike, each on a free cell (`LoadedMap.parking`).
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import resources.maps
from fsm.config.errors import ConfigError
from fsm.config.fleet_config import Station, parse_stations
from fsm.config.yaml_fields import config_error, expect_list, expect_mapping, reject_unknown_keys
from sim.maps.floor_plan import FloorPlan, load_floor_plan
from sim.maps.occupancy_grid import OccupancyGrid
from sim.maps.ros_map import check_map_cells, line_of, load_ros_map, read_yaml_file

BUNDLED_DIR = Path(resources.maps.__file__).resolve().parent
FLOOR_PLAN_FILE = "floor_plan.yaml"
ROS_MAP_FILE = "map.yaml"
STATIONS_FILE = "stations.yaml"
STATIONS_KEY = "stations"
PARKING_KEY = "parking"
# A ROS map (made by SLAM) loses occupied blobs smaller than this many cells (e.g. 2 x 2 cells,
# 10 x 10 cm at 0.05 m): speckle that is noise, not furniture. Without it the simulated world has
# those specks as physical posts that the lidar sees and the robots stop for (ours).
SLAM_SPECKLE_CELLS = 5
RASTER_RESOLUTION_M = 0.05


@dataclass
class LoadedMap:
    """A map ready for the simulator and the console."""

    name: str
    """bundled name, or the map.yaml's stem/directory name."""
    grid: OccupancyGrid
    """the occupancy grid (unknown = blocked)."""
    stations: dict[str, Station] = field(default_factory=dict)
    """station id → `Station` (empty when the map has none)."""
    floor_plan: FloorPlan | None = None
    """the vector plan when the map came from one (rooms for labels), else None."""
    source_path: Path | None = None
    """the file the grid was read from (floor_plan.yaml or map.yaml)."""
    parking: dict[str, Station] = field(default_factory=dict)
    """parking spot id → `Station`: where idle robots wait (empty when the map has none)."""


def bundled_map_names() -> list[str]:
    """Names of the maps shipped in ``resources/maps/``, sorted."""
    if not BUNDLED_DIR.is_dir():
        return []
    return sorted(p.name for p in BUNDLED_DIR.iterdir()
                  if p.is_dir() and ((p / FLOOR_PLAN_FILE).is_file() or (p / ROS_MAP_FILE).is_file()))


def bundled_map_dir(name: str) -> Path:
    """The directory of bundled map ``name`` (no check that it exists)."""
    return BUNDLED_DIR / name


def _check_on_free_cells(places: dict[str, Station], items: Sequence[Any], grid: OccupancyGrid, path: Path,
                         key: str, what: str) -> None:
    for i, place in enumerate(places.values()):
        if grid.is_free(place.x_m, place.y_m):
            continue
        item = items[i] if i < len(items) else None
        where = "off the map" if not grid.in_bounds(*grid.world_to_cell(place.x_m, place.y_m)) \
            else "on an occupied or unknown cell"
        raise ConfigError(f"{what} {place.id!r} at ({place.x_m}, {place.y_m}) is {where}",
                          file=os.fspath(path), line=line_of(item, "x") if item is not None else None,
                          field=f"{key}[{i}]")


def _parse_places(items: Any, path: Path, key: str) -> dict[str, Station]:
    """`parse_stations` on a list found under ``key``, its errors naming ``key`` (not stations)."""
    try:
        return parse_stations(items, os.fspath(path))
    except ConfigError as exc:
        if key == STATIONS_KEY or exc.field is None:
            raise
        raise ConfigError(exc.problem, file=exc.file, line=exc.line,
                          field=key + exc.field[len(STATIONS_KEY):]) from None


def load_places_file(path: Path, grid: OccupancyGrid | None = None
                     ) -> tuple[dict[str, Station], dict[str, Station]]:
    """(stations, parking spots) from ``path``; with ``grid``, each must lie on a free cell of it."""
    file = os.fspath(path)
    data = read_yaml_file(path)
    parking_items: Sequence[Any] = []
    if isinstance(data, dict) and PARKING_KEY in data:
        expect_mapping(data, file=file, field="")
        reject_unknown_keys(data, (STATIONS_KEY, PARKING_KEY), file)
        parking_items = expect_list(data[PARKING_KEY], file=file, field=PARKING_KEY,
                                    line=line_of(data, PARKING_KEY))
        if STATIONS_KEY not in data:
            raise config_error("missing required field", file=file, field=STATIONS_KEY, container=data)
        data = expect_list(data[STATIONS_KEY], file=file, field=STATIONS_KEY,
                           line=line_of(data, STATIONS_KEY))
    stations = _parse_places(data, path, STATIONS_KEY)
    parking = _parse_places(parking_items, path, PARKING_KEY) if parking_items else {}
    for i, spot_id in enumerate(parking):
        if spot_id in stations:
            raise ConfigError(f"parking spot id {spot_id!r} is also a station id", file=file,
                              line=line_of(parking_items[i], "id"), field=f"{PARKING_KEY}[{i}].id")
    if grid is not None:
        station_items = data if isinstance(data, list) else (data or {}).get(STATIONS_KEY, [])
        _check_on_free_cells(stations, station_items, grid, path, STATIONS_KEY, "station")
        _check_on_free_cells(parking, parking_items, grid, path, PARKING_KEY, "parking spot")
    return stations, parking


def load_stations_file(path: Path, grid: OccupancyGrid | None = None) -> dict[str, Station]:
    """Stations from ``path``; with ``grid``, each must lie on a free cell of it."""
    return load_places_file(path, grid)[0]


def _places_beside(map_path: Path, grid: OccupancyGrid) -> tuple[dict[str, Station], dict[str, Station]]:
    stations_path = map_path.parent / STATIONS_FILE
    return load_places_file(stations_path, grid) if stations_path.is_file() else ({}, {})


def _rasterise(plan: FloorPlan, path: Path) -> OccupancyGrid:
    """The plan at ``RASTER_RESOLUTION_M``, refused first if that is more than the map-size limit."""
    check_map_cells(round(plan.width_m / RASTER_RESOLUTION_M), round(plan.height_m / RASTER_RESOLUTION_M),
                    os.fspath(path), field="outline")
    return plan.rasterise(RASTER_RESOLUTION_M)


def _load_dir(name: str, directory: Path) -> LoadedMap:
    plan_path = directory / FLOOR_PLAN_FILE
    plan: FloorPlan | None = None
    if plan_path.is_file():
        plan = load_floor_plan(plan_path)
        grid = _rasterise(plan, plan_path)
        source = plan_path
    else:
        source = directory / ROS_MAP_FILE
        grid = load_ros_map(source, despeckle=SLAM_SPECKLE_CELLS)
    stations, parking = _places_beside(source, grid)
    return LoadedMap(name, grid, stations, plan, source, parking)


def load_map(spec: str, base_dir: Path | None = None) -> LoadedMap:
    """Load a map by bundled name (``hospital``) or by path to a ROS ``map.yaml`` (relative paths
    against ``base_dir``, default the working directory). A path to a floor_plan.yaml also works."""
    spec = str(spec).strip()
    if not spec:
        raise ConfigError("empty map name; use a bundled name (" + ", ".join(bundled_map_names())
                          + ") or a path to a map.yaml", field="map")
    looks_like_path = os.sep in spec or "/" in spec or spec.endswith((".yaml", ".yml"))
    if not looks_like_path and spec in bundled_map_names():
        return _load_dir(spec, bundled_map_dir(spec))
    path = Path(spec).expanduser()
    if not path.is_absolute():
        path = (Path(base_dir) if base_dir is not None else Path.cwd()) / path
    if path.is_dir():
        if (path / FLOOR_PLAN_FILE).is_file() or (path / ROS_MAP_FILE).is_file():
            return _load_dir(path.name, path)
        raise ConfigError(f"directory holds neither {FLOOR_PLAN_FILE} nor {ROS_MAP_FILE}",
                          file=os.fspath(path), field="map")
    if not path.is_file():
        if not looks_like_path:
            raise ConfigError(f"unknown map {spec!r}; bundled maps: "
                              + (", ".join(bundled_map_names()) or "none")
                              + ", or give a path to a map.yaml", field="map")
        raise ConfigError("map file not found", file=os.fspath(path), field="map")
    if path.name == FLOOR_PLAN_FILE:
        plan = load_floor_plan(path)
        grid = plan.rasterise(RASTER_RESOLUTION_M)
        stations, parking = _places_beside(path, grid)
        return LoadedMap(path.parent.name, grid, stations, plan, path, parking)
    grid = load_ros_map(path, despeckle=SLAM_SPECKLE_CELLS)
    stations, parking = _places_beside(path, grid)
    name = path.stem if path.stem != "map" else path.parent.name
    return LoadedMap(name, grid, stations, None, path, parking)
