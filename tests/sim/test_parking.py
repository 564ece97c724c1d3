"""Parking spots in stations.yaml (`LoadedMap.parking`) and the bundled AWS hospital map."""

from __future__ import annotations

import itertools
import math
from pathlib import Path

import pytest

from fsm.config.errors import ConfigError
from sim.maps.map_loader import bundled_map_dir, bundled_map_names, load_map
from sim.motion.path_planner import GridPlanner
from sim.traffic.geometry import distance_to_polyline

MAPS = ("hospital", "aws_hospital")
LARGEST_FLEET = 8  # the most robots a soak scenario has (benchmarks/soak.py); the paper's had 3
PARKING_APART_M = 2.0  # two robots parked on neighbouring spots stay clear of each other


def test_aws_hospital_is_bundled_with_its_licence() -> None:
    assert "aws_hospital" in bundled_map_names()
    directory = bundled_map_dir("aws_hospital")
    assert "MIT No Attribution" in (directory / "LICENSE").read_text() or \
        "without restriction" in (directory / "LICENSE").read_text()
    assert (directory / "NOTICE").read_text().strip()
    loaded = load_map("aws_hospital")
    assert (loaded.grid.nx, loaded.grid.ny) == (520, 1140)
    assert loaded.grid.origin_x_m == pytest.approx(-13.0) and loaded.grid.origin_y_m == pytest.approx(-35.5)
    assert len(loaded.stations) == 12


@pytest.mark.parametrize("name", MAPS)
def test_parking_spots_out_of_the_way(name: str) -> None:
    """One spot per robot of the largest soak fleet (with fewer, the robots without a home stood
    idle where their last task ended, on stations and in doorways), >= 1 m from walls, >= 2.5 m
    from every station, >= 1.4 m from every station-to-station path (so a parked robot blocks
    nobody) and >= 2 m from each other."""
    loaded = load_map(name)
    assert len(loaded.parking) >= LARGEST_FLEET
    for a, b in itertools.combinations(loaded.parking.values(), 2):
        assert math.hypot(a.x_m - b.x_m, a.y_m - b.y_m) >= PARKING_APART_M, (a.id, b.id)
    clearance = loaded.grid.distance_to_obstacle_m()
    planner = GridPlanner(loaded.grid, 0.27, 0.1)
    stations = list(loaded.stations.values())
    paths = [planner.plan((a.x_m, a.y_m), (b.x_m, b.y_m)) for a, b in itertools.combinations(stations, 2)]
    assert all(p is not None for p in paths)
    for spot in loaded.parking.values():
        ix, iy = loaded.grid.world_to_cell(spot.x_m, spot.y_m)
        assert clearance[iy, ix] >= 1.0, spot.id
        assert min(math.hypot(s.x_m - spot.x_m, s.y_m - spot.y_m) for s in stations) >= 2.5, spot.id
        assert min(distance_to_polyline(spot.x_m, spot.y_m, p.points) for p in paths) >= 1.4, spot.id


def _write_map(tmp_path: Path, stations_text: str) -> Path:
    (tmp_path / "map.pgm").write_bytes(b"P5\n20 20\n255\n" + bytes([254]) * 400)
    (tmp_path / "map.yaml").write_text("image: map.pgm\nresolution: 0.5\norigin: [0.0, 0.0, 0.0]\n"
                                       "negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n")
    (tmp_path / "stations.yaml").write_text(stations_text)
    return tmp_path / "map.yaml"


def test_parking_loaded_from_a_ros_map_directory(tmp_path: Path) -> None:
    path = _write_map(tmp_path, "stations:\n  - {id: a, x: 2, y: 2}\nparking:\n  - {id: p1, x: 8, y: 8, yaw: 1.5}\n")
    loaded = load_map(str(path))
    assert list(loaded.stations) == ["a"]
    assert loaded.parking["p1"].x_m == 8 and loaded.parking["p1"].yaw_rad == 1.5


def test_a_plain_station_list_has_no_parking(tmp_path: Path) -> None:
    assert load_map(str(_write_map(tmp_path, "- {id: a, x: 2, y: 2}\n"))).parking == {}


@pytest.mark.parametrize("text, match", [
    ("stations:\n  - {id: a, x: 2, y: 2}\nparking:\n  - {id: p1, x: 80, y: 8}\n",
     r"stations.yaml:4: parking\[0\]: parking spot 'p1' at \(80.0, 8.0\) is off the map"),
    ("stations:\n  - {id: a, x: 2, y: 2}\nparking:\n  - {id: a, x: 8, y: 8}\n",
     r"stations.yaml:4: parking\[0\].id: parking spot id 'a' is also a station id"),
    ("stations:\n  - {id: a, x: 2, y: 2}\nparking:\n  - {id: p1, y: 8}\n",
     r"stations.yaml:4: parking\[0\].x: missing required field"),
    ("stations:\n  - {id: a, x: 2, y: 2}\nparking: 3\n", r"stations.yaml:3: parking: "),
    ("stations:\n  - {id: a, x: 2, y: 2}\nparking:\n  - {id: p1, x: 8, y: 8}\nhomes: []\n",
     r"stations.yaml:5: homes: unknown field"),
])
def test_bad_parking_is_one_line_naming_file_and_field(tmp_path: Path, text: str, match: str) -> None:
    with pytest.raises(ConfigError, match=match) as info:
        load_map(str(_write_map(tmp_path, text)))
    assert "\n" not in str(info.value)
