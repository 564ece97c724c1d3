"""A way off a wall for an omnidirectional robot that a wall holds at rest on its path.

The planner plans for a disc (`sim.motion.path_planner`); a rectangle standing close beside a
wall, the path leading off at an angle into that side, closes in on the wall as soon as it moves:
its obstacle check (`sim.motion.local_obstacles`) then holds it at rest for good (a preempted
Ridgeback turning back past a door jamb stood there 60 s, and its priority-9 task failed). Nav2's
BackUp and move_base's recoveries move the robot off such a spot; here the map says which
straight drives are free (`sim.motion.wall_sweep`), and the robot takes the one closest to where
its path leads, for a short way, before it follows its path again; a robot held a little off the
line of its path ahead (a tight door's) drives sideways onto that line instead, where it can.
"""

from __future__ import annotations

import math

from sim.motion.local_obstacles import STOP_GAP_M, WALL_MARGIN_M
from sim.motion.wall_sweep import WallSweep

ESCAPE_STEP_RAD = math.radians(22.5)  # candidate directions this far apart on either side ...
ESCAPE_MAX_STEPS = 6  # ... out to 135 degrees off the path's direction (backing away, aslant)
ESCAPE_DISTANCE_M = 0.25  # drive at most this far off the wall ...
ESCAPE_MIN_M = 0.08  # ... and only a direction free for at least this far
ESCAPE_SPEED_MPS = 0.2
# A robot held a little off the line of its path ahead drives sideways onto it first, when it is
# this far off it [m] (a tight door's line: 5.5 cm a side for a Ridgeback in 0.90 m)
ONTO_LINE_MIN_M = 0.005
ONTO_LINE_MAX_M = 0.15


def escape_route(sweep: WallSweep, pose: tuple[float, float, float], path_yaw_rad: float,
                 line_ahead: tuple[tuple[float, float], tuple[float, float]] | None = None,
                 ) -> tuple[float, float] | None:
    """(world direction [rad], distance [m]) of the sideways drive onto the line of the path
    ahead (`line_ahead`: the point ahead and the path's unit direction there, as
    `PathFollower.line_ahead` gives them) where `_onto_line` finds one; else of the straight
    drive closest to `path_yaw_rad` that keeps the footprint WALL_MARGIN_M off the walls for
    ESCAPE_DISTANCE_M (else the one with the most room, at least ESCAPE_MIN_M); None if none."""
    if line_ahead is not None:
        onto = _onto_line(sweep, pose, line_ahead)
        if onto is not None:
            return onto
    look = ESCAPE_DISTANCE_M + STOP_GAP_M
    best: tuple[float, float] | None = None
    for k in range(1, ESCAPE_MAX_STEPS + 1):
        for sign in (1.0, -1.0):
            yaw = path_yaw_rad + sign * k * ESCAPE_STEP_RAD
            free = sweep.swept_m(pose, yaw, WALL_MARGIN_M, look)
            room = min(ESCAPE_DISTANCE_M, look if free is None else free)
            if room >= ESCAPE_DISTANCE_M:
                return yaw, room
            if room >= ESCAPE_MIN_M and (best is None or room > best[1]):
                best = (yaw, room)
    return best


def _onto_line(sweep: WallSweep, pose: tuple[float, float, float],
               line_ahead: tuple[tuple[float, float], tuple[float, float]]) -> tuple[float, float] | None:
    """(world direction [rad], distance [m]) of a sideways drive onto the line through the point
    ahead along the path's direction there, for a robot a wall ahead holds a little off it
    (ONTO_LINE_MIN_M .. ONTO_LINE_MAX_M), where that drive is free; else None. A Ridgeback 4 cm
    off the line through a 0.90 m door (5.5 cm a side, a 3 cm wall margin) was held by the jamb,
    drove 0.15 m off the wall and was off the line again, for 60 s (AWS 20261223 #46)."""
    (px, py), (hx, hy) = line_ahead
    # the foot of the perpendicular from the robot to the line through the point ahead
    t = (pose[0] - px) * hx + (pose[1] - py) * hy
    fx, fy = px + t * hx, py + t * hy
    dist = math.hypot(fx - pose[0], fy - pose[1])
    if not ONTO_LINE_MIN_M <= dist <= ONTO_LINE_MAX_M:
        return None
    yaw = math.atan2(fy - pose[1], fx - pose[0])
    free = sweep.swept_m(pose, yaw, WALL_MARGIN_M, dist + STOP_GAP_M)
    return (yaw, dist) if free is None or free >= dist else None
