"""How a rectangular robot's motion meets the walls of the map: its turn, and its straight drive.

The lidar's swing check (`sim.motion.local_obstacles.may_turn`) looks ahead of the motion only,
and a Ridgeback's 270 degree scan does not see behind it: a rear corner swung into a door jamb
the robot had just passed (soak runs on both bundled maps). The walls are the map's occupied
cells, and the simulator builds them from exactly those cells, so the robot may ask the map:
the footprint is placed at a few poses along the next SWEEP_HORIZON_S of the commanded motion,
and its gap to the nearest occupied cell is measured exactly (convex polygons: the smallest
vertex-to-polygon distance either way). A turn that would take that gap below the wall contact
guard, and below the gap the robot has now, is not made; one that opens it (turning away from
the wall) is, so a robot in a tight spot can always turn out of it.

Driving straight, the lidar's coarse obstacle scan (13 rays over a quarter turn) can fall either
side of a door jamb's corner that a Ridgeback's leading side, strafing aslant, runs into:
`swept_m` measures on the map how far the footprint, grown by a margin, drives before it meets a
wall (convex shapes in translation first meet vertex to edge: the cells' corners against the
grown outline, and the outline's corners against the grown cells).
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

from sim.maps.occupancy_grid import OccupancyGrid
from sim.motion.sweep_geometry import ray_box_entry_m
from sim.robots.footprint import Footprint

# Ours. The turn is checked this far ahead at the commanded rates: at least one control step
# (0.05 s) with the margin of two, since a corner at 1.5 rad/s moves 4.6 cm per step, more than
# the guard.
SWEEP_HORIZON_S = 0.15
SWEEP_STEP_RAD = 0.03  # poses along the horizon at most this far apart in heading
# Beyond this distance [m] past the corners no wall can be touched this soon (0.15 s at the top
# speed, 1.1 m/s, and the guard, with room to spare).
SWEEP_REACH_M = 0.25
CORRIDOR_STEP_M = 0.1  # the map's clearance is sampled this often along the line of a straight drive
DISC_STEP_M = 0.02  # a round robot's straight drive is checked against the wall cells this often [m]


@lru_cache(maxsize=64)
def _horizon_times(n: int) -> np.ndarray:
    """``np.linspace(0, SWEEP_HORIZON_S, n + 1)``, read-only and cached (a turn's check uses one
    of a few n; np.linspace costs ~10 us a call)."""
    t = np.linspace(0.0, SWEEP_HORIZON_S, n + 1)
    t.setflags(write=False)
    return t


class _MapWalls:
    """One footprint's view of one map's walls: the clearance and the wall cells near a line."""

    def __init__(self, grid: OccupancyGrid, bound_m: float) -> None:
        self.grid = grid
        self._clear = grid.distance_to_obstacle_m()
        self._bound_m = bound_m  # the footprint's bounding circle [m]
        self._steps_cache: dict[float, list[float]] = {}

    def _corridor_clear(self, x: float, y: float, dc: float, ds: float, guard_m: float, look_m: float) -> bool:
        """True when the map's clearance along the next `look_m` of the centre's line keeps every
        wall out of the disc round the footprint (grown by `guard_m`): no wall can be met. Most
        calls end here, down a corridor or across a room."""
        grid = self.grid
        # cell centre to cell centre, less half a cell's diagonal, less half a sample step
        need = self._bound_m + guard_m + 0.75 * grid.resolution_m + 0.5 * CORRIDOR_STEP_M
        # A dozen samples, every scan of every robot: a plain loop that stops at the first one off
        # the map or too close to a wall costs a third of the numpy calls over them (the same
        # float arithmetic per sample, so the same cells and the same answer).
        ox, oy, res = grid.origin_x_m, grid.origin_y_m, grid.resolution_m
        nx, ny = grid.nx, grid.ny
        clear = self._clear
        floor = math.floor
        for step in self._steps(look_m):
            ix = floor((x + step * dc - ox) / res)
            iy = floor((y + step * ds - oy) / res)
            if ix < 0 or iy < 0 or ix >= nx or iy >= ny or not clear[iy, ix] > need:
                return False
        return True

    def _steps(self, look_m: float) -> list[float]:
        """Distances [m] along the line at which `_corridor_clear` samples the clearance."""
        steps = self._steps_cache.get(look_m)
        if steps is None:
            steps = self._steps_cache[look_m] = np.arange(0.0, look_m + CORRIDOR_STEP_M, CORRIDOR_STEP_M).tolist()
        return steps

    def _corridor_cells(self, x: float, y: float, dc: float, ds: float, side_m: float, reach_m: float) -> np.ndarray:
        """Centres (M, 2) [m] of the wall surface cells within `side_m` of the centre's line from
        (x, y) along (dc, ds), from `side_m` behind to `reach_m` ahead."""
        half = 0.5 * self.grid.resolution_m
        xs = (x - side_m * dc, x + (reach_m + half) * dc)
        ys = (y - side_m * ds, y + (reach_m + half) * ds)
        wide_x, wide_y = side_m * abs(ds), side_m * abs(dc)
        cells = self._cells_in(min(xs) - wide_x, min(ys) - wide_y, max(xs) + wide_x, max(ys) + wide_y)
        rx, ry = cells[:, 0] - x, cells[:, 1] - y
        along = rx * dc + ry * ds
        near: np.ndarray = cells[(along > -side_m) & (along < reach_m + half) & (np.abs(ry * dc - rx * ds) < side_m)]
        return near

    def _cells_in(self, x0: float, y0: float, x1: float, y1: float) -> np.ndarray:
        """Centres (M, 2) [m] of the wall surface cells in the box [x0, x1] x [y0, y1] [m]."""
        grid = self.grid
        res = grid.resolution_m
        ix0 = max(0, math.floor((x0 - grid.origin_x_m) / res))
        iy0 = max(0, math.floor((y0 - grid.origin_y_m) / res))
        ix1 = min(grid.nx, math.ceil((x1 - grid.origin_x_m) / res) + 1)
        iy1 = min(grid.ny, math.ceil((y1 - grid.origin_y_m) / res) + 1)
        if ix0 >= ix1 or iy0 >= iy1:
            return np.empty((0, 2))
        wy, wx = np.nonzero(grid.surface()[iy0:iy1, ix0:ix1])
        return np.column_stack([grid.origin_x_m + (wx + ix0 + 0.5) * res,
                                grid.origin_y_m + (wy + iy0 + 0.5) * res])


class DiscWallSweep(_MapWalls):
    """How a round robot's straight drive meets the walls of the map. Its coarse obstacle scan
    (33 rays over 240 degrees) can pass either side of a wall's corner beside it: a TIAGo setting
    off aslant from where it had stood aside swept its side over one (soak, hospital)."""

    def __init__(self, grid: OccupancyGrid, radius_m: float) -> None:
        super().__init__(grid, radius_m)
        self._radius_m = radius_m

    def swept_m(self, pose: tuple[float, float, float], direction_rad: float, guard_m: float,
                look_m: float) -> float | None:
        """How far [m] the disc at `pose` drives in the world direction `direction_rad` before its
        gap to a wall falls below `guard_m` and below the gap it has now (driving along or away
        from a wall it already stands close to is free); None when that is farther than `look_m`."""
        x, y = pose[0], pose[1]
        dc, ds = math.cos(direction_rad), math.sin(direction_rad)
        if self._corridor_clear(x, y, dc, ds, guard_m, look_m):
            return None
        half = 0.5 * self.grid.resolution_m
        cells = self._corridor_cells(x, y, dc, ds, self._radius_m + guard_m + 1.5 * half, self._radius_m + look_m)
        if cells.shape[0] == 0:
            return None
        steps = np.arange(0.0, look_m + DISC_STEP_M, DISC_STEP_M)
        px, py = x + steps * dc, y + steps * ds
        ddx = np.abs(px[:, None] - cells[None, :, 0]) - half
        ddy = np.abs(py[:, None] - cells[None, :, 1]) - half
        gaps = np.hypot(np.maximum(ddx, 0.0), np.maximum(ddy, 0.0)).min(axis=1) - self._radius_m
        met = (gaps < guard_m) & (gaps < gaps[0] - 1e-4)
        return float(steps[int(np.argmax(met))]) if met.any() else None


class WallSweep(_MapWalls):
    """The wall gaps of one rectangular footprint on one map's grid."""

    def __init__(self, grid: OccupancyGrid, footprint: Footprint) -> None:
        super().__init__(grid, footprint.bounding_radius_m)
        self._hl = 0.5 * footprint.length_m
        self._hw = 0.5 * footprint.width_m
        self._reach_m = footprint.bounding_radius_m + SWEEP_REACH_M
        self._corners = np.array([[self._hl, self._hw], [self._hl, -self._hw],
                                  [-self._hl, -self._hw], [-self._hl, self._hw]])
        h = 0.5 * grid.resolution_m
        self._cell_offsets = np.array([[h, h], [h, -h], [-h, -h], [-h, h]])

    def gaps_m(self, pose: tuple[float, float, float], vx_mps: float, vy_mps: float,
               wz_radps: float) -> tuple[float, float] | None:
        """(gap now, smallest gap along the next SWEEP_HORIZON_S) between the footprint and the
        walls [m], or None when no wall is near enough to matter."""
        x, y, yaw = pose
        grid = self.grid
        ix, iy = grid.world_to_cell(x, y)
        if grid.in_bounds(ix, iy) and self._clear[iy, ix] > self._reach_m + grid.resolution_m:
            return None
        cells = self._wall_cells(x, y, self._reach_m)
        if cells.shape[0] == 0:
            return None
        n = max(1, math.ceil(abs(wz_radps) * SWEEP_HORIZON_S / SWEEP_STEP_RAD))
        t = _horizon_times(n)
        gaps = self._gaps(cells, x + vx_mps * t, y + vy_mps * t, yaw + wz_radps * t)
        return float(gaps[0]), float(gaps[1:].min())

    def swept_m(self, pose: tuple[float, float, float], direction_rad: float, guard_m: float,
                look_m: float) -> float | None:
        """How far [m] the footprint at `pose` drives in the world direction `direction_rad`
        before, grown by `guard_m`, it meets a wall; None when that is farther than `look_m`."""
        x, y, yaw = pose
        dc, ds = math.cos(direction_rad), math.sin(direction_rad)
        if self._corridor_clear(x, y, dc, ds, guard_m, look_m):
            return None
        reach = self._bound_m + guard_m + look_m
        half = 0.5 * self.grid.resolution_m
        # only the cells in the corridor the outline's circle sweeps can be met
        cells = self._corridor_cells(x, y, dc, ds, self._bound_m + guard_m + 1.5 * half, reach)
        if cells.shape[0] == 0:
            return None
        c, s = math.cos(yaw), math.sin(yaw)
        m = cells.shape[0]
        # (a) the cells' corners, in the robot's frame, driven back along the motion onto the
        # grown outline; (b) the outline's corners, in the world, driven along the motion onto
        # the grown cells: one call for both
        corners = (cells[:, None, :] + self._cell_offsets[None, :, :]).reshape(-1, 2)
        dx, dy = corners[:, 0] - x, corners[:, 1] - y
        wx = x + self._corners[:, 0] * c - self._corners[:, 1] * s
        wy = y + self._corners[:, 0] * s + self._corners[:, 1] * c
        lc, ls = dc * c + ds * s, -dc * s + ds * c
        k = 4 * m
        px = np.concatenate([dx * c + dy * s, (wx[:, None] - cells[None, :, 0]).ravel()])
        py = np.concatenate([-dx * s + dy * c, (wy[:, None] - cells[None, :, 1]).ravel()])
        ux = np.concatenate([np.full(k, -lc), np.full(k, dc)])
        uy = np.concatenate([np.full(k, -ls), np.full(k, ds)])
        hx = np.concatenate([np.full(k, self._hl + guard_m), np.full(k, half + guard_m)])
        hy = np.concatenate([np.full(k, self._hw + guard_m), np.full(k, half + guard_m)])
        d = float(ray_box_entry_m(px, py, ux, uy, hx, hy).min())
        return d if d <= look_m else None

    def _wall_cells(self, x: float, y: float, reach: float) -> np.ndarray:
        """Centres (M, 2) [m] of the wall surface cells within `reach` [m] (a square) of (x, y)."""
        return self._cells_in(x - reach, y - reach, x + reach, y + reach)

    def _gaps(self, cells: np.ndarray, xs: np.ndarray, ys: np.ndarray, yaws: np.ndarray) -> np.ndarray:
        """Gap [m] between the footprint at each pose (K,) and the cells (M, 2) (0: overlap)."""
        half = 0.5 * self.grid.resolution_m
        c, s = np.cos(yaws)[:, None], np.sin(yaws)[:, None]
        # the cells' corners in each pose's robot frame, against the rectangle
        corners = (cells[:, None, :] + self._cell_offsets[None, :, :]).reshape(-1, 2)
        dx = corners[None, :, 0] - xs[:, None]
        dy = corners[None, :, 1] - ys[:, None]
        lx, ly = dx * c + dy * s, -dx * s + dy * c
        to_rect = np.hypot(np.maximum(np.abs(lx) - self._hl, 0.0), np.maximum(np.abs(ly) - self._hw, 0.0))
        # the rectangle's corners in the world, against the cells
        px = xs[:, None] + self._corners[None, :, 0] * c - self._corners[None, :, 1] * s
        py = ys[:, None] + self._corners[None, :, 0] * s + self._corners[None, :, 1] * c
        ddx = np.abs(px[:, :, None] - cells[None, None, :, 0]) - half
        ddy = np.abs(py[:, :, None] - cells[None, None, :, 1]) - half
        to_cells = np.hypot(np.maximum(ddx, 0.0), np.maximum(ddy, 0.0))
        return np.asarray(np.minimum(to_rect.min(axis=1), to_cells.min(axis=(1, 2))))
