"""The hot loop's fast paths give exactly what the plain numpy forms they replaced gave.

Each reference below is the earlier implementation, kept here verbatim as the specification: the
fast path must agree with it bit for bit (the simulation's behaviour fingerprints depend on it),
on the bundled hospital map and on random inputs, edge cases included (off the map, exactly
axis-aligned directions, cell boundaries)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sim.maps.map_loader import load_map
from sim.motion.fine_clearance import FineClearance
from sim.motion.navigation import RobotNavigator
from sim.motion.path_planner import GridPlanner
from sim.motion.planning_graph import PlanningGraph
from sim.motion.tight_passages import CHORD_TIGHT_M, _narrowest_chord, narrowest_chord_below
from sim.motion.wall_sweep import CORRIDOR_STEP_M, DiscWallSweep, WallSweep, _MapWalls
from sim.robots.robot_model import load_robot_model

SEED = 20261225


@pytest.fixture(scope="module")
def hospital():
    return load_map("hospital").grid


def corridor_clear_reference(walls: _MapWalls, x: float, y: float, dc: float, ds: float, guard_m: float,
                             look_m: float) -> bool:
    grid = walls.grid
    steps = np.arange(0.0, look_m + CORRIDOR_STEP_M, CORRIDOR_STEP_M)
    ix = np.floor((x + steps * dc - grid.origin_x_m) / grid.resolution_m).astype(np.int64)
    iy = np.floor((y + steps * ds - grid.origin_y_m) / grid.resolution_m).astype(np.int64)
    if ix.min() < 0 or iy.min() < 0 or ix.max() >= grid.nx or iy.max() >= grid.ny:
        return False
    need = walls._bound_m + guard_m + 0.75 * grid.resolution_m + 0.5 * CORRIDOR_STEP_M
    return bool(walls.grid.distance_to_obstacle_m()[iy, ix].min() > need)


def random_lines(grid, n: int, rng: np.random.Generator):
    """(x, y, dc, ds) over the map and a little beyond it, some directions exactly on an axis."""
    x0, y0, x1, y1 = grid.bounds_m
    for k in range(n):
        x = float(rng.uniform(x0 - 1.0, x1 + 1.0))
        y = float(rng.uniform(y0 - 1.0, y1 + 1.0))
        if k % 5 == 0:  # on a cell boundary
            x = grid.origin_x_m + round((x - grid.origin_x_m) / grid.resolution_m) * grid.resolution_m
        a = float(rng.uniform(-math.pi, math.pi)) if k % 7 else float(rng.integers(-2, 3)) * math.pi / 2
        yield x, y, math.cos(a), math.sin(a)


@pytest.mark.parametrize("model", ["tiago_base", "ridgeback"])
def test_corridor_clear_agrees_with_the_numpy_form(hospital, model):
    footprint = load_robot_model(model).footprint
    walls = DiscWallSweep(hospital, footprint.radius_m) if footprint.is_circle else WallSweep(hospital, footprint)
    rng = np.random.default_rng(SEED)
    answers = []
    for x, y, dc, ds in random_lines(hospital, 4000, rng):
        guard = float(rng.choice([0.03, 0.06, float(rng.uniform(0.0, 0.4))]))
        look = float(rng.choice([1.15, 1.158, float(rng.uniform(0.0, 3.0))]))
        expected = corridor_clear_reference(walls, x, y, dc, ds, guard, look)
        assert walls._corridor_clear(x, y, dc, ds, guard, look) is expected, (x, y, dc, ds, guard, look)
        answers.append(expected)
    assert 0.1 < np.mean(answers) < 0.9  # both answers were tested, many times


def segment_reference(fine: FineClearance, a: np.ndarray, b: np.ndarray) -> float:
    length = float(np.hypot(*(b - a)))
    n = max(2, math.ceil(length / (0.5 * fine.grid.resolution_m)) + 1)
    t = np.linspace(0.0, 1.0, n)
    px = a[0] + t * (b[0] - a[0])
    py = a[1] + t * (b[1] - a[1])
    ix = np.floor((px - fine.grid.origin_x_m) / fine.grid.resolution_m).astype(np.int64)
    iy = np.floor((py - fine.grid.origin_y_m) / fine.grid.resolution_m).astype(np.int64)
    ix_lo, ix_hi = (ix[0], ix[-1]) if ix[0] <= ix[-1] else (ix[-1], ix[0])
    iy_lo, iy_hi = (iy[0], iy[-1]) if iy[0] <= iy[-1] else (iy[-1], iy[0])
    if ix_lo < 0 or iy_lo < 0 or ix_hi >= fine.grid.nx or iy_hi >= fine.grid.ny:
        return 0.0
    return float(fine.clear[iy, ix].min())


def test_segment_clearance_agrees_with_the_numpy_form(hospital):
    fine = FineClearance(hospital, 0.3)
    rng = np.random.default_rng(SEED)
    lines = list(random_lines(hospital, 6000, rng))
    for k, (x, y, dc, ds) in enumerate(lines):
        length = [0.0, 0.01, float(rng.uniform(0.0, 2.0)), float(rng.uniform(0.0, 30.0))][k % 4]
        a = np.array([x, y])
        b = np.array([x + length * dc, y + length * ds])
        assert fine.segment(a, b) == segment_reference(fine, a, b), (a, b)
    # ends on and just off the map's edges (the bounds test moved before the floor)
    x0, y0, x1, y1 = hospital.bounds_m
    eps = 1e-12
    for ax, ay in [(x0, y0), (x0 - eps, y0 + 5.0), (x1, y0 + 5.0), (x1 - eps, y0 + 5.0), (x0 + 5.0, y1),
                   (x0 + 5.0, y1 - eps), (x0 + 5.0, y0 - eps)]:
        for bx, by in [(x0 + 10.0, y0 + 10.0), (ax, ay), (x1 - 1e-9, y1 - 1e-9)]:
            a, b = np.array([ax, ay]), np.array([bx, by])
            assert fine.segment(a, b) == segment_reference(fine, a, b), (a, b)


def node_at_reference(graph: PlanningGraph, x: float, y: float) -> tuple[int, float]:
    ix = math.floor((x - graph.grid.origin_x_m) / graph.resolution_m)
    iy = math.floor((y - graph.grid.origin_y_m) / graph.resolution_m)
    if not (0 <= ix < graph.shape[1] and 0 <= iy < graph.shape[0]):
        return -1, math.inf
    if graph.free[iy, ix]:
        return int(graph.node_of[iy, ix]), 0.0
    return int(graph._escape_node[iy, ix]), float(graph._escape_dist_m[iy, ix])


def test_node_lookup_and_cells_agree_with_the_numpy_forms(hospital):
    graph = GridPlanner(hospital, 0.3).graph
    rng = np.random.default_rng(SEED)
    free_seen = 0
    for x, y, _dc, _ds in random_lines(hospital, 20000, rng):
        node, escape = graph.node_at(x, y)
        expected = node_at_reference(graph, x, y)
        assert (node, escape) == expected and type(node) is int and type(escape) is float, (x, y)
        free_seen += escape == 0.0
        assert hospital.world_to_cell(x, y) == (int(np.floor((x - hospital.origin_x_m) / hospital.resolution_m)),
                                                int(np.floor((y - hospital.origin_y_m) / hospital.resolution_m)))
    assert 1000 < free_seen < 19000


def test_the_nearest_wall_transform_is_made_once_per_map_and_is_the_feature_transform(hospital):
    from scipy import ndimage

    first, second = FineClearance(hospital, 0.25), FineClearance(hospital, 0.35)
    assert first.nearest_wall_xy(20.0, 19.25) == second.nearest_wall_xy(20.0, 19.25)
    assert hospital.nearest_blocked_cell() is hospital.nearest_blocked_cell()  # cached on the grid
    _d, indices = ndimage.distance_transform_edt(~hospital.occupied, return_indices=True)
    assert np.array_equal(hospital.nearest_blocked_cell(), indices)


def test_a_replan_from_where_the_last_one_was_made_gives_the_planners_answer_again(hospital):
    model = load_robot_model("tiago_base")
    planner = GridPlanner(hospital, 0.3)
    nav = RobotNavigator("r", model, planner)
    calls = []
    plan = planner.plan

    def counting(*args, **kwargs):
        calls.append(args)
        return plan(*args, **kwargs)

    planner.plan = counting  # type: ignore[method-assign]
    pose, goal = (14.0, 19.25, 0.0), (46.5, 19.25)
    assert nav.set_goal(1, goal, pose, 0.0)
    first = nav.path
    assert nav.replan((14.0, 19.25, 1.0), 1.0)  # the same place (the heading is no part of a plan)
    assert len(calls) == 1 and nav.path is not first and np.array_equal(nav.path, first)
    assert np.array_equal(nav.path, plan(pose[:2], goal).points)
    nav.replan((14.0, 19.25 + 1e-12, 0.0), 2.0)  # anywhere else: asked again
    nav.replan((14.0, 19.25, 0.0), 3.0, blocked=[(30.0, 19.25, 0.3)])  # blocked: always asked
    assert len(calls) == 3 and nav.replan((14.0, 19.25 + 1e-12, 0.0), 4.0)  # the last unblocked request
    assert len(calls) == 3
    nav.replan((14.0, 19.25, 0.0), 4.0)  # only the last request is kept
    assert len(calls) == 4 and np.array_equal(nav.path, first)
    nav.goal_xy = (13.0, 19.25)
    nav.replan((14.0, 19.25, 0.0), 5.0)  # another goal: asked
    assert calls[-1][1] == (13.0, 19.25)


def test_a_one_off_goal_gets_the_complete_fields_path_from_the_bounded_search(hospital):
    bounded, reference = GridPlanner(hospital, 0.3, cache_size=4), GridPlanner(hospital, 0.3, cache_size=4)
    reference._one_off_field = lambda goal, start: None  # type: ignore[method-assign]  # always the complete field
    rng = np.random.default_rng(SEED)
    free = np.argwhere(~hospital.inflated(0.35))
    found = 0
    for k in range(120):
        iy, ix = free[rng.integers(len(free))]
        sx, sy = hospital.cell_center(int(ix), int(iy))
        r, a = float(rng.uniform(0.5, 8.0) if k % 4 else rng.uniform(5.0, 40.0)), float(rng.uniform(-math.pi, math.pi))
        goal = (sx + r * math.cos(a), sy + r * math.sin(a))
        got, expected = bounded.plan((sx, sy), goal), reference.plan((sx, sy), goal)
        assert (got is None) == (expected is None), ((sx, sy), goal)
        if got is not None and expected is not None:
            assert got.points.tobytes() == expected.points.tobytes() and got.length_m == expected.length_m
            found += 1
    assert found > 50 and bounded.one_off_searches > 40 and reference.one_off_searches == 0


def test_a_tie_on_the_path_is_not_forced():
    from scipy.sparse import csr_matrix
    from scipy.sparse.csgraph import dijkstra

    from sim.motion.bounded_field import path_is_forced

    # goal 0 -> 1 -> 3 and 0 -> 2 -> 3: the start 3 is reached the same way through 1 and 2
    for w2, forced in ((1.0, False), (1.5, True)):
        edges = csr_matrix(([1.0, w2, 1.0, 1.0], ([0, 0, 1, 2], [1, 2, 3, 3])), shape=(4, 4))
        dist, pred = dijkstra(edges, directed=True, indices=0, return_predecessors=True)
        assert path_is_forced(edges.tocsc(), dist, pred, 3, 0) is forced


@pytest.mark.parametrize("map_name", ["hospital", "aws_hospital"])
def test_a_chord_shorter_than_a_width_is_the_narrowest_chord_where_that_is_shorter(map_name):
    """The march cut short at the width less the point's clearance finds exactly the full march's
    chord whenever that one is shorter than the width, and none otherwise."""
    grid = load_map(map_name).grid
    rng = np.random.default_rng(SEED)
    short = 0
    for radius_m in (0.27, 0.42):
        fine = FineClearance(grid, radius_m)
        width_m = 2.0 * (fine.hard_m + CHORD_TIGHT_M)  # what a start in a tight passage asks
        iy, ix = np.nonzero((fine.clear >= fine.hard_m) & (fine.clear < fine.hard_m + 0.2))
        for k in rng.choice(len(ix), 300, replace=False).tolist():
            x = grid.origin_x_m + (ix[k] + 0.5) * grid.resolution_m
            y = grid.origin_y_m + (iy[k] + 0.5) * grid.resolution_m
            full = _narrowest_chord(fine, x, y)
            want = full if full is not None and full[2] < width_m else None
            assert narrowest_chord_below(fine, x, y, width_m) == want, (x, y)
            short += want is not None
    assert short > 0  # some points do have a short chord: the comparison is not all None
