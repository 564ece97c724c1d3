"""`OccupancyGrid`: a boolean occupancy map in world coordinates, with inflation and distance fields.

Conventions (the same as ROS ``nav_msgs/OccupancyGrid``):

* ``occupied[iy, ix]`` is True where the cell is blocked (a wall, furniture, or unknown space).
* Row 0 is the row at the origin's y, i.e. the BOTTOM row of the map (an image shows it last).
* ``origin_x_m, origin_y_m`` are the world coordinates [m] of the lower-left corner of cell [0, 0].
* Cell ``(ix, iy)`` covers ``[origin_x + ix*res, origin_x + (ix+1)*res)`` in x, likewise in y.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy import ndimage


@dataclass
class OccupancyGrid:
    """A 2-D occupancy grid; see the module docstring for the axis conventions."""

    occupied: np.ndarray
    """bool array ``[iy, ix]``; True = blocked (occupied or unknown)."""
    resolution_m: float
    """edge length of one square cell [m]."""
    origin_x_m: float = 0.0
    """world x [m] of the lower-left corner of cell [0, 0]."""
    origin_y_m: float = 0.0
    """world y [m] of the lower-left corner of cell [0, 0]."""
    _edt_cache: np.ndarray | None = field(default=None, init=False, repr=False, compare=False)
    _inflation_cache: dict[float, np.ndarray] = field(default_factory=dict, init=False, repr=False, compare=False)
    _surface_cache: np.ndarray | None = field(default=None, init=False, repr=False, compare=False)
    _nearest_blocked_cache: np.ndarray | None = field(default=None, init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        occ = np.asarray(self.occupied)
        if occ.ndim != 2:
            raise ValueError(f"occupied must be 2-D, got shape {occ.shape}")
        if not self.resolution_m > 0:
            raise ValueError(f"resolution_m must be > 0, got {self.resolution_m}")
        self.occupied = np.ascontiguousarray(occ, dtype=bool)
        self.resolution_m = float(self.resolution_m)
        self.origin_x_m = float(self.origin_x_m)
        self.origin_y_m = float(self.origin_y_m)

    # --- geometry -------------------------------------------------------------------------------
    @property
    def shape(self) -> tuple[int, int]:
        """``(rows, cols)`` = ``(ny, nx)``."""
        rows, cols = self.occupied.shape
        return int(rows), int(cols)

    @property
    def nx(self) -> int:
        return int(self.occupied.shape[1])

    @property
    def ny(self) -> int:
        return int(self.occupied.shape[0])

    @property
    def width_m(self) -> float:
        """extent in x [m]."""
        return self.nx * self.resolution_m

    @property
    def height_m(self) -> float:
        """extent in y [m]."""
        return self.ny * self.resolution_m

    @property
    def bounds_m(self) -> tuple[float, float, float, float]:
        """``(x_min, y_min, x_max, y_max)`` [m]."""
        return (self.origin_x_m, self.origin_y_m,
                self.origin_x_m + self.width_m, self.origin_y_m + self.height_m)

    def world_to_cell(self, x: float, y: float) -> tuple[int, int]:
        """The cell ``(ix, iy)`` containing world point (x, y) [m]; may be out of bounds."""
        # math.floor: the same integer as int(np.floor(...)) for any finite float, without two
        # numpy scalar calls (the wall checks ask this for every robot every step)
        ix = math.floor((x - self.origin_x_m) / self.resolution_m)
        iy = math.floor((y - self.origin_y_m) / self.resolution_m)
        return ix, iy

    def world_to_cell_many(self, xs: np.ndarray, ys: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Vectorised `world_to_cell`: int arrays ``(ix, iy)``; may be out of bounds."""
        ix = np.floor((np.asarray(xs, dtype=float) - self.origin_x_m) / self.resolution_m)
        iy = np.floor((np.asarray(ys, dtype=float) - self.origin_y_m) / self.resolution_m)
        return ix.astype(np.int64), iy.astype(np.int64)

    def cell_center(self, ix: int, iy: int) -> tuple[float, float]:
        """World coordinates [m] of the centre of cell (ix, iy)."""
        return (self.origin_x_m + (ix + 0.5) * self.resolution_m,
                self.origin_y_m + (iy + 0.5) * self.resolution_m)

    def cell_center_many(self, ix: np.ndarray, iy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Vectorised `cell_center`."""
        return (self.origin_x_m + (np.asarray(ix) + 0.5) * self.resolution_m,
                self.origin_y_m + (np.asarray(iy) + 0.5) * self.resolution_m)

    def in_bounds(self, ix: int, iy: int) -> bool:
        """True when cell (ix, iy) lies on the map."""
        return 0 <= ix < self.nx and 0 <= iy < self.ny

    def in_bounds_many(self, ix: np.ndarray, iy: np.ndarray) -> np.ndarray:
        """Vectorised `in_bounds`."""
        ix = np.asarray(ix)
        iy = np.asarray(iy)
        return (ix >= 0) & (ix < self.nx) & (iy >= 0) & (iy < self.ny)

    def is_free(self, x: float, y: float) -> bool:
        """True when world point (x, y) [m] is on the map and not blocked."""
        ix, iy = self.world_to_cell(x, y)
        return self.in_bounds(ix, iy) and not self.occupied[iy, ix]

    def is_free_many(self, xs: np.ndarray, ys: np.ndarray) -> np.ndarray:
        """Vectorised `is_free` (off-map points are not free)."""
        ix, iy = self.world_to_cell_many(xs, ys)
        ok = self.in_bounds_many(ix, iy)
        out = np.zeros(ix.shape, dtype=bool)
        out[ok] = ~self.occupied[iy[ok], ix[ok]]
        return out

    # --- distance fields ------------------------------------------------------------------------
    def distance_to_obstacle_m(self) -> np.ndarray:
        """Float array ``[iy, ix]``: distance [m] from each cell centre to the nearest blocked cell
        centre (0 on blocked cells). Off-map counts as free space here, so a map with no border
        walls does not push robots off its edge; cached."""
        if self._edt_cache is None:
            if self.occupied.any():
                edt = ndimage.distance_transform_edt(~self.occupied) * self.resolution_m
            else:
                edt = np.full(self.shape, np.inf)
            edt.setflags(write=False)
            self._edt_cache = edt
        return self._edt_cache

    def nearest_blocked_cell(self) -> np.ndarray | None:
        """Int array ``[2, iy, ix]``: the ``(iy, ix)`` of the blocked cell nearest each cell centre
        (the feature transform of `distance_to_obstacle_m`); None when no cell is blocked; cached
        (a ~0.1 s transform of the bundled hospital: every planner of the map shares it)."""
        if self._nearest_blocked_cache is None and self.occupied.any():
            _d, indices = ndimage.distance_transform_edt(~self.occupied, return_indices=True)
            indices.setflags(write=False)
            self._nearest_blocked_cache = indices
        return self._nearest_blocked_cache

    def surface(self) -> np.ndarray:
        """Bool array ``[iy, ix]``: the blocked cells beside a free one (4-neighbours), the only
        ones a robot can touch; cached."""
        if self._surface_cache is None:
            inner = ndimage.binary_erosion(self.occupied, border_value=1)
            surface = self.occupied & ~inner
            surface.setflags(write=False)
            self._surface_cache = surface
        return self._surface_cache

    def inflated(self, radius_m: float) -> np.ndarray:
        """Bool array ``[iy, ix]``: the configuration-space obstacle of a disc robot of ``radius_m``
        [m]: cells whose centre lies closer than ``radius_m + resolution_m / 2`` to a blocked cell
        centre, i.e. a disc there would reach into the blocked cell's square. Cached."""
        key = round(float(radius_m), 6)
        cached = self._inflation_cache.get(key)
        if cached is None:
            if radius_m <= 0:
                cached = self.occupied.copy()
            else:
                cached = self.distance_to_obstacle_m() < radius_m + 0.5 * self.resolution_m
            cached.setflags(write=False)
            self._inflation_cache[key] = cached
        return cached

    def footprint_free(self, x: float, y: float, radius_m: float) -> bool:
        """True when a disc of ``radius_m`` [m] centred at (x, y) [m] touches no blocked cell and
        its centre is on the map."""
        ix, iy = self.world_to_cell(x, y)
        if not self.in_bounds(ix, iy):
            return False
        return not bool(self.inflated(radius_m)[iy, ix])

    def copy(self) -> OccupancyGrid:
        """An independent copy (caches not shared)."""
        return OccupancyGrid(self.occupied.copy(), self.resolution_m, self.origin_x_m, self.origin_y_m)

    def despeckled(self, min_cells: int = 2) -> OccupancyGrid:
        """A copy with 8-connected occupied blobs smaller than ``min_cells`` cells removed (SLAM
        speckle). Optional: the planner copes with speckle without it."""
        labels, n = ndimage.label(self.occupied, structure=np.ones((3, 3), dtype=bool))
        if n == 0:
            return self.copy()
        sizes = np.bincount(labels.ravel())
        keep = sizes >= min_cells
        keep[0] = False
        return OccupancyGrid(keep[labels], self.resolution_m, self.origin_x_m, self.origin_y_m)
