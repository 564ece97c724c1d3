"""What a scan means for the next control steps (`assess_scans`): walls, robots, the contact guard."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sim.motion.local_obstacles import (
    CONTACT_GUARD_M,
    HIT_NOTHING_OR_WALL,
    HIT_ROBOT,
    HIT_STANDING_ASIDE,
    ROBOT_STANDOFF_M,
    WALL_MARGIN_M,
    assess_scans,
    speed_limit_mps,
)
from sim.robots.robot_model import load_robot_model

TIAGO = load_robot_model("tiago_base")
RIDGEBACK = load_robot_model("ridgeback")
RANGE_M = 3.0


def scan_with(model, hits: list[tuple[float, float, int]]):
    """A scan whose rays all miss except `hits`: (angle [rad], range from the sensor [m], kind)."""
    angles = np.array([a for a, _, _ in hits] + [math.pi / 2 + 0.3])
    ranges = np.array([r for _, r, _ in hits] + [RANGE_M])
    kinds = np.array([k for _, _, k in hits] + [HIT_NOTHING_OR_WALL], dtype=np.int8)
    return angles, ranges, kinds


def view(model, hits, direction_rad=0.0):
    angles, ranges, kinds = scan_with(model, hits)
    (v,) = assess_scans([model], [direction_rad], ranges, angles, kinds, [RANGE_M], [len(ranges)])
    return v


@pytest.mark.parametrize("model", [TIAGO, RIDGEBACK], ids=lambda m: m.name)
def test_a_wall_straight_ahead_is_its_distance_from_the_footprint_front(model):
    """A disc's corridor ends at its front; a rectangle keeps the wall margin all round."""
    v = view(model, [(0.0, 2.0, HIT_NOTHING_OR_WALL)])
    margin = 0.0 if model.footprint.is_circle else WALL_MARGIN_M
    assert v.ahead_m == pytest.approx(model.lidar_offset_x_m + 2.0 - model.footprint.front_m - margin)


def test_a_robot_ahead_is_kept_a_standoff_further_away_than_a_wall():
    wall = view(TIAGO, [(0.0, 2.0, HIT_NOTHING_OR_WALL)])
    robot = view(TIAGO, [(0.0, 2.0, HIT_ROBOT)])
    assert robot.ahead_m == pytest.approx(wall.ahead_m - ROBOT_STANDOFF_M)
    assert robot.near_m is not None


def test_a_robot_standing_aside_is_not_braked_for_but_still_counts_for_the_contact_guard():
    v = view(TIAGO, [(0.0, 1.0, HIT_STANDING_ASIDE)])
    assert v.ahead_m is None and v.near_m is None
    close = view(TIAGO, [(0.0, TIAGO.radius_m - TIAGO.lidar_offset_x_m + 0.02, HIT_STANDING_ASIDE)])
    assert close.clearance_m == pytest.approx(0.02, abs=1e-9)
    assert speed_limit_mps(close, TIAGO) == 0.0


def test_returns_behind_the_direction_of_motion_do_not_stop_the_robot():
    v = view(RIDGEBACK, [(math.pi, 0.9, HIT_NOTHING_OR_WALL)], direction_rad=0.0)
    assert v.ahead_m is None
    assert speed_limit_mps(v, RIDGEBACK) == RIDGEBACK.max_speed_mps


def test_the_batch_gives_each_robot_what_it_alone_would_get():
    one = view(TIAGO, [(0.1, 1.5, HIT_NOTHING_OR_WALL)])
    two = view(RIDGEBACK, [(-0.2, 2.5, HIT_ROBOT)], direction_rad=0.3)
    a1, r1, k1 = scan_with(TIAGO, [(0.1, 1.5, HIT_NOTHING_OR_WALL)])
    a2, r2, k2 = scan_with(RIDGEBACK, [(-0.2, 2.5, HIT_ROBOT)])
    both = assess_scans([TIAGO, RIDGEBACK], [0.0, 0.3], np.concatenate([r1, r2]), np.concatenate([a1, a2]),
                        np.concatenate([k1, k2]), [RANGE_M, RANGE_M], [len(r1), len(r2)])
    assert both == [one, two]


def robot_frame_hit(model, x_m: float, y_m: float, kind: int = HIT_NOTHING_OR_WALL) -> tuple[float, float, int]:
    """The ray hit of a return at (x, y) in the robot's frame [m] (the sensor sits ahead of the centre)."""
    dx = x_m - model.lidar_offset_x_m
    return math.atan2(y_m, dx), math.hypot(dx, y_m), kind


def test_a_rectangle_moving_aslant_is_swept_exactly_not_as_its_bounding_box():
    """A Ridgeback strafing back and right at 137 degrees. A wall 6 cm beside its right side at
    the front corner is behind the centre in the direction of motion, yet its right side closes
    in on it: ahead, after the 3 cm it may close before the wall margin (a yielding Ridgeback ran
    that corner into a jamb at 0.9 m/s). A jamb 2 cm off its front-left corner, which it moves
    away from, is not ahead (inside the motion's bounding box, it held a Ridgeback in a door)."""
    half_w, half_l = RIDGEBACK.width_m / 2, RIDGEBACK.length_m / 2
    direction = math.radians(-137.0)
    v = view(RIDGEBACK, [robot_frame_hit(RIDGEBACK, 0.46, -half_w - 0.06)], direction_rad=direction)
    assert v.wall_clearance_m == pytest.approx(0.06, abs=1e-9)
    assert v.ahead_m == pytest.approx((0.06 - WALL_MARGIN_M) / math.sin(-direction), abs=1e-9)
    assert speed_limit_mps(v, RIDGEBACK) == 0.0  # well inside the stop gap
    jamb = view(RIDGEBACK, [robot_frame_hit(RIDGEBACK, half_l + 0.014, half_w + 0.014)], direction_rad=direction)
    assert jamb.ahead_m is None
    assert jamb.wall_clearance_m is None  # nor closed in on
    assert speed_limit_mps(jamb, RIDGEBACK) == RIDGEBACK.max_speed_mps


def test_a_wall_alongside_the_motion_does_not_brake_the_robot():
    half_w = RIDGEBACK.width_m / 2
    v = view(RIDGEBACK, [robot_frame_hit(RIDGEBACK, 0.2, -half_w - 0.2)], direction_rad=0.0)
    assert v.ahead_m is None
    assert speed_limit_mps(v, RIDGEBACK) == RIDGEBACK.max_speed_mps


def test_any_robot_in_the_sweep_is_braked_for_at_the_full_deceleration_whatever_the_claims_say():
    """A robot standing aside (the claims leave it out of `ahead_m`) 0.3 m to the side and 0.4 m
    ahead of a TIAGo's centre is inside its sweep grown by the contact guard: the TIAGo is held
    to a speed it can stop from before that guard (soak 8675309 #65: a TIAGo making way ran into
    the Ridgeback it made way for at 0.7 m/s). One 0.4 m to the side is passed at full speed."""
    r = TIAGO.radius_m + CONTACT_GUARD_M
    dx = 0.4 - TIAGO.lidar_offset_x_m
    inside = view(TIAGO, [(math.atan2(0.3, dx), math.hypot(dx, 0.3), HIT_STANDING_ASIDE)])
    assert inside.ahead_m is None
    assert inside.robot_swept_m == pytest.approx(0.4 - math.sqrt(r * r - 0.3 ** 2), abs=1e-9)
    assert speed_limit_mps(inside, TIAGO) == pytest.approx(math.sqrt(2.0 * TIAGO.max_decel_mps2 * inside.robot_swept_m))
    assert speed_limit_mps(inside, TIAGO) < TIAGO.max_speed_mps
    beside = view(TIAGO, [(math.atan2(0.4, dx), math.hypot(dx, 0.4), HIT_STANDING_ASIDE)])
    assert beside.robot_swept_m is None
    assert speed_limit_mps(beside, TIAGO) == TIAGO.max_speed_mps
