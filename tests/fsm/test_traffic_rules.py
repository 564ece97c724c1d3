"""Traffic rules (paper Sect. 4.2) at the edges of every threshold."""

from __future__ import annotations

import math
import random

import pytest

from fsm import constants as C
from fsm.traffic_rules import (
    LEFT,
    RIGHT,
    Pose,
    YieldTarget,
    crossing,
    crossing_angle,
    gives_way,
    head_on,
    pass_released,
    wrap_angle,
    yield_released,
    yield_target,
)

PI = math.pi


def _random_pose(rng: random.Random, span_m: float = 5.0) -> Pose:
    return Pose(rng.uniform(-span_m, span_m), rng.uniform(-span_m, span_m), rng.uniform(-4.0, 4.0))


# --- wrap_angle ----------------------------------------------------------------------------

@pytest.mark.parametrize("a, expected", [
    (0.0, 0.0), (PI, PI), (-PI, PI), (3 * PI, PI), (-3 * PI, PI), (PI / 2, PI / 2),
    (-PI / 2, -PI / 2), (2 * PI + 0.1, 0.1), (-2 * PI - 0.1, -0.1), (PI + 0.1, -PI + 0.1),
])
def test_wrap_angle(a: float, expected: float) -> None:
    assert wrap_angle(a) == pytest.approx(expected, abs=1e-12)


def test_wrap_angle_range() -> None:
    rng = random.Random(1)
    for _ in range(2000):
        w = wrap_angle(rng.uniform(-50.0, 50.0))
        assert -PI < w <= PI


# --- head_on (rule 1) ----------------------------------------------------------------------

@pytest.mark.parametrize("distance_m, expected", [
    (3.99, True), (4.0, True), (4.01, False), (0.5, True), (10.0, False),
])
def test_head_on_distance_edge(distance_m: float, expected: bool) -> None:
    a = Pose(0.0, 0.0, 0.0)
    b = Pose(distance_m, 0.0, PI)
    assert head_on(a, b) is expected
    assert head_on(b, a) is expected


@pytest.mark.parametrize("yaw_error_rad, expected", [
    (0.0, True), (0.26, True), (-0.26, True), (0.28, False), (-0.28, False), (1.0, False),
])
def test_head_on_yaw_tolerance_edge(yaw_error_rad: float, expected: bool) -> None:
    a = Pose(0.0, 0.0, 0.0)
    b = Pose(3.0, 0.0, PI + yaw_error_rad)
    assert head_on(a, b) is expected
    assert head_on(b, a) is expected


def test_head_on_needs_each_ahead_of_the_other() -> None:
    # opposite headings but moving apart: each is behind the other
    assert not head_on(Pose(0.0, 0.0, PI), Pose(3.0, 0.0, 0.0))
    # b ahead of a, but a is behind b (b faces away... same heading is not opposite anyway)
    assert not head_on(Pose(0.0, 0.0, 0.0), Pose(3.0, 0.0, 0.0))
    # laterally offset but still ahead of each other: head on
    assert head_on(Pose(0.0, 0.0, 0.0), Pose(3.0, 1.0, PI))
    # exactly abreast (x = 0 in the other's frame) is not "ahead" (strictly positive)
    assert not head_on(Pose(0.0, 0.0, PI / 2), Pose(1.0, 0.0, -PI / 2))


def test_head_on_symmetric_random() -> None:
    rng = random.Random(42)
    hits = 0
    for _ in range(5000):
        a = _random_pose(rng)
        # bias half the samples toward opposite headings so both outcomes are exercised
        b = _random_pose(rng)
        if rng.random() < 0.5:
            b = Pose(b.x, b.y, a.yaw + PI + rng.uniform(-0.4, 0.4))
        assert head_on(a, b) == head_on(b, a)
        hits += head_on(a, b)
    assert hits > 100


# --- crossing (rule 2) ---------------------------------------------------------------------

def _crossing_pair(angle_rad: float) -> tuple[Pose, Pose]:
    """a along +x from the origin; b's 2 m segment crosses a's at its middle (1, 0)."""
    a = Pose(0.0, 0.0, 0.0)
    b = Pose(1.0 - math.cos(angle_rad), -math.sin(angle_rad), angle_rad)
    return a, b


@pytest.mark.parametrize("angle_rad, expected", [
    (1.46, False), (1.48, True), (PI / 2, True), (2.0, True), (2.86, True), (2.88, False),
    (0.5, False), (3.0, False),
])
def test_crossing_angle_edges(angle_rad: float, expected: bool) -> None:
    a, b = _crossing_pair(angle_rad)
    assert crossing_angle(a, b) == pytest.approx(angle_rad)
    assert crossing(a, b) is expected
    assert crossing(b, a) is expected
    assert pass_released(a, b) is (not expected)


@pytest.mark.parametrize("start_y, expected", [
    (-2.0, True),    # b's end point touches a's segment at (1, 0)
    (-2.01, False),  # just misses it
    (0.0, True),     # b's start lies on a's segment
    (0.01, False),   # b starts just beyond it (moving away)
])
def test_crossing_segments_touch_or_miss(start_y: float, expected: bool) -> None:
    a = Pose(0.0, 0.0, 0.0)
    b = Pose(1.0, start_y, PI / 2)
    assert crossing(a, b) is expected
    assert crossing(b, a) is expected


@pytest.mark.parametrize("end_x, expected", [(2.0, True), (2.01, False)])
def test_crossing_lookahead_length_edge(end_x: float, expected: bool) -> None:
    # b's segment is the vertical x = end_x; a's 2 m look-ahead ends at x = 2.0
    a = Pose(0.0, 0.0, 0.0)
    b = Pose(end_x, -1.0, PI / 2)
    assert crossing(a, b) is expected


def test_crossing_symmetric_random() -> None:
    rng = random.Random(7)
    hits = 0
    for _ in range(5000):
        a, b = _random_pose(rng, 2.5), _random_pose(rng, 2.5)
        assert crossing(a, b) == crossing(b, a)
        hits += crossing(a, b)
    assert hits > 50


def test_collinear_segments_do_not_cross() -> None:
    # same line, opposite headings: angle pi, outside the range even though segments overlap
    assert not crossing(Pose(0.0, 0.0, 0.0), Pose(1.0, 0.0, PI))


# --- gives_way -----------------------------------------------------------------------------

@pytest.mark.parametrize("a_prio, a_rem, b_prio, b_rem, a_id, b_id, expected", [
    (3, 10.0, 5, 1.0, "r1", "r2", True),     # lower priority gives way
    (5, 1.0, 3, 10.0, "r1", "r2", False),
    (4, 2.0, 4, 8.0, "r1", "r2", True),      # equal priority: smaller remaining gives way
    (4, 8.0, 4, 2.0, "r1", "r2", False),
    (4, 5.0, 4, 5.0, "r1", "r2", False),     # full tie: the later id gives way
    (4, 5.0, 4, 5.0, "r2", "r1", True),
    (4, 5.0, 4, 5.0, "r1", "r1", False),     # identical: nobody
    (None, 0.0, 0, 100.0, "r1", "r2", True),  # idle gives way to any task
    (0, 100.0, None, 0.0, "r1", "r2", False),
    (None, 1.0, None, 2.0, "r1", "r2", False),  # two idle robots: no need
    (None, 2.0, None, 1.0, "r2", "r1", False),
    (9, 0.0, 0, 99.0, "z", "a", False),
])
def test_gives_way_table(a_prio: int | None, a_rem: float, b_prio: int | None, b_rem: float,
                         a_id: str, b_id: str, expected: bool) -> None:
    assert gives_way(a_prio, a_rem, b_prio, b_rem, a_id=a_id, b_id=b_id) is expected


def test_gives_way_exactly_one_of_a_pair() -> None:
    rng = random.Random(3)
    prios = [None, *range(C.PRIORITY_MIN, C.PRIORITY_MAX + 1)]
    for _ in range(5000):
        pa, pb = rng.choice(prios), rng.choice(prios)
        ra, rb = rng.choice([1.0, 2.0, 2.5]), rng.choice([1.0, 2.0, 2.5])
        ia, ib = rng.choice(["r1", "r2", "r3"]), rng.choice(["r1", "r2", "r3"])
        ab = gives_way(pa, ra, pb, rb, a_id=ia, b_id=ib)
        ba = gives_way(pb, rb, pa, ra, a_id=ib, b_id=ia)
        if (pa is None and pb is None) or (pa, ra, ia) == (pb, rb, ib):
            assert not ab and not ba
        else:
            assert ab != ba


@pytest.mark.parametrize("bad", [-1, 10])
def test_gives_way_rejects_bad_priority(bad: int) -> None:
    with pytest.raises(ValueError, match=r"outside 0\.\.9"):
        gives_way(bad, 1.0, 3, 1.0)


# --- yield_target ---------------------------------------------------------------------------

def _free(x: float, y: float) -> bool:
    return True


def test_yield_target_prefers_the_side_the_lpr_is_on() -> None:
    hpr = Pose(4.0, 0.0, PI)  # moving toward -x: its left is -y
    lpr_on_hprs_right = Pose(0.0, 0.3, 0.0)
    t = yield_target(lpr_on_hprs_right, hpr, _free)
    assert t is not None
    assert t.side == RIGHT
    assert (t.x, t.y) == pytest.approx((0.0, 0.3 + C.YIELD_SIDESTEP_M))
    assert t.yaw == pytest.approx(PI / 2)  # HPR's yaw - 90 degrees, wrapped
    lpr_on_hprs_left = Pose(0.0, -0.3, 0.0)
    t = yield_target(lpr_on_hprs_left, hpr, _free)
    assert t is not None and t.side == LEFT
    assert (t.x, t.y) == pytest.approx((0.0, -0.3 - C.YIELD_SIDESTEP_M))
    assert t.yaw == pytest.approx(-PI / 2)


def test_yield_target_on_the_line_keeps_to_the_lprs_right() -> None:
    hpr = Pose(4.0, 0.0, PI)
    t = yield_target(Pose(0.0, 0.0, 0.0), hpr, _free)
    assert t is not None
    # LPR heads +x, its right is -y, which is the HPR's left
    assert t.side == LEFT and t.y == pytest.approx(-C.YIELD_SIDESTEP_M)


def test_yield_target_turn_is_relative_to_the_hpr_direction() -> None:
    hpr = Pose(3.0, 3.0, -3 * PI / 4)
    lpr = Pose(0.2, 0.0, PI / 4)
    t = yield_target(lpr, hpr, _free)
    assert t is not None
    assert abs(wrap_angle(t.yaw - hpr.yaw)) == pytest.approx(C.YIELD_TURN_RAD)
    assert math.hypot(t.x - lpr.x, t.y - lpr.y) == pytest.approx(C.YIELD_SIDESTEP_M)


def test_yield_target_falls_back_to_the_other_side() -> None:
    hpr = Pose(4.0, 0.0, PI)
    lpr = Pose(0.0, 0.3, 0.0)  # prefers +y
    t = yield_target(lpr, hpr, lambda x, y: y < 0.3)
    assert t is not None and t.side == LEFT and t.y == pytest.approx(0.3 - C.YIELD_SIDESTEP_M)


def test_yield_target_checks_the_midpoint() -> None:
    hpr = Pose(4.0, 0.0, PI)
    lpr = Pose(0.0, 0.3, 0.0)
    # a thin wall between 0.5 and 0.7 on the preferred side: the target is free, the way is not
    t = yield_target(lpr, hpr, lambda x, y: not 0.5 < y < 0.7)
    assert t is not None and t.side == LEFT


def test_yield_target_none_when_both_sides_blocked() -> None:
    calls: list[tuple[float, float]] = []

    def blocked(x: float, y: float) -> bool:
        calls.append((x, y))
        return False

    assert yield_target(Pose(0.0, 0.3, 0.0), Pose(4.0, 0.0, PI), blocked) is None
    assert calls  # both sides were asked about


def test_yield_target_is_a_frozen_value() -> None:
    t = YieldTarget(1.0, 2.0, 0.5, LEFT)
    with pytest.raises(AttributeError):
        t.x = 3.0  # type: ignore[misc]


# --- releases -------------------------------------------------------------------------------

@pytest.mark.parametrize("hpr_x, clearance_m, expected", [
    (1.0, 0.0, False),   # the HPR is at the leave point: not yet passed
    (0.99, 0.0, True),   # just past it (HPR moves toward -x)
    (2.0, 0.0, False),   # still before it
    (0.5, 0.5, False),   # passed by exactly the clearance: not "more than"
    (0.49, 0.5, True),
])
def test_yield_released(hpr_x: float, clearance_m: float, expected: bool) -> None:
    hpr = Pose(hpr_x, 0.0, PI)
    assert yield_released((1.0, 0.7), hpr, clearance_m) is expected


def test_pass_released_when_hpr_moved_on() -> None:
    lpr = Pose(1.0, -1.0, PI / 2)
    assert not pass_released(lpr, Pose(0.0, 0.0, 0.0))
    assert pass_released(lpr, Pose(1.5, 0.0, 0.0))  # the HPR is past the LPR's route
