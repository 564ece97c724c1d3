"""Tight passages on a planned grid path: crossed straight along the passage's axis.

A path node closer than the hard threshold + `ALIGN_ZONE_M` to a wall is in a tight passage (a
door, a narrow gap). The path crosses it on a straight line along the passage's axis
(perpendicular to the nearest wall at its narrowest point, through the passage's middle), reaching
up to `ALIGN_APPROACH_M` either side where that is free; the line's ends and middle are anchors no
shortcut may skip. So a robot enters a door square to it, not diagonally off a corner.

Where the passage is tight for the robot (`CHORD_TIGHT_M`: a Ridgeback in the AWS world's 0.90 m
doors, 5.5 cm a side), the nearest wall is not enough: at a jamb's corner its direction is aslant.
There the axis is square to the passage's narrowest chord, measured from wall face to wall face
(`narrowest_chord`), and the line runs through that chord's middle. A path that starts with the
robot in or beside such a passage first leaves it along the axis (`_start_in_tight`).
"""

from __future__ import annotations

import math
from weakref import WeakKeyDictionary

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


# Exact axes where a passage is tight for the robot (ours): a passage whose clearance is within
# CHORD_TIGHT_M of the hard threshold is crossed square to its narrowest chord.
CHORD_TIGHT_M = 0.10
CHORD_ANGLES = 360  # directions the narrowest chord is looked for in (half a degree apart)
CHORD_REACH_M = 1.5  # ... out to this far either side of the point
CHORD_STEP_CELLS = 0.25  # the rays' march step [cells]; each hit is then moved to the cell's face


Chord = tuple[tuple[float, float], tuple[float, float], float]
# each map's chords, kept as long as its planner (a soak builds hundreds of planners in one process)
_CHORDS: WeakKeyDictionary[FineClearance, dict[tuple[float, float], Chord | None]] = WeakKeyDictionary()
_SHORT_CHORDS: WeakKeyDictionary[FineClearance, dict[tuple[float, float, float], Chord | None]] = WeakKeyDictionary()


def narrowest_chord(fine: FineClearance, x: float, y: float) -> Chord | None:
    """The middle [m], the unit direction across and the length [m] of the shortest free chord
    through (x, y), from wall face to wall face, or None when none ends within CHORD_REACH_M.

    A passage's axis is square to that chord. The nearest wall cell gives no axis at a door's
    mouth: it is the jamb's corner, aslant (a Ridgeback's line through a 0.90 m AWS door ran
    0.11 rad off the door's axis, where its 5.5 cm a side allow about 0.05). The faces, not the
    cells' centres: a chord's length then grows smoothly with its angle off square, so its
    minimum is one direction, not a run of ties on the grid. Cached: the map does not change."""
    known = _CHORDS.setdefault(fine, {})
    if (x, y) not in known:
        known[(x, y)] = _narrowest_chord(fine, x, y)
    return known[(x, y)]


def narrowest_chord_below(fine: FineClearance, x: float, y: float, width_m: float) -> Chord | None:
    """`narrowest_chord(fine, x, y)` if it is shorter than `width_m` [m], else None; cheaper where
    it is not cached. A chord's two ends are walls, each at least about the point's clearance away,
    so when it is shorter than `width_m` neither end lies farther than `width_m` less that: the
    rays march that far, not CHORD_REACH_M (the same samples, the same first hits; most points a
    path starts at beside a wall have no short chord, and there the full march was 0.8 s of 60 s
    of 30 robots). Cached like `narrowest_chord`."""
    full = _CHORDS.get(fine, {})
    if (x, y) in full:
        chord = full[(x, y)]
        return chord if chord is not None and chord[2] < width_m else None
    known = _SHORT_CHORDS.setdefault(fine, {})
    key = (x, y, width_m)
    if key not in known:
        g = fine.grid
        res = g.resolution_m
        # a lower bound on how far either end lies: the clearance is measured between cells'
        # centres (less a cell for where the point and the face sit), and the map's edge stops
        # a ray too
        edge_m = min(x - g.origin_x_m, g.origin_x_m + g.nx * res - x, y - g.origin_y_m, g.origin_y_m + g.ny * res - y)
        near_m = max(0.0, min(fine.at(x, y) - res, edge_m))
        # the sample that finds a wall lies less than a step past its face: two steps' slack
        step = CHORD_STEP_CELLS * res
        chord = _narrowest_chord(fine, x, y, min(CHORD_REACH_M, width_m - near_m + 2.0 * step))
        known[key] = chord if chord is not None and chord[2] < width_m else None
    return known[key]


def _narrowest_chord(fine: FineClearance, x: float, y: float, reach_m: float = CHORD_REACH_M) -> Chord | None:
    g = fine.grid
    res = g.resolution_m
    step = CHORD_STEP_CELLS * res
    theta = np.arange(CHORD_ANGLES) * (math.pi / CHORD_ANGLES)
    t = np.arange(1, int(reach_m / step) + 1) * step

    def face_m(ux: np.ndarray, uy: np.ndarray) -> np.ndarray:
        ix = np.floor((x + ux[:, None] * t - g.origin_x_m) / res).astype(np.int64)
        iy = np.floor((y + uy[:, None] * t - g.origin_y_m) / res).astype(np.int64)
        inside = (ix >= 0) & (iy >= 0) & (ix < g.nx) & (iy < g.ny)
        hit = ~inside
        hit[inside] = g.occupied[iy[inside], ix[inside]]
        found = hit.any(axis=1)
        first = hit.argmax(axis=1)
        rows = np.arange(len(ux))
        hx, hy = ix[rows, first], iy[rows, first]
        # where the ray enters the hit cell: the later of its two slab entries
        with np.errstate(divide="ignore", invalid="ignore"):
            x_face = g.origin_x_m + (hx + (ux < 0)) * res
            y_face = g.origin_y_m + (hy + (uy < 0)) * res
            tx = np.where(np.abs(ux) > 1e-12, (x_face - x) / ux, -np.inf)
            ty = np.where(np.abs(uy) > 1e-12, (y_face - y) / uy, -np.inf)
        enter = np.clip(np.maximum(tx, ty), 0.0, t[first])
        return np.where(found, enter, np.inf)

    ux, uy = np.cos(theta), np.sin(theta)
    ahead, behind = face_m(ux, uy), face_m(-ux, -uy)
    width = ahead + behind
    i = int(np.argmin(width))
    if not math.isfinite(width[i]):
        return None
    ax, ay = float(ux[i]), float(uy[i])
    shift = 0.5 * (float(ahead[i]) - float(behind[i]))
    return (x + ax * shift, y + ay * shift), (ax, ay), float(width[i])


def _tight_axis(fine: FineClearance, raw: np.ndarray, raw_clear: np.ndarray, s: int, e: int
                ) -> tuple[int, tuple[float, float], tuple[float, float]] | None:
    """(k, middle, unit axis) of a passage tight for the robot from the narrowest chord through the
    span's points s..e, or None where it is not that tight (or no middle is free)."""
    chords = [(c[2], j, c) for j in range(s, e + 1) if raw_clear[j] < fine.hard_m + CHORD_TIGHT_M
              and (c := narrowest_chord(fine, float(raw[j][0]), float(raw[j][1]))) is not None]
    if not chords:
        return None
    _width, k, ((mx, my), (cx, cy), _w) = min(chords, key=lambda c: (c[0], c[1]))
    if fine.at(mx, my) < fine.hard_m:
        return None
    return k, (mx, my), (-cy, cx)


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
    start = _start_in_tight(fine, raw, raw_clear)
    if start is not None:
        out = _lay_line(fine, out, cum, 0, (float(raw[0][0]), float(raw[0][1])), start, anchors)
    edges = np.diff(np.concatenate([[0], tight.astype(np.int8), [0]]))
    for s, e in zip(np.nonzero(edges == 1)[0], np.nonzero(edges == -1)[0] - 1, strict=True):
        exact = _tight_axis(fine, raw, raw_clear, int(s), int(e))
        if exact is not None:
            k, (px, py), (ax, ay) = exact
        else:
            k = int(s + np.argmin(raw_clear[s:e + 1]))
            px, py = float(raw[k][0]), float(raw[k][1])
            wall = fine.nearest_wall_xy(px, py)
            if wall is None or (wall[0] == px and wall[1] == py):
                continue
            vx, vy = px - wall[0], py - wall[1]
            norm = math.hypot(vx, vy)
            ax, ay = -vy / norm, vx / norm
            px, py = passage_middle(fine, wall, (vx / norm, vy / norm), (px, py))
        if anchors and k <= anchors[-1]:
            continue  # the line from a start inside it crosses it already
        tx, ty = raw[min(k + 1, n - 1)] - raw[max(k - 1, 0)]
        if ax * tx + ay * ty < 0:
            ax, ay = -ax, -ay
        out = _lay_line(fine, out, cum, k, (px, py), (ax, ay), anchors)
    return out, np.array(sorted(set(anchors)), dtype=np.int64)


START_LOOK_M = 0.4  # a passage tight for the robot is looked for this far round a path's start ...
START_LOOK_STEP_M = 0.1  # ... on a lattice this fine


def _start_in_tight(fine: FineClearance, raw: np.ndarray, raw_clear: np.ndarray) -> tuple[float, float] | None:
    """The unit axis, pointing the path's way, of a passage tight for the robot that the path
    starts in or beside (None: none). A robot re-planned with its body in a door leaves it along
    its axis: a path leading out aslant swung a Ridgeback's rear into a 0.90 m AWS door's jamb,
    where it stood wedged (AWS soak 20261226 #12). Its centre may already be out of the door,
    where no chord through it is short: so the chords round it."""
    if raw_clear[0] >= fine.hard_m + ALIGN_ZONE_M:
        return None
    g = fine.grid
    res = g.resolution_m
    sx, sy = float(raw[0][0]), float(raw[0][1])
    offsets = np.arange(-START_LOOK_M, START_LOOK_M + 1e-9, START_LOOK_STEP_M)
    tight_m = 2.0 * (fine.hard_m + CHORD_TIGHT_M)  # a passage with a chord shorter than this
    best: tuple[float, tuple[float, float]] | None = None
    for dx in offsets:
        for dy in offsets:
            # on cells' centres, so that the cache serves every start near the door
            ix, iy = g.world_to_cell(sx + dx, sy + dy)
            cx, cy = g.origin_x_m + (ix + 0.5) * res, g.origin_y_m + (iy + 0.5) * res
            # a chord's ends are walls, so a point this far off every wall has no short chord
            if not fine.hard_m <= fine.at(cx, cy) < fine.hard_m + CHORD_TIGHT_M + res:
                continue
            chord = narrowest_chord_below(fine, cx, cy, tight_m)
            if chord is not None and (best is None or chord[2] < best[0]):
                best = (chord[2], chord[1])
    if best is None:
        return None
    ux, uy = best[1]
    ax, ay = -uy, ux
    tx, ty = raw[min(3, len(raw) - 1)] - raw[0]
    return (-ax, -ay) if ax * tx + ay * ty < 0 else (ax, ay)


def _lay_line(fine: FineClearance, out: np.ndarray, cum: np.ndarray, k: int, point: tuple[float, float],
              axis: tuple[float, float], anchors: list[int]) -> np.ndarray:
    """`out` with its points within ALIGN_APPROACH_M of point k (by path length; halved until the
    line is free, not below ALIGN_MIN_APPROACH_M) moved onto the line through `point` along `axis`;
    the line's ends and k are added to `anchors`. Never the exact start or goal, never a point
    of an earlier line."""
    n = len(out)
    (px, py), (ax, ay) = point, axis
    reach = ALIGN_APPROACH_M
    while reach >= ALIGN_MIN_APPROACH_M:
        idx = np.nonzero((np.abs(cum - cum[k]) <= reach) & (np.arange(n) > 0) & (np.arange(n) < n - 1))[0]
        if anchors:
            idx = idx[idx > anchors[-1]]  # never rewrite an earlier passage's line
        if idx.size and (k in idx or k == 0):
            trial = out.copy()
            trial[idx, 0] = px + ax * (cum[idx] - cum[k])
            trial[idx, 1] = py + ay * (cum[idx] - cum[k])
            lo, hi = int(idx[0]), int(idx[-1])
            if all(fine.segment(trial[j], trial[j + 1]) >= fine.hard_m
                   for j in range(lo - 1, hi + 1)):
                anchors += [lo, k, hi] if k else [lo, hi]
                return trial
        reach /= 2.0
    return out
