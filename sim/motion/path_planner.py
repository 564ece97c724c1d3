"""Global path planning on an `OccupancyGrid` for a disc robot: Dijkstra cost-to-go fields on a
coarse planning grid, then line-of-sight shortcutting.

* Hard constraint: the robot's centre stays on cells whose clearance (distance to the nearest
  blocked cell of the map, `OccupancyGrid.distance_to_obstacle_m`) is at least ``robot_radius_m``
  (the same test as `OccupancyGrid.inflated`). Isolated SLAM speckles simply inflate to small
  discs, so speckled maps plan fine without cleaning.
* Narrow passages: a planning cell is free when all its map cells pass the hard test, its node
  then at the cell's centre. A cell only some of whose map cells pass (a door barely wider than
  the robot needs, whose middle a coarse cell's centre can miss by half a cell) is free too, its
  node at its widest map cell, and its edges are kept only where the straight line between the
  nodes passes the hard test on the map (`NARROW_EDGE_SAMPLES` points): so a robot fits through
  every door the map's own cells let it through, at the coarse grid's cost.
* Soft cost: each step costs its length times ``1 + wall_cost * exp(-(clearance - radius) /
  wall_decay_m)``, so paths run down the middle of corridors rather than along walls.
* Search: one ``scipy.sparse.csgraph.dijkstra`` from the GOAL gives a cost-to-go field; following
  its predecessor links from any start is a path. Fields are cached per goal cell (goals are mostly
  stations: after the first request every start to that station costs only the path walk and the
  smoothing). The search is limited to a cost bound that grows until the start is reached, so near
  goals are cheap even uncached.
* Smoothing: greedy line-of-sight shortcuts on the fine map. A shortcut must keep a clearance of
  ``radius + margin`` or at least as much as the grid path it replaces had (through a door the grid
  path itself may be closer than ``radius + margin``), so smoothed paths are not staircase-shaped
  and still stay off walls.
* Tight passages (doors, narrow gaps: clearance below the hard threshold + `ALIGN_ZONE_M`): the
  path crosses them straight along the passage's axis (perpendicular to the nearest wall at its
  narrowest point), on a line reaching up to `ALIGN_APPROACH_M` either side where that is free,
  and no shortcut skips the line's ends or its middle: a robot enters a door square to it, not
  diagonally off a corner, and a rectangular one is in line with the door before it gets there.
* A start inside the inflation (a robot brushed a wall) escapes to the nearest free cell; a goal
  inside it snaps to the nearest free cell within ``goal_snap_m``.
* ``blocked`` circles (other robots) are extra hard obstacles for one request (not cached). A
  circle that already contains the start or the goal is ignored, so a robot can always leave.
"""

from __future__ import annotations

import logging
import math
from collections import OrderedDict
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from scipy import ndimage
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import connected_components, dijkstra

from sim.maps.occupancy_grid import OccupancyGrid

log = logging.getLogger(__name__)

_BLOCKED_WEIGHT = 1e7
NARROW_EDGE_SAMPLES = 5  # points checked on the fine map along an edge to a narrow-passage node
ALIGN_ZONE_M = 0.30  # a path node closer than hard threshold + this to a wall is in a tight passage
ALIGN_APPROACH_M = 1.2  # the straight line through a tight passage reaches this far either side
ALIGN_MIN_APPROACH_M = 0.25  # ... shortened (halved) until free, not below this
_STEPS = ((0, 1), (1, 0), (1, 1), (1, -1))  # (dy, dx); each edge stored in both directions


@lru_cache(maxsize=512)
def _unit_steps(n: int) -> np.ndarray:
    """``np.linspace(0, 1, n)``, read-only and cached (segment checks ask for the same few n)."""
    t = np.linspace(0.0, 1.0, n)
    t.setflags(write=False)
    return t


@dataclass(frozen=True)
class Path:
    """A planned path: ``points`` shape (N, 2) [m] from start to goal, ``length_m`` [m]."""

    points: np.ndarray
    length_m: float

    @staticmethod
    def from_points(points: np.ndarray) -> Path:
        pts = np.asarray(points, dtype=float).reshape(-1, 2)
        length = float(np.sum(np.hypot(*np.diff(pts, axis=0).T))) if len(pts) > 1 else 0.0
        pts.setflags(write=False)
        return Path(pts, length)


class GridPlanner:
    """Plans collision-free paths for a disc robot on ``grid``; see the module docstring."""

    def __init__(self, grid: OccupancyGrid, robot_radius_m: float, margin_m: float = 0.1,
                 planning_resolution_m: float = 0.1, *, wall_cost: float = 4.0,
                 wall_decay_m: float = 0.35, goal_snap_m: float = 0.3,
                 cache_size: int = 64) -> None:
        """
        grid: the map; robot_radius_m: radius of the robot's enclosing disc [m];
        margin_m: extra clearance [m] smoothed paths keep where the grid path had it;
        planning_resolution_m: cell size [m] of the search grid, rounded to a multiple of the
        map's resolution; wall_cost, wall_decay_m: soft-cost weight and decay length [m];
        goal_snap_m: how far [m] a goal inside the inflation may move to a free cell;
        cache_size: how many cost-to-go fields (goal cells) to keep.
        """
        if robot_radius_m < 0 or margin_m < 0 or planning_resolution_m <= 0:
            raise ValueError("robot_radius_m, margin_m must be >= 0, planning_resolution_m > 0")
        self.grid = grid
        self.robot_radius_m = float(robot_radius_m)
        self.margin_m = float(margin_m)
        self.wall_cost = float(wall_cost)
        self.wall_decay_m = float(wall_decay_m)
        self.goal_snap_m = float(goal_snap_m)
        self._cache_size = int(cache_size)
        self._cache: OrderedDict[int, tuple[np.ndarray, np.ndarray, float]] = OrderedDict()

        self.factor = max(1, round(planning_resolution_m / grid.resolution_m))
        self.resolution_m = self.factor * grid.resolution_m
        # clearance of the fine map, and the hard threshold matching OccupancyGrid.inflated
        self._fine_clear = grid.distance_to_obstacle_m()
        self._hard_m = self.robot_radius_m + 0.5 * grid.resolution_m
        # coarse clearance: the worst fine cell of each block (off-map = 0)
        k = self.factor
        ny, nx = -(-grid.ny // k), -(-grid.nx // k)
        padded = np.zeros((ny * k, nx * k))
        padded[:grid.ny, :grid.nx] = self._fine_clear
        blocks = padded.reshape(ny, k, nx, k).transpose(0, 2, 1, 3).reshape(ny, nx, k * k)
        self.clearance = blocks.min(axis=2)
        self.shape = (ny, nx)
        # node positions [m]: block centres, or the widest fine cell of a narrow-passage block
        iy, ix = np.mgrid[0:ny, 0:nx]
        self._cell_x = grid.origin_x_m + (ix + 0.5) * self.resolution_m
        self._cell_y = grid.origin_y_m + (iy + 0.5) * self.resolution_m
        best = blocks.argmax(axis=2)
        self.narrow = (self.clearance < self._hard_m) & (blocks.max(axis=2) >= self._hard_m)
        self._cell_x[self.narrow] = grid.origin_x_m + (ix * k + best % k + 0.5)[self.narrow] * grid.resolution_m
        self._cell_y[self.narrow] = grid.origin_y_m + (iy * k + best // k + 0.5)[self.narrow] * grid.resolution_m
        self.free = (self.clearance >= self._hard_m) | self.narrow
        self._build_graph()
        self._nearest_wall: np.ndarray | None = None  # fine map: nearest blocked cell, made when needed
        self._node_cx: np.ndarray | None = None  # node centres [m], made on the first blocked request
        self._node_cy: np.ndarray | None = None
        # nearest free coarse cell of every coarse cell, for escaping / snapping
        if self.free.any():
            dist, (iy, ix) = ndimage.distance_transform_edt(~self.free, return_indices=True)
            self._escape_dist_m = dist * self.resolution_m
            self._escape_node = self._node_of[iy, ix]
        else:
            self._escape_dist_m = np.full(self.shape, np.inf)
            self._escape_node = np.full(self.shape, -1)

    # --- graph ----------------------------------------------------------------------------------
    def _build_graph(self) -> None:
        ny, nx = self.shape
        node_of = np.full(self.shape, -1, dtype=np.int64)
        n = int(self.free.sum())
        node_of[self.free] = np.arange(n)
        self._node_of = node_of
        self._node_iy, self._node_ix = np.nonzero(self.free)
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
        self._graph = csr_matrix((w, (r, c)), shape=(n, n))
        self._graph.sort_indices()
        self.n_nodes = n
        # connected components: a goal in another component is refused without any search
        if n:
            _count, self._component = connected_components(self._graph, directed=False)
        else:
            self._component = np.zeros(0, dtype=np.int32)

    def _narrow_edges_clear(self, a: np.ndarray, b: np.ndarray, ok: np.ndarray) -> np.ndarray:
        """Of the candidate edges a-b (node ids, `ok` where both exist), those touching a
        narrow-passage node whose straight line fails the fine hard test are dropped."""
        keep = ok.copy()
        na, nb = a[ok], b[ok]
        ia, ib = self._node_iy[na], self._node_iy[nb]
        ja, jb = self._node_ix[na], self._node_ix[nb]
        check = self.narrow[ia, ja] | self.narrow[ib, jb]
        if not check.any():
            return keep
        xa, ya = self._cell_x[ia, ja][check], self._cell_y[ia, ja][check]
        xb, yb = self._cell_x[ib, jb][check], self._cell_y[ib, jb][check]
        g = self.grid
        good = np.ones(xa.shape, dtype=bool)
        for t in np.linspace(0.0, 1.0, NARROW_EDGE_SAMPLES):
            fx = np.floor((xa + t * (xb - xa) - g.origin_x_m) / g.resolution_m).astype(np.int64)
            fy = np.floor((ya + t * (yb - ya) - g.origin_y_m) / g.resolution_m).astype(np.int64)
            inside = (fx >= 0) & (fy >= 0) & (fx < g.nx) & (fy < g.ny)
            clear = np.zeros(fx.shape)
            clear[inside] = self._fine_clear[fy[inside], fx[inside]]
            good &= clear >= self._hard_m
        sub = np.ones(na.shape, dtype=bool)
        sub[np.nonzero(check)[0]] = good
        keep[ok] = sub
        return keep

    def _node_at(self, x: float, y: float) -> tuple[int, float]:
        """(node, escape distance [m]) of the free coarse cell nearest to (x, y); (-1, inf) off-map."""
        ix = math.floor((x - self.grid.origin_x_m) / self.resolution_m)
        iy = math.floor((y - self.grid.origin_y_m) / self.resolution_m)
        if not (0 <= ix < self.shape[1] and 0 <= iy < self.shape[0]):
            return -1, math.inf
        if self.free[iy, ix]:
            return int(self._node_of[iy, ix]), 0.0
        return int(self._escape_node[iy, ix]), float(self._escape_dist_m[iy, ix])

    def node_center(self, node: int) -> tuple[float, float]:
        """World position [m] of a planning-grid node (its cell's centre, or for a narrow-passage
        cell its widest map cell's centre)."""
        iy, ix = self._node_iy[node], self._node_ix[node]
        return float(self._cell_x[iy, ix]), float(self._cell_y[iy, ix])

    # --- fields ---------------------------------------------------------------------------------
    def _field(self, goal: int, start: int, graph: csr_matrix | None = None
               ) -> tuple[np.ndarray, np.ndarray] | None:
        """Cost-to-go (dist, predecessors) from ``goal`` reaching ``start``; None if unreachable."""
        cached = self._cache.get(goal) if graph is None else None
        if cached is not None:
            dist, pred, limit = cached
            if np.isfinite(dist[start]) or math.isinf(limit):
                self._cache.move_to_end(goal)
                return (dist, pred) if np.isfinite(dist[start]) else None
        if self._component[goal] != self._component[start]:
            return None
        g = self._graph if graph is None else graph
        gx, gy = self.node_center(goal)
        sx, sy = self.node_center(start)
        # A one-off request (a blocked graph): a bounded search first (cost-to-go rarely exceeds
        # 3x the straight line on building maps; a bounded search costs about the area it covers),
        # then an unbounded one. A cached goal (a station: many robots, from everywhere) gets its
        # complete field at once, so it is searched once, not again for every farther start.
        limit = 3.0 * math.hypot(gx - sx, gy - sy) + 5.0 if graph is not None else math.inf
        while True:
            dist, pred = dijkstra(g, directed=True, indices=goal, return_predecessors=True,
                                  limit=limit)
            if np.count_nonzero(np.isfinite(dist)) == self.n_nodes:
                limit = math.inf  # the whole graph was reached: the field is complete
            if np.isfinite(dist[start]) or math.isinf(limit):
                break
            limit = math.inf
        if graph is None:
            self._cache[goal] = (dist, pred, limit)
            self._cache.move_to_end(goal)
            while len(self._cache) > self._cache_size:
                self._cache.popitem(last=False)
        if not np.isfinite(dist[start]) or dist[start] >= _BLOCKED_WEIGHT:
            return None
        return dist, pred

    def cost_to_go(self, start_xy: tuple[float, float], goal_xy: tuple[float, float]) -> float | None:
        """The cost-to-go field's value at `start_xy` for `goal_xy` (path length weighted by the
        wall cost: it only falls as a robot truly gets nearer, whatever detour it takes); None
        when unreachable."""
        start, _ = self._node_at(float(start_xy[0]), float(start_xy[1]))
        goal, _ = self._node_at(float(goal_xy[0]), float(goal_xy[1]))
        if start < 0 or goal < 0:
            return None
        field = self._field(goal, start)
        return None if field is None else float(field[0][start])

    def warm(self, goals_xy: list[tuple[float, float]]) -> None:
        """Precompute full cost-to-go fields for these goals (e.g. every station)."""
        for x, y in goals_xy:
            goal, snap = self._node_at(x, y)
            if goal < 0 or snap > self.goal_snap_m:
                continue
            dist, pred = dijkstra(self._graph, directed=True, indices=goal,
                                  return_predecessors=True)
            self._cache[goal] = (dist, pred, math.inf)
            while len(self._cache) > self._cache_size:
                self._cache.popitem(last=False)

    def _blocked_graph(self, blocked: list[tuple[float, float, float]], start_xy: tuple[float, float],
                       goal_xy: tuple[float, float]) -> csr_matrix | None:
        """A copy of the graph whose edges into cells covered by ``blocked`` are prohibitive."""
        if self._node_cx is None or self._node_cy is None:
            self._node_cx = self._cell_x[self._node_iy, self._node_ix]
            self._node_cy = self._cell_y[self._node_iy, self._node_ix]
            # entries of the graph's data per column (edges INTO a node), for the weight change
            order = np.argsort(self._graph.indices, kind="stable")
            self._into = order
            self._into_ptr = np.concatenate([[0], np.cumsum(np.bincount(self._graph.indices,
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
            idx = self._node_of[iy0:iy1, ix0:ix1].ravel()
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
        data = self._graph.data.copy()
        data[positions] += _BLOCKED_WEIGHT
        g = csr_matrix((data, self._graph.indices, self._graph.indptr), shape=self._graph.shape, copy=False)
        g.has_sorted_indices = True
        return g

    # --- planning -------------------------------------------------------------------------------
    def plan(self, start_xy: tuple[float, float], goal_xy: tuple[float, float],
             blocked: list[tuple[float, float, float]] | None = None) -> Path | None:
        """A smoothed path from ``start_xy`` to ``goal_xy`` [m], or None when unreachable.

        ``blocked``: circles (x, y, radius) [m] to keep the robot's disc out of for this request.
        """
        sx, sy = float(start_xy[0]), float(start_xy[1])
        gx, gy = float(goal_xy[0]), float(goal_xy[1])
        start, _escape = self._node_at(sx, sy)
        goal, snap = self._node_at(gx, gy)
        if start < 0 or goal < 0 or snap > self.goal_snap_m:
            return None
        goal_point = (gx, gy) if snap == 0.0 else self.node_center(goal)
        graph = self._blocked_graph(blocked, (sx, sy), (gx, gy)) if blocked else None
        if start == goal:
            return Path.from_points(np.array([[sx, sy], goal_point]))
        field = self._field(goal, start, graph)
        if field is None:
            return None
        _dist, pred = field
        nodes = [start]
        node = start
        limit = self.n_nodes
        while node != goal and limit > 0:
            node = int(pred[node])
            if node < 0:
                return None
            nodes.append(node)
            limit -= 1
        nodes_arr = np.array(nodes)
        xs = self._cell_x[self._node_iy[nodes_arr], self._node_ix[nodes_arr]]
        ys = self._cell_y[self._node_iy[nodes_arr], self._node_ix[nodes_arr]]
        raw = np.column_stack([xs, ys])
        raw_clear = self.clearance[self._node_iy[nodes_arr], self._node_ix[nodes_arr]]
        # the exact start and goal replace their cells' centres (start keeps its centre when it
        # had to escape: the first leg leaves the inflation straight to the free cell)
        if _escape == 0.0:
            raw[0] = (sx, sy)
        else:
            raw = np.vstack([[sx, sy], raw])
            raw_clear = np.concatenate([[0.0], raw_clear])
        raw[-1] = goal_point
        raw, anchors = self._straighten_tight(raw, raw_clear)
        pts = self._shortcut(raw, raw_clear, escape=_escape > 0.0, blocked_graph=graph is not None,
                             blocked=blocked, anchors=anchors)
        return Path.from_points(pts)

    def _segment_clearance(self, a: np.ndarray, b: np.ndarray) -> float:
        """Smallest fine-map clearance [m] sampled along segment a-b."""
        length = float(np.hypot(*(b - a)))
        n = max(2, math.ceil(length / (0.5 * self.grid.resolution_m)) + 1)
        t = _unit_steps(n)
        px = a[0] + t * (b[0] - a[0])
        py = a[1] + t * (b[1] - a[1])
        ix = np.floor((px - self.grid.origin_x_m) / self.grid.resolution_m).astype(np.int64)
        iy = np.floor((py - self.grid.origin_y_m) / self.grid.resolution_m).astype(np.int64)
        # px, py are monotone in t (so are their cells): the extremes are the two ends
        ix_lo, ix_hi = (ix[0], ix[-1]) if ix[0] <= ix[-1] else (ix[-1], ix[0])
        iy_lo, iy_hi = (iy[0], iy[-1]) if iy[0] <= iy[-1] else (iy[-1], iy[0])
        if ix_lo < 0 or iy_lo < 0 or ix_hi >= self.grid.nx or iy_hi >= self.grid.ny:
            return 0.0
        return float(self._fine_clear[iy, ix].min())

    def _clear_of_blocked(self, a: np.ndarray, b: np.ndarray,
                          blocked: list[tuple[float, float, float]] | None) -> bool:
        if not blocked:
            return True
        d = b - a
        dd = float(d @ d)
        for bx, by, br in blocked:
            reach = float(br) + self.robot_radius_m
            c = np.array([bx, by])
            t = 0.0 if dd == 0 else float(np.clip((c - a) @ d / dd, 0.0, 1.0))
            if np.hypot(*(a + t * d - c)) < reach:
                # a circle around the start/goal is ignored by the search as well
                if np.hypot(*(a - c)) < reach or np.hypot(*(b - c)) < reach:
                    continue
                return False
        return True

    def _nearest_wall_xy(self, x: float, y: float) -> tuple[float, float] | None:
        """Centre [m] of the blocked map cell nearest to (x, y)."""
        if self._nearest_wall is None:
            occupied = self.grid.occupied
            if not occupied.any():
                return None
            _d, self._nearest_wall = ndimage.distance_transform_edt(~occupied, return_indices=True)
        ix, iy = self.grid.world_to_cell(x, y)
        if not self.grid.in_bounds(ix, iy):
            return None
        wy, wx = self._nearest_wall[0][iy, ix], self._nearest_wall[1][iy, ix]
        res = self.grid.resolution_m
        return self.grid.origin_x_m + (wx + 0.5) * res, self.grid.origin_y_m + (wy + 0.5) * res

    def _passage_middle(self, wall: tuple[float, float], across: tuple[float, float],
                        point: tuple[float, float]) -> tuple[float, float]:
        """The middle [m] between `wall` (a blocked cell's centre) and the first blocked cell
        beyond `point` along `across` (a unit vector away from `wall`); `point` if none is near."""
        g = self.grid
        step = 0.5 * g.resolution_m
        occupied = g.occupied
        for i in range(1, int(2.0 * self._hard_m / step) + 8):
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
                return (cx, cy) if self._fine_clearance_at(cx, cy) >= self._hard_m else point
        return point

    def _fine_clearance_at(self, x: float, y: float) -> float:
        ix, iy = self.grid.world_to_cell(x, y)
        return float(self._fine_clear[iy, ix]) if self.grid.in_bounds(ix, iy) else 0.0

    def _straighten_tight(self, raw: np.ndarray, raw_clear: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The grid path with each tight passage crossed on a straight line along its axis (see
        the module docstring), and the indices no shortcut may skip (the lines' ends and middles)."""
        n = len(raw)
        tight = raw_clear < self._hard_m + ALIGN_ZONE_M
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
            wall = self._nearest_wall_xy(px, py)
            if wall is None or (wall[0] == px and wall[1] == py):
                continue
            vx, vy = px - wall[0], py - wall[1]
            norm = math.hypot(vx, vy)
            ax, ay = -vy / norm, vx / norm
            px, py = self._passage_middle(wall, (vx / norm, vy / norm), (px, py))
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
                    if all(self._segment_clearance(trial[j], trial[j + 1]) >= self._hard_m
                           for j in range(lo - 1, hi + 1)):
                        out = trial
                        anchors += [lo, k, hi]
                        break
                reach /= 2.0
        return out, np.array(sorted(set(anchors)), dtype=np.int64)

    def _shortcut(self, raw: np.ndarray, raw_clear: np.ndarray, *, escape: bool,
                  blocked_graph: bool, blocked: list[tuple[float, float, float]] | None,
                  anchors: np.ndarray | None = None) -> np.ndarray:
        """Greedy line-of-sight shortcuts along the grid path ``raw`` (galloping search for the
        farthest visible point from each anchor; every accepted segment is verified); no shortcut
        skips one of ``anchors`` (indices into ``raw``)."""
        n = len(raw)
        if n <= 2:
            return raw
        kept = np.zeros(n + 1, dtype=np.int64)
        if anchors is not None and anchors.size:
            marks = np.zeros(n, dtype=np.int64)
            marks[anchors] = 1
            kept[1:] = np.cumsum(marks)
        want = self.robot_radius_m + self.margin_m
        out = [raw[0]]
        i = 0
        if escape:  # leave the inflation along the escape leg first
            out.append(raw[1])
            i = 1
        circles = blocked if blocked_graph else None

        def visible(a: int, b: int) -> bool:
            if kept[b] - kept[a + 1] > 0:  # an anchor strictly between a and b
                return False
            need = max(min(want, float(raw_clear[a:b + 1].min())), self._hard_m)
            if self._segment_clearance(raw[a], raw[b]) < need:
                return False
            return self._clear_of_blocked(raw[a], raw[b], circles)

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
