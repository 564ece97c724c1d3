"""How much room a robot needs: the doorway rule for planning, and whether a goal is within reach.

The rule (issue 10): a robot passes any opening its footprint fits with at least
`MIN_SIDE_GAP_M` to spare on each side, slowly where it is tight (the local obstacle rules'
`TIGHT_SPEED_MPS`). Across its direction of travel a footprint is its half width wide (a disc's
radius, a rectangle's half width: a rectangular robot crosses a door aligned with its path), so
the planner keeps the robot's centre `half width + MIN_SIDE_GAP_M` from the walls.

The map's clearance (`OccupancyGrid.distance_to_obstacle_m`) is measured between cell centres, and
the planner adds half a cell to its radius (`GridPlanner`'s hard test); `planning_radius_m` takes
that half cell off again, so an opening of exactly `required_opening_m` (a whole number of cells)
passes. The grid cannot tell an opening of n cells from one of n - 1 (their middle cells have the
same clearance), so one a cell narrower passes too (then with half a cell less to spare a side).

`reach` answers, for the pure part of refusing a task that cannot fit: given the grid, a robot
model and start/goal, is the goal reachable, and if not, where on the widest path (the one an
ideally thin robot would take, keeping as far from walls as it can) is the narrowest passage,
and how wide is it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from sim.maps.occupancy_grid import OccupancyGrid
from sim.robots.robot_model import RobotModel

MIN_SIDE_GAP_M = 0.05
"""A robot passes an opening with at least this much room on each side of its footprint [m]."""
RECT_TURNING_ALLOWANCE_M = 0.10
"""Before the doorway rule: a rectangle's inscribed radius plus this was its planning radius [m]."""


def half_width_m(model: RobotModel) -> float:
    """Half the footprint's width across its direction of travel [m]."""
    return model.footprint.half_width_m


def required_opening_m(model: RobotModel) -> float:
    """The narrowest opening the robot passes: its width plus the gap on each side [m]."""
    return 2.0 * (half_width_m(model) + MIN_SIDE_GAP_M)


def planning_radius_m(model: RobotModel, resolution_m: float = 0.05) -> float:
    """The disc radius the global planner keeps clear of walls [m], for a map of `resolution_m`:
    the half width plus `MIN_SIDE_GAP_M`, less the planner's half cell, so the robot fits through
    a door `required_opening_m` wide and never plans closer to a wall than the gap.

    Before this rule a disc robot planned with its radius (0 cm to a wall's edge at the hard limit)
    and a rectangle with its inscribed radius + `RECT_TURNING_ALLOWANCE_M` (0.50 m for a Ridgeback:
    it could not take a 0.90 m door it fits with 5.5 cm to spare on each side)."""
    return half_width_m(model) + MIN_SIDE_GAP_M - 0.5 * resolution_m


@dataclass(frozen=True)
class Reach:
    """Whether a robot fits from start to goal; if not, where the passage is too narrow."""

    reachable: bool
    required_m: float
    """the opening the robot needs (`required_opening_m`) [m]."""
    narrowest_m: float | None = None
    """width of the narrowest passage on the widest start-goal path [m] (None: no path at all,
    e.g. the goal is enclosed or off the map; or reachable)."""
    narrowest_xy: tuple[float, float] | None = None
    """where that passage is (its middle) [m]."""

    def reason(self, robot_width_m: float) -> str | None:
        """One line for a refused task (None when reachable)."""
        if self.reachable:
            return None
        if self.narrowest_m is None or self.narrowest_xy is None:
            return "no path to the goal for any robot (it is enclosed or off the free map)"
        x, y = self.narrowest_xy
        return (f"does not fit: the robot is {robot_width_m:.2f} m wide and needs {self.required_m:.2f} m; "
                f"the narrowest passage on the way is {self.narrowest_m:.2f} m wide at ({x:.2f}, {y:.2f})")


class ClearanceMap:
    """Reachability by passage width on one grid (the distance transform computed once)."""

    def __init__(self, grid: OccupancyGrid) -> None:
        self.grid = grid
        self.clearance = grid.distance_to_obstacle_m()
        self._levels = np.unique(self.clearance[self.clearance > 0])

    def _cell(self, xy: tuple[float, float]) -> tuple[int, int] | None:
        ix, iy = self.grid.world_to_cell(*xy)
        if not self.grid.in_bounds(ix, iy) or self.clearance[iy, ix] <= 0:
            return None
        return iy, ix

    def _connected(self, a: tuple[int, int], b: tuple[int, int], level: float) -> bool:
        labels, _ = ndimage.label(self.clearance >= level)
        return bool(labels[a] != 0 and labels[a] == labels[b])

    def bottleneck(self, start_xy: tuple[float, float], goal_xy: tuple[float, float]
                   ) -> tuple[float, tuple[float, float]] | None:
        """(opening width [m], its middle (x, y) [m]) of the narrowest passage on the widest path
        from start to goal; None when no free path joins them at all.

        The widest path's clearance is the largest level at which start and goal are still in one
        free region (binary search over the map's clearance values); the passage is where that
        region is pinched: the cell of that clearance on the shortest path through the region
        (a breadth-first search on it)."""
        a, b = self._cell(start_xy), self._cell(goal_xy)
        if a is None or b is None:
            return None
        top = min(self.clearance[a], self.clearance[b])
        levels = self._levels[self._levels <= top]
        if not levels.size or not self._connected(a, b, float(levels[0])):
            return None
        lo, hi = 0, len(levels) - 1
        while lo < hi:
            mid = (lo + hi + 1) // 2
            if self._connected(a, b, float(levels[mid])):
                lo = mid
            else:
                hi = mid - 1
        level = float(levels[lo])
        path = self._bfs(a, b, self.clearance >= level)
        values = self.clearance[path[:, 0], path[:, 1]]
        iy, ix = path[int(np.argmin(values))]
        res = self.grid.resolution_m
        x = self.grid.origin_x_m + (ix + 0.5) * res
        y = self.grid.origin_y_m + (iy + 0.5) * res
        # cell-centre clearance c: the free gap across the pinch is 2c less one cell (half a cell
        # to each wall's edge)
        return 2.0 * float(values.min()) - res, (x, y)

    @staticmethod
    def _bfs(a: tuple[int, int], b: tuple[int, int], free: np.ndarray) -> np.ndarray:
        """Cells (iy, ix) of a shortest 4-connected path from a to b within `free`."""
        ny, nx = free.shape
        parent = np.full(free.size, -1, dtype=np.int64)
        start, goal = a[0] * nx + a[1], b[0] * nx + b[1]
        parent[start] = start
        frontier = np.array([start])
        flat = free.ravel()
        while frontier.size and parent[goal] < 0:
            nxt = []
            for step, ok in ((-nx, frontier >= nx), (nx, frontier < (ny - 1) * nx),
                             (-1, frontier % nx > 0), (1, frontier % nx < nx - 1)):
                src = frontier[ok]
                dst = src + step
                new = flat[dst] & (parent[dst] < 0)
                dst, src = dst[new], src[new]
                dst, first = np.unique(dst, return_index=True)
                parent[dst] = src[first]
                nxt.append(dst)
            frontier = np.concatenate(nxt)
        cells = [goal]
        while cells[-1] != start:
            cells.append(int(parent[cells[-1]]))
        idx = np.array(cells[::-1])
        return np.column_stack([idx // nx, idx % nx])

    def reach(self, model: RobotModel, start_xy: tuple[float, float], goal_xy: tuple[float, float]) -> Reach:
        """Whether `model`'s footprint fits from `start_xy` to `goal_xy` (the doorway rule: the
        planner's hard test with `planning_radius_m`), and if not, the narrowest passage."""
        required = required_opening_m(model)
        need = planning_radius_m(model, self.grid.resolution_m) + 0.5 * self.grid.resolution_m
        found = self.bottleneck(start_xy, goal_xy)
        if found is None:
            return Reach(False, required)
        width, xy = found
        if (width + self.grid.resolution_m) / 2.0 >= need - 1e-9:
            return Reach(True, required)
        return Reach(False, required, round(width, 3), (round(xy[0], 2), round(xy[1], 2)))


def robot_width_m(model: RobotModel) -> float:
    """The footprint's width across its direction of travel [m] (for messages)."""
    return 2.0 * half_width_m(model)

