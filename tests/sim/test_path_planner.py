"""GridPlanner: clearance, doors, unreachable goals, blocked circles, escapes, SLAM speckle."""

from __future__ import annotations

from itertools import pairwise

import numpy as np
import pytest

from sim.maps.map_loader import load_map
from sim.maps.occupancy_grid import OccupancyGrid
from sim.motion.path_planner import GridPlanner

RES = 0.05


def two_rooms(door_width_m: float = 1.2, sealed_room: bool = False) -> OccupancyGrid:
    """10 x 6 m: border walls, a wall at x = 5 with a door at y 1-2.2 (or none); optionally a
    sealed 1.5 m box at the top right."""
    nx, ny = int(10 / RES), int(6 / RES)
    occ = np.zeros((ny, nx), dtype=bool)
    occ[:4, :] = occ[-4:, :] = True
    occ[:, :4] = occ[:, -4:] = True
    occ[:, 98:102] = True  # x 4.9-5.1
    if door_width_m > 0:
        occ[int(1.0 / RES):int((1.0 + door_width_m) / RES), 98:102] = False
    if sealed_room:
        occ[int(3.5 / RES):int(5.5 / RES), int(7.5 / RES):int(9.5 / RES)] = True
        occ[int(3.7 / RES):int(5.3 / RES), int(7.7 / RES):int(9.3 / RES)] = False
    return OccupancyGrid(occ, RES)


def path_clearance(grid: OccupancyGrid, points: np.ndarray) -> float:
    """Smallest distance [m] from the path (sampled densely) to a blocked cell centre."""
    d = grid.distance_to_obstacle_m()
    samples = []
    for a, b in pairwise(points):
        n = max(2, int(np.hypot(*(b - a)) / 0.01))
        t = np.linspace(0, 1, n)[:, None]
        samples.append(a + t * (b - a))
    s = np.vstack(samples)
    ix, iy = grid.world_to_cell_many(s[:, 0], s[:, 1])
    return float(d[iy, ix].min())


@pytest.mark.parametrize("radius", [0.27, 0.5])
def test_route_through_the_door_keeps_clearance(radius: float) -> None:
    grid = two_rooms()
    path = GridPlanner(grid, radius).plan((2.0, 4.5), (8.0, 4.5))
    assert path is not None
    assert path.points[0] == pytest.approx((2.0, 4.5)) and path.points[-1] == pytest.approx((8.0, 4.5))
    assert path_clearance(grid, path.points) >= radius
    assert len(path.points) <= 6  # shortcut, not a staircase
    assert path.length_m > 8.0  # straight would be 6 m; it has to dip down to the door (y 1-2.2)
    assert min(p[1] for p in path.points) < 2.2
    assert path.length_m == pytest.approx(np.sum(np.hypot(*np.diff(path.points, axis=0).T)))


def test_too_narrow_door_is_unreachable() -> None:
    grid = two_rooms(door_width_m=1.2)
    assert GridPlanner(grid, 0.27).plan((2.0, 4.5), (8.0, 4.5)) is not None
    assert GridPlanner(grid, 0.62).plan((2.0, 4.5), (8.0, 4.5)) is None


def test_sealed_room_is_unreachable() -> None:
    grid = two_rooms(sealed_room=True)
    planner = GridPlanner(grid, 0.27)
    assert planner.plan((2.0, 4.5), (8.5, 4.5)) is None
    assert planner.plan((2.0, 4.5), (8.5, 4.5)) is None  # cached field, same answer
    assert planner.plan((2.0, 4.5), (50.0, 4.5)) is None  # off the map


def test_reachable_says_what_plan_finds() -> None:
    """`reachable` (the check at assignment) answers as `plan` does, for pairs that are reachable,
    behind a door too narrow, in a sealed room, off the map, and a start on the goal."""
    grid = two_rooms(sealed_room=True)
    rng = np.random.default_rng(3)
    points = [tuple(p) for p in rng.uniform((-1.0, -1.0), (11.0, 7.0), size=(40, 2))]
    points += [(2.0, 4.5), (8.0, 4.5), (8.5, 4.5), (50.0, 4.5)]
    for radius in (0.27, 0.62):
        planner = GridPlanner(grid, radius)
        answers = [(planner.reachable(a, b), planner.plan(a, b) is not None) for a in points[::3] for b in points]
        assert all(r == p for r, p in answers)
        assert any(r for r, _ in answers) and not all(r for r, _ in answers)
        assert planner.reachable((2.0, 4.5), (2.0, 4.5))
    assert not GridPlanner(grid, 0.62).reachable((2.0, 4.5), (8.0, 4.5))  # the 1.2 m door


def test_blocked_circle_forces_a_detour() -> None:
    grid = load_map("hospital").grid
    planner = GridPlanner(grid, 0.27)
    start, goal = (16.0, 19.25), (40.0, 19.25)  # along the north corridor
    direct = planner.plan(start, goal)
    assert direct is not None and direct.length_m < 25.0
    blocked = [(28.0, 19.25, 1.0)]  # a robot filling the corridor (2.5 m wide) at x = 28
    detour = planner.plan(start, goal, blocked=blocked)
    assert detour is not None and detour.length_m > direct.length_m + 10.0  # via the south corridor
    pts = detour.points
    for a, b in pairwise(pts):
        t = np.linspace(0, 1, 200)[:, None]
        seg = a + t * (b - a)
        assert np.hypot(seg[:, 0] - 28.0, seg[:, 1] - 19.25).min() >= 1.0 + 0.27 - 1e-6
    assert path_clearance(grid, pts) >= 0.27
    # the cached unblocked field is untouched
    again = planner.plan(start, goal)
    assert again is not None and again.length_m == pytest.approx(direct.length_m)


def test_fully_blocking_circle_gives_none() -> None:
    grid = two_rooms()
    planner = GridPlanner(grid, 0.27)
    assert planner.plan((2.0, 4.5), (8.0, 4.5), blocked=[(5.0, 1.6, 0.5)]) is None


def test_start_inside_inflation_escapes() -> None:
    grid = two_rooms()
    planner = GridPlanner(grid, 0.3)
    start = (0.35, 3.0)  # 0.15 m from the west wall's face
    path = planner.plan(start, (3.0, 3.0))
    assert path is not None
    assert path.points[0] == pytest.approx(start)
    assert path_clearance(grid, path.points[1:]) >= 0.3


def test_speckled_slam_map() -> None:
    rng = np.random.default_rng(11)
    grid = two_rooms(door_width_m=1.4)
    occ = grid.occupied.copy()
    occ |= rng.random(occ.shape) < 0.0005  # isolated false positives all over the free space
    near_wall = grid.distance_to_obstacle_m() < 0.11
    occ |= near_wall & (rng.random(occ.shape) < 0.05)  # ragged wall edges
    thin = np.zeros_like(occ)
    thin[:, 150] = True  # a 1-cell wall at x = 7.5 with a gap
    thin[60:90, 150] = False
    occ |= thin
    slam = OccupancyGrid(occ, RES)
    for radius in (0.27, 0.4):
        path = GridPlanner(slam, radius).plan((2.0, 4.5), (9.0, 5.0))
        assert path is not None
        assert path_clearance(slam, path.points) >= radius
    assert GridPlanner(slam.despeckled(2), 0.27).plan((2.0, 4.5), (9.0, 5.0)) is not None


def test_paths_stay_centred_in_a_corridor() -> None:
    grid = load_map("hospital").grid
    path = GridPlanner(grid, 0.27).plan((14.0, 8.75), (46.0, 8.75))  # along the south corridor
    assert path is not None
    assert np.abs(path.points[:, 1] - 8.75).max() < 0.3


def test_a_search_within_the_bound_gives_no_far_detour_and_the_same_near_one() -> None:
    grid = load_map("hospital").grid
    planner = GridPlanner(grid, 0.27)
    blocked = [(28.0, 19.25, 1.0)]  # the north corridor filled at x = 28
    # 4 m apart: the way round by the south corridor costs far more than 3x the straight line + 5 m
    near_start, near_goal = (26.0, 19.25), (30.0, 19.25)
    far_way = planner.plan(near_start, near_goal, blocked=blocked)
    assert far_way is not None and far_way.length_m > 25.0
    assert planner.plan(near_start, near_goal, blocked=blocked, within_bound=True) is None
    # 24 m apart: the same detour is within the bound, and is the same path
    start, goal = (16.0, 19.25), (40.0, 19.25)
    detour = planner.plan(start, goal, blocked=blocked)
    bounded = planner.plan(start, goal, blocked=blocked, within_bound=True)
    assert detour is not None and bounded is not None
    np.testing.assert_array_equal(bounded.points, detour.points)
