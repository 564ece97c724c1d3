"""Line-of-sight smoothing of a planned grid path on the fine map.

Greedy shortcuts: from each kept point, the farthest later point visible from it (galloping, then
binary search; every accepted segment is verified). A shortcut must keep a clearance of
``radius + margin`` or at least as much as the grid path it replaces had (through a door the grid
path itself may be closer than that), never less than the hard threshold, must stay clear of the
request's blocked circles, and may not skip an anchor (a tight passage's line, `tight_passages`).
"""

from __future__ import annotations

import numpy as np

from sim.motion.fine_clearance import FineClearance


def clear_of_blocked(a: np.ndarray, b: np.ndarray, blocked: list[tuple[float, float, float]] | None,
                     robot_radius_m: float) -> bool:
    """Whether a disc of ``robot_radius_m`` [m] moving along a-b stays out of every ``blocked``
    circle (x, y, radius) [m] that contains neither end."""
    if not blocked:
        return True
    d = b - a
    dd = float(d @ d)
    for bx, by, br in blocked:
        reach = float(br) + robot_radius_m
        c = np.array([bx, by])
        t = 0.0 if dd == 0 else float(np.clip((c - a) @ d / dd, 0.0, 1.0))
        if np.hypot(*(a + t * d - c)) < reach:
            # a circle around the start/goal is ignored by the search as well
            if np.hypot(*(a - c)) < reach or np.hypot(*(b - c)) < reach:
                continue
            return False
    return True


def shortcut(fine: FineClearance, raw: np.ndarray, raw_clear: np.ndarray, *, robot_radius_m: float,
             margin_m: float, escape: bool, circles: list[tuple[float, float, float]] | None,
             anchors: np.ndarray | None = None) -> np.ndarray:
    """Greedy line-of-sight shortcuts along the grid path ``raw`` (points [m], ``raw_clear`` their
    clearances [m]) for a robot of ``robot_radius_m`` keeping ``margin_m`` [m] where it can; the
    first leg kept when the start had to ``escape`` the inflation; segments clear of ``circles``;
    no shortcut skips one of ``anchors`` (indices into ``raw``)."""
    n = len(raw)
    if n <= 2:
        return raw
    kept = np.zeros(n + 1, dtype=np.int64)
    if anchors is not None and anchors.size:
        marks = np.zeros(n, dtype=np.int64)
        marks[anchors] = 1
        kept[1:] = np.cumsum(marks)
    want = robot_radius_m + margin_m
    out = [raw[0]]
    i = 0
    if escape:  # leave the inflation along the escape leg first
        out.append(raw[1])
        i = 1

    def visible(a: int, b: int) -> bool:
        if kept[b] - kept[a + 1] > 0:  # an anchor strictly between a and b
            return False
        need = max(min(want, float(raw_clear[a:b + 1].min())), fine.hard_m)
        if fine.segment(raw[a], raw[b]) < need:
            return False
        return clear_of_blocked(raw[a], raw[b], circles, robot_radius_m)

    while i < n - 1:
        best = i + 1
        step = 1
        hi = None
        while True:  # gallop
            j = i + step * 2
            if j >= n - 1:
                j = n - 1
            if visible(i, j):
                best = j
                if j == n - 1:
                    break
                step *= 2
            else:
                hi = j
                break
        if hi is not None:  # binary search between best (visible) and hi (not)
            lo = best
            while hi - lo > 1:
                mid = (lo + hi) // 2
                if visible(i, mid):
                    lo = mid
                else:
                    hi = mid
            best = lo
        out.append(raw[best])
        i = best
    return np.array(out)
