"""Tight passages (sim.motion.tight_passages, sim.motion.path_follower): a door the robot fits
with a few centimetres a side is crossed square to its axis and through its middle, also from an
aslant approach and from a start inside it; a rectangle with no room to turn holds the axis."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from sim.maps.map_loader import load_map
from sim.motion.clearance import planning_radius_m
from sim.motion.fine_clearance import FineClearance
from sim.motion.local_obstacles import ObstacleView
from sim.motion.navigation import RobotNavigator
from sim.motion.path_follower import BACKING_SPEED_MPS, make_follower
from sim.motion.path_planner import GridPlanner
from sim.motion.tight_passages import narrowest_chord
from sim.motion.wall_sweep import WallSweep
from sim.robots.robot_model import load_robot_model
from tests.sim.test_doorways import RES, wall_with_door
from tests.sim.test_wall_escape import drive_to_the_end_clear_of_walls, map_view

DOOR_Y = (2.9, 3.1)  # wall_with_door's wall [m]


@pytest.fixture(scope="module")
def ridgeback():
    return load_robot_model("ridgeback")


def door(door_m: float, offset_cells: int = 0) -> tuple[object, float]:
    """wall_with_door's grid and the x [m] of its door's middle."""
    return wall_with_door(door_m, offset_cells=offset_cells), 2.0 + offset_cells * RES + door_m / 2


def crossing_heading_rad(points: np.ndarray) -> float:
    """The heading of the path's leg through the wall's band, and the x where it crosses y = 3."""
    inside = [i for i, (_, y) in enumerate(points) if DOOR_Y[0] - 0.5 < y < DOOR_Y[1] + 0.5]
    a, b = points[max(inside[0] - 1, 0)], points[min(inside[-1] + 1, len(points) - 1)]
    return math.atan2(b[1] - a[1], b[0] - a[0])


@pytest.mark.parametrize("offset_cells", [0, 1])
def test_the_narrowest_chord_of_a_door_is_square_across_it_and_centred(offset_cells) -> None:
    grid, middle = door(0.90, offset_cells)
    fine = FineClearance(grid, 0.42)
    centre, across, width = narrowest_chord(fine, middle - 0.02, 3.0)
    assert width == pytest.approx(0.90, abs=1e-6)
    assert abs(across[1]) < 1e-9 and centre[0] == pytest.approx(middle, abs=1e-6)


@pytest.mark.parametrize("offset_cells", [0, 1])
@pytest.mark.parametrize("start, goal", [((0.8, 1.0), (4.8, 5.0)), ((4.8, 1.2), (0.9, 4.7)),
                                         ((2.4, 1.2), (2.4, 4.8))])
def test_a_ridgeback_crosses_a_door_it_fits_with_5_cm_a_side_square_and_centred(ridgeback, start, goal,
                                                                                 offset_cells) -> None:
    """From an aslant approach too. The nearest wall cell gave the axis at a jamb's corner: lines
    0.11-0.17 rad aslant through the AWS world's 0.90 m doors, where 5.5 cm a side allow ~0.05."""
    grid, middle = door(0.90, offset_cells)
    planner = GridPlanner(grid, planning_radius_m(ridgeback, RES), 0.1)
    path = planner.plan(start, goal)
    assert path is not None
    pts = path.points
    band = [p for p in pts if DOOR_Y[0] - 0.1 <= p[1] <= DOOR_Y[1] + 0.1]
    heading = crossing_heading_rad(pts)
    assert abs(abs(heading) - math.pi / 2) < 0.01
    # the straight leg crosses the wall's band through the door's middle
    i = next(i for i in range(len(pts) - 1) if (pts[i][1] - 3.0) * (pts[i + 1][1] - 3.0) <= 0)
    (ax, ay), (bx, by) = pts[i], pts[i + 1]
    x_at_3 = ax + (bx - ax) * (3.0 - ay) / (by - ay)
    assert x_at_3 == pytest.approx(middle, abs=0.005), band


def test_a_ridgeback_replanned_with_its_body_in_a_door_leaves_it_along_the_axis(ridgeback) -> None:
    """AWS soak 20261226 #12: a Ridgeback preempted with its rear in a 0.90 m door (x -3.25 ..
    -2.35 m, y -10.15 .. -9.95 m), its centre just past the face (no short chord through it), its
    new goal far to the north-west. The path led out aslant (2.06 rad), the turn swung its rear
    into the jamb and it stood wedged until four tasks failed. Now it runs straight out along the
    axis until the rear is clear of the door."""
    loaded = load_map("aws_hospital")
    planner = GridPlanner(loaded.grid, planning_radius_m(ridgeback, loaded.grid.resolution_m), 0.1)
    path = planner.plan((-2.80, -9.88), (-8.0, 14.5))
    assert path is not None
    clear_y = -9.95 + ridgeback.length_m / 2 + 0.05
    first_off = next(i for i, (x, _) in enumerate(path.points) if abs(x + 2.80) > 0.005)
    assert path.points[first_off - 1][1] >= clear_y


def test_a_rectangle_with_no_room_to_turn_drives_backwards_along_the_axis(ridgeback) -> None:
    """Facing south in a door, its path north: it does not turn round (that swung it into the
    jambs), it holds the axis and backs out; with room to turn it turns to face the way."""
    path = np.array([[2.45, 3.0], [2.45, 4.2]])
    for hold, turns in ((True, False), (False, True)):
        follower = make_follower(ridgeback)
        follower.reset(path, align_yaw_to_motion=True)
        follower.hold_axis = hold
        x, y, yaw = 2.45, 3.0, -math.pi / 2 + 0.04
        vx = vy = wz = 0.0
        top_mps = 0.0
        for _ in range(40):
            cmd = follower.command(x, y, yaw, vx, vy, wz, 0.05, speed_limit_mps=1.1)
            vx, vy, wz = cmd.vx_world, cmd.vy_world, cmd.yaw_rate
            x, y, yaw = x + vx * 0.05, y + vy * 0.05, yaw + wz * 0.05
            top_mps = max(top_mps, math.hypot(vx, vy))
        if turns:
            assert abs(yaw + math.pi / 2) > 0.3  # turning round (the old way)
        else:
            assert abs(yaw + math.pi / 2) < 0.01 and y > 3.2  # backed out, square to the door
            assert top_mps <= BACKING_SPEED_MPS + 1e-9  # slowly: its lidar looks the other way


@pytest.mark.parametrize("off_m", [0.04, -0.04])
def test_a_ridgeback_held_off_a_tight_doors_line_drives_onto_it_and_through(ridgeback, off_m) -> None:
    """4 cm off the line in front of a 0.90 m door (5.5 cm a side, a 3 cm wall margin), the jamb
    "ahead" holds it. It drives sideways onto the line and through; it used to drive 0.15 m off
    the wall, off the line again, and shuttle there until its task failed (AWS 20261223 #46)."""
    grid, middle = door(0.90)
    planner = GridPlanner(grid, planning_radius_m(ridgeback, RES), 0.1)
    sweep = WallSweep(grid, ridgeback.footprint)
    nav = RobotNavigator("rb", ridgeback, planner)
    x, y, yaw = middle + off_m, DOOR_Y[0] - ridgeback.length_m / 2 - 0.03, math.pi / 2
    path = planner.plan((x, y), (middle, 4.8))
    assert path is not None
    nav.follow(path.points)
    drive_to_the_end_clear_of_walls(nav, sweep, (x, y, yaw))



def test_a_ridgeback_that_cannot_turn_square_in_front_of_a_tight_door_backs_out_turns_and_goes_through(
        ridgeback) -> None:
    """A 0.90 m door in a corner: its east jamb runs on south as a wall 0.1 m on. 0.6 rad off the
    door's axis, 0.55 m in front of its wall and 0.65 m from the side wall (its turning circle
    0.63 m and the obstacle check's 6 cm guard round it), it cannot turn into line where it stands,
    and aslant it does not fit the door. It drives to the nearest spot with room to turn, turns
    there and goes through square; it used to give up turning, shuttle 0.1-0.25 m off the jamb and
    back, and fail its task (AWS soak of 9-12 robots, 20261235 #3)."""
    grid = wall_with_door(0.90)
    grid.occupied[0:62, 60:64] = True  # the side wall, x 3.0-3.2, up to the door's wall
    fine = FineClearance(grid, 0.0)
    planner = GridPlanner(grid, planning_radius_m(ridgeback, RES), 0.1)
    sweep = WallSweep(grid, ridgeback.footprint)
    nav = RobotNavigator("rb", ridgeback, planner)
    start = (2.35, DOOR_Y[0] - 0.55, math.pi / 2 + 0.6)
    path = planner.plan(start[:2], (2.45, 4.8))
    assert path is not None
    nav.follow(path.points)

    def view(pose: tuple[float, float, float]) -> ObstacleView:
        # the map's view, and what the lidar says of the room to turn: the walls' distance
        # beyond the circle the corners sweep (the returns lie on the cells' faces)
        swing = fine.at(pose[0], pose[1]) - 0.5 * RES - ridgeback.footprint.bounding_radius_m
        return dataclasses.replace(map_view(sweep, nav, pose), swing_room_m=swing)

    drive_to_the_end_clear_of_walls(nav, sweep, start, seconds=30.0, view=view)
