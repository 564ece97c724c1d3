"""OccupancyGrid: axes, world<->cell, free tests, distance field, inflation, footprint."""

from __future__ import annotations

import numpy as np
import pytest

from sim.maps.occupancy_grid import OccupancyGrid


@pytest.fixture
def grid() -> OccupancyGrid:
    occ = np.zeros((20, 40), dtype=bool)  # 2 m x 4 m at 0.1 m, origin (-1, 2)
    occ[0, :] = True  # bottom row
    occ[:, 39] = True  # right column
    return OccupancyGrid(occ, 0.1, -1.0, 2.0)


def test_shape_and_extent(grid: OccupancyGrid) -> None:
    assert grid.shape == (20, 40)
    assert grid.width_m == pytest.approx(4.0)
    assert grid.height_m == pytest.approx(2.0)
    assert grid.bounds_m == pytest.approx((-1.0, 2.0, 3.0, 4.0))


def test_world_to_cell_and_back(grid: OccupancyGrid) -> None:
    assert grid.world_to_cell(-1.0, 2.0) == (0, 0)
    assert grid.world_to_cell(-0.95, 2.05) == (0, 0)
    assert grid.world_to_cell(2.99, 3.99) == (39, 19)
    assert grid.cell_center(0, 0) == pytest.approx((-0.95, 2.05))
    ix, iy = grid.world_to_cell_many(np.array([-1.0, 2.99]), np.array([2.0, 3.99]))
    assert ix.tolist() == [0, 39] and iy.tolist() == [0, 19]
    cx, cy = grid.cell_center_many(np.array([0, 39]), np.array([0, 19]))
    assert cx == pytest.approx([-0.95, 2.95]) and cy == pytest.approx([2.05, 3.95])


def test_row_zero_is_bottom(grid: OccupancyGrid) -> None:
    assert not grid.is_free(0.0, 2.05)  # bottom row occupied
    assert grid.is_free(0.0, 3.95)


def test_off_map_is_not_free(grid: OccupancyGrid) -> None:
    assert not grid.is_free(-1.01, 3.0)
    assert not grid.is_free(0.0, 4.01)
    assert not grid.in_bounds(40, 0) and grid.in_bounds(39, 19)
    assert grid.is_free_many(np.array([0.0, -5.0, 0.0]), np.array([3.0, 3.0, 2.05])).tolist() == \
        [True, False, False]


def test_distance_and_inflation(grid: OccupancyGrid) -> None:
    d = grid.distance_to_obstacle_m()
    assert d[0, 5] == 0.0
    assert d[5, 5] == pytest.approx(0.5)
    assert d is grid.distance_to_obstacle_m()  # cached
    infl = grid.inflated(0.3)
    assert infl[3, 5] and not infl[4, 5]  # 0.3 m from the wall centre is blocked, 0.4 m is not
    assert grid.footprint_free(0.0, 3.0, 0.3)
    assert not grid.footprint_free(0.0, 2.3, 0.3)
    assert not grid.footprint_free(10.0, 3.0, 0.1)


def test_empty_grid_has_infinite_clearance() -> None:
    g = OccupancyGrid(np.zeros((3, 3), dtype=bool), 0.5)
    assert np.isinf(g.distance_to_obstacle_m()).all()
    assert g.footprint_free(0.75, 0.75, 10.0)


def test_despeckle_removes_single_cells() -> None:
    occ = np.zeros((10, 10), dtype=bool)
    occ[5, 5] = True
    occ[0:2, :] = True
    g = OccupancyGrid(occ, 0.1).despeckled(2)
    assert not g.occupied[5, 5] and g.occupied[0:2].all()


def test_rejects_bad_arrays() -> None:
    with pytest.raises(ValueError):
        OccupancyGrid(np.zeros(5, dtype=bool), 0.1)
    with pytest.raises(ValueError):
        OccupancyGrid(np.zeros((2, 2), dtype=bool), 0.0)
