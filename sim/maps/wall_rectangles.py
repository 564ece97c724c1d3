"""Merge the occupied cells of a grid into few axis-aligned rectangles (static collision bodies).

Rectangles are half-open cell ranges ``(ix0, iy0, ix1, iy1)``: they cover cells
``ix0 <= ix < ix1`` and ``iy0 <= iy < iy1``. Together they cover exactly the occupied cells and
never overlap.

Method (all numpy, no per-cell Python loop): cut every row into maximal horizontal runs, then stack
runs with the same ``[ix0, ix1)`` in consecutive rows into one rectangle. The same is done on the
transposed grid (vertical runs stacked sideways) and the result with fewer rectangles wins. Walls,
which are long thin boxes, become about one rectangle per straight wall piece plus a few at
junctions; a 1000 x 1000 SLAM-like map with speckle merges in a few tens of milliseconds.
"""

from __future__ import annotations

import numpy as np

from sim.maps.occupancy_grid import OccupancyGrid


def _row_runs(occupied: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(row, x0, x1) of every maximal horizontal run of True cells, x1 exclusive, row-major."""
    ny, nx = occupied.shape
    padded = np.zeros((ny, nx + 2), dtype=np.int8)
    padded[:, 1:-1] = occupied
    edges = np.diff(padded, axis=1)
    sy, sx = np.nonzero(edges == 1)
    _ey, ex = np.nonzero(edges == -1)
    # nonzero is row-major, and every start has its end in the same row, in order
    return sy, sx, ex


def _stack_runs(occupied: np.ndarray) -> np.ndarray:
    """Rectangles (x0, y0, x1, y1) half-open from stacking identical runs of consecutive rows."""
    rows, x0, x1 = _row_runs(occupied)
    if rows.size == 0:
        return np.zeros((0, 4), dtype=np.int64)
    order = np.lexsort((rows, x1, x0))
    rows, x0, x1 = rows[order], x0[order], x1[order]
    new = np.ones(rows.size, dtype=bool)
    new[1:] = (x0[1:] != x0[:-1]) | (x1[1:] != x1[:-1]) | (rows[1:] != rows[:-1] + 1)
    first = np.nonzero(new)[0]
    last = np.append(first[1:] - 1, rows.size - 1)
    return np.column_stack([x0[first], rows[first], x1[first], rows[last] + 1]).astype(np.int64)


def merge_occupied_cells(occupied: np.ndarray) -> list[tuple[int, int, int, int]]:
    """Non-overlapping rectangles ``(ix0, iy0, ix1, iy1)`` (half-open, see the module docstring)
    whose union is exactly the True cells of ``occupied[iy, ix]``."""
    occ = np.asarray(occupied, dtype=bool)
    by_rows = _stack_runs(occ)
    by_cols = _stack_runs(occ.T)[:, [1, 0, 3, 2]]  # transposed back: (x0, y0, x1, y1)
    best = by_rows if len(by_rows) <= len(by_cols) else by_cols
    return [(ix0, iy0, ix1, iy1) for ix0, iy0, ix1, iy1 in best.tolist()]


def rectangles_world(grid: OccupancyGrid) -> list[tuple[float, float, float, float]]:
    """The grid's occupied cells as boxes ``(cx, cy, half_x, half_y)`` [m] in world coordinates."""
    rects = merge_occupied_cells(grid.occupied)
    if not rects:
        return []
    r = np.asarray(rects, dtype=float)
    res = grid.resolution_m
    cx = grid.origin_x_m + 0.5 * (r[:, 0] + r[:, 2]) * res
    cy = grid.origin_y_m + 0.5 * (r[:, 1] + r[:, 3]) * res
    hx = 0.5 * (r[:, 2] - r[:, 0]) * res
    hy = 0.5 * (r[:, 3] - r[:, 1]) * res
    return [(float(a), float(b), float(c), float(d)) for a, b, c, d in zip(cx, cy, hx, hy, strict=True)]
