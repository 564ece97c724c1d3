"""Vector floor plans: parsing, doors, rasterising, errors; the bundled hospital and its export."""

from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np
import pytest
import yaml

from fsm.config.errors import ConfigError
from sim.maps.export_hospital_map import export_is_current, export_map
from sim.maps.floor_plan import load_floor_plan
from sim.maps.map_loader import bundled_map_dir, bundled_map_names, load_map
from sim.maps.ros_map import load_ros_map
from sim.motion.path_planner import GridPlanner

SMALL_PLAN = """
size_m: [6.0, 4.0]
outer_wall_thickness_m: 0.2
walls:
  - points: [[3.0, 0.0], [3.0, 4.0]]
doors:
  - {at: [3.0, 2.0], width_m: 1.0, name: middle door}
rooms:
  - {name: West, kind: ward, rect: [0, 0, 3, 4]}
  - {name: East, rect: [3, 0, 6, 4]}
furniture:
  - {name: box, rect: [4.0, 0.5, 5.0, 1.0]}
"""


def write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "floor_plan.yaml"
    path.write_text(text)
    return path


def test_small_plan_rasterises(tmp_path: Path) -> None:
    plan = load_floor_plan(write(tmp_path, SMALL_PLAN))
    grid = plan.rasterise(0.05)
    assert grid.shape == (80, 120)
    assert not grid.is_free(0.05, 2.0) and not grid.is_free(5.95, 2.0)  # outer walls
    assert not grid.is_free(3.0, 1.0) and not grid.is_free(3.0, 3.2)  # dividing wall
    assert grid.is_free(3.0, 2.0) and grid.is_free(3.0, 1.55)  # the door gap (1.5-2.5)
    assert not grid.is_free(3.0, 1.45)
    assert not grid.is_free(4.5, 0.75)  # furniture
    assert [r.name for r in plan.rooms] == ["West", "East"]
    assert plan.rooms[0].center == (1.5, 2.0) and plan.rooms[0].polygon.shape == (4, 2)
    assert plan.room_at(4.0, 3.0).name == "East"


@pytest.mark.parametrize("text, field", [
    ("walls: []\n", "size_m"),
    ("size_m: [6, -1]\n", "size_m"),
    ("size_m: [6, 4]\nwalls:\n  - points: [[0, 0]]\n", "walls[0].points"),
    ("size_m: [6, 4]\nwalls:\n  - points: [[0, 0], [1, 'a']]\n", "walls[0].points"),
    ("size_m: [6, 4]\nwalls:\n  - {points: [[0, 0], [1, 0]], thickness_m: 0}\n",
     "walls[0].thickness_m"),
    ("size_m: [6, 4]\nwalls:\n  - points: [[0, 1], [6, 1]]\ndoors:\n  - {at: [2, 3], width_m: 1}\n",
     "doors[0].at"),
    ("size_m: [6, 4]\nwalls:\n  - points: [[0, 1], [6, 1]]\ndoors:\n  - {at: [2, 1]}\n",
     "doors[0].width_m"),
    ("size_m: [6, 4]\nrooms:\n  - {name: A, rect: [2, 2, 1, 3]}\n", "rooms[0].rect"),
    ("size_m: [6, 4]\nrooms:\n  - {name: A, rect: [0, 0, 1, 1]}\n  - {name: A, rect: [1, 1, 2, 2]}\n",
     "rooms[1].name"),
    ("size_m: [6, 4]\nwals: []\n", "wals"),
    ("- not a mapping\n", None),
])
def test_bad_plans_name_file_and_field(tmp_path: Path, text: str, field: str | None) -> None:
    path = write(tmp_path, text)
    with pytest.raises(ConfigError) as err:
        load_floor_plan(path)
    message = str(err.value)
    assert str(path) in message and "\n" not in message
    if field:
        assert field in message


# --- the bundled hospital ---------------------------------------------------------------------
HOSPITAL_DIR = bundled_map_dir("hospital")
RIDGEBACK_RADIUS_M = 0.62  # half-diagonal of 0.96 x 0.79 m


@pytest.fixture(scope="module")
def hospital():
    return load_map("hospital")


def test_hospital_is_bundled(hospital) -> None:
    assert "hospital" in bundled_map_names()
    assert hospital.floor_plan is not None
    assert hospital.grid.width_m >= 40 and hospital.grid.height_m >= 25
    assert hospital.grid.resolution_m == 0.05


def test_hospital_has_the_papers_rooms(hospital) -> None:
    kinds = [r.kind for r in hospital.floor_plan.rooms]
    assert kinds.count("ward") >= 3 and kinds.count("storage") >= 2
    assert kinds.count("staircase") >= 1
    for kind in ("lobby", "pharmacy", "lab", "break_room", "corridor"):
        assert kind in kinds
    for door in hospital.floor_plan.doors:
        assert 1.0 <= door.width_m <= 1.4


def test_hospital_stations_inside_rooms(hospital) -> None:
    assert len(hospital.stations) >= 10
    plan = hospital.floor_plan
    for station in hospital.stations.values():
        room = plan.room_at(station.x_m, station.y_m)
        assert room is not None and room.kind != "corridor", station.id
        assert hospital.grid.footprint_free(station.x_m, station.y_m, RIDGEBACK_RADIUS_M + 0.1)


def test_every_station_pair_reachable_for_a_ridgeback(hospital) -> None:
    planner = GridPlanner(hospital.grid, RIDGEBACK_RADIUS_M)
    stations = list(hospital.stations.values())
    for a, b in itertools.permutations(stations, 2):
        path = planner.plan((a.x_m, a.y_m), (b.x_m, b.y_m))
        assert path is not None, f"{a.id} -> {b.id}"


def test_committed_export_matches_fresh_rasterisation(hospital, tmp_path: Path) -> None:
    committed = load_ros_map(HOSPITAL_DIR / "map.yaml")
    assert np.array_equal(committed.occupied, hospital.grid.occupied)
    assert (committed.resolution_m, committed.origin_x_m, committed.origin_y_m) == \
        (hospital.grid.resolution_m, hospital.grid.origin_x_m, hospital.grid.origin_y_m)
    assert export_is_current("hospital"), "run: python -m sim.maps.export_hospital_map"
    fresh = export_map("hospital", tmp_path)
    assert (tmp_path / "map.pgm").read_bytes() == (HOSPITAL_DIR / "map.pgm").read_bytes()
    assert yaml.safe_load(fresh.read_text()) == yaml.safe_load((HOSPITAL_DIR / "map.yaml").read_text())


def test_load_ros_map_by_path_picks_up_stations(tmp_path: Path, hospital) -> None:
    loaded = load_map("resources/maps/hospital/map.yaml", base_dir=HOSPITAL_DIR.parents[2])
    assert loaded.floor_plan is None and set(loaded.stations) == set(hospital.stations)
    export_map("hospital", tmp_path)
    alone = load_map("map.yaml", base_dir=tmp_path)
    assert alone.stations == {} and alone.grid.shape == hospital.grid.shape


def test_load_map_errors(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match=r"unknown map 'nowhere'.*hospital"):
        load_map("nowhere")
    with pytest.raises(ConfigError, match="not found"):
        load_map("missing/map.yaml", base_dir=tmp_path)
    export_map("hospital", tmp_path)
    (tmp_path / "stations.yaml").write_text("- {id: inwall, x: 0.05, y: 0.05}\n")
    with pytest.raises(ConfigError, match=r"stations.yaml:1: stations\[0\].*inwall"):
        load_map(str(tmp_path / "map.yaml"))
