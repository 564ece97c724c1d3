"""The doorway rule (issue 10): a robot passes any opening its footprint fits with at least 5 cm
to spare on each side, slowly where it is tight; a goal it cannot fit to is found out beforehand,
with the narrowest passage on the way (sim.motion.clearance)."""

from __future__ import annotations

import dataclasses
import itertools
import math

import numpy as np
import pytest

import sim.engine.engine as engine_module
import sim.engine.world_setup as world_setup
from fsm.config.fleet_config import RobotSpec
from sim.maps.map_loader import load_map
from sim.maps.occupancy_grid import OccupancyGrid
from sim.motion import clearance
from sim.motion.clearance import (
    MIN_SIDE_GAP_M,
    ClearanceMap,
    planning_radius_m,
    required_opening_m,
)
from sim.motion.local_obstacles import (
    CONTACT_GUARD_M,
    TIGHT_SPEED_MPS,
    ObstacleView,
    assess_scans,
    speed_limit_mps,
)
from sim.motion.path_planner import GridPlanner
from sim.robots.robot_model import load_robot_model
from sim.world.scenario import ScheduledTask, load_scenario

MODELS = ("tiago_base", "ridgeback")
RES = 0.05


@pytest.fixture(scope="module")
def models():
    return {m: load_robot_model(m) for m in MODELS}


def wall_with_door(door_m: float, *, offset_cells: int = 0) -> OccupancyGrid:
    """A 6 x 6 m room split by a wall (y 2.9-3.1 m) with one door `door_m` wide."""
    n = round(6.0 / RES)
    occ = np.zeros((n, n), dtype=bool)
    occ[0, :] = occ[-1, :] = occ[:, 0] = occ[:, -1] = True
    occ[58:62, :] = True
    width = round(door_m / RES)
    x0 = 40 + offset_cells
    occ[58:62, x0:x0 + width] = False
    return OccupancyGrid(occ, RES, 0.0, 0.0)


# --- the rule ---------------------------------------------------------------------------------
def test_required_openings(models) -> None:
    assert required_opening_m(models["tiago_base"]) == pytest.approx(0.54 + 2 * MIN_SIDE_GAP_M)
    assert required_opening_m(models["ridgeback"]) == pytest.approx(0.79 + 2 * MIN_SIDE_GAP_M)
    # the planner's hard test (radius + half a cell, on cell-centre clearance) is the rule
    assert planning_radius_m(models["ridgeback"], RES) + RES / 2 == pytest.approx(0.79 / 2 + MIN_SIDE_GAP_M)


@pytest.mark.parametrize("offset_cells", [0, 1])  # the door's middle on or off a planning cell's centre
@pytest.mark.parametrize("door_m, fits", [(0.90, True), (0.80, False)])
def test_ridgeback_plans_through_a_door_it_fits_with_5_cm_to_spare(models, door_m, fits, offset_cells) -> None:
    grid = wall_with_door(door_m, offset_cells=offset_cells)
    planner = GridPlanner(grid, planning_radius_m(models["ridgeback"], RES), 0.1)
    path = planner.plan((2.4, 1.2), (2.4, 4.8))
    assert (path is not None) == fits
    if path is not None:  # through the door square to it: the crossing is straight and centred
        middle = 2.0 + offset_cells * RES + door_m / 2
        crossing = [p for p in path.points if 2.5 < p[1] < 3.5]
        assert crossing and all(abs(x - middle) < 0.03 for x, _ in crossing)


@pytest.mark.parametrize("name", ["hospital", "aws_hospital"])
@pytest.mark.parametrize("model", MODELS)
def test_every_station_pair_is_reachable_by_both_models(name, model, models) -> None:
    loaded = load_map(name)
    planner = GridPlanner(loaded.grid, planning_radius_m(models[model], loaded.grid.resolution_m), 0.1)
    stations = list(loaded.stations.values()) + list(loaded.parking.values())
    bad = [(a.id, b.id) for a, b in itertools.combinations(stations, 2)
           if planner.plan((a.x_m, a.y_m), (b.x_m, b.y_m)) is None]
    assert bad == []


# --- local checks: walls beside a fitting footprint do not stop it; tight means slow --------
def _scan_beside_walls(model, gap_m: float):
    """Returns of two walls running along the direction of motion, `gap_m` beside the footprint."""
    half = clearance.half_width_m(model)
    xs = np.linspace(-0.3, 2.0, 60)
    pts = [(x, s * (half + gap_m)) for x in xs for s in (-1.0, 1.0)]
    px = np.array([p[0] for p in pts]) - model.lidar_offset_x_m
    py = np.array([p[1] for p in pts])
    return np.hypot(px, py), np.arctan2(py, px), np.zeros(len(pts), dtype=np.int8)


def _assess(model, ranges, angles, kinds) -> ObstacleView:
    return assess_scans([model], [0.0], ranges, angles, kinds, [10.0], [len(ranges)])[0]


@pytest.mark.parametrize("model", MODELS)
def test_walls_5_cm_beside_the_footprint_slow_it_but_do_not_stop_it(models, model) -> None:
    m = models[model]
    ranges, angles, kinds = _scan_beside_walls(m, MIN_SIDE_GAP_M)
    view = _assess(m, ranges, angles, kinds)
    assert view.ahead_m is None
    assert speed_limit_mps(view, m) == pytest.approx(TIGHT_SPEED_MPS)
    wide = _assess(m, *_scan_beside_walls(m, 0.5))
    assert speed_limit_mps(wide, m) == pytest.approx(m.max_speed_mps)


def test_a_robot_as_close_as_a_wall_may_be_still_stops(models) -> None:
    m = models["tiago_base"]
    assert speed_limit_mps(ObstacleView(clearance_m=0.03, wall_clearance_m=0.03), m) > 0.0
    assert speed_limit_mps(ObstacleView(clearance_m=0.03, robot_clearance_m=0.03), m) == 0.0
    assert CONTACT_GUARD_M > 0.03


def test_a_vanishing_limit_is_a_stop(models) -> None:
    """Creeping ever slower towards the stop gap never ends; a stop lets a robot turn to its path."""
    m = models["tiago_base"]
    from sim.motion.local_obstacles import STOP_GAP_M
    assert speed_limit_mps(ObstacleView(ahead_m=STOP_GAP_M + 1e-4), m) == 0.0


# --- driving alone through doors (the engine with the doorway rule) -------------------------
def test_the_engine_plans_a_round_robot_with_the_rule_and_a_rectangle_wider_where_it_can() -> None:
    """A TIAGo's planner keeps its centre its radius plus the gap off walls: planned with its bare
    radius, a path round a robot standing aside ran 5 mm off a wall, where the obstacle check held
    it until its task failed (soak 1618033 hospital #0). A Ridgeback keeps the wider radius it had
    (`sim.engine.world_setup.planning_radius_m`) where that gets it there, and has a second
    planner with the rule for the rest (the AWS world's 0.90 m single doors)."""
    engine = engine_module.Engine(load_scenario("paper_aws"))
    try:
        res = engine.world.grid.resolution_m
        for r in engine.traffic.robots.values():
            model = r.nav.model
            rule = planning_radius_m(model, res)
            wider = model.inscribed_radius_m + world_setup.RECT_TURNING_ALLOWANCE_M
            if model.footprint.is_circle:
                assert r.nav.roomy_planner.robot_radius_m == pytest.approx(rule, abs=1e-3)
                assert r.nav.tight_planner is None
            else:
                assert r.nav.roomy_planner.robot_radius_m == pytest.approx(wider, abs=1e-3)
                assert r.nav.tight_planner is not None
                assert r.nav.tight_planner.robot_radius_m == pytest.approx(rule, abs=1e-3)
    finally:
        engine.close()


def test_a_ridgeback_uses_its_tight_planner_only_where_the_roomy_one_does_not_get_there() -> None:
    """Along the AWS world's corridors the roomy planner; into a room behind a 0.90 m door, and out
    of that door, the tight one."""
    engine = engine_module.Engine(load_scenario("paper_aws"))
    try:
        nav = next(r.nav for r in engine.traffic.robots.values() if not r.nav.model.footprint.is_circle)
        st = engine.world.stations
        corridor = nav.planner_for((st["reception"].x_m, st["reception"].y_m),
                                   (st["elevator_lobby"].x_m, st["elevator_lobby"].y_m))
        into_room = nav.planner_for((st["reception"].x_m, st["reception"].y_m),
                                    (st["storage_nw"].x_m, st["storage_nw"].y_m))
        out_of_door = nav.planner_for((-2.80, -10.05), (st["reception"].x_m, st["reception"].y_m))
        assert corridor is nav.roomy_planner
        assert into_room is nav.tight_planner and out_of_door is nav.tight_planner
        assert not nav.roomy_planner.reachable((st["reception"].x_m, st["reception"].y_m),
                                               (st["storage_nw"].x_m, st["storage_nw"].y_m))
    finally:
        engine.close()


def drive_alone(map_name: str, model: str, start: str, goal: str):
    base = load_scenario("paper")
    scenario = dataclasses.replace(
        base, name="alone", map=map_name, stations=(), robots=(RobotSpec("r", model, start),),
        tasks=(ScheduledTask("r", goal, 5, "delivery", 0.0, 0.0),),
        options=dataclasses.replace(base.options, max_sim_time_s=120.0))
    engine = engine_module.Engine(scenario)
    try:
        engine.run()
        task = engine.all_tasks()[0]
        return task.status.value, task.reason, engine.metrics.robot_wall_collisions
    finally:
        engine.close()


@pytest.mark.slow
@pytest.mark.parametrize("map_name, model, start, goal", [
    # the hospital's 1.4 m doors: out of Ward D, along the corridors, into Ward C
    ("hospital", "ridgeback", "ward_d", "ward_c"),
    # the AWS world's 1.45 m ward doors (the stuck Ridgeback)
    ("aws_hospital", "ridgeback", "reception", "ward_w2"),
    # the AWS world's 0.90 m single doors: both ends, and a Ridgeback in (5.5 cm a side)
    ("aws_hospital", "tiago_base", "storage_nw", "supply_ne"),
    ("aws_hospital", "ridgeback", "elevator_lobby", "storage_nw"),
])
def test_alone_through_doors(map_name, model, start, goal) -> None:
    assert drive_alone(map_name, model, start, goal) == ("completed", None, 0)


@pytest.mark.slow
def test_ridgeback_through_two_single_doors_alone() -> None:
    """Out of one 0.90 m door and into another, 5.5 cm a side: it stalled at the first when a turn
    swung its rear corner onto the jamb behind it (`sim.motion.wall_sweep`)."""
    assert drive_alone("aws_hospital", "ridgeback", "storage_nw", "supply_ne") == ("completed", None, 0)


# --- refusing what cannot fit -----------------------------------------------------------------
def test_reach_names_the_narrowest_passage(models) -> None:
    grid = wall_with_door(0.80)
    cmap = ClearanceMap(grid)
    assert cmap.reach(models["tiago_base"], (2.4, 1.2), (2.4, 4.8)).reachable
    reach = cmap.reach(models["ridgeback"], (2.4, 1.2), (2.4, 4.8))
    assert not reach.reachable
    assert reach.narrowest_m == pytest.approx(0.80, abs=0.051)
    x, y = reach.narrowest_xy
    assert abs(x - 2.4) < 0.1 and 2.85 < y < 3.15
    line = reach.reason(clearance.robot_width_m(models["ridgeback"]))
    assert "0.79 m wide" in line and "0.89 m" in line and f"({x:.2f}, {y:.2f})" in line and "\n" not in line
    assert reach.reason(0.79) == line and cmap.reach(models["tiago_base"], (2.4, 1.2), (2.4, 4.8)).reason(0.54) is None


def test_reach_of_an_enclosed_goal(models) -> None:
    grid = wall_with_door(0.0)
    reach = ClearanceMap(grid).reach(models["tiago_base"], (2.4, 1.2), (2.4, 4.8))
    assert not reach.reachable and reach.narrowest_m is None
    assert "no path" in reach.reason(0.54)


def test_reach_agrees_with_the_planner_on_both_maps(models) -> None:
    for name in ("hospital", "aws_hospital"):
        loaded = load_map(name)
        cmap = ClearanceMap(loaded.grid)
        first = next(iter(loaded.stations.values()))
        for model in models.values():
            for st in loaded.stations.values():
                assert cmap.reach(model, (first.x_m, first.y_m), (st.x_m, st.y_m)).reachable, (name, st.id)


def test_reach_is_fast_enough_for_assignment(models) -> None:
    import time
    loaded = load_map("aws_hospital")
    cmap = ClearanceMap(loaded.grid)
    a, b = loaded.stations["reception"], loaded.stations["recovery_ward_s"]
    t0 = time.perf_counter()
    cmap.reach(models["ridgeback"], (a.x_m, a.y_m), (b.x_m, b.y_m))
    assert time.perf_counter() - t0 < 2.0
    assert math.isfinite(cmap.bottleneck((a.x_m, a.y_m), (b.x_m, b.y_m))[0])
