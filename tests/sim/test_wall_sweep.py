"""A rectangular robot does not swing a corner onto a wall the lidar cannot see (`WallSweep`)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sim.maps.occupancy_grid import OccupancyGrid
from sim.motion.local_obstacles import WALL_CONTACT_GUARD_M, ObstacleView
from sim.motion.navigation import RobotNavigator, Velocity
from sim.motion.path_planner import GridPlanner
from sim.motion.wall_sweep import WallSweep
from sim.robots.robot_model import load_robot_model

RIDGEBACK = load_robot_model("ridgeback")
RES_M = 0.05
POSE = (1.5, 1.5, 0.0)  # facing +x; its rear-left corner is at (1.02, 1.895)


def grid_with_wall(x0_m: float, x1_m: float, y0_m: float, y1_m: float) -> OccupancyGrid:
    """A 3 x 3 m room whose one wall block spans [x0, x1) x [y0, y1) [m]."""
    occupied = np.zeros((60, 60), dtype=bool)
    occupied[round(y0_m / RES_M):round(y1_m / RES_M), round(x0_m / RES_M):round(x1_m / RES_M)] = True
    return OccupancyGrid(occupied, RES_M)


# A block behind the robot's left side, its face 0.07 m from the rear-left corner: out of the
# lidar's 270 degrees and outside the forward half the lidar's swing check looks at.
BEHIND_LEFT = (0.80, 0.95, 1.80, 2.40)


def test_the_gap_is_the_exact_distance_between_footprint_and_wall():
    sweep = WallSweep(grid_with_wall(*BEHIND_LEFT), RIDGEBACK.footprint)
    gaps = sweep.gaps_m(POSE, 0.0, 0.0, 0.0)
    assert gaps is not None
    assert gaps[0] == pytest.approx(1.02 - 0.95, abs=1e-9)
    assert gaps[1] == pytest.approx(gaps[0], abs=1e-9)  # standing still sweeps nothing


def test_turning_towards_the_wall_closes_the_gap_and_turning_away_opens_it():
    sweep = WallSweep(grid_with_wall(*BEHIND_LEFT), RIDGEBACK.footprint)
    now, towards = sweep.gaps_m(POSE, 0.0, 0.0, RIDGEBACK.max_yaw_rate_radps)  # anticlockwise
    assert towards < WALL_CONTACT_GUARD_M < now
    _, away = sweep.gaps_m(POSE, 0.0, 0.0, -RIDGEBACK.max_yaw_rate_radps)
    assert away > now


def test_no_wall_within_reach_needs_no_check():
    sweep = WallSweep(grid_with_wall(0.0, 0.1, 0.0, 0.1), RIDGEBACK.footprint)
    assert sweep.gaps_m(POSE, 0.0, 0.0, 1.5) is None


def navigator_turning(direction: int) -> RobotNavigator:
    """A Ridgeback at POSE with a path leading off at 90 degrees to `direction` (+1: left, its
    turn into line anticlockwise; -1: right, clockwise)."""
    grid = grid_with_wall(*BEHIND_LEFT)
    nav = RobotNavigator("rb", RIDGEBACK, GridPlanner(grid, RIDGEBACK.footprint.inscribed_radius_m))
    x, y, _ = POSE
    nav.follow(np.array([[x, y], [x, y + direction * 0.5], [x, y + direction * 1.0]]))
    return nav


def drive(nav: RobotNavigator, steps: int, dt_s: float = 0.05) -> list[tuple[float, float, float]]:
    """The poses of `steps` control steps of `nav`'s commands, integrated exactly (no physics)."""
    x, y, yaw = POSE
    poses = []
    for _ in range(steps):
        vel, _ = nav.command((x, y, yaw), dt_s, ObstacleView())
        x, y, yaw = x + vel.vx_mps * dt_s, y + vel.vy_mps * dt_s, yaw + vel.wz_radps * dt_s
        poses.append((x, y, yaw))
    return poses


def test_a_ridgeback_does_not_turn_its_rear_corner_into_a_wall_behind_it():
    nav = navigator_turning(+1)
    sweep = WallSweep(nav.planner.grid, RIDGEBACK.footprint)
    poses = drive(nav, 20)  # 1 s: time enough to turn into line at 1.5 rad/s
    gaps = [sweep.gaps_m(p, 0.0, 0.0, 0.0)[0] for p in poses]
    assert min(gaps) >= WALL_CONTACT_GUARD_M - 0.005  # it stopped its turn at the guard ...
    assert poses[-1][2] < math.pi / 4  # ... well before it was in line


def test_a_ridgeback_turns_away_from_a_wall_behind_it():
    nav = navigator_turning(-1)
    poses = drive(nav, 40)
    assert poses[-1][2] < -math.pi / 4  # well on its way into line


def test_a_straight_drive_meets_a_wall_corner_beside_its_leading_side():
    """Driving aslant (down and right, facing right) past a block below and ahead of it: its
    bottom passes above the block's top, then the block's corner comes in against its front
    once that has covered the 0.22 m to the block, less the guard: that times sqrt(2) of travel
    (the coarse scan's rays can fall either side of such a corner). Down and left it never meets
    the block."""
    grid = grid_with_wall(2.20, 2.60, 0.90, 1.00)
    sweep = WallSweep(grid, RIDGEBACK.footprint)
    guard = 0.03
    d = sweep.swept_m(POSE, math.radians(-45.0), guard, 3.0)
    assert d == pytest.approx((2.20 - guard - (POSE[0] + 0.48)) * math.sqrt(2.0), abs=1e-9)
    assert sweep.swept_m(POSE, math.radians(-135.0), guard, 3.0) is None
    assert sweep.swept_m(POSE, math.radians(-45.0), guard, d - 0.01) is None  # beyond the look


def test_a_ridgeback_held_mid_turn_stops_turning_where_its_corner_would_meet_a_wall():
    """From hospital soak 20261228 #8: a Ridgeback turning on the spot at 1.5 rad/s was put in
    PASS. Held, it braked the turn at its yaw-acceleration limit (2 rad/s²: 0.56 rad more), which
    nothing checked against the walls, and a corner met the wall. Here its front-left corner is
    10.5 cm below a wall that 0.25 rad of turning brings it to: held, it stops turning short of the
    wall guard, where braking alone would have swung the corner into the wall."""
    grid = grid_with_wall(1.6, 2.2, 2.0, 2.4)
    nav = RobotNavigator("rb", RIDGEBACK, GridPlanner(grid, 0.42))
    assert nav.wall_sweep is not None

    def held(check: bool) -> float:
        """The smallest wall gap [m] while held from 1.5 rad/s (`check`: the navigator's command)."""
        nav.hold()
        nav.velocity = Velocity(0.0, 0.0, 1.5)
        pose = (1.5, 1.5, 0.0)
        least = math.inf
        for _ in range(40):
            if check:
                v = nav.command(pose, 0.05, ObstacleView())[0]
            else:
                v = nav.velocity = nav._braked(0.05)
            pose = (pose[0], pose[1], pose[2] + v.wz_radps * 0.05)
            gaps = nav.wall_sweep.gaps_m(pose, 0.0, 0.0, 0.0)
            least = min(least, math.inf if gaps is None else gaps[0])
        return least

    assert held(check=False) <= 0.0  # braking alone: the corner goes into the wall (a gap of 0: touching)
    assert held(check=True) > 0.5 * WALL_CONTACT_GUARD_M  # held: it stops turning in time
