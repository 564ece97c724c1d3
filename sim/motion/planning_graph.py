"""The coarse planning graph of a disc robot on an `OccupancyGrid`: nodes, edges, weights.

* Cells: the planning grid's cells are blocks of ``factor`` x ``factor`` map cells; a block's
  clearance is its worst map cell's. A cell is free when all its map cells pass the hard test
  (`FineClearance`), its node then at its centre; a cell only some of whose map cells pass (a
  narrow passage) is free too, its node at its widest map cell, and its edges are kept only where
  the straight line between the nodes passes the hard test on the map (`NARROW_EDGE_SAMPLES`).
* Edges: 8-connected without corner cutting, each weighted by its length times
  ``1 + wall_cost * exp(-(clearance - radius) / wall_decay_m)`` (mean of its two ends).
* Connected components (a goal in another one is refused without a search), the nearest free
  cell of every cell (a start escapes to it, a goal snaps to it), and for one request a copy of
  the edges with those into ``blocked`` circles made prohibitive (`BLOCKED_WEIGHT`).
"""

from __future__ import annotations

import math

import numpy as np
from scipy import ndimage
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import connected_components

from sim.maps.occupancy_grid import OccupancyGrid
from sim.motion.fine_clearance import FineClearance

BLOCKED_WEIGHT = 1e7  # added to every edge into a blocked circle; a cost-to-go beyond it is refused
NARROW_EDGE_SAMPLES = 5  # points checked on the fine map along an edge to a narrow-passage node
_STEPS = ((0, 1), (1, 0), (1, 1), (1, -1))  # (dy, dx); each edge stored in both directions


class PlanningGraph:
    """The planning graph on ``fine.grid``; see the module docstring."""

    def __init__(self, fine: FineClearance, robot_radius_m: float, planning_resolution_m: float,
                 wall_cost: float, wall_decay_m: float) -> None:
        """
        fine: the map's clearance and hard test; robot_radius_m: the robot's radius [m];
        planning_resolution_m: cell size [m], rounded to a multiple of the map's resolution;
        wall_cost, wall_decay_m: soft-cost weight and decay length [m].
        """
        grid: OccupancyGrid = fine.grid
        self.grid = grid
        self._fine = fine
        self.robot_radius_m = robot_radius_m
        self.wall_cost = wall_cost
        self.wall_decay_m = wall_decay_m
        self.factor = max(1, round(planning_resolution_m / grid.resolution_m))
        self.resolution_m = self.factor * grid.resolution_m
        hard_m = fine.hard_m
        # coarse clearance: the worst fine cell of each block (off-map = 0)
        k = self.factor
        ny, nx = -(-grid.ny // k), -(-grid.nx // k)
        padded = np.zeros((ny * k, nx * k))
        padded[:grid.ny, :grid.nx] = fine.clear
        blocks = padded.reshape(ny, k, nx, k).transpose(0, 2, 1, 3).reshape(ny, nx, k * k)
        self.clearance = blocks.min(axis=2)
        self.shape = (ny, nx)
        # node positions [m]: block centres, or the widest fine cell of a narrow-passage block
        iy, ix = np.mgrid[0:ny, 0:nx]
        self.cell_x = grid.origin_x_m + (ix + 0.5) * self.resolution_m
        self.cell_y = grid.origin_y_m + (iy + 0.5) * self.resolution_m
        best = blocks.argmax(axis=2)
        self.narrow = (self.clearance < hard_m) & (blocks.max(axis=2) >= hard_m)
        self.cell_x[self.narrow] = grid.origin_x_m + (ix * k + best % k + 0.5)[self.narrow] * grid.resolution_m
        self.cell_y[self.narrow] = grid.origin_y_m + (iy * k + best // k + 0.5)[self.narrow] * grid.resolution_m
        self.free = (self.clearance >= hard_m) | self.narrow
        self._build_edges()
        self._node_cx: np.ndarray | None = None  # node centres [m], made on the first blocked request
        self._node_cy: np.ndarray | None = None
        # nearest free coarse cell of every coarse cell, for escaping / snapping
        if self.free.any():
            dist, (iy, ix) = ndimage.distance_transform_edt(~self.free, return_indices=True)
            self._escape_dist_m = dist * self.resolution_m
            self._escape_node = self.node_of[iy, ix]
        else:
            self._escape_dist_m = np.full(self.shape, np.inf)
            self._escape_node = np.full(self.shape, -1)
        # node_at's answer per cell, read with one lookup each (it runs for every robot every
        # step: the progress watch's cost-to-go)
        self._node_at = np.where(self.free, self.node_of, self._escape_node)
        self._escape_at = np.where(self.free, 0.0, self._escape_dist_m)

    def _build_edges(self) -> None:
        ny, nx = self.shape
        node_of = np.full(self.shape, -1, dtype=np.int64)
        n = int(self.free.sum())
        node_of[self.free] = np.arange(n)
        self.node_of = node_of
        self.node_iy, self.node_ix = np.nonzero(self.free)
        excess = np.clip(self.clearance - self.robot_radius_m, 0.0, None)
        cost = 1.0 + self.wall_cost * np.exp(-excess / self.wall_decay_m)
        rows, cols, weights = [], [], []
        for dy, dx in _STEPS:
            a = node_of[0:ny - dy, max(0, -dx):nx - max(0, dx)]
            b = node_of[dy:ny, max(0, dx):nx + min(0, dx)]
            ok = (a >= 0) & (b >= 0)
            if dy and dx:  # diagonal: both side cells must be free (no corner cutting)
                side1 = node_of[0:ny - dy, max(0, dx):nx + min(0, dx)]
                side2 = node_of[dy:ny, max(0, -dx):nx - max(0, dx)]
                ok &= (side1 >= 0) & (side2 >= 0)
            if self.narrow.any():
                ok &= self._narrow_edges_clear(a, b, ok)
            ca = cost[0:ny - dy, max(0, -dx):nx - max(0, dx)][ok]
            cb = cost[dy:ny, max(0, dx):nx + min(0, dx)][ok]
            w = math.hypot(dy, dx) * self.resolution_m * 0.5 * (ca + cb)
            rows += [a[ok], b[ok]]
            cols += [b[ok], a[ok]]
            weights += [w, w]
        r = np.concatenate(rows) if rows else np.zeros(0, np.int64)
        c = np.concatenate(cols) if cols else np.zeros(0, np.int64)
        w = np.concatenate(weights) if weights else np.zeros(0)
        self.edges = csr_matrix((w, (r, c)), shape=(n, n))
        self.edges.sort_indices()
        self.n_nodes = n
        # connected components: a goal in another component is refused without any search
        if n:
            _count, self.component = connected_components(self.edges, directed=False)
        else:
            self.component = np.zeros(0, dtype=np.int32)

    def _narrow_edges_clear(self, a: np.ndarray, b: np.ndarray, ok: np.ndarray) -> np.ndarray:
        """Of the candidate edges a-b (node ids, `ok` where both exist), those touching a
        narrow-passage node whose straight line fails the fine hard test are dropped."""
        keep = ok.copy()
        na, nb = a[ok], b[ok]
        ia, ib = self.node_iy[na], self.node_iy[nb]
        ja, jb = self.node_ix[na], self.node_ix[nb]
        check = self.narrow[ia, ja] | self.narrow[ib, jb]
        if not check.any():
            return keep
        xa, ya = self.cell_x[ia, ja][check], self.cell_y[ia, ja][check]
        xb, yb = self.cell_x[ib, jb][check], self.cell_y[ib, jb][check]
        g = self.grid
        good = np.ones(xa.shape, dtype=bool)
        for t in np.linspace(0.0, 1.0, NARROW_EDGE_SAMPLES):
            fx = np.floor((xa + t * (xb - xa) - g.origin_x_m) / g.resolution_m).astype(np.int64)
            fy = np.floor((ya + t * (yb - ya) - g.origin_y_m) / g.resolution_m).astype(np.int64)
            inside = (fx >= 0) & (fy >= 0) & (fx < g.nx) & (fy < g.ny)
            clear = np.zeros(fx.shape)
            clear[inside] = self._fine.clear[fy[inside], fx[inside]]
            good &= clear >= self._fine.hard_m
        sub = np.ones(na.shape, dtype=bool)
        sub[np.nonzero(check)[0]] = good
        keep[ok] = sub
        return keep

    def node_at(self, x: float, y: float) -> tuple[int, float]:
        """(node, escape distance [m]) of the free coarse cell nearest to (x, y); (-1, inf) off-map."""
        ix = math.floor((x - self.grid.origin_x_m) / self.resolution_m)
        iy = math.floor((y - self.grid.origin_y_m) / self.resolution_m)
        if not (0 <= ix < self.shape[1] and 0 <= iy < self.shape[0]):
            return -1, math.inf
        node: int = self._node_at.item(iy, ix)
        escape_m: float = self._escape_at.item(iy, ix)
        return node, escape_m

    def node_center(self, node: int) -> tuple[float, float]:
        """World position [m] of a planning-grid node (its cell's centre, or for a narrow-passage
        cell its widest map cell's centre)."""
        iy, ix = self.node_iy[node], self.node_ix[node]
        return float(self.cell_x[iy, ix]), float(self.cell_y[iy, ix])

    def blocked_edges(self, blocked: list[tuple[float, float, float]], start_xy: tuple[float, float],
                      goal_xy: tuple[float, float]) -> csr_matrix | None:
        """A copy of ``edges`` with every edge into a cell covered by ``blocked`` made prohibitive;
        None when no node is covered (circles holding the start or the goal are ignored)."""
        if self._node_cx is None or self._node_cy is None:
            self._node_cx = self.cell_x[self.node_iy, self.node_ix]
            self._node_cy = self.cell_y[self.node_iy, self.node_ix]
            # entries of the graph's data per column (edges INTO a node), for the weight change
            order = np.argsort(self.edges.indices, kind="stable")
            self._into = order
            self._into_ptr = np.concatenate([[0], np.cumsum(np.bincount(self.edges.indices,
                                                                        minlength=self.n_nodes))])
        cx, cy = self._node_cx, self._node_cy
        mask = np.zeros(self.n_nodes, dtype=bool)
        res = self.resolution_m
        ny, nx = self.shape
        for bx, by, br in blocked:
            reach = float(br) + self.robot_radius_m
            if (math.hypot(start_xy[0] - bx, start_xy[1] - by) < reach
                    or math.hypot(goal_xy[0] - bx, goal_xy[1] - by) < reach):
                continue
            # the cells whose centres can lie within `reach` (one cell of slack each way), then
            # exactly the test on the centres
            ix0 = max(0, math.floor((bx - reach - self.grid.origin_x_m) / res) - 1)
            ix1 = min(nx, math.floor((bx + reach - self.grid.origin_x_m) / res) + 2)
            iy0 = max(0, math.floor((by - reach - self.grid.origin_y_m) / res) - 1)
            iy1 = min(ny, math.floor((by + reach - self.grid.origin_y_m) / res) + 2)
            if ix0 >= ix1 or iy0 >= iy1:
                continue
            idx = self.node_of[iy0:iy1, ix0:ix1].ravel()
            idx = idx[idx >= 0]
            near = (np.abs(cx[idx] - bx) < reach) & (np.abs(cy[idx] - by) < reach)
            idx = idx[near]
            inside = np.hypot(cx[idx] - bx, cy[idx] - by) < reach
            mask[idx[inside]] = True
        nodes = np.nonzero(mask)[0]
        if not nodes.size:
            return None
        lo, hi = self._into_ptr[nodes], self._into_ptr[nodes + 1]
        lengths = hi - lo
        positions = self._into[np.repeat(lo - np.cumsum(lengths) + lengths, lengths) + np.arange(lengths.sum())]
        data = self.edges.data.copy()
        data[positions] += BLOCKED_WEIGHT
        g = csr_matrix((data, self.edges.indices, self.edges.indptr), shape=self.edges.shape, copy=False)
        g.has_sorted_indices = True
        return g
