"""What one robot claims each tick, and how fast its claim lets it drive."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from fsm.robot_states import RobotState
from sim.motion.navigation import NavMode
from sim.motion.sim_robot import SimRobot
from sim.traffic.claims import (
    CLAIM_MARGIN_M,
    CLAIM_SAMPLE_M,
    STOP_EXTRA_M,
    ClaimGrid,
    ClaimRequest,
    resample_path,
    stopping_distance_m,
)
from sim.traffic.geometry import unit

STOP_GAP_M = 0.05  # a robot stops this short of the end of its claim [m]
BRAKING_FRACTION = 0.7  # of the deceleration limit, braking towards the end of a claim
# A robot faster than this whose path leads elsewhere claims, with its body, the floor it rolls
# over while it brakes (ours) [m/s]
CARRY_MIN_SPEED_MPS = 0.1
# ... and which strays this far from its path while it brakes (the claim margin's worth) [m]
CARRY_STRAY_M = CLAIM_MARGIN_M
# A rectangular robot allowed to turn that turns faster than this, or is turning into line,
# claims the circle its corners sweep (ours) [rad/s]
TURNING_RADPS = 0.02


def speed_cap_mps(decel_mps2: float, free_m: float, tick_s: float) -> float:
    """The speed at which a robot braking at `decel_mps2` keeps within the `free_m` [m] its claim
    reaches: it can stop there braking gently, and at the next rules tick (`tick_s` [s] on) its
    committed stretch, the stopping distance plus STOP_EXTRA_M, still ends inside that claim. By
    braking alone, the committed stretch outgrew a claim of under 1 m by up to 0.4 m and took floor
    granted to another robot the tick before: the other's committed stretch was then cut off, and it
    was stopped at speed (hospital soak 20261221 #5, a p3 crossing ahead of a p5)."""
    gap = free_m - STOP_GAP_M
    if gap <= 0.0:
        return 0.0
    gentle = math.sqrt(2.0 * BRAKING_FRACTION * decel_mps2 * gap)
    # the largest v with v * tick_s + v^2 / (2 decel) + STOP_EXTRA_M <= free_m
    room = max(0.0, free_m - STOP_EXTRA_M)
    kept = decel_mps2 * (math.sqrt(tick_s * tick_s + 2.0 * room / decel_mps2) - tick_s)
    return min(gentle, kept)


def claim_request(grid: ClaimGrid, r: SimRobot, pose: Sequence[float], rank: tuple[float, ...],
                  passes_beside: str | None = None) -> ClaimRequest:
    """The robot's body, and its path ahead while it drives (or waits in PASS to drive on);
    `passes_beside`: a robot it steps away from, whose body does not stop it."""
    x, y, yaw = pose[0], pose[1], pose[2]
    nav = r.nav
    path = np.zeros((0, 2))
    state = r.machine.state
    moving = nav.mode is not NavMode.HOLD
    wants = moving or (state == RobotState.PASS and nav.path is not None)
    if wants and nav.path is not None:
        path = _path_ahead(grid, r, x, y)
    fp = nav.footprint
    half = fp.half_width_m if fp.is_circle else \
        max(fp.half_width_m, fp.extent(nav.motion_yaw((x, y, yaw)) - yaw)[0])
    stop_m = stopping_distance_m(nav.velocity.speed_mps, nav.model.max_decel_mps2)
    body = grid.body_cells(fp, x, y, yaw)
    # discs of the bounding circle: where its corners swing while it turns on the spot (with its
    # body), and where it rolls while it brakes off its path (apart: ClaimRequest.carried_cells)
    reach = fp.bounding_radius_m + CLAIM_MARGIN_M
    if _turning(r):
        cells = grid.cells_of_points(np.array([(x, y)]), reach)
        body = np.unique(np.concatenate([body, cells[cells >= 0]]))
    carried = None
    carry = _carried_to(nav.velocity.vx_mps, nav.velocity.vy_mps, path, stop_m - STOP_EXTRA_M)
    if carry is not None:
        cells = grid.cells_of_points(np.array([(x + carry[0] * f, y + carry[1] * f) for f in (0.5, 1.0)]), reach)
        carried = np.unique(cells[cells >= 0])
    rect = None if fp.is_circle else (0.5 * fp.length_m, 0.5 * fp.width_m)
    return ClaimRequest(r.name, rank, body, path, half + CLAIM_MARGIN_M, stop_m, passes_beside, rect, yaw, carried)


def _path_ahead(grid: ClaimGrid, r: SimRobot, x: float, y: float) -> np.ndarray:
    """The path samples ahead of the robot at (x, y). A robot standing still on the same path (about
    40 % of the requests of a 30-robot fleet) asks for the same samples tick after tick: those made
    from exactly the same path, progress and position are kept (read-only) and reused."""
    pts, progress_m, active = r.nav.follower.path_state
    key = (progress_m, float(active), x, y)
    kept = grid.paths_ahead.get(r.name)
    if kept is not None and kept[0] is pts and _same_floats(kept[1], key):
        return kept[2]
    path = resample_path(np.array([(x, y), *r.nav.follower.remaining_point_list(x, y)]))
    path.setflags(write=False)
    grid.paths_ahead[r.name] = (pts, key, path)
    return path


def _same_floats(a: Sequence[float], b: Sequence[float]) -> bool:
    """Whether two tuples of floats are equal down to the sign of a zero."""
    return all(u == v and (u != 0.0 or math.copysign(1.0, u) == math.copysign(1.0, v))
               for u, v in zip(a, b, strict=True))


def _turning(r: SimRobot) -> bool:
    """A rectangular robot that turns on the spot (or is about to, into line with its path) where
    the traffic layer lets it: its corners sweep its bounding circle."""
    nav = r.nav
    if nav.footprint.is_circle or nav.turn_blocked or nav.mode is NavMode.HOLD:
        return False
    return abs(nav.velocity.wz_radps) > TURNING_RADPS or nav.follower.aligning


def _carried_to(vx_mps: float, vy_mps: float, path: np.ndarray, braking_m: float) -> tuple[float, float] | None:
    """Where (dx, dy) [m] a robot moving at (vx, vy) is carried while it brakes, when that strays
    from its path by more than CARRY_STRAY_M (it has none, a new one leads elsewhere, or it drives
    aslant of it: a robot told to YIELD back the way it came still rolls on towards the other);
    None when its path covers it. Measured against the path's point as far along as the braking
    distance: a TIAGo on its way out of another's way drove 39 degrees off its new route at
    0.8 m/s, outside its claim (the old rule carried beyond 45 degrees only), and touched the
    robot it made way for (AWS soak 20261240 #12)."""
    if math.hypot(vx_mps, vy_mps) < CARRY_MIN_SPEED_MPS or braking_m <= 0.0:
        return None
    ux, uy = unit(vx_mps, vy_mps) or (0.0, 0.0)
    cx, cy = ux * braking_m, uy * braking_m
    if len(path) > 1:
        k = min(len(path) - 1, round(braking_m / CLAIM_SAMPLE_M))
        (x0, y0), (xk, yk) = path[0].tolist(), path[k].tolist()
        if math.hypot(cx - (xk - x0), cy - (yk - y0)) <= CARRY_STRAY_M:
            return None
    return cx, cy
