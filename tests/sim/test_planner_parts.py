"""The planner's parts on their own: the fine map's hard test, the planning graph, tight passages
and smoothing (`GridPlanner` end to end is in test_path_planner.py)."""

from __future__ import annotations

from itertools import pairwise

import numpy as np
import pytest

from sim.maps.occupancy_grid import OccupancyGrid
from sim.motion.fine_clearance import FineClearance
from sim.motion.path_smoothing import clear_of_blocked, shortcut
from sim.motion.planning_graph import BLOCKED_WEIGHT, PlanningGraph
from sim.motion.tight_passages import straighten_tight
from tests.sim.test_path_planner import RES, two_rooms

RADIUS_M = 0.27


@pytest.fixture()
def fine() -> FineClearance:
    return FineClearance(two_rooms(), RADIUS_M)


def through_the_door(fine: FineClearance) -> tuple[np.ndarray, np.ndarray]:
    """A grid-like path along y = 1.3 (off the door's middle, y 1-2.2) from x 3 to 7, and its
    clearances."""
    xs = np.arange(3.0, 7.01, 0.1)
    raw = np.column_stack([xs, np.full_like(xs, 1.3)])
    return raw, np.array([fine.at(x, y) for x, y in raw])


def test_fine_clearance_is_the_inflation_test(fine: FineClearance) -> None:
    assert fine.hard_m == pytest.approx(RADIUS_M + 0.5 * RES)
    assert fine.at(2.0, 3.0) == pytest.approx(1.85)  # 1.9 m to the wall at x 4.9, between centres
    assert fine.at(5.0, 3.0) == 0.0 and fine.at(-1.0, -1.0) == 0.0  # in the wall; off the map
    assert fine.segment(np.array([2.0, 3.0]), np.array([8.0, 3.0])) == 0.0  # through the wall
    assert fine.segment(np.array([2.0, 1.6]), np.array([8.0, 1.6])) == pytest.approx(0.6)  # door middle
    assert fine.segment(np.array([2.0, 1.6]), np.array([20.0, 1.6])) == 0.0  # leaves the map
    wall = fine.nearest_wall_xy(4.5, 3.0)
    assert wall is not None and wall == pytest.approx((4.925, 3.025))
    assert FineClearance(OccupancyGrid(np.zeros((10, 10), dtype=bool), RES), RADIUS_M).nearest_wall_xy(0.2, 0.2) is None


def test_planning_graph_nodes_components_and_blocked_edges(fine: FineClearance) -> None:
    graph = PlanningGraph(fine, RADIUS_M, 0.1, 4.0, 0.35)
    left, escape_m = graph.node_at(2.0, 3.0)
    right, _ = graph.node_at(8.0, 3.0)
    assert left >= 0 and escape_m == 0.0 and graph.node_center(left) == pytest.approx((2.05, 3.05))
    assert graph.component[left] == graph.component[right]  # through the door
    assert graph.node_at(-5.0, 0.0) == (-1, np.inf)
    inside_wall, escape_m = graph.node_at(5.0, 3.0)
    assert inside_wall >= 0 and 0.0 < escape_m <= 0.35  # escapes to the nearest free cell
    # a circle around the start is ignored; one on the way makes the edges into it prohibitive
    assert graph.blocked_edges([(2.0, 3.0, 0.3)], (2.0, 3.0), (8.0, 3.0)) is None
    blocked = graph.blocked_edges([(3.0, 3.0, 0.3)], (2.0, 3.0), (8.0, 3.0))
    covered, _ = graph.node_at(3.0, 3.0)
    assert blocked is not None
    assert blocked[:, covered].max() == pytest.approx(graph.edges[:, covered].max() + BLOCKED_WEIGHT)
    assert blocked[:, left].max() == pytest.approx(graph.edges[:, left].max())  # elsewhere unchanged


def test_a_sealed_room_is_another_component() -> None:
    graph = PlanningGraph(FineClearance(two_rooms(sealed_room=True), RADIUS_M), RADIUS_M, 0.1, 4.0, 0.35)
    outside, _ = graph.node_at(8.0, 1.5)
    inside, _ = graph.node_at(8.5, 4.5)
    assert graph.component[outside] != graph.component[inside]


def test_a_tight_passage_is_crossed_on_a_straight_anchored_line(fine: FineClearance) -> None:
    raw, raw_clear = through_the_door(fine)
    out, anchors = straighten_tight(fine, raw, raw_clear)
    assert len(anchors) == 3  # the line's two ends and its middle
    lo, hi = int(anchors[0]), int(anchors[-1])
    line = out[lo:hi + 1]
    direction = (line[-1] - line[0]) / np.hypot(*(line[-1] - line[0]))
    off_line = (line - line[0]) @ np.array([-direction[1], direction[0]])
    assert np.abs(off_line).max() < 1e-9  # straight
    assert np.array_equal(out[:lo], raw[:lo]) and np.array_equal(out[hi + 1:], raw[hi + 1:])
    assert all(fine.segment(a, b) >= fine.hard_m for a, b in pairwise(out[lo - 1:hi + 2]))


def test_shortcuts_skip_no_anchor(fine: FineClearance) -> None:
    raw, raw_clear = through_the_door(fine)
    assert len(shortcut(fine, raw, raw_clear, robot_radius_m=RADIUS_M, margin_m=0.1,
                        escape=False, circles=None)) == 2  # the line is free: start and goal
    out, anchors = straighten_tight(fine, raw, raw_clear)
    smoothed = shortcut(fine, out, raw_clear, robot_radius_m=RADIUS_M, margin_m=0.1,
                        escape=False, circles=None, anchors=anchors)
    for k in anchors:
        assert any(np.array_equal(p, out[k]) for p in smoothed)
    escaped = shortcut(fine, raw, raw_clear, robot_radius_m=RADIUS_M, margin_m=0.1,
                       escape=True, circles=None)
    assert np.array_equal(escaped[1], raw[1])  # the escape leg is kept


def test_clear_of_blocked_ignores_circles_around_an_end() -> None:
    a, b = np.array([0.0, 0.0]), np.array([4.0, 0.0])
    assert clear_of_blocked(a, b, None, RADIUS_M)
    assert not clear_of_blocked(a, b, [(2.0, 0.4, 0.2)], RADIUS_M)  # 0.4 < 0.2 + radius
    assert clear_of_blocked(a, b, [(2.0, 0.5, 0.2)], RADIUS_M)
    assert clear_of_blocked(a, b, [(0.0, 0.0, 0.2)], RADIUS_M)  # holds the start
