"""A Ridgeback that a wall holds at rest on its path drives a short way off it (`sim.motion.wall_escape`)."""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import pytest

from sim.maps.occupancy_grid import OccupancyGrid
from sim.motion.local_obstacles import (
    WALL_CONTACT_GUARD_M,
    WALL_MARGIN_M,
    ObstacleView,
    look_ahead_m,
    speed_limit_mps,
)
from sim.motion.navigation import RobotNavigator
from sim.motion.path_planner import GridPlanner
from sim.motion.wall_escape import ESCAPE_DISTANCE_M, escape_route
from sim.motion.wall_sweep import WallSweep
from sim.robots.robot_model import load_robot_model

RIDGEBACK = load_robot_model("ridgeback")
RES_M = 0.05
START = (1.5, 1.5, 0.0)  # facing +x, its bottom side 5.5 cm above the block below it
GOAL = (3.0, 0.5)


def room_with_block_below(top_m: float = 1.05) -> OccupancyGrid:
    """A 4 x 3 m room with a block [0, 1.6) x [0.9, top) m below the robot's rear half."""
    occupied = np.zeros((60, 80), dtype=bool)
    occupied[18:round(top_m / RES_M), 0:32] = True
    return OccupancyGrid(occupied, RES_M)


def map_view(sweep: WallSweep, nav: RobotNavigator, pose: tuple[float, float, float]) -> ObstacleView:
    """What the obstacle check would see from the map alone, for the direction the robot moves
    (the contact guard's gap only where that motion closes it)."""
    yaw = nav.motion_yaw(pose)
    ahead = sweep.swept_m(pose, yaw, WALL_MARGIN_M, look_ahead_m(RIDGEBACK))
    gaps = sweep.gaps_m(pose, math.cos(yaw), math.sin(yaw), 0.0)
    gap = None if gaps is None or gaps[1] >= gaps[0] else gaps[0]
    return ObstacleView(ahead_m=ahead, clearance_m=gap, wall_clearance_m=gap)


def test_the_straight_drive_closest_to_the_path_that_is_free_is_chosen():
    sweep = WallSweep(room_with_block_below(), RIDGEBACK.footprint)
    path_yaw = math.atan2(GOAL[1] - START[1], GOAL[0] - START[0])
    # the path's own direction closes the bottom side in on the block within the stop gap
    assert speed_limit_mps(ObstacleView(ahead_m=sweep.swept_m(START, path_yaw, WALL_MARGIN_M, 1.0)), RIDGEBACK) == 0.0
    yaw, distance = escape_route(sweep, START, path_yaw)
    # the least turn off the path that is free all the way: 45 degrees up, a little away from
    # the block (22.5 degrees up still closes in on it, and meets its margin after 13 cm)
    assert yaw == pytest.approx(path_yaw + math.radians(45.0))
    assert distance == ESCAPE_DISTANCE_M
    assert sweep.swept_m(START, yaw, WALL_MARGIN_M, 1.0) is None
    assert sweep.swept_m(START, path_yaw + math.radians(22.5), WALL_MARGIN_M, 1.0) < distance


@pytest.mark.parametrize("block_top_m", [1.05, 1.0], ids=["5.5 cm off the block", "10.5 cm off, room to set off"])
def test_a_ridgeback_held_beside_a_wall_works_its_way_off_it_and_on_along_its_path(block_top_m):
    """It may not turn into line (another robot is inside its turning circle, say). Close beside
    the block it drives off it at once; with room around it, it first sets off along its path,
    and when that does not free it either (the path leads the same way), it drives off the block
    after all (soak 271828 #9: a Ridgeback stood so at a junction from 117 s to the end)."""
    grid = room_with_block_below(block_top_m)
    sweep = WallSweep(grid, RIDGEBACK.footprint)
    nav = RobotNavigator("rb", RIDGEBACK, GridPlanner(grid, RIDGEBACK.footprint.inscribed_radius_m))
    nav.follow(np.array([START[:2], GOAL]))
    nav.turn_blocked = True
    drive_to_the_end_clear_of_walls(nav, sweep, START)


def drive_to_the_end_clear_of_walls(nav: RobotNavigator, sweep: WallSweep, start: tuple[float, float, float],
                                    seconds: float = 20.0,
                                    view: Callable[[tuple[float, float, float]], ObstacleView] | None = None) -> None:
    """Drive `nav` along its path from `start` (kinematics, the map's view only, or `view`'s)
    and assert that it gets to the end, never closer to a wall than the contact guard."""
    x, y, yaw = start
    dt = 0.05
    gaps = []
    done = False
    for _ in range(int(seconds / dt)):
        pose = (x, y, yaw)
        vel, done = nav.command(pose, dt, map_view(sweep, nav, pose) if view is None else view(pose))
        x, y, yaw = x + vel.vx_mps * dt, y + vel.vy_mps * dt, yaw + vel.wz_radps * dt
        gaps.append(sweep.gaps_m((x, y, yaw), 0.0, 0.0, 0.0))
        if done:
            break
    assert done, f"held at {(x, y, yaw)}"
    assert min(g[0] for g in gaps if g is not None) >= WALL_CONTACT_GUARD_M


def test_a_robot_ahead_is_not_a_wall_to_drive_off():
    """Held at rest by a robot ahead (its path runs along the block, clear of it), a Ridgeback
    close beside a wall stays where it is: without traffic rules one drove off the wall towards
    the TIAGo ahead of it and the two stood nose to nose 9 cm apart for good (paper.yaml, no rules)."""
    grid = room_with_block_below()
    nav = RobotNavigator("rb", RIDGEBACK, GridPlanner(grid, RIDGEBACK.footprint.inscribed_radius_m))
    nav.follow(np.array([START[:2], (3.5, START[1])]))
    robot_ahead = ObstacleView(ahead_m=0.1, clearance_m=0.055, wall_clearance_m=0.055, robot_clearance_m=0.5)
    for _ in range(60):  # 3 s: well past the holds that lead to the drive off a wall
        vel, _ = nav.command(START, 0.05, robot_ahead)
        assert vel.speed_mps == 0.0
