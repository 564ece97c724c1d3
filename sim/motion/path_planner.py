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
  goals are cheap even uncached. A goal without a field (a one-off: a refuge spot) is first
  searched within such a bound, uncached, and that search's path is taken where it provably is
  the complete field's (`sim.motion.bounded_field`).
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

Where each part lives: the planning graph (cells, narrow passages, weights, blocked circles) in
`planning_graph`, the fine map's hard test in `fine_clearance`, tight passages in
`tight_passages`, smoothing in `path_smoothing`; this module holds the search, its field cache and
the path walk that puts them together.
"""

from __future__ import annotations

import logging
import math
from collections import OrderedDict
from dataclasses import dataclass

import numpy as np
from scipy.sparse import csc_matrix, csr_matrix
from scipy.sparse.csgraph import dijkstra

from sim.maps.occupancy_grid import OccupancyGrid
from sim.motion.bounded_field import bounded_field
from sim.motion.fine_clearance import FineClearance
from sim.motion.path_smoothing import shortcut
from sim.motion.planning_graph import BLOCKED_WEIGHT, PlanningGraph
from sim.motion.tight_passages import straighten_tight

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class Path:
    """A planned path: ``points`` shape (N, 2) [m] from start to goal, ``length_m`` [m]."""

    points: np.ndarray
    length_m: float

    def copy(self) -> Path:
        """The same path in a new (read-only) array."""
        pts = self.points.copy()
        pts.setflags(write=False)
        return Path(pts, self.length_m)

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
        self.goal_snap_m = float(goal_snap_m)
        self._cache_size = int(cache_size)
        self._cache: OrderedDict[int, tuple[np.ndarray, np.ndarray, float]] = OrderedDict()
        # the fine map's clearance and the hard threshold matching OccupancyGrid.inflated
        self.fine = FineClearance(grid, self.robot_radius_m)
        self.graph = PlanningGraph(self.fine, self.robot_radius_m, planning_resolution_m,
                                   float(wall_cost), float(wall_decay_m))
        self._in_edges: csc_matrix | None = None  # the graph's edges by target node, for `bounded_field`
        self.one_off_searches = 0  # one-off goals planned with a bounded search (a statistic)

    def node_center(self, node: int) -> tuple[float, float]:
        """World position [m] of a planning-grid node (`PlanningGraph.node_center`)."""
        return self.graph.node_center(node)

    # --- fields ---------------------------------------------------------------------------------
    def _field(self, goal: int, start: int, graph: csr_matrix | None = None, bounded_only: bool = False
               ) -> tuple[np.ndarray, np.ndarray] | None:
        """Cost-to-go (dist, predecessors) from ``goal`` reaching ``start``; None if unreachable
        (``bounded_only``: a blocked request's first, bounded search alone)."""
        cached = self._cache.get(goal) if graph is None else None
        if cached is not None:
            dist, pred, limit = cached
            reached = math.isfinite(dist[start])  # a scalar: math's test, not a numpy call
            if reached or math.isinf(limit):
                self._cache.move_to_end(goal)
                return (dist, pred) if reached else None
        if self.graph.component[goal] != self.graph.component[start]:
            return None
        g = self.graph.edges if graph is None else graph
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
            if np.count_nonzero(np.isfinite(dist)) == self.graph.n_nodes:
                limit = math.inf  # the whole graph was reached: the field is complete
            if np.isfinite(dist[start]) or math.isinf(limit) or bounded_only:
                break
            limit = math.inf
        if graph is None:
            self._cache[goal] = (dist, pred, limit)
            self._cache.move_to_end(goal)
            while len(self._cache) > self._cache_size:
                self._cache.popitem(last=False)
        if not np.isfinite(dist[start]) or dist[start] >= BLOCKED_WEIGHT:
            return None
        return dist, pred

    def _one_off_field(self, goal: int, start: int) -> tuple[np.ndarray, np.ndarray] | None:
        """For a goal without a field (a one-off, e.g. a refuge spot the traffic layer tries): a
        search bounded as a blocked request's first one, not cached, when it gives the complete
        field's path from `start` (`sim.motion.bounded_field`); None otherwise (then the caller
        makes the complete field, as for any goal)."""
        if self.graph.component[goal] != self.graph.component[start]:
            return None
        if self._in_edges is None:
            self._in_edges = self.graph.edges.tocsc()
        gx, gy = self.node_center(goal)
        sx, sy = self.node_center(start)
        field = bounded_field(self.graph.edges, self._in_edges, goal, start, 3.0 * math.hypot(gx - sx, gy - sy) + 5.0)
        if field is None or not field[0][start] < BLOCKED_WEIGHT:
            return None
        self.one_off_searches += 1
        return field

    def cost_to_go(self, start_xy: tuple[float, float], goal_xy: tuple[float, float]) -> float | None:
        """The cost-to-go field's value at `start_xy` for `goal_xy` (path length weighted by the
        wall cost: it only falls as a robot truly gets nearer, whatever detour it takes); None
        when unreachable."""
        start, _ = self.graph.node_at(float(start_xy[0]), float(start_xy[1]))
        goal, _ = self.graph.node_at(float(goal_xy[0]), float(goal_xy[1]))
        if start < 0 or goal < 0:
            return None
        field = self._field(goal, start)
        return None if field is None else float(field[0][start])

    def warm(self, goals_xy: list[tuple[float, float]]) -> None:
        """Precompute full cost-to-go fields for these goals (e.g. every station)."""
        for x, y in goals_xy:
            goal, snap = self.graph.node_at(x, y)
            if goal < 0 or snap > self.goal_snap_m:
                continue
            dist, pred = dijkstra(self.graph.edges, directed=True, indices=goal,
                                  return_predecessors=True)
            self._cache[goal] = (dist, pred, math.inf)
            while len(self._cache) > self._cache_size:
                self._cache.popitem(last=False)

    # --- planning -------------------------------------------------------------------------------
    def _end_nodes(self, sx: float, sy: float, gx: float, gy: float) -> tuple[int, float, int, float] | None:
        """(start node, its escape [m], goal node, its snap [m]) of a request; None when either end
        is off the planning graph or the goal is farther than goal_snap_m from its node."""
        start, escape = self.graph.node_at(sx, sy)
        goal, snap = self.graph.node_at(gx, gy)
        if start < 0 or goal < 0 or snap > self.goal_snap_m:
            return None
        return start, escape, goal, snap

    def reachable(self, start_xy: tuple[float, float], goal_xy: tuple[float, float]) -> bool:
        """Whether `plan` finds a path between them (the same search; the path is not built or
        smoothed: a task's reachability check at assignment asks only this)."""
        nodes_at = self._end_nodes(float(start_xy[0]), float(start_xy[1]), float(goal_xy[0]), float(goal_xy[1]))
        if nodes_at is None:
            return False
        start, _escape, goal, _snap = nodes_at
        return start == goal or self._field(goal, start) is not None

    def plan(self, start_xy: tuple[float, float], goal_xy: tuple[float, float],
             blocked: list[tuple[float, float, float]] | None = None, *, within_bound: bool = False) -> Path | None:
        """A smoothed path from ``start_xy`` to ``goal_xy`` [m], or None when unreachable.

        ``blocked``: circles (x, y, radius) [m] to keep the robot's disc out of for this request;
        ``within_bound``: with them, only a path whose cost-to-go is within the bounded search's
        reach (3x the straight line + 5 m), else None: for a caller that takes no longer detour,
        the search of the whole map that finds one (or finds there is none) is saved.
        """
        sx, sy = float(start_xy[0]), float(start_xy[1])
        gx, gy = float(goal_xy[0]), float(goal_xy[1])
        nodes_at = self._end_nodes(sx, sy, gx, gy)
        if nodes_at is None:
            return None
        start, _escape, goal, snap = nodes_at
        goal_point = (gx, gy) if snap == 0.0 else self.node_center(goal)
        graph = self.graph.blocked_edges(blocked, (sx, sy), (gx, gy)) if blocked else None
        if start == goal:
            return Path.from_points(np.array([[sx, sy], goal_point]))
        field = self._one_off_field(goal, start) if graph is None and goal not in self._cache else None
        if field is None:
            field = self._field(goal, start, graph, bounded_only=within_bound and graph is not None)
        if field is None:
            return None
        _dist, pred = field
        nodes = [start]
        node = start
        limit = self.graph.n_nodes
        while node != goal and limit > 0:
            node = int(pred[node])
            if node < 0:
                return None
            nodes.append(node)
            limit -= 1
        nodes_arr = np.array(nodes)
        node_iy, node_ix = self.graph.node_iy[nodes_arr], self.graph.node_ix[nodes_arr]
        xs = self.graph.cell_x[node_iy, node_ix]
        ys = self.graph.cell_y[node_iy, node_ix]
        raw = np.column_stack([xs, ys])
        raw_clear = self.graph.clearance[node_iy, node_ix]
        # the exact start and goal replace their cells' centres (start keeps its centre when it
        # had to escape: the first leg leaves the inflation straight to the free cell)
        if _escape == 0.0:
            raw[0] = (sx, sy)
        else:
            raw = np.vstack([[sx, sy], raw])
            raw_clear = np.concatenate([[0.0], raw_clear])
        raw[-1] = goal_point
        raw, anchors = straighten_tight(self.fine, raw, raw_clear)
        pts = shortcut(self.fine, raw, raw_clear, robot_radius_m=self.robot_radius_m,
                       margin_m=self.margin_m, escape=_escape > 0.0,
                       circles=blocked if graph is not None else None, anchors=anchors)
        return Path.from_points(pts)
