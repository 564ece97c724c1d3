"""The movement rules of Safin et al. 2021, Sect. 4.2, as pure geometry.

Rule 1 (state YIELD): two robots moving toward each other within 4 m; the lower priority robot
(LPR) turns 90 degrees relative to the higher priority robot's (HPR) direction of motion, moves
70 cm aside, and rejoins its route once the HPR is behind the point where the LPR left it.

Rule 2 (state PASS): the 2 m look-ahead segments of two robots intersect at an angle in
[1.47, 2.87] rad; the LPR stops until the condition no longer holds.

Who is the LPR is decided by `gives_way` (task priority, then remaining path length, Sect. 4.2).

Conventions: positions in metres in the map frame; `yaw` is the robot's direction of *motion*
(radians, map frame, counter-clockwise from +x). Every threshold is a named constant from
`fsm.constants`.

People are not modelled here. The paper gives humans (patients, guests, staff) a priority
"always higher than that of the robots" and leaves human detection and avoidance to future work
(Sect. 4.2 and Conclusions); so do we.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

from fsm.constants import (
    CROSSING_ANGLE_MAX_RAD,
    CROSSING_ANGLE_MIN_RAD,
    CROSSING_LOOKAHEAD_M,
    HEAD_ON_YAW_TOLERANCE_RAD,
    PRIORITY_MAX,
    PRIORITY_MIN,
    SEGMENT_TOUCH_TOLERANCE_M2,
    YIELD_SIDESTEP_M,
    YIELD_TRIGGER_DISTANCE_M,
    YIELD_TURN_RAD,
)

__all__ = [
    "LEFT",
    "RIGHT",
    "Pose",
    "YieldTarget",
    "crossing",
    "crossing_angle",
    "gives_way",
    "head_on",
    "pass_released",
    "wrap_angle",
    "yield_released",
    "yield_target",
]

LEFT = "left"  # a YieldTarget side: to the left of the HPR's direction of motion
RIGHT = "right"  # ... to its right


@dataclass(frozen=True)
class Pose:
    """A robot's planar pose.

    x, y: position in the map frame [m]
    yaw: direction of motion in the map frame [rad]
    """

    x: float
    y: float
    yaw: float


@dataclass(frozen=True)
class YieldTarget:
    """Where a yielding LPR should drive to (rule 1).

    x, y: target position in the map frame [m]
    yaw: the turned direction of motion (HPR's direction +/- 90 degrees) [rad], in (-pi, pi]
    side: `LEFT` or `RIGHT` of the HPR's direction of motion
    """

    x: float
    y: float
    yaw: float
    side: str


def wrap_angle(a: float) -> float:
    """`a` [rad] wrapped into (-pi, pi]."""
    r = math.remainder(a, math.tau)  # exact, odd, in [-pi, pi]
    return math.pi if r <= -math.pi else r


def _yaw_difference(a: Pose, b: Pose) -> float:
    """Absolute angle between the two directions of motion, in [0, pi]; exactly symmetric."""
    return abs(wrap_angle(a.yaw - b.yaw))


def _forward_offset(origin: Pose, x: float, y: float) -> float:
    """x coordinate of the point (x, y) in the frame of `origin` (ahead of it when > 0) [m]."""
    return (x - origin.x) * math.cos(origin.yaw) + (y - origin.y) * math.sin(origin.yaw)


def head_on(a: Pose, b: Pose) -> bool:
    """Rule 1 trigger: `a` and `b` move toward each other within reach (symmetric).

    True when all of:
    - their distance is <= YIELD_TRIGGER_DISTANCE_M;
    - their directions of motion are opposite within HEAD_ON_YAW_TOLERANCE_RAD, i.e.
      |wrap(a.yaw - b.yaw - pi)| <= tolerance (computed as pi - |wrap(a.yaw - b.yaw)|, the same
      quantity, so that swapping a and b gives bit-identical results);
    - each lies strictly ahead of the other (positive x in the other's frame).
    """
    if math.hypot(b.x - a.x, b.y - a.y) > YIELD_TRIGGER_DISTANCE_M:
        return False
    if math.pi - _yaw_difference(a, b) > HEAD_ON_YAW_TOLERANCE_RAD:
        return False
    return _forward_offset(a, b.x, b.y) > 0.0 and _forward_offset(b, a.x, a.y) > 0.0


def _lookahead_end(p: Pose) -> tuple[float, float]:
    return (p.x + CROSSING_LOOKAHEAD_M * math.cos(p.yaw),
            p.y + CROSSING_LOOKAHEAD_M * math.sin(p.yaw))


def _orientation(px: float, py: float, qx: float, qy: float, rx: float, ry: float) -> int:
    """Sign of the turn p -> q -> r: +1 left, -1 right, 0 collinear (within the tolerance)."""
    cross = (qx - px) * (ry - py) - (qy - py) * (rx - px)
    if abs(cross) <= SEGMENT_TOUCH_TOLERANCE_M2:
        return 0
    return 1 if cross > 0 else -1


def _within_box(px: float, py: float, qx: float, qy: float, rx: float, ry: float) -> bool:
    """Whether r (known collinear with p-q) lies within the bounding box of segment p-q."""
    return min(px, qx) <= rx <= max(px, qx) and min(py, qy) <= ry <= max(py, qy)


def _segments_intersect(p1: tuple[float, float], p2: tuple[float, float],
                        q1: tuple[float, float], q2: tuple[float, float]) -> bool:
    """Closed-segment intersection: a shared point counts, including an endpoint touching."""
    o1 = _orientation(*p1, *p2, *q1)
    o2 = _orientation(*p1, *p2, *q2)
    o3 = _orientation(*q1, *q2, *p1)
    o4 = _orientation(*q1, *q2, *p2)
    if o1 * o2 < 0 and o3 * o4 < 0:
        return True  # proper crossing
    return ((o1 == 0 and _within_box(*p1, *p2, *q1))
            or (o2 == 0 and _within_box(*p1, *p2, *q2))
            or (o3 == 0 and _within_box(*q1, *q2, *p1))
            or (o4 == 0 and _within_box(*q1, *q2, *p2)))


def crossing_angle(a: Pose, b: Pose) -> float:
    """Angle between the two directions of motion, in [0, pi] [rad] (the rule 2 angle)."""
    return _yaw_difference(a, b)


def crossing(a: Pose, b: Pose) -> bool:
    """Rule 2 trigger: the robots' routes cross (symmetric).

    The route of a robot is the segment from its position CROSSING_LOOKAHEAD_M along its
    direction of motion. True when the two closed segments share a point (touching counts: an
    endpoint lying on the other segment is a crossing; a rounding tolerance of
    SEGMENT_TOUCH_TOLERANCE_M2 applies) and the angle between the directions of motion, in
    [0, pi], lies in [CROSSING_ANGLE_MIN_RAD, CROSSING_ANGLE_MAX_RAD] inclusive.
    """
    angle = crossing_angle(a, b)
    if not CROSSING_ANGLE_MIN_RAD <= angle <= CROSSING_ANGLE_MAX_RAD:
        return False
    return _segments_intersect((a.x, a.y), _lookahead_end(a), (b.x, b.y), _lookahead_end(b))


def _check_priority(priority: int | None, name: str) -> None:
    if priority is not None and not PRIORITY_MIN <= priority <= PRIORITY_MAX:
        raise ValueError(f"{name}={priority!r} is outside {PRIORITY_MIN}..{PRIORITY_MAX}")


def gives_way(a_priority: int | None, a_remaining_m: float, b_priority: int | None,
              b_remaining_m: float, *, a_id: str = "", b_id: str = "") -> bool:
    """Whether robot a must give way to robot b (a is the LPR of the pair).

    a_priority, b_priority: the priority (0..9, 9 most urgent) of each robot's ongoing task, or
        None for an idle robot
    a_remaining_m, b_remaining_m: remaining path length to each robot's station [m]
    a_id, b_id: robot names, used only to break an exact tie

    Order of the rules:
    1. two idle robots never need to give way (False both ways);
    2. an idle robot gives way to any robot with a task;
    3. the lower priority gives way (Sect. 4.2);
    4. equal priorities: the robot with the *smaller* remaining path length gives way (Sect. 4.2:
       otherwise the robot farthest from its station would give way ever more often);
    5. equal priority and equal remaining length: the robot whose id sorts later
       (lexicographically greater string) gives way, so "robot_1" keeps right of way over
       "robot_2". Identical ids with everything else equal: False both ways.
    Hence exactly one of gives_way(a, b) and gives_way(b, a) is true unless both robots are idle
    or the two argument sets are identical.
    """
    _check_priority(a_priority, "a_priority")
    _check_priority(b_priority, "b_priority")
    if a_priority is None or b_priority is None:
        return a_priority is None and b_priority is not None
    if a_priority != b_priority:
        return a_priority < b_priority
    if a_remaining_m != b_remaining_m:
        return a_remaining_m < b_remaining_m
    return a_id > b_id


def _offset(p: Pose, direction: float, distance: float) -> tuple[float, float]:
    return p.x + distance * math.cos(direction), p.y + distance * math.sin(direction)


def _preferred_side(lpr: Pose, hpr: Pose) -> str:
    """The side of the HPR's line of motion the LPR is on; on the line, the LPR's own right."""
    side = _orientation(hpr.x, hpr.y, *_offset(hpr, hpr.yaw, 1.0), lpr.x, lpr.y)
    if side > 0:
        return LEFT
    if side < 0:
        return RIGHT
    # Exactly on the line: keep to the LPR's own right (right-hand traffic). For an LPR facing
    # the HPR that is the HPR's left; cos(lpr.yaw - hpr.yaw) <= 0 means "facing it".
    return LEFT if math.cos(lpr.yaw - hpr.yaw) <= 0.0 else RIGHT


def yield_target(lpr: Pose, hpr: Pose,
                 is_free: Callable[[float, float], bool]) -> YieldTarget | None:
    """The rule 1 sidestep of the LPR, or None when both sides are blocked.

    The LPR turns YIELD_TURN_RAD (90 degrees) relative to the HPR's direction of motion and moves
    YIELD_SIDESTEP_M (0.7 m) that way. The preferred side is the one of the HPR's line of motion
    the LPR already is on (it moves away from the HPR's path rather than across it; exactly on
    the line: the LPR's own right). A side is usable when `is_free(x, y)` holds at the target and
    at the midpoint of the sidestep; otherwise the other side is tried; if neither is usable the
    result is None and the caller reports it.

    is_free: (x [m], y [m]) -> whether a robot may stand there (map frame)
    """
    first = _preferred_side(lpr, hpr)
    for side in (first, RIGHT if first == LEFT else LEFT):
        direction = wrap_angle(hpr.yaw + (YIELD_TURN_RAD if side == LEFT else -YIELD_TURN_RAD))
        mx, my = _offset(lpr, direction, YIELD_SIDESTEP_M / 2.0)
        tx, ty = _offset(lpr, direction, YIELD_SIDESTEP_M)
        if is_free(mx, my) and is_free(tx, ty):
            return YieldTarget(tx, ty, direction, side)
    return None


def yield_released(leave_point: tuple[float, float], hpr: Pose, clearance_m: float = 0.0) -> bool:
    """Rule 1 release: the HPR has passed the point where the LPR left its route.

    leave_point: (x, y) where the LPR left its original route [m]
    clearance_m: how far behind the HPR the point must be [m]; strictly more than this
    """
    return _forward_offset(hpr, *leave_point) < -clearance_m


def pass_released(lpr: Pose, hpr: Pose) -> bool:
    """Rule 2 release: the crossing condition no longer holds."""
    return not crossing(lpr, hpr)
