"""The sensing stage: lidar scans that are due, cast in one batch, read as obstacle views.

Each robot scans at its lidar's rate, at most OBSTACLE_CHECK_RATE_HZ off screen. A robot standing
still with nowhere to go is not scanned (rays set the simulator's pace), unless the console shows
its rays. The obstacle check casts only
the rays in the half-plane of motion out to `OBSTACLE_CHECK_RANGE_M`; shown robots cast them all.
A robot's `ahead_m` also takes, from the map, how far it drives before it meets a wall
(`sim.motion.wall_sweep`): the coarse scan can miss a door jamb's corner between two rays.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from sim.motion.local_obstacles import (
    HIT_ROBOT,
    HIT_STANDING_ASIDE,
    WALL_MARGIN_M,
    ObstacleView,
    assess_scans,
    look_ahead_m,
)
from sim.motion.navigation import NavMode
from sim.motion.sim_robot import SimRobot
from sim.physics.lidar import LidarScanner, RayBatch, angles as lidar_angles
from sim.robots.footprint import Drive
from sim.robots.robot_model import LidarSpec, RobotModel

# The obstacle check casts only the lidar's rays within this angle of the direction of motion: the
# half-plane the robot moves into, all that its corridor checks and its contact guard look at.
OBSTACLE_CONE_RAD = math.radians(90.0)
# ... and only out to this range: nothing farther can require braking yet (stopping from 1.1 m/s
# takes < 1 m); long rays cost more broadphase work in pybullet.
OBSTACLE_CHECK_RANGE_M = 3.0
# ... and at most this often: between scans the view is shifted by the distance driven (walls do
# not move), and 0.1 s at the top speed of 1.1 m/s is 0.11 m, well inside the stopping margins.
# A lidar that scans faster (the Ridgeback's 40 Hz) scans at its own rate only on screen. Rays set
# the simulator's pace: this halves the ray batches of the paper's fleet.
OBSTACLE_CHECK_RATE_HZ = 10.0


@dataclass
class ScanState:
    """One robot's latest scan and how far it has driven since."""

    next_scan_s: float = 0.0
    obstacles: ObstacleView = field(default_factory=ObstacleView)
    scanned_at_odometer_m: float = 0.0
    odometer_m: float = 0.0
    scan_cast: np.ndarray | None = None  # the last scan's rays as cast ...
    scan_mask: np.ndarray | None = None  # ... and which of the lidar's rays they were (None: all)

    @property
    def ranges(self) -> np.ndarray | None:
        """The last scan's ranges, one per lidar ray (NaN: not cast)."""
        return None if self.scan_cast is None else RayBatch.expand(self.scan_cast, self.scan_mask)

    def view(self, holding: bool) -> ObstacleView:
        """The obstacle view for this step, shifted by the distance driven since the scan (a holding
        robot brakes whatever it sees: no shift needed)."""
        return self.obstacles if holding else self.obstacles.driven(self.odometer_m - self.scanned_at_odometer_m)


class ObstacleSensing:
    """Owns every robot's `ScanState`; `scan(...)` casts the rays that are due this step."""

    def __init__(self, scanner: LidarScanner, robots: Sequence[SimRobot], robot_body_ids: list[int],
                 max_body_id: int) -> None:
        self._scanner = scanner
        self._robots = list(robots)
        self.state = {r.name: ScanState() for r in robots}
        self._robot_body_list = robot_body_ids
        self._max_body_id = max_body_id
        self._obstacle_specs = {r.name: dataclasses.replace(
            r.nav.model.lidar, range_m=min(r.nav.model.lidar.range_m, OBSTACLE_CHECK_RANGE_M)) for r in robots}
        self._ray_units: dict[str, tuple[np.ndarray, np.ndarray]] = {}
        self._look_ahead_m = {r.name: look_ahead_m(r.nav.model) for r in robots}  # the map sweep's reach
        self._forward_cones: dict[str, np.ndarray] = {}
        self.shown: frozenset[str] = frozenset()  # robots whose rays go into snapshots (any thread swaps it)
        # With the traffic layer on, its claims keep robots apart: the lidar then brakes for walls
        # only (and its contact guard for anything); braking for robots as well would stop robots
        # that the claims let pass each other.
        self.robots_by_claims = False

    def add_odometry(self, moved_m: list[float]) -> None:
        """Distance each robot moved this step, by physics row."""
        for r in self._robots:
            self.state[r.name].odometer_m += moved_m[r.index]

    def scan(self, poses: np.ndarray, now_s: float, standing_aside: Callable[[], dict[str, list[int]]]) -> None:
        """Cast the scans due at `now_s`; `standing_aside()`: robot -> bodies standing aside for it."""
        shown = self.shown
        due = [r for r in self._robots if now_s + 1e-9 >= self.state[r.name].next_scan_s
               and (r.nav.mode is not NavMode.HOLD or r.nav.velocity.speed_mps > 0.0 or r.name in shown)]
        if not due:
            return
        names = [r.name for r in due]
        specs: list[LidarSpec] = [r.nav.model.lidar if r.name in shown else self._obstacle_specs[r.name] for r in due]
        rows = poses.tolist()
        directions = [self._motion_direction_robot_frame(r, (rows[r.index][0], rows[r.index][1], rows[r.index][2]))
                      for r in due]
        # Rays pointing behind the direction of motion cannot change the checks below; they are
        # cast only for a robot on screen.
        masks = [None if r.name in shown else self._ray_cone(r.nav.model, d)
                 for r, d in zip(due, directions, strict=True)]
        batch = self._scanner.cast(names, specs, poses[[r.index for r in due]], masks)
        assert batch is not None  # robots were due
        kinds = np.zeros(self._max_body_id + 2, dtype=np.int8)  # index -1 (no hit) is the last
        kinds[self._robot_body_list] = HIT_STANDING_ASIDE if self.robots_by_claims else HIT_ROBOT
        kinds = kinds[batch.bodies]
        bounds = batch.bounds()
        aside = standing_aside()
        for i, r in enumerate(due):
            st = self.state[r.name]
            rate_hz = r.nav.model.lidar.rate_hz
            period_s = 1.0 / (rate_hz if r.name in shown else min(rate_hz, OBSTACLE_CHECK_RATE_HZ))
            # on a common beat (multiples of the period), so that robots scan in the same batch
            st.next_scan_s = (math.floor(now_s / period_s + 1e-6) + 1) * period_s
            a, b = bounds[i], bounds[i + 1]
            st.scan_cast, st.scan_mask = batch.ranges[a:b], masks[i]
            st.scanned_at_odometer_m = st.odometer_m
            for body in aside.get(r.name, ()):
                seg = kinds[a:b]
                seg[batch.bodies[a:b] == body] = HIT_STANDING_ASIDE
        views = assess_scans([r.nav.model for r in due], directions, batch.ranges, batch.angles, kinds,
                             [spec.range_m for spec in specs], batch.counts.tolist())
        for r, view, direction in zip(due, views, directions, strict=True):
            sweep = r.nav.wall_sweep if r.nav.wall_sweep is not None else r.nav.disc_sweep
            if sweep is not None:
                pose = (rows[r.index][0], rows[r.index][1], rows[r.index][2])
                mapped = sweep.swept_m(pose, pose[2] + direction, WALL_MARGIN_M, self._look_ahead_m[r.name])
                if mapped is not None and (view.ahead_m is None or mapped < view.ahead_m):
                    view = dataclasses.replace(view, ahead_m=mapped)
            self.state[r.name].obstacles = view

    def _ray_cone(self, model: RobotModel, direction_rad: float) -> np.ndarray:
        """The rays of `model`'s lidar within OBSTACLE_CONE_RAD of `direction_rad` (robot frame)."""
        if direction_rad == 0.0:  # a differential robot's, every scan: the same cone
            cone = self._forward_cones.get(model.name)
            if cone is None:
                cone = self._forward_cones[model.name] = self._cone(model, 0.0)
                cone.setflags(write=False)
            return cone
        return self._cone(model, direction_rad)

    def _cone(self, model: RobotModel, direction_rad: float) -> np.ndarray:
        unit = self._ray_units.get(model.name)
        if unit is None:
            a = lidar_angles(model.lidar)
            unit = self._ray_units[model.name] = (np.cos(a), np.sin(a))
        cos_to_direction = unit[0] * math.cos(direction_rad) + unit[1] * math.sin(direction_rad)
        return np.asarray(cos_to_direction >= math.cos(OBSTACLE_CONE_RAD) - 1e-9)

    @staticmethod
    def _motion_direction_robot_frame(robot: SimRobot, pose: tuple[float, float, float]) -> float:
        if robot.nav.model.drive is Drive.DIFFERENTIAL:
            return 0.0
        return robot.nav.motion_yaw(pose) - pose[2]
