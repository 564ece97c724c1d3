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

from sim.motion.fine_clearance import FineClearance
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
# A rectangle that could not turn into line with its path where it stands (a wall within its
# turning circle) drives at most this far [m], in this fine a step, to the nearest spot where it can
TURN_ROOM_REACH_M = 0.6
TURN_ROOM_STEP_M = 0.05
TURN_ROOM_DIRECTIONS = 16


def escape_route(sweep: WallSweep, pose: tuple[float, float, float], path_yaw_rad: float,
                 line_ahead: tuple[tuple[float, float], tuple[float, float]] | None = None,
                 turn_room: tuple[FineClearance, float] | None = None) -> tuple[float, float] | None:
    """(world direction [rad], distance [m]) of the drive to the nearest spot with room to turn,
    for a robot that must turn into line first (`turn_room`: the map's clearance and the room its
    turn needs; `turning_room_route`); else of the sideways drive onto the line of the path
    ahead (`line_ahead`: the point ahead and the path's unit direction there, as
    `PathFollower.line_ahead` gives them) where `_onto_line` finds one; else of the straight
    drive closest to `path_yaw_rad` that keeps the footprint WALL_MARGIN_M off the walls for
    ESCAPE_DISTANCE_M (else the one with the most room, at least ESCAPE_MIN_M); None if none."""
    if turn_room is not None:
        route = turning_room_route(sweep, turn_room[0], pose, turn_room[1], path_yaw_rad)
        if route is not None:
            return route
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


def has_turning_room(fine: FineClearance, x_m: float, y_m: float, room_m: float) -> bool:
    """Whether the map's walls are at least `room_m` [m] from (x, y). The map's clearance is
    measured between cells' centres, and the lidar's returns lie on a wall cell's face, up to a
    cell nearer when aslant: a cell more (half a cell left a Ridgeback's first try to turn
    blocked)."""
    return fine.at(x_m, y_m) >= room_m + fine.grid.resolution_m


def turning_room_route(sweep: WallSweep, fine: FineClearance, pose: tuple[float, float, float],
                       room_m: float, path_yaw_rad: float) -> tuple[float, float] | None:
    """(world direction [rad], distance [m]) of the shortest free straight drive, within
    TURN_ROOM_REACH_M, to a spot whose walls are at least `room_m` [m] away (a turn on the spot
    sweeps the footprint's circumscribed circle, and its obstacle check keeps a guard round that:
    `sim.motion.local_obstacles.may_turn`); on a tie, the direction nearest `path_yaw_rad`; None
    if none.

    Where a rectangle cannot turn into line it drives on misaligned, and that is no way through a
    door it fits only square: a Ridgeback that had turned 0.6 rad off while stepping aside,
    0.55 m in front of a 0.90 m door (its turning circle 0.63 m), was held by the jamb, drove
    0.1-0.25 m off the wall and back, and never turned, for 60 s (AWS soak of 9-12 robots,
    20261235 #3). One that backs out to where it can turn turns there and goes on square."""
    best: tuple[float, float, float] | None = None  # (distance, |off the path's direction|, direction)
    steps = round(TURN_ROOM_REACH_M / TURN_ROOM_STEP_M)
    for k in range(TURN_ROOM_DIRECTIONS):
        yaw = path_yaw_rad + 2.0 * math.pi * k / TURN_ROOM_DIRECTIONS
        off = abs(math.remainder(yaw - path_yaw_rad, 2.0 * math.pi))
        for j in range(1, steps + 1):
            dist = j * TURN_ROOM_STEP_M
            if best is not None and (dist, off) >= best[:2]:
                break
            if has_turning_room(fine, pose[0] + dist * math.cos(yaw), pose[1] + dist * math.sin(yaw), room_m):
                free = sweep.swept_m(pose, yaw, WALL_MARGIN_M, dist + STOP_GAP_M)
                if free is None or free >= dist:
                    best = (dist, off, yaw)
                break  # farther along this direction is only longer
    return None if best is None else (best[2], best[0])
