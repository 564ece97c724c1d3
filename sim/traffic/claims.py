"""Space claims: who may drive where next (ours; the safety half of the traffic layer).

Every rules tick each robot claims the floor its footprint will sweep: its body now, the stretch
it needs to stop from its present speed ("committed", claimed by everyone first, whatever their
priority), then, in precedence order, its path ahead up to `CLAIM_HORIZON_M`. Claims live on a
coarse cell grid and never overlap: a robot's claim ends where another's begins, and it may drive
only as far as its claim reaches. Two robots therefore never drive into the same floor, and a
robot that cannot claim further knows whom it waits for (the owner of the cell that stopped it):
the edges of the wait-for graph.

Pure numpy on plain data: no pybullet, no state machines.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from fsm.constants import YIELD_TRIGGER_DISTANCE_M
from sim.robots.footprint import Footprint
from sim.traffic.geometry import unit

CLAIM_CELL_M = 0.1  # claim grid resolution [m]
CLAIM_MARGIN_M = 0.06  # a claim is this much wider than the footprint on every side [m]
CLAIM_SAMPLE_M = 0.1  # path samples this far apart [m]
# Robots claim this far ahead: the paper's trigger distance for its rules (Sect. 4.2), so robots
# see each other as early as the paper's YIELD / PASS would.
CLAIM_HORIZON_M = YIELD_TRIGGER_DISTANCE_M
STOP_EXTRA_M = 0.2  # claimed beyond the stopping distance, for the control delay [m]


@dataclass(frozen=True)
class ClaimRequest:
    """What one robot asks for this tick."""

    name: str
    rank: tuple[float, ...]  # precedence: the smallest rank claims first
    body_cells: np.ndarray  # flat cell ids under the footprint (plus margin) now
    path_xy: np.ndarray  # (K, 2) samples along the path ahead, CLAIM_SAMPLE_M apart, first at the robot [m]
    half_width_m: float  # half width of the swept corridor around the samples (footprint + margin) [m]
    committed_m: float  # the path it needs to stop: claimed before any precedence applies [m]
    # a robot standing beside it that it steps away from along a way checked exactly: that one's
    # body does not stop it either (the grid's cells cannot tell their outlines apart)
    passes_beside: str | None = None
    # a rectangle's half length and half width [m]: where its claim ends, it also claims the cells
    # its outline covers there, whose front corners reach past the discs (None: a round robot, its
    # disc its outline), at its yaw now [rad] (the discs' width is its width across its motion now)
    rect_half_m: tuple[float, float] | None = None
    yaw_rad: float = 0.0
    # the cells it rolls over while it brakes, where that strays from its path (None: it does not):
    # claimed right after the bodies, and where they meet another robot's body or its own such
    # cells, both robots brake (whatever their precedence: neither may roll into the other)
    carried_cells: np.ndarray | None = None


@dataclass(frozen=True)
class ClaimResult:
    free_m: float  # how far along its path the robot may drive [m]
    blocked_by: str | None  # whose claim stopped it (None: it claimed all it asked for)
    complete: bool  # it claimed its whole request


class ClaimGrid:
    """The cell grid claims are made on, covering a map's bounds."""

    def __init__(self, x0_m: float, y0_m: float, width_m: float, height_m: float) -> None:
        self.x0_m, self.y0_m = x0_m, y0_m
        self._body_cache: dict[tuple[int, float, float, float], np.ndarray] = {}
        self._disc_offsets: dict[float, np.ndarray] = {}  # a disc stencil's flat cell offsets, by radius
        # robot -> the path vertices and the (progress, followed, x, y) its last path samples were
        # made from, and those samples (`robot_claims.claim_request` reuses them)
        self.paths_ahead: dict[str, tuple[np.ndarray, tuple[float, ...], np.ndarray]] = {}
        self.nx = math.ceil(width_m / CLAIM_CELL_M) + 1
        self.ny = math.ceil(height_m / CLAIM_CELL_M) + 1
        # Scratch arrays reused tick after tick (a fresh grid-sized array per tick costs more than
        # the claims themselves); `resolve_claims` leaves them as it found them. The last cell
        # stands for "off the grid".
        self.owner = np.full(self.nx * self.ny + 1, -1, dtype=np.int32)
        self.mark = np.zeros(self.nx * self.ny + 1, dtype=bool)

    def cells_of_points(self, xy: np.ndarray, radius_m: float) -> np.ndarray:
        """(K, S) flat cell ids of a disc of `radius_m` around each of the K points; -1 off the grid."""
        key = round(radius_m, 3)
        dx, dy = _disc_stencil(key)
        cx = np.floor((xy[:, 0] - self.x0_m) / CLAIM_CELL_M).astype(np.int64)
        cy = np.floor((xy[:, 1] - self.y0_m) / CLAIM_CELL_M).astype(np.int64)
        n = _disc_reach(key)
        if len(cx) and cx.min() >= n and cy.min() >= n and cx.max() < self.nx - n and cy.max() < self.ny - n:
            # every disc lies on the grid (nearly always): flat ids are the centre's plus offsets
            flat: np.ndarray = (cy * self.nx + cx)[:, None] + self._offsets(key)[None, :]
            return flat
        ix = cx[:, None] + dx[None, :]
        iy = cy[:, None] + dy[None, :]
        ok = (ix >= 0) & (ix < self.nx) & (iy >= 0) & (iy < self.ny)
        return np.where(ok, iy * self.nx + ix, -1)

    def disc_cells(self, x_m: float, y_m: float, radius_m: float) -> np.ndarray:
        """The cells of `cells_of_points` for the one point (x, y), those off the grid dropped (a
        round robot's body, every tick it moves: plain floats cost less than (1, 2) arrays)."""
        key = round(radius_m, 3)
        cx = math.floor((x_m - self.x0_m) / CLAIM_CELL_M)
        cy = math.floor((y_m - self.y0_m) / CLAIM_CELL_M)
        n = _disc_reach(key)
        if n <= cx < self.nx - n and n <= cy < self.ny - n:
            flat: np.ndarray = self._offsets(key) + (cy * self.nx + cx)
            return flat
        cells: np.ndarray = self.cells_of_points(np.array([[x_m, y_m]]), radius_m)[0]
        return cells[cells >= 0]

    def _offsets(self, key: float) -> np.ndarray:
        """The flat cell offsets of the disc stencil of radius `key` (rounded) from its centre's cell."""
        offsets = self._disc_offsets.get(key)
        if offsets is None:
            dx, dy = _disc_stencil(key)
            offsets = self._disc_offsets[key] = dy * self.nx + dx
        return offsets

    def trim_behind(self, path_xy: np.ndarray, cells: np.ndarray, radius_m: float) -> np.ndarray:
        """`cells` (K, S) of the discs round a path's samples without the cells behind its start
        (against the path's first direction): the discs of the first samples reach back past the
        robot, where its body is claimed anyway, and would stop a robot driving away from a
        neighbour close behind it. Dropped cells become -1. Only for a robot at rest (one that
        moves may still be carried that way while it brakes)."""
        k = min(len(path_xy), math.ceil(radius_m / CLAIM_SAMPLE_M) + 1)
        if k < 2:
            return cells
        # (tens of robots every tick, on a few rows: plain floats and one divmod save numpy calls)
        (x0, y0), (xk, yk) = path_xy[[0, k - 1]].tolist()
        u = unit(xk - x0, yk - y0)
        if u is None:
            return cells
        head = cells[:k]
        ok = head >= 0
        iy, ix = np.divmod(head, self.nx)
        cx = self.x0_m + (ix + 0.5) * CLAIM_CELL_M - x0
        cy = self.y0_m + (iy + 0.5) * CLAIM_CELL_M - y0
        behind = ok & (cx * u[0] + cy * u[1] < -0.5 * CLAIM_CELL_M)
        if not behind.any():
            return cells
        out = cells.copy()
        out[:k] = np.where(behind, -1, head)
        return out

    def body_cells(self, footprint: Footprint, x_m: float, y_m: float, yaw_rad: float) -> np.ndarray:
        """Flat cell ids covered by `footprint` at the pose, grown by CLAIM_MARGIN_M (robots standing
        still ask for the same cells tick after tick: the last ones per footprint are kept)."""
        key = (id(footprint), x_m, y_m, yaw_rad)
        cached = self._body_cache.get(key)
        if cached is None:
            if len(self._body_cache) > 512:
                self._body_cache.clear()
            cached = self._body_cache[key] = self._body_cells(footprint, x_m, y_m, yaw_rad)
        return cached

    def _body_cells(self, footprint: Footprint, x_m: float, y_m: float, yaw_rad: float) -> np.ndarray:
        if footprint.is_circle:
            return self.disc_cells(x_m, y_m, footprint.radius_m + CLAIM_MARGIN_M)
        reach = footprint.bounding_radius_m + CLAIM_MARGIN_M
        n = math.ceil(reach / CLAIM_CELL_M) + 1
        ix0 = math.floor((x_m - self.x0_m) / CLAIM_CELL_M)
        iy0 = math.floor((y_m - self.y0_m) / CLAIM_CELL_M)
        dx, dy = _square_stencil(n)
        gx, gy = ix0 + dx, iy0 + dy
        cx = self.x0_m + (gx + 0.5) * CLAIM_CELL_M - x_m
        cy = self.y0_m + (gy + 0.5) * CLAIM_CELL_M - y_m
        c, s = math.cos(yaw_rad), math.sin(yaw_rad)
        lx, ly = c * cx + s * cy, -s * cx + c * cy
        half = CLAIM_CELL_M / 2.0  # a cell counts when its centre is within half a cell of it
        inside = (np.abs(lx) <= footprint.front_m + CLAIM_MARGIN_M + half) & \
                 (np.abs(ly) <= footprint.half_width_m + CLAIM_MARGIN_M + half)
        if n <= ix0 < self.nx - n and n <= iy0 < self.ny - n:  # all on the grid (nearly always)
            ok = inside
        else:
            ok = inside & (gx >= 0) & (gx < self.nx) & (gy >= 0) & (gy < self.ny)
        flat: np.ndarray = (gy * self.nx + gx)[ok]
        return flat

    def outline_cells(self, xy: np.ndarray, yaw_rad: float, half_length_m: float, half_width_m: float) -> np.ndarray:
        """Flat cell ids of the cells a rectangle (half sizes [m]) centred at `xy` [m] at `yaw_rad`
        covers (off the grid dropped)."""
        dx, dy = _rect_stencil(round(half_length_m, 3), round(half_width_m, 3), _yaw_bin(yaw_rad))
        ix = math.floor((xy[0] - self.x0_m) / CLAIM_CELL_M) + dx
        iy = math.floor((xy[1] - self.y0_m) / CLAIM_CELL_M) + dy
        ok = (ix >= 0) & (ix < self.nx) & (iy >= 0) & (iy < self.ny)
        cells: np.ndarray = (iy * self.nx + ix)[ok]
        return cells


YAW_BIN_RAD = math.radians(5.0)  # a rectangle's outline stencil is made for yaws this far apart


def _yaw_bin(yaw_rad: float) -> int:
    """The stencil bin of a yaw (a rectangle is the same turned half a turn)."""
    bins = round(math.pi / YAW_BIN_RAD)
    return round(yaw_rad / YAW_BIN_RAD) % bins


@lru_cache(maxsize=512)
def _rect_stencil(half_length_m: float, half_width_m: float, yaw_bin: int) -> tuple[np.ndarray, np.ndarray]:
    # a cell whose centre lies within the rectangle, turned half a bin either way, plus half a cell
    # (the point's own cell offset), as the disc stencil. Not grown by the claim margin: the discs
    # are, and an outline grown as well held 8 robots jammed in the south corridor to the end of
    # the run (hospital soak 8086 #1; 576 s for #12), where the outline alone takes 288 s
    reach = math.hypot(half_length_m, half_width_m) + CLAIM_CELL_M
    n = math.ceil(reach / CLAIM_CELL_M) + 1
    dx, dy = np.meshgrid(np.arange(-n, n + 1), np.arange(-n, n + 1))
    px, py = dx * CLAIM_CELL_M, dy * CLAIM_CELL_M
    keep = np.zeros(dx.shape, dtype=bool)
    pad = 0.5 * CLAIM_CELL_M
    for yaw in (yaw_bin - 0.5, yaw_bin, yaw_bin + 0.5):
        c, s = math.cos(yaw * YAW_BIN_RAD), math.sin(yaw * YAW_BIN_RAD)
        lx, ly = c * px + s * py, -s * px + c * py
        keep |= (np.abs(lx) <= half_length_m + pad) & (np.abs(ly) <= half_width_m + pad)
    return dx[keep].astype(np.int64), dy[keep].astype(np.int64)


@lru_cache(maxsize=64)
def _square_stencil(n: int) -> tuple[np.ndarray, np.ndarray]:
    """The cell offsets -n..n on both axes, as two (2n+1, 2n+1) grids."""
    dx, dy = np.meshgrid(np.arange(-n, n + 1), np.arange(-n, n + 1))
    dx.setflags(write=False)
    dy.setflags(write=False)
    return dx, dy


@lru_cache(maxsize=64)
def _disc_stencil(radius_m: float) -> tuple[np.ndarray, np.ndarray]:
    n = math.ceil(radius_m / CLAIM_CELL_M) + 1
    dx, dy = np.meshgrid(np.arange(-n, n + 1), np.arange(-n, n + 1))
    # a cell whose centre lies within the radius (plus half a cell: the point's own cell offset)
    keep = np.hypot(dx, dy) * CLAIM_CELL_M <= radius_m + 0.5 * CLAIM_CELL_M
    return dx[keep].astype(np.int64), dy[keep].astype(np.int64)


@lru_cache(maxsize=64)
def _disc_reach(radius_m: float) -> int:
    """How many cells the disc stencil of `radius_m` reaches out from its centre's cell."""
    return int(_disc_stencil(radius_m)[0].max(initial=0))


def resample_path(points: np.ndarray, horizon_m: float = CLAIM_HORIZON_M) -> np.ndarray:
    """Points every CLAIM_SAMPLE_M along the polyline `points` (N, 2), up to `horizon_m` [m]."""
    n = len(points)
    if n == 0:
        return np.zeros((0, 2))
    # (runs for every robot every tick on a few points: slicing and `out=` instead of np.diff,
    # np.concatenate and np.column_stack, whose per-call overhead outweighed the arithmetic)
    s = np.zeros(n)  # arc length at each point
    if n > 1:
        d = points[1:] - points[:-1]
        np.cumsum(np.hypot(d[:, 0], d[:, 1]), out=s[1:])
    end = min(float(s[-1]), horizon_m)
    ts = np.arange(0.0, end + 1e-9, CLAIM_SAMPLE_M)
    if ts[-1] < end - 1e-6:
        ts = np.append(ts, end)
    out = np.empty((len(ts), 2))
    out[:, 0] = np.interp(ts, s, points[:, 0])
    out[:, 1] = np.interp(ts, s, points[:, 1])
    return out


def stopping_distance_m(speed_mps: float, decel_mps2: float) -> float:
    """The path a robot needs to stop from `speed_mps`, plus STOP_EXTRA_M [m]."""
    return speed_mps * speed_mps / (2.0 * decel_mps2) + STOP_EXTRA_M


def resolve_claims(grid: ClaimGrid, requests: Sequence[ClaimRequest]) -> dict[str, ClaimResult]:
    """Grant the claims: bodies and committed stretches first, then the rest by rank."""
    owner = grid.owner
    sample_cells = _sample_cells(grid, requests)
    outlines: list[np.ndarray] = []
    try:
        return _resolve(grid, requests, sample_cells, outlines)
    finally:  # every cell written is a body, sample or outline cell of some request: clear just those
        for req, cells in zip(requests, sample_cells, strict=True):
            owner[req.body_cells] = -1
            owner[cells.ravel()] = -1
            if req.carried_cells is not None:
                owner[req.carried_cells] = -1
        for cells in outlines:
            owner[cells] = -1


def _sample_cells(grid: ClaimGrid, requests: Sequence[ClaimRequest]) -> list[np.ndarray]:
    """Per request, (K, S) cell ids of the discs round its path samples; a robot at rest (its
    committed stretch is the control delay alone) without those behind it. One look-up per disc
    size for all the requests of that size (a handful of sizes, tens of requests)."""
    out = [np.zeros((0, 1), dtype=np.int64)] * len(requests)
    by_radius: dict[float, list[int]] = {}
    for i, req in enumerate(requests):
        if len(req.path_xy):
            by_radius.setdefault(req.half_width_m, []).append(i)
    for radius, idx in by_radius.items():
        cells = grid.cells_of_points(np.concatenate([requests[i].path_xy for i in idx]), radius)
        end = 0
        for i in idx:  # each request's rows (plain slices: np.split costs more than the rest of the loop)
            req = requests[i]
            start, end = end, end + len(req.path_xy)
            part = cells[start:end]
            at_rest = req.committed_m <= STOP_EXTRA_M + 1e-6
            out[i] = grid.trim_behind(req.path_xy, part, radius) if at_rest else part
    return out


class _Outlines:
    """A rectangle's outline where it would stop at a path sample, less the cells its own body
    (and the body of the robot it steps away from) covers."""

    def __init__(self, grid: ClaimGrid, requests: Sequence[ClaimRequest], index: dict[str, int]) -> None:
        self.grid, self.requests, self.index = grid, requests, index

    def at(self, i: int, j: int) -> np.ndarray | None:
        req = self.requests[i]
        if req.rect_half_m is None or not 0 <= j < len(req.path_xy):
            return None
        cells = self.grid.outline_cells(req.path_xy[j], req.yaw_rad, *req.rect_half_m)
        mark = self.grid.mark
        exempt = _own_cells(self.requests, self.index, i)
        mark[exempt] = True
        out: np.ndarray = cells[~mark[cells]]
        mark[exempt] = False
        return out


def _own_cells(requests: Sequence[ClaimRequest], index: dict[str, int], i: int) -> np.ndarray:
    """The cells that never stop request `i`: its body's, and the body's of the robot it steps away from."""
    req = requests[i]
    beside = index.get(req.passes_beside) if req.passes_beside is not None else None
    return req.body_cells if beside is None else np.concatenate([req.body_cells, requests[beside].body_cells])


def _foreign(owner: np.ndarray, cells: np.ndarray, i: int) -> int | None:
    """The first owner other than `i` of any of `cells`, or None."""
    return _first_foreign(owner[cells], i)


def _first_foreign(taken: np.ndarray, i: int) -> int | None:
    """The first owner other than `i` among the owners `taken` (-1: none), or None."""
    clash = taken[(taken >= 0) & (taken != i)]
    return int(clash[0]) if clash.size else None


def _resolve(grid: ClaimGrid, requests: Sequence[ClaimRequest], sample_cells: list[np.ndarray],
             outlines_written: list[np.ndarray]) -> dict[str, ClaimResult]:
    mark, owner = grid.mark, grid.owner
    order = sorted(range(len(requests)), key=lambda i: requests[i].rank)
    # the samples within the committed stretch (its end rounded down: the last disc still reaches
    # the robot's half width and the margin beyond it, and the stretch has STOP_EXTRA_M to spare)
    committed_k = [min(len(r.path_xy), math.floor(r.committed_m / CLAIM_SAMPLE_M + 1e-9) + 1) for r in requests]
    pre_blocked: dict[int, int] = {}
    # A robot's own body cells never stop it: two robots standing closer than their margins (their
    # grown bodies overlap) may each still drive away from the other, never into it.
    index = {r.name: i for i, r in enumerate(requests)} if any(r.passes_beside for r in requests) else {}
    for i in range(len(requests)):
        if len(sample_cells[i]):
            cells = _own_cells(requests, index, i)
            mark[cells] = True
            sample_cells[i] = np.where(mark[sample_cells[i]], -1, sample_cells[i])
            mark[cells] = False
    outline = _Outlines(grid, requests, index)
    for i in order:  # bodies first, everyone: nobody may claim the floor another robot stands on
        cells = requests[i].body_cells
        taken = owner[cells]
        owner[cells[taken < 0]] = i
    for i in order:  # then where robots roll while they brake, off their paths: a clash stops both
        carried = requests[i].carried_cells
        if carried is None:
            continue
        taken = owner[carried]
        clash = _first_foreign(taken, i)
        if clash is not None:
            pre_blocked.setdefault(i, clash)
            pre_blocked.setdefault(clash, i)
        owner[carried[taken < 0]] = i
    for i in order:  # then the stretches needed to stop (a rectangle: with its outline there), everyone
        cells = sample_cells[i][:committed_k[i]].ravel()
        cells = cells[cells >= 0]
        end = outline.at(i, committed_k[i] - 1)
        if end is not None:
            cells = np.concatenate([cells, end])
            outlines_written.append(end)
        taken = owner[cells]  # read once: for the clash and for the cells still free
        clash = _first_foreign(taken, i)
        if clash is not None:
            pre_blocked.setdefault(i, clash)
        owner[cells[taken < 0]] = i
    results: dict[str, ClaimResult] = {}
    for i in order:
        req = requests[i]
        k0 = committed_k[i]
        rows = sample_cells[i]
        if i in pre_blocked:
            results[req.name] = ClaimResult(0.0, requests[pre_blocked[i]].name, False)
            continue
        rest = rows[k0:]
        blocker: int | None = None
        if rest.size:
            taken = owner[rest]  # -1 (off the grid) reads the last cell, never owned
            blocked_rows = ((taken >= 0) & (taken != i)).any(axis=1)
            first = int(np.argmax(blocked_rows)) if blocked_rows.any() else len(rest)
            if first < len(rest):
                blocker = _first_foreign(taken[first], i)
            # a rectangle stops where its outline, front corners and all, is free too
            while first > 0:
                end = outline.at(i, k0 + first - 1)
                clash = None if end is None else _foreign(owner, end, i)
                if clash is None:
                    if end is not None:
                        owner[end[owner[end] < 0]] = i
                        outlines_written.append(end)
                    break
                blocker, first = clash, first - 1
            granted = rest[:first].ravel()
            owner[granted[granted >= 0]] = i
        else:
            first = 0
        last = k0 + first - 1  # the last sample whose disc is claimed (samples are CLAIM_SAMPLE_M apart)
        free = max(0, last) * CLAIM_SAMPLE_M
        blocked_by = None if blocker is None else requests[blocker].name
        results[req.name] = ClaimResult(free, blocked_by, blocked_by is None)
    return results
