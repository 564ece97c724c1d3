"""One straight step that parts two robots jammed inside each other's turning circles."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from sim.engine.engine import Engine
from sim.traffic.giving_way import GiveWayAction, GivingWay
from sim.traffic.step_apart import (
    STEP_CLEAR_M,
    STEP_GAP_M,
    _gap_along_m,
    _outline,
    _wall_gap_along_m,
    _wall_margin_m,
    step_apart_route,
)
from sim.world.scenario import load_scenario
from tests.sim.scenario_factory import robot, task, write_scenario


def exact_wall_gap_m(grid, fp, yaw: float, x: float, y: float) -> float:
    """The distance from a rectangle's outline (points 5 mm apart) to the nearest blocked cell's
    square, by brute force over the cells within 1.5 m [m]."""
    hl, hw = fp.length_m / 2, fp.width_m / 2
    corners = np.array([[-hl, -hw], [hl, -hw], [hl, hw], [-hl, hw], [-hl, -hw]])
    local = np.vstack([a + np.linspace(0, 1, 200, endpoint=False)[:, None] * (b - a)
                       for a, b in itertools.pairwise(corners)])
    c, s = math.cos(yaw), math.sin(yaw)
    pts = local @ np.array([[c, s], [-s, c]]) + np.array([x, y])
    res = grid.resolution_m
    iy, ix = np.nonzero(grid.occupied)
    cx, cy = grid.origin_x_m + (ix + 0.5) * res, grid.origin_y_m + (iy + 0.5) * res
    near = np.hypot(cx - x, cy - y) < 1.5
    cx, cy = cx[near], cy[near]
    dx = np.maximum(np.abs(pts[:, 0][:, None] - cx[None, :]) - res / 2, 0.0)
    dy = np.maximum(np.abs(pts[:, 1][:, None] - cy[None, :]) - res / 2, 0.0)
    return float(np.hypot(dx, dy).min())


def outline_gap_m(e: Engine, mover: str, other: str, step: np.ndarray) -> float:
    """The smallest gap between the two robots' outlines while `mover` takes `step` [m]."""
    fm, fo = e.traffic.robots[mover].nav.footprint, e.traffic.robots[other].nav.footprint
    pm, po = e.physics.pose(mover), e.physics.pose(other)
    return _gap_along_m(fm, pm[2], _outline(fm, pm[2]), fo, po, _outline(fo, po[2]) + np.array(po[:2]),
                        tuple(step[0]), tuple(step[1]))


@pytest.fixture
def side_by_side(tmp_path):
    """Two Ridgebacks abreast in the 2.6 m south corridor, heading opposite ways (soak 5150 #50)."""
    robots = [robot("a", "ridgeback", 20.55, 9.27, 3.11), robot("b", "ridgeback", 20.70, 8.24, -0.04)]
    e = Engine(load_scenario(write_scenario(tmp_path, "abreast", robots, [], stations=[])))
    yield e
    e.physics.close()


def test_the_step_parts_the_turning_circles_and_keeps_clear_of_the_other_all_along(side_by_side):
    e = side_by_side
    ra, rb = e.traffic.robots["a"], e.traffic.robots["b"]
    pa, pb = e.physics.pose("a"), e.physics.pose("b")
    step = step_apart_route(e.traffic._grid, rb, pb, ra, pa, [])
    assert step is not None and step.shape == (2, 2)
    assert np.allclose(step[0], pb[:2])
    parted = rb.nav.footprint.bounding_radius_m + ra.nav.footprint.bounding_radius_m + STEP_CLEAR_M
    assert math.hypot(step[1][0] - pa[0], step[1][1] - pa[1]) >= parted
    # the corridor leaves no room across it: the step runs along it, past the other's side
    assert abs(step[1][1] - pb[1]) < 0.2
    assert outline_gap_m(e, "b", "a", step) >= STEP_GAP_M


def test_no_step_towards_a_third_robot_close_by(side_by_side):
    """With a third robot just ahead along the corridor, the step goes the other way."""
    e = side_by_side
    ra, rb = e.traffic.robots["a"], e.traffic.robots["b"]
    pa, pb = e.physics.pose("a"), e.physics.pose("b")
    ahead = (pb[0] + 1.4, pb[1], rb.nav.footprint.bounding_radius_m)
    step = step_apart_route(e.traffic._grid, rb, pb, ra, pa, [ahead])
    assert step is not None and step[1][0] < pb[0]


def test_boxed_in_there_is_no_step(side_by_side):
    """Third robots close on both sides along the corridor: no step fits (None)."""
    e = side_by_side
    ra, rb = e.traffic.robots["a"], e.traffic.robots["b"]
    pa, pb = e.physics.pose("a"), e.physics.pose("b")
    r = rb.nav.footprint.bounding_radius_m
    assert step_apart_route(e.traffic._grid, rb, pb, ra, pa, [(pb[0] + 1.3, pb[1], r), (pb[0] - 1.3, pb[1], r)]) is None


def test_a_round_robot_steps_straight_away_and_keeps_clear_of_a_rectangle(tmp_path):
    """A TIAGo jammed beside a Ridgeback (round: it may turn anywhere, so any heading will do):
    its step parts their turning circles and keeps 0.1 m off the Ridgeback's outline all along."""
    robots = [robot("rb", "ridgeback", 20.5, 9.2, 0.0), robot("ti", "tiago_base", 20.6, 8.3, 0.0)]
    e = Engine(load_scenario(write_scenario(tmp_path, "mixed", robots, [], stations=[])))
    try:
        rb, ti = e.traffic.robots["rb"], e.traffic.robots["ti"]
        prb, pti = e.physics.pose("rb"), e.physics.pose("ti")
        step = step_apart_route(e.traffic._grid, ti, pti, rb, prb, [])
        assert step is not None
        parted = ti.nav.footprint.bounding_radius_m + rb.nav.footprint.bounding_radius_m + STEP_CLEAR_M
        assert math.hypot(step[1][0] - prb[0], step[1][1] - prb[1]) >= parted
        assert outline_gap_m(e, "ti", "rb", step) >= STEP_GAP_M
    finally:
        e.physics.close()


def test_closer_than_the_gap_beside_the_other_the_step_does_not_run_along_its_side(tmp_path):
    """Two Ridgebacks abreast 0.05 m apart (claims let robots stand closer than their margins): a
    step along the other's side, or towards it, would not widen that 0.05 m; the step leads away
    from it, and the gap never shrinks on the way (a first version asked for STEP_GAP_M all along,
    start included, and so found no step for such a pair at all)."""
    robots = [robot("a", "ridgeback", 20.0, 19.9, 0.0), robot("b", "ridgeback", 20.0, 19.06, 0.0)]
    e = Engine(load_scenario(write_scenario(tmp_path, "tight", robots, [], stations=[])))
    try:
        ra, rb = e.traffic.robots["a"], e.traffic.robots["b"]
        pa, pb = e.physics.pose("a"), e.physics.pose("b")
        step = step_apart_route(e.traffic._grid, rb, pb, ra, pa, [])
        assert step is not None and step[1][1] < pb[1] - 0.1
        # the gap where it starts: it only widens
        assert outline_gap_m(e, "b", "a", step) == pytest.approx(0.05, abs=1e-6)
    finally:
        e.physics.close()


def test_turned_closer_to_a_wall_than_its_margin_it_still_steps_and_never_nears_the_wall(tmp_path):
    """Hospital soak 20261224 #68: an idle Ridgeback pulled over beside the north corridor's south
    wall, turned 43 degrees, its corner 5 cm from the wall (inside the 3 cm margin a strafing
    outline keeps off wall cells, measured to their centres), and a p1 Ridgeback abreast of it. A
    first version asked every step to keep the margin from its very start, found none, and the p1
    stood 280 s to the end of the run. Now the step only must not bring it nearer the wall."""
    robots = [robot("idle", "ridgeback", 13.68, 18.74, -2.43), robot("busy", "ridgeback", 13.56, 19.87, 3.06)]
    e = Engine(load_scenario(write_scenario(tmp_path, "by_the_wall", robots, [task("busy", "storage_a", 1)],
                                            stations=[])))
    try:
        e.step(0.05)  # the busy one's task starts (it ranks before the idle one)
        ri, rb = e.traffic.robots["idle"], e.traffic.robots["busy"]
        pi, pb = e.physics.pose("idle"), e.physics.pose("busy")
        fp, grid = ri.nav.footprint, e.traffic._grid
        outline = _outline(fp, pi[2])
        at_start = _wall_gap_along_m(grid, fp, outline, pi[0], pi[1], pi[0], pi[1])
        assert at_start < _wall_margin_m(grid, fp)  # the case: already inside the margin
        step = step_apart_route(grid, ri, pi, rb, pb, [])
        assert step is not None
        (x0, y0), (x1, y1) = step.tolist()
        assert math.hypot(x1 - pb[0], y1 - pb[1]) >= math.hypot(x0 - pb[0], y0 - pb[1]) + 0.1
        # measured apart from the code under test: the outline's exact distance to the wall
        # cells' squares, every centimetre along; it never falls below where it starts
        gaps = [exact_wall_gap_m(grid, fp, pi[2], x0 + f * (x1 - x0), y0 + f * (y1 - y0))
                for f in np.linspace(0.0, 1.0, 111)]
        assert min(gaps) >= gaps[0] - 0.005, (gaps[0], min(gaps))
        # and the step is strafed: the rectangle keeps its heading beside the wall
        stage = e.traffic
        rows = stage._poses().tolist()
        stage.giving["idle"] = GivingWay("busy", GiveWayAction.MAKE_WAY, 0.0, (), (-1.0, 0.0, -1.0, 1.0),
                                         (pi[0], pi[1]))
        stage._step_apart(("busy", "idle"), 0.0, rows, stage._ranks(rows), lambda name: None)
        assert np.allclose(ri.nav.path, step)
        assert ri.nav.mode.name == "SIDESTEP" and ri.nav.follower.align_yaw_to_motion is False
        assert outline_gap_m(e, "idle", "busy", step) >= min(STEP_GAP_M, outline_gap_m(e, "idle", "busy", step[[0, 0]]))
    finally:
        e.physics.close()

