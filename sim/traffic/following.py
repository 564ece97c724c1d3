"""Whether one robot drives behind another the same way: it then follows, it does not overtake."""

from __future__ import annotations

import math

from sim.motion.sim_robot import SimRobot
from sim.traffic.geometry import Rows, direction_ahead, unit

# A robot ahead whose path leads on the same way as one's own (within 45 deg, over this much of
# each path) is followed, not overtaken, at equal priority [m]
SAME_WAY_AHEAD_M = 1.5
SAME_WAY_COS = math.cos(math.radians(45.0))


def follows(ra: SimRobot, rb: SimRobot, rows: Rows) -> bool:
    """Whether `rb` stands ahead of `ra` and both their paths lead on the same way."""
    pa, pb = rows[ra.index], rows[rb.index]
    da, db = _direction_ahead(ra, pa), _direction_ahead(rb, pb)
    ahead = unit(pb[0] - pa[0], pb[1] - pa[1])
    if da is None or db is None or ahead is None:
        return False
    return da[0] * db[0] + da[1] * db[1] > SAME_WAY_COS and da[0] * ahead[0] + da[1] * ahead[1] > SAME_WAY_COS


def _direction_ahead(r: SimRobot, pose: list[float]) -> tuple[float, float] | None:
    if r.nav.path is None:
        return None
    return direction_ahead(r.nav.remaining_path(pose[0], pose[1]), pose[0], pose[1], SAME_WAY_AHEAD_M)
