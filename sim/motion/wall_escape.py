"""A way off a wall for an omnidirectional robot that a wall holds at rest on its path.

The planner plans for a disc (`sim.motion.path_planner`); a rectangle standing close beside a
wall, the path leading off at an angle into that side, closes in on the wall as soon as it moves:
its obstacle check (`sim.motion.local_obstacles`) then holds it at rest for good (a preempted
Ridgeback turning back past a door jamb stood there 60 s, and its priority-9 task failed). Nav2's
BackUp and move_base's recoveries move the robot off such a spot; here the map says which
straight drives are free (`sim.motion.wall_sweep`), and the robot takes the one closest to where
its path leads, for a short way, before it follows its path again.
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


def escape_route(sweep: WallSweep, pose: tuple[float, float, float],
                 path_yaw_rad: float) -> tuple[float, float] | None:
    """(world direction [rad], distance [m]) of the straight drive closest to `path_yaw_rad`
    that keeps the footprint WALL_MARGIN_M off the walls for ESCAPE_DISTANCE_M (else the one
    with the most room, at least ESCAPE_MIN_M); None if none."""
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
