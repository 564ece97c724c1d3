"""The map's own clearance for a disc robot's centre, as the planner tests it on the fine map.

The hard test (the same as `OccupancyGrid.inflated`): a centre is allowed where the map's clearance
(distance to the nearest blocked cell, `OccupancyGrid.distance_to_obstacle_m`) is at least the
robot's radius plus half a cell. `FineClearance` holds that clearance and threshold and answers the
questions the planner asks of the fine map: clearance at a point, along a segment, and where the
nearest wall is.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

from sim.maps.occupancy_grid import OccupancyGrid


@lru_cache(maxsize=512)
def _unit_steps(n: int) -> np.ndarray:
    """``np.linspace(0, 1, n)``, read-only and cached (segment checks ask for the same few n)."""
    t = np.linspace(0.0, 1.0, n)
    t.setflags(write=False)
    return t


class FineClearance:
    """Clearance [m] of every cell of ``grid`` (``clear``) and the hard threshold ``hard_m`` [m] a
    robot of ``robot_radius_m`` [m] needs there (its radius plus half a cell)."""

    def __init__(self, grid: OccupancyGrid, robot_radius_m: float) -> None:
        self.grid = grid
        self.clear = grid.distance_to_obstacle_m()
        # what `segment` reads, as plain numbers (the grid does not change)
        self._clear_flat = self.clear.ravel()  # a view, indexed by iy * nx + ix
        self._origin_x_m, self._origin_y_m = grid.origin_x_m, grid.origin_y_m
        self._resolution_m, self._half_cell_m = grid.resolution_m, 0.5 * grid.resolution_m
        self._nx, self._ny = grid.nx, grid.ny
        self.hard_m = robot_radius_m + 0.5 * grid.resolution_m

    def segment(self, a: np.ndarray, b: np.ndarray) -> float:
        """Smallest fine-map clearance [m] sampled along segment a-b."""
        # Thousands of calls per planned path (the smoothing's visibility tests): scalar ends,
        # in-place array arithmetic and a flat index cut the numpy calls and temporaries; each
        # sample is still (a + t * (b - a) - origin) / resolution, floored, as ever.
        (ax, ay), (bx, by) = a.tolist(), b.tolist()
        dx, dy = bx - ax, by - ay
        n = max(2, math.ceil(float(np.hypot(dx, dy)) / self._half_cell_m) + 1)
        t = _unit_steps(n)
        px = t * dx
        px += ax
        px -= self._origin_x_m
        px /= self._resolution_m
        py = t * dy
        py += ay
        py -= self._origin_y_m
        py /= self._resolution_m
        # px, py are monotone in t: the extremes are the two ends. floor(v) < 0 exactly when
        # v < 0, and floor(v) >= nx exactly when v >= nx; on the map (v >= 0) the integer cast,
        # which truncates, floors.
        x0, x1, y0, y1 = px[0], px[-1], py[0], py[-1]
        if min(x0, x1) < 0.0 or min(y0, y1) < 0.0 or max(x0, x1) >= self._nx or max(y0, y1) >= self._ny:
            return 0.0
        cells = py.astype(np.int64)
        cells *= self._nx
        cells += px.astype(np.int64)
        return float(self._clear_flat[cells].min())

    def at(self, x: float, y: float) -> float:
        """Clearance [m] of the map cell holding (x, y); 0 off the map."""
        ix, iy = self.grid.world_to_cell(x, y)
        return float(self.clear[iy, ix]) if self.grid.in_bounds(ix, iy) else 0.0

    def nearest_wall_xy(self, x: float, y: float) -> tuple[float, float] | None:
        """Centre [m] of the blocked map cell nearest to (x, y)."""
        nearest = self.grid.nearest_blocked_cell()  # made when first needed, shared by the map's planners
        if nearest is None:
            return None
        ix, iy = self.grid.world_to_cell(x, y)
        if not self.grid.in_bounds(ix, iy):
            return None
        wy, wx = nearest[0][iy, ix], nearest[1][iy, ix]
        res = self.grid.resolution_m
        return self.grid.origin_x_m + (wx + 0.5) * res, self.grid.origin_y_m + (wy + 0.5) * res
