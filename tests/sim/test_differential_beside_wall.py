"""A TIAGo whose path runs along a wall, a few centimetres off it, gets onto it and along it.

From soaks: a path planned round a robot standing aside runs along a wall or a door jamb with
4 cm to spare. A TIAGo standing a little off that path, heading for it, sees the wall inside its
swept corridor and is held at rest (a differential robot cannot strafe off, as a Ridgeback does),
until the progress watch fails its task: seed 20261220 hospital #22 (a p9), AWS #59.
The loop here is the navigator's own, closed over an exact scan of one straight wall.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from sim.maps.occupancy_grid import OccupancyGrid
from sim.motion.local_obstacles import HIT_NOTHING_OR_WALL, assess_scans
from sim.motion.navigation import RobotNavigator
from sim.motion.path_planner import GridPlanner
from sim.physics.lidar import angles as lidar_angles
from sim.robots.robot_model import load_robot_model

TIAGO = load_robot_model("tiago_base")
SCAN_RANGE_M = 3.0
PATH_GAP_M = 0.045  # between the footprint on the path and the wall (the planner's few cm)
DT_S = 0.05


def wall_scan(pose: tuple[float, float, float]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The forward half of the TIAGo's scan of the wall y <= 0 (angles, ranges, kinds)."""
    a = lidar_angles(TIAGO.lidar)
    a = a[np.abs(a) <= math.pi / 2]
    _, y, yaw = pose
    sensor_y = y + TIAGO.lidar_offset_x_m * math.sin(yaw)
    down = -np.sin(yaw + a)
    ranges = np.where(down > 1e-9, sensor_y / np.maximum(down, 1e-9), SCAN_RANGE_M)
    ranges = np.minimum(ranges, SCAN_RANGE_M)  # a miss reads the range
    return a, ranges, np.full(a.shape, HIT_NOTHING_OR_WALL, dtype=np.int8)


def drive(start: tuple[float, float, float], path: list[tuple[float, float]], seconds: float
          ) -> tuple[tuple[float, float, float], float, bool]:
    """Drive the navigator from `start` along `path`: (last pose, least wall gap [m], arrived)."""
    grid = OccupancyGrid(np.zeros((40, 120), dtype=bool), 0.05)
    nav = RobotNavigator("t", TIAGO, GridPlanner(grid, TIAGO.footprint.inscribed_radius_m))
    nav.follow(np.array(path))
    x, y, yaw = start
    least_gap = y - TIAGO.radius_m
    for _ in range(round(seconds / DT_S)):
        pose = (x, y, yaw)
        angles, ranges, kinds = wall_scan(pose)
        (view,) = assess_scans([TIAGO], [0.0], ranges, angles, kinds, [SCAN_RANGE_M], [len(ranges)])
        vel, done = nav.command(pose, DT_S, view)
        if done:
            return pose, least_gap, True
        x, y, yaw = x + vel.vx_mps * DT_S, y + vel.vy_mps * DT_S, yaw + vel.wz_radps * DT_S
        least_gap = min(least_gap, y - TIAGO.radius_m)
    return (x, y, yaw), least_gap, False


ON_PATH_Y_M = TIAGO.radius_m + PATH_GAP_M


@pytest.mark.parametrize("off_m, heading_rad", [(0.15, -0.57), (0.07, -0.12)],
                         ids=["15 cm off, heading for it (20261220 #22)", "7 cm off, nearly along it (as before)"])
def test_a_tiago_off_a_path_along_a_wall_gets_onto_it_and_arrives_without_touching(off_m, heading_rad):
    start_y = ON_PATH_Y_M + off_m
    path = [(0.0, start_y), (off_m / math.tan(-heading_rad), ON_PATH_Y_M), (4.0, ON_PATH_Y_M)]
    pose, least_gap, arrived = drive((0.0, start_y, heading_rad), path, seconds=30.0)
    assert arrived, f"held at {pose}"
    assert least_gap > 0.02  # never closer to the wall than its contact guard
