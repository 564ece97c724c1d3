"""Tight passages on a planned grid path: crossed straight along the passage's axis.

A path node closer than the hard threshold + `ALIGN_ZONE_M` to a wall is in a tight passage (a
door, a narrow gap). The path crosses it on a straight line along the passage's axis
(perpendicular to the nearest wall at its narrowest point, through the passage's middle), reaching
up to `ALIGN_APPROACH_M` either side where that is free; the line's ends and middle are anchors no
shortcut may skip. So a robot enters a door square to it, not diagonally off a corner.
"""

from __future__ import annotations

import math

import numpy as np

from sim.motion.fine_clearance import FineClearance

ALIGN_ZONE_M = 0.30  # a path node closer than hard threshold + this to a wall is in a tight passage
ALIGN_APPROACH_M = 1.2  # the straight line through a tight passage reaches this far either side
ALIGN_MIN_APPROACH_M = 0.25  # ... shortened (halved) until free, not below this


def passage_middle(fine: FineClearance, wall: tuple[float, float], across: tuple[float, float],
                   point: tuple[float, float]) -> tuple[float, float]:
    """The middle [m] between `wall` (a blocked cell's centre) and the first blocked cell
    beyond `point` along `across` (a unit vector away from `wall`); `point` if none is near."""
    g = fine.grid
    step = 0.5 * g.resolution_m
    occupied = g.occupied
    for i in range(1, int(2.0 * fine.hard_m / step) + 8):
        x, y = point[0] + across[0] * i * step, point[1] + across[1] * i * step
        ix, iy = g.world_to_cell(x, y)
        if not g.in_bounds(ix, iy):
            break
        if occupied[iy, ix]:
            ox = g.origin_x_m + (ix + 0.5) * g.resolution_m
            oy = g.origin_y_m + (iy + 0.5) * g.resolution_m
            # the far wall's cell centre projected on the across line, then the middle
            t = (ox - wall[0]) * across[0] + (oy - wall[1]) * across[1]
            mx, my = wall[0] + across[0] * t / 2.0, wall[1] + across[1] * t / 2.0
            # keep the along-axis position of `point`
            along = (point[0] - mx) * -across[1] + (point[1] - my) * across[0]
            cx, cy = mx - across[1] * along, my + across[0] * along
            return (cx, cy) if fine.at(cx, cy) >= fine.hard_m else point
    return point


def straighten_tight(fine: FineClearance, raw: np.ndarray,
                     raw_clear: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The grid path ``raw`` (points [m], ``raw_clear`` their clearances [m]) with each tight
    passage crossed on a straight line along its axis (see the module docstring), and the indices
    no shortcut may skip (the lines' ends and middles)."""
    n = len(raw)
    tight = raw_clear < fine.hard_m + ALIGN_ZONE_M
    tight[0] = tight[-1] = False  # the exact start and goal stay where they are
    anchors: list[int] = []
    if n < 3 or not tight.any():
        return raw, np.zeros(0, dtype=np.int64)
    out = raw.copy()
    cum = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(raw, axis=0).T))])
    edges = np.diff(np.concatenate([[0], tight.astype(np.int8), [0]]))
    for s, e in zip(np.nonzero(edges == 1)[0], np.nonzero(edges == -1)[0] - 1, strict=True):
        k = int(s + np.argmin(raw_clear[s:e + 1]))
        px, py = float(raw[k][0]), float(raw[k][1])
        wall = fine.nearest_wall_xy(px, py)
        if wall is None or (wall[0] == px and wall[1] == py):
            continue
        vx, vy = px - wall[0], py - wall[1]
        norm = math.hypot(vx, vy)
        ax, ay = -vy / norm, vx / norm
        px, py = passage_middle(fine, wall, (vx / norm, vy / norm), (px, py))
        tx, ty = raw[min(k + 1, n - 1)] - raw[max(k - 1, 0)]
        if ax * tx + ay * ty < 0:
            ax, ay = -ax, -ay
        reach = ALIGN_APPROACH_M
        while reach >= ALIGN_MIN_APPROACH_M:
            idx = np.nonzero((np.abs(cum - cum[k]) <= reach) & (np.arange(n) > 0) & (np.arange(n) < n - 1))[0]
            if anchors:
                idx = idx[idx > anchors[-1]]  # never rewrite an earlier passage's line
            if idx.size and k in idx:
                trial = out.copy()
                trial[idx, 0] = px + ax * (cum[idx] - cum[k])
                trial[idx, 1] = py + ay * (cum[idx] - cum[k])
                lo, hi = int(idx[0]), int(idx[-1])
                if all(fine.segment(trial[j], trial[j + 1]) >= fine.hard_m
                       for j in range(lo - 1, hi + 1)):
                    out = trial
                    anchors += [lo, k, hi]
                    break
            reach /= 2.0
    return out, np.array(sorted(set(anchors)), dtype=np.int64)
