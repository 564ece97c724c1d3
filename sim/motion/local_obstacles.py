"""Local obstacle handling from the lidar: what one scan means for the next few control steps.

A scan is turned into these distances, all for the robot's direction of motion:

- `ahead_m`: how far the footprint drives before a return comes within LOCAL_MARGIN_M of it (a
  robot) or WALL_MARGIN_M (a wall; so a doorway with `sim.motion.clearance.MIN_SIDE_GAP_M` to spare
  on each side is not an obstacle ahead). A disc sweeps a corridor of its width; a rectangle is
  swept exactly (keeping the margin all round), which matters when it moves aslant. Another
  robot counts ROBOT_STANDOFF_M nearer than a wall, so two robots that meet keep room to turn
  away;
- `near_m`: the same for other robots and a wider margin (NEAR_MARGIN_M), to slow down when one
  closes in from the side;
- `clearance_m`: the smallest gap between the footprint and any return ahead or that the motion
  closes in on (the contact guard: CONTACT_GUARD_M for robots, WALL_CONTACT_GUARD_M for walls; a
  wall within TIGHT_GAP_M caps the speed at TIGHT_SPEED_MPS, slowly through a tight door);
- `wall_clearance_m`, `robot_clearance_m`: the same for walls alone, for robots alone;
- `swing_room_m`: for a rectangular footprint, the gap between the circle its corners sweep when
  turning and the returns on that side;
- `robot_swept_m`: how far the footprint drives before it comes within CONTACT_GUARD_M of any
  robot, standing aside or not: the last word on braking (at the full deceleration), whatever the
  traffic layer's claims allow. A TIGHT_GAP_M-style guard alone cannot stop a robot: a TIAGo
  making way at 0.8 m/s was inside the 6 cm guard of the Ridgeback it made way for before its
  brakes took hold (soak 8675309 #65).

Returns of robots standing aside for this robot (giving way to it in YIELD or PASS) are left out
of `ahead_m` and `near_m`: braking for them would let the lower priority delay the higher (paper
Sect. 4.2). Which return is a robot is known because the fleet shares poses; the simulator reads
it off the ray's hit body.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sim.motion.sweep_geometry import ray_box_entry_m
from sim.robots.robot_model import RobotModel

# All ours (the paper delegates local behaviour to move_base/TEB).
STOP_GAP_M = 0.15  # stop this far before an obstacle ahead, counted from the footprint's front
LOCAL_MARGIN_M = 0.08  # the swept corridor is this much wider than the footprint on each side
# ... for walls only this much: less than the 5 cm a doorway leaves on each side of a footprint
# that fits it (sim.motion.clearance.MIN_SIDE_GAP_M); the global path runs down the door's middle
WALL_MARGIN_M = 0.03
ROBOT_STANDOFF_M = 0.35  # extra distance kept from another robot ahead
NEAR_MARGIN_M = 0.35  # the wider look for robots closing in from the side ...
NEAR_ZONE_M = 1.0  # ... closer than this ahead ...
NEAR_SPEED_MPS = 0.5  # ... caps the speed at this
# A return this close to the footprint, on the side the robot moves towards, stops its
# translation; a rectangular robot also stops turning when one lies this close to the circle its
# corners sweep. The global planner keeps walls farther away than this.
CONTACT_GUARD_M = 0.06
WALL_CONTACT_GUARD_M = 0.02  # the same for walls: below the 5 cm a fitting doorway leaves
# Slow where tight (ours): a wall this close beside the footprint caps the speed, so a door with
# a few centimetres to spare is crossed at a walking pace a tracking error cannot turn into a
# contact (robots close by are NEAR_* and the traffic rules' business).
TIGHT_GAP_M = 0.10
TIGHT_SPEED_MPS = 0.25
# A limit below this is a stop: creeping ever slower towards the stop gap would never end, and a
# stopped differential robot turns towards its path (`RobotNavigator.command`), which frees it.
MIN_MOVING_SPEED_MPS = 0.03
BRAKING_FRACTION = 0.5  # of the decel limit, for braking towards an obstacle ...
APPROACH_TIME_S = 0.6  # ... and at most one metre of gap per this long

HIT_NOTHING_OR_WALL = 0
HIT_ROBOT = 1
HIT_STANDING_ASIDE = 2  # a robot giving way to this one, out of its way


@dataclass(frozen=True)
class ObstacleView:
    """What one scan says; None: nothing of that kind in view."""

    ahead_m: float | None = None
    near_m: float | None = None
    clearance_m: float | None = None
    swing_room_m: float | None = None
    wall_clearance_m: float | None = None
    robot_clearance_m: float | None = None
    robot_swept_m: float | None = None

    def robot_closer_than(self, gap_m: float) -> bool:
        """Whether a robot is within `gap_m` of the footprint, or of its sweep ahead."""
        return any(gap is not None and gap < gap_m for gap in (self.robot_clearance_m, self.robot_swept_m))

    def wall_closer_than(self, gap_m: float) -> bool:
        """Whether a wall is within `gap_m` of the footprint."""
        return self.wall_clearance_m is not None and self.wall_clearance_m < gap_m

    def driven(self, distance_m: float) -> ObstacleView:
        """The view after driving `distance_m` since the scan (gaps shrink by as much)."""
        if distance_m == 0.0:
            return self
        def less(v: float | None) -> float | None:
            return None if v is None else v - distance_m
        return ObstacleView(less(self.ahead_m), less(self.near_m), less(self.clearance_m), self.swing_room_m,
                            less(self.wall_clearance_m), less(self.robot_clearance_m), less(self.robot_swept_m))


def footprint_extent(model: RobotModel, direction_rad: float) -> tuple[float, float]:
    """(half width across, extent ahead) of the footprint for motion at `direction_rad` (robot frame)."""
    return model.footprint.extent(direction_rad)


def speed_limit_mps(view: ObstacleView, model: RobotModel) -> float:
    """The highest speed the view allows now [m/s]."""
    limit = model.max_speed_mps
    if view.ahead_m is not None:
        gap = view.ahead_m - STOP_GAP_M
        limit = 0.0 if gap <= 0.0 else min(limit, math.sqrt(2.0 * BRAKING_FRACTION * model.max_decel_mps2 * gap),
                                           gap / APPROACH_TIME_S)
    if view.robot_swept_m is not None:
        gap = view.robot_swept_m
        limit = 0.0 if gap <= 0.0 else min(limit, math.sqrt(2.0 * model.max_decel_mps2 * gap))
    if view.near_m is not None and view.near_m < NEAR_ZONE_M:
        limit = min(limit, NEAR_SPEED_MPS)
    if view.wall_closer_than(TIGHT_GAP_M):
        limit = min(limit, TIGHT_SPEED_MPS)
    if _below(view.robot_clearance_m, CONTACT_GUARD_M) or view.wall_closer_than(WALL_CONTACT_GUARD_M):
        limit = 0.0
    return 0.0 if limit < MIN_MOVING_SPEED_MPS else limit


def look_ahead_m(model: RobotModel) -> float:
    """How far ahead [m] a return can still lower `speed_limit_mps`: the stop gap and the braking
    distance from top speed."""
    return STOP_GAP_M + model.max_speed_mps ** 2 / (2.0 * BRAKING_FRACTION * model.max_decel_mps2)


def _below(value: float | None, threshold: float) -> bool:
    return value is not None and value < threshold


def may_turn(view: ObstacleView, model: RobotModel) -> bool:
    """Whether turning in place is safe: always for a round robot, else if its corners have room."""
    return model.footprint.is_circle or view.swing_room_m is None or view.swing_room_m >= CONTACT_GUARD_M


def assess_scans(models: list[RobotModel], directions_rad: list[float], ranges: np.ndarray,
                 angles: np.ndarray, hit_kinds: np.ndarray, max_range_m: list[float],
                 counts: list[int]) -> list[ObstacleView]:
    """The ObstacleView of each robot's scan, for many robots at once.

    ``ranges``, ``angles`` and ``hit_kinds`` are the rays actually cast, concatenated robot after
    robot (``counts[i]`` rays of ``models[i]``, moving at ``directions_rad[i]`` in its frame, its
    sensor's range ``max_range_m[i]``). One set of numpy operations for all rays (the per-call
    overhead of numpy dominates for a few hundred rays per robot)."""
    n = len(models)
    if n == 0:
        return []
    counts_arr = np.asarray(counts, dtype=np.int64)
    # per-robot constants, one column per robot, repeated to the rays in one call (a dozen
    # np.repeat calls, one per constant, cost more than the arithmetic on the rays)
    constants: list[tuple[float, ...]] = []
    circle = [model.footprint.is_circle for model in models]
    for model, d, range_m, round_ in zip(models, directions_rad, max_range_m, circle, strict=True):
        half, front = footprint_extent(model, d)
        shape = (model.radius_m, 0.0, 0.0, 0.0) if round_ else \
            (0.0, model.length_m / 2.0, model.width_m / 2.0, model.bounding_radius_m)
        constants.append((model.lidar_offset_x_m, math.cos(d), math.sin(d), half + LOCAL_MARGIN_M,
                          half + WALL_MARGIN_M, half + NEAR_MARGIN_M, front, range_m - 1e-6, *shape))
    (ox_r, cr, sr, corridor_r, wall_corridor_r, near_w_r, front_r, thr_r, radius_r, hl_r, hw_r,
     bound_r) = np.repeat(np.array(constants, dtype=float).T, counts_arr, axis=1)

    r = ranges
    valid = np.isfinite(r) & (r < thr_r)
    px = ox_r + r * np.cos(angles)
    py = r * np.sin(angles)
    along = px * cr + py * sr
    lateral = np.abs(py * cr - px * sr)
    forward = valid & (along > 0.0)
    in_corridor = forward & (lateral <= corridor_r)
    in_wall_corridor = forward & (lateral <= wall_corridor_r)
    is_wall = hit_kinds == HIT_NOTHING_OR_WALL
    is_robot = hit_kinds == HIT_ROBOT
    dist = np.hypot(px, py)
    circle_r = np.repeat(np.array(circle, dtype=bool), counts_arr)
    # from the footprint's nearest point to the return (a circle's: along the radius)
    ex = np.where(circle_r, px, np.sign(px) * np.maximum(np.abs(px) - hl_r, 0.0))
    ey = np.where(circle_r, py, np.sign(py) * np.maximum(np.abs(py) - hw_r, 0.0))
    clear = np.where(circle_r, dist - radius_r, np.hypot(ex, ey))
    # the gap to a return shrinks when the motion has a component along that vector: for a
    # rectangle moving aslant, a return beside its leading side's far end is behind the centre
    # yet in its way
    closing = forward | (valid & (ex * cr + ey * sr > 0.0))
    # How far the footprint drives before a return enters it grown by each margin: a disc's
    # corridor is its sweep; a rectangle's is swept exactly (the ray from the return back along
    # the motion against the grown outline). The rotated rectangle's bounding box in the frame of
    # the motion, the corridor a disc would use, is far wider when it moves aslant: a jamb beside
    # its side stood "ahead" of a Ridgeback strafing away from it, and held it there.
    inf = np.inf
    ahead_wall = np.where(in_wall_corridor, along - front_r, inf)
    ahead_robot = np.where(in_corridor, along - front_r, inf)
    ahead_near = np.where(forward & (lateral <= near_w_r), along - front_r, inf)
    # any robot's return, into the disc's sweep grown by the contact guard
    guard_r = radius_r + CONTACT_GUARD_M
    in_guard = forward & (lateral <= guard_r)
    robot_swept = np.where(in_guard & ~is_wall,
                           along - np.sqrt(np.maximum(guard_r * guard_r - lateral * lateral, 0.0)), inf)
    rect_rays = np.flatnonzero(~circle_r & valid)
    if rect_rays.size:  # the four margins in one pass over the rectangles' rays
        k = rect_rays.size
        sel = np.tile(rect_rays, 4)
        grow = np.repeat(np.array([WALL_MARGIN_M, LOCAL_MARGIN_M, NEAR_MARGIN_M, CONTACT_GUARD_M]), k)
        box = ray_box_entry_m(px[sel], py[sel], -cr[sel], -sr[sel], hl_r[sel] + grow,
                              hw_r[sel] + grow).reshape(4, k)
        ahead_wall[rect_rays], ahead_robot[rect_rays], ahead_near[rect_rays], robot_swept[rect_rays] = box
        robot_swept[rect_rays] = np.where(is_wall[rect_rays], inf, robot_swept[rect_rays])

    swing = dist - bound_r
    columns = np.stack([
        np.where(is_wall, ahead_wall, inf),
        np.where(is_robot, ahead_robot, inf),
        np.where(is_robot, ahead_near, inf),
        np.where(closing, clear, inf),
        np.where(forward, swing, inf),
        np.where(valid, 0.0, inf),
        np.where(closing & is_wall, clear, inf),
        np.where(closing & ~is_wall, clear, inf),
        robot_swept,
    ])
    nonempty = counts_arr > 0
    starts = (np.cumsum(counts_arr) - counts_arr)[nonempty]
    mins = np.full((9, n), inf)
    if starts.size:
        mins[:, nonempty] = np.minimum.reduceat(columns, starts, axis=1)
    out = []
    for i, (walls, robots, near, clearance, swing_i, any_valid, wall_clear, robot_clear, robot_swept_i) in enumerate(
            mins.T.tolist()):
        if any_valid == inf:
            out.append(ObstacleView())
            continue
        candidates = [v for v in (None if walls == inf else walls,
                                  None if robots == inf else robots - ROBOT_STANDOFF_M) if v is not None]
        ahead = min(candidates) if candidates else None
        clearance_v = None if clearance == inf else clearance
        swing_v = None if circle[i] or clearance_v is None else swing_i
        out.append(ObstacleView(ahead, None if near == inf else near, clearance_v, swing_v,
                                None if wall_clear == inf else wall_clear,
                                None if robot_clear == inf else robot_clear,
                                None if robot_swept_i == inf else robot_swept_i))
    return out
