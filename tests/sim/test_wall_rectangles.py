"""merge_occupied_cells covers exactly the occupied cells, without overlap, with few rectangles."""

from __future__ import annotations

import time

import numpy as np
import pytest

from sim.maps.map_loader import load_map
from sim.maps.occupancy_grid import OccupancyGrid
from sim.maps.wall_rectangles import merge_occupied_cells, rectangles_world


def _paint(shape, rects) -> np.ndarray:
    out = np.zeros(shape, dtype=np.int32)
    for ix0, iy0, ix1, iy1 in rects:
        assert 0 <= ix0 < ix1 <= shape[1] and 0 <= iy0 < iy1 <= shape[0]
        out[iy0:iy1, ix0:ix1] += 1
    return out


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_union_is_exact_on_random_maps(seed: int) -> None:
    rng = np.random.default_rng(seed)
    occ = rng.random((120, 90)) < 0.3
    occ[10:14, :] = True
    occ[:, 40:43] = True
    painted = _paint(occ.shape, merge_occupied_cells(occ))
    assert painted.max() <= 1  # no overlap
    assert np.array_equal(painted == 1, occ)


def test_empty_and_full() -> None:
    assert merge_occupied_cells(np.zeros((5, 7), dtype=bool)) == []
    assert merge_occupied_cells(np.ones((5, 7), dtype=bool)) == [(0, 0, 7, 5)]


def test_hospital_is_few_rectangles() -> None:
    grid = load_map("hospital").grid
    rects = merge_occupied_cells(grid.occupied)
    assert np.array_equal(_paint(grid.shape, rects) == 1, grid.occupied)
    assert len(rects) < 150


def test_world_boxes() -> None:
    occ = np.zeros((4, 6), dtype=bool)
    occ[1:3, 2:5] = True
    grid = OccupancyGrid(occ, 0.5, 10.0, -1.0)
    assert rectangles_world(grid) == [pytest.approx((11.75, 0.0, 0.75, 0.5))]


def test_speckled_megapixel_map_is_fast() -> None:
    rng = np.random.default_rng(7)
    occ = rng.random((1000, 1000)) < 0.03
    occ[200:206, :] = True
    occ[:, 600:605] = True
    start = time.perf_counter()
    rects = merge_occupied_cells(occ)
    assert time.perf_counter() - start < 2.0
    assert np.array_equal(_paint(occ.shape, rects) == 1, occ)
