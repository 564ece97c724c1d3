"""What one robot claims each tick, and how fast its claim lets it drive."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from fsm.robot_states import RobotState
from sim.motion.navigation import NavMode
from sim.motion.sim_robot import SimRobot
from sim.traffic.claims import CLAIM_MARGIN_M, ClaimGrid, ClaimRequest, resample_path, stopping_distance_m

STOP_GAP_M = 0.05  # a robot stops this short of the end of its claim [m]
BRAKING_FRACTION = 0.7  # of the deceleration limit, braking towards the end of a claim


def speed_cap_mps(r: SimRobot, free_m: float) -> float:
    """The speed from which the robot can still stop within the `free_m` its claim reaches."""
    gap = free_m - STOP_GAP_M
    return 0.0 if gap <= 0.0 else math.sqrt(2.0 * BRAKING_FRACTION * r.nav.model.max_decel_mps2 * gap)


def claim_request(grid: ClaimGrid, r: SimRobot, pose: Sequence[float], rank: tuple[float, ...]) -> ClaimRequest:
    """The robot's body, and its path ahead while it drives (or waits in PASS to drive on)."""
    x, y, yaw = pose[0], pose[1], pose[2]
    nav = r.nav
    path = np.zeros((0, 2))
    state = r.machine.state
    moving = nav.mode is not NavMode.HOLD
    wants = moving or (state == RobotState.PASS and nav.path is not None)
    if wants and nav.path is not None:
        ahead = nav.remaining_path(x, y)
        path = resample_path(np.vstack([[x, y], ahead]))
    fp = nav.footprint
    half = fp.half_width_m if fp.is_circle else \
        max(fp.half_width_m, fp.extent(nav.motion_yaw((x, y, yaw)) - yaw)[0])
    return ClaimRequest(r.name, rank, grid.body_cells(fp, x, y, yaw), path, half + CLAIM_MARGIN_M,
                        stopping_distance_m(nav.velocity.speed_mps, nav.model.max_decel_mps2))

