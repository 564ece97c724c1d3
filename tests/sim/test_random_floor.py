"""benchmarks/random_floor.py: generated floors load, hold what a soak needs, and a seed is a floor."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from benchmarks import random_floor
from sim.maps.map_loader import load_map
from sim.motion.clearance import planning_radius_m
from sim.motion.path_planner import GridPlanner
from sim.robots.robot_model import load_robot_model

SEEDS = (1, 3)  # seed 1's first draw is rejected (the soak's anchor): the redraw is covered too
FILES = ("floor_plan.yaml", "stations.yaml", "README.md")


@pytest.fixture(scope="module")
def floors(random_floor_made) -> dict[int, tuple[Path, dict]]:
    return {seed: random_floor_made(seed) for seed in SEEDS}


@pytest.mark.parametrize("seed", SEEDS)
def test_floor_loads_with_stations_doors_and_parking(floors, seed) -> None:
    directory, info = floors[seed]
    loaded = load_map(str(directory))
    assert loaded.floor_plan is not None and info["validation"]["ok"]
    assert len(loaded.stations) >= random_floor.MIN_STATIONS == 8
    assert len(loaded.stations) == info["stations"] and len(loaded.parking) == info["parking"]
    assert random_floor.MIN_PARKING <= len(loaded.parking) <= random_floor.PARKING_SPOTS
    assert loaded.floor_plan.doors and min(d.width_m for d in loaded.floor_plan.doors) >= 0.90
    clearance = loaded.grid.distance_to_obstacle_m()
    for place in [*loaded.stations.values(), *loaded.parking.values()]:
        ix, iy = loaded.grid.world_to_cell(place.x_m, place.y_m)
        assert clearance[iy, ix] >= 1.0, place.id
    for spot in loaded.parking.values():
        assert min(math.hypot(s.x_m - spot.x_m, s.y_m - spot.y_m) for s in loaded.stations.values()) >= 2.5


@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.parametrize("model", ["tiago_base", "ridgeback"])
def test_every_station_reachable_by_both_models(floors, seed, model) -> None:
    """With the doorway rule's radius, as tests/sim/test_doorways.py checks the bundled maps (one
    field: the planning graph is undirected, so reaching one station means every pair)."""
    loaded = load_map(str(floors[seed][0]))
    planner = GridPlanner(loaded.grid, planning_radius_m(load_robot_model(model), loaded.grid.resolution_m), 0.1)
    places = [*loaded.stations.values(), *loaded.parking.values()]
    first = (places[0].x_m, places[0].y_m)
    assert [p.id for p in places if not planner.reachable((p.x_m, p.y_m), first)] == []


def test_a_seed_gives_byte_identical_files(floors, tmp_path) -> None:
    seed = SEEDS[0]
    random_floor.make_floor(seed, tmp_path, out_label="DIR")
    for name in FILES:
        assert (tmp_path / name).read_bytes() == (floors[seed][0] / name).read_bytes(), name
    assert (tmp_path / "floor_plan.yaml").read_bytes() != (floors[SEEDS[1]][0] / "floor_plan.yaml").read_bytes()


@pytest.mark.parametrize("argv, message", [
    (["--seed", "-1", "--out", "X"], "--seed: must be >= 0, got -1"),
    (["--seed", "one", "--out", "X"], "--seed: expected a whole number, got 'one'"),
    (["--out", "X"], "the following arguments are required: --seed"),
])
def test_bad_arguments_are_one_line(argv, message, capsys) -> None:
    with pytest.raises(SystemExit) as info:
        random_floor.main(argv)
    assert info.value.code == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1


def test_out_that_is_a_file_is_refused(tmp_path, capsys) -> None:
    (tmp_path / "f").write_text("")
    with pytest.raises(SystemExit):
        random_floor.main(["--seed", "1", "--out", str(tmp_path / "f")])
    assert "is not a directory" in capsys.readouterr().err
