"""Find and load a map: a bundled one by name (``hospital``) or a ROS ``map.yaml`` by path.

A bundled map is a directory under ``resources/maps/`` holding a vector ``floor_plan.yaml``
(preferred, rasterised at 0.05 m) or a ROS ``map.yaml``, plus ``stations.yaml``. A ROS map given
by path gets the stations of a ``stations.yaml`` beside it, if there is one, else none.
Every station must lie on a free cell of the map (else a `ConfigError` naming the station). A map
of more than ``MAX_MAP_CELLS`` cells is refused before it is rasterised or decoded.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

import resources.maps
from fsm.config.errors import ConfigError
from fsm.config.fleet_config import Station, parse_stations
from sim.maps.floor_plan import FloorPlan, load_floor_plan
from sim.maps.occupancy_grid import OccupancyGrid
from sim.maps.ros_map import check_map_cells, line_of, load_ros_map, read_yaml_file

BUNDLED_DIR = Path(resources.maps.__file__).resolve().parent
FLOOR_PLAN_FILE = "floor_plan.yaml"
ROS_MAP_FILE = "map.yaml"
STATIONS_FILE = "stations.yaml"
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


def bundled_map_names() -> list[str]:
    """Names of the maps shipped in ``resources/maps/``, sorted."""
    if not BUNDLED_DIR.is_dir():
        return []
    return sorted(p.name for p in BUNDLED_DIR.iterdir()
                  if p.is_dir() and ((p / FLOOR_PLAN_FILE).is_file() or (p / ROS_MAP_FILE).is_file()))


def bundled_map_dir(name: str) -> Path:
    """The directory of bundled map ``name`` (no check that it exists)."""
    return BUNDLED_DIR / name


def load_stations_file(path: Path, grid: OccupancyGrid | None = None) -> dict[str, Station]:
    """Stations from ``path``; with ``grid``, each must lie on a free cell of it."""
    data = read_yaml_file(path)
    stations = parse_stations(data, os.fspath(path))
    if grid is not None:
        items = data if isinstance(data, list) else (data or {}).get("stations", [])
        for i, station in enumerate(stations.values()):
            item = items[i] if i < len(items) else None
            line = line_of(item, "x") if item is not None else None
            if not grid.is_free(station.x_m, station.y_m):
                where = "off the map" if not grid.in_bounds(*grid.world_to_cell(
                    station.x_m, station.y_m)) else "on an occupied or unknown cell"
                raise ConfigError(f"station {station.id!r} at ({station.x_m}, {station.y_m}) is "
                                  f"{where}", file=os.fspath(path), line=line,
                                  field=f"stations[{i}]")
    return stations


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
    stations_path = directory / STATIONS_FILE
    stations = load_stations_file(stations_path, grid) if stations_path.is_file() else {}
    return LoadedMap(name, grid, stations, plan, source)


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
    stations_path = path.parent / STATIONS_FILE
    if path.name == FLOOR_PLAN_FILE:
        plan = load_floor_plan(path)
        grid = _rasterise(plan, path)
        stations = load_stations_file(stations_path, grid) if stations_path.is_file() else {}
        return LoadedMap(path.parent.name, grid, stations, plan, path)
    grid = load_ros_map(path, despeckle=SLAM_SPECKLE_CELLS)
    stations = load_stations_file(stations_path, grid) if stations_path.is_file() else {}
    name = path.stem if path.stem != "map" else path.parent.name
    return LoadedMap(name, grid, stations, None, path)
