"""Where a robot told to YIELD steps aside (paper Sect. 4.2 rule 1, lengthened where needed: ours)."""

from __future__ import annotations

import math
from collections.abc import Callable

from fsm.traffic_rules import Pose, yield_target
from sim.motion.local_obstacles import CONTACT_GUARD_M
from sim.motion.path_follower import ARRIVAL_TOLERANCE_M

# The side-step is lengthened, as far as the room allows, when the paper's 0.7 m would leave less
# than this gap between the yielding robot and the passing robot's swept footprint (the contact
# guard's distance plus the arrival tolerance of the move).
YIELD_LATERAL_GAP_M = CONTACT_GUARD_M + ARRIVAL_TOLERANCE_M
YIELD_EXTENSION_STEP_M = 0.05


def yield_spot(lpr_pose: Pose, hpr_pose: Pose, lpr_radius_m: float, hpr_half_width_m: float,
               is_free: Callable[[float, float], bool]) -> tuple[float, float] | None:
    """The spot the lower-priority robot (at `lpr_pose`, moving its way) steps aside to for the
    higher-priority one (at `hpr_pose`), or None when neither side has room."""
    target = yield_target(lpr_pose, hpr_pose, is_free)
    if target is None:
        return None
    needed = hpr_half_width_m + lpr_radius_m + YIELD_LATERAL_GAP_M
    side = 1.0 if target.side == "left" else -1.0
    lateral_now = side * (-(lpr_pose.x - hpr_pose.x) * math.sin(hpr_pose.yaw)
                          + (lpr_pose.y - hpr_pose.y) * math.cos(hpr_pose.yaw))
    extra = needed - (lateral_now + math.hypot(target.x - lpr_pose.x, target.y - lpr_pose.y))
    tx, ty = target.x, target.y
    while extra > 1e-9:  # the longest extension up to `extra` that still leaves room
        ex, ey = tx + extra * math.cos(target.yaw), ty + extra * math.sin(target.yaw)
        if is_free(ex, ey):
            return ex, ey
        extra -= YIELD_EXTENSION_STEP_M
    return tx, ty
