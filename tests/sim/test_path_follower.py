"""Path followers: every robot model passes the same controller suite (one subclass per model)."""

from __future__ import annotations

import math
from typing import ClassVar

import numpy as np
import pytest

from fsm.config.errors import ConfigError
from fsm.constants import YIELD_SIDESTEP_M
from sim.motion.path_follower import (
    ARRIVAL_TOLERANCE_M,
    ARRIVAL_YAW_TOLERANCE_RAD,
    TURN_ON_THE_SPOT_MPS,
    HolonomicFollower,
    PurePursuitFollower,
    make_follower,
)
from sim.physics.physics_world import PhysicsWorld
from sim.robots.robot_model import RobotModel, load_robot_model

# Measured velocities are pose differences: on an arc the chord is a hair shorter than the arc,
# so a limit may look exceeded by a fraction of a percent.
LIMIT_SLACK = 1.01
EPS = 1e-9


def drive(model: RobotModel, path, start=(0.0, 0.0, 0.0), max_s: float = 60.0, final_yaw=None,
          speed_limit=None, goto=False):
    """Run the follower in an empty world; return (commands (K, 3), poses (K, 3), follower, done)."""
    with PhysicsWorld([]) as w:
        w.add_robot("r", model, *start)
        f = make_follower(model)
        if goto:
            f.goto_pose(start[0], start[1], path[0], path[1], final_yaw)
        else:
            f.reset(np.asarray(path, dtype=float), final_yaw=final_yaw)
        cmds, poses, remaining = [], [], []
        done = False
        for _ in range(int(max_s / w.timestep_s)):
            x, y, yaw = w.pose("r")
            vx, vy, wz = w.velocity("r")
            remaining.append(f.remaining_length_m(x, y))
            c = f.command(x, y, yaw, vx, vy, wz, w.timestep_s, speed_limit_mps=speed_limit)
            cmds.append((c.vx_world, c.vy_world, c.yaw_rate))
            poses.append((x, y, yaw))
            if c.done:
                done = True
                break
            w.set_velocity_command("r", c.vx_world, c.vy_world, c.yaw_rate)
            w.step()
        return np.array(cmds), np.array(poses), f, done, np.array(remaining), w.timestep_s


class FollowerSuite:
    """The behaviour every robot model's follower must show. Subclasses set ``model``."""

    model: RobotModel
    follower_type: type

    L_PATH: ClassVar[list[tuple[float, float]]] = [(0.0, 0.0), (4.0, 0.0), (4.0, 3.0)]

    def assert_within_limits(self, cmds: np.ndarray, poses: np.ndarray, dt: float, speed_cap=None):
        m = self.model
        speed = np.hypot(cmds[:, 0], cmds[:, 1])
        assert speed.max() <= (speed_cap or m.max_speed_mps) + EPS
        assert np.abs(cmds[:, 2]).max() <= m.max_yaw_rate_radps + EPS
        dspeed = np.diff(speed) / dt
        assert dspeed.max() <= m.max_accel_mps2 * LIMIT_SLACK
        assert dspeed.min() >= -m.max_decel_mps2 * LIMIT_SLACK
        dv = np.hypot(*np.diff(cmds[:, :2], axis=0).T) / dt
        assert dv.max() <= max(m.max_accel_mps2, m.max_decel_mps2) * LIMIT_SLACK
        assert np.abs(np.diff(cmds[:, 2])).max() / dt <= m.max_yaw_accel_radps2 * LIMIT_SLACK
        # the first command starts from rest
        assert speed[0] <= m.max_accel_mps2 * dt + EPS

    def test_make_follower_picks_the_drive(self):
        assert type(make_follower(self.model)) is self.follower_type

    def test_follows_l_path_and_arrives_within_limits(self):
        cmds, poses, _f, done, remaining, dt = drive(self.model, self.L_PATH)
        assert done
        x, y, _ = poses[-1]
        assert math.hypot(x - 4.0, y - 3.0) <= ARRIVAL_TOLERANCE_M
        self.assert_within_limits(cmds, poses, dt)
        assert np.all(cmds[-1] == 0.0)
        # stayed near the L (corner cut bounded by the lookahead)
        dev = np.minimum(np.abs(poses[:, 1]), np.abs(poses[:, 0] - 4.0))
        assert dev.max() < 0.35
        # progress: starts at the path length, ends near zero, never grows much
        assert remaining[0] == pytest.approx(7.0, abs=1e-9)
        assert remaining[-1] <= ARRIVAL_TOLERANCE_M + 1e-6
        assert np.diff(remaining).max() < 0.02
        # reached a reasonable speed on the straight
        assert np.hypot(cmds[:, 0], cmds[:, 1]).max() >= 0.9 * self.model.max_speed_mps

    def test_speed_limit_is_honoured(self):
        cmds, poses, _, done, _, dt = drive(self.model, self.L_PATH, speed_limit=0.4)
        assert done
        self.assert_within_limits(cmds, poses, dt, speed_cap=0.4)

    def test_goal_behind_the_robot(self):
        cmds, poses, _, done, _, dt = drive(self.model, [(0.0, 0.0), (-2.0, 0.5)])
        assert done
        assert math.hypot(poses[-1, 0] + 2.0, poses[-1, 1] - 0.5) <= ARRIVAL_TOLERANCE_M
        self.assert_within_limits(cmds, poses, dt)
        assert poses[:, 0].max() < 0.1  # never ran off forward

    def test_yield_side_step_goto_pose(self):
        # YIELD: turn 90 degrees to the HPR's direction (here +x) and move 0.7 m sideways (+y)
        target = (0.0, YIELD_SIDESTEP_M)
        heading = math.pi / 2
        cmds, poses, _, done, _, dt = drive(self.model, target, final_yaw=heading, goto=True, max_s=20)
        assert done
        x, y, yaw = poses[-1]
        assert math.hypot(x - target[0], y - target[1]) <= ARRIVAL_TOLERANCE_M
        assert abs(math.remainder(yaw - heading, 2 * math.pi)) <= ARRIVAL_YAW_TOLERANCE_RAD + 0.02
        self.assert_within_limits(cmds, poses, dt)
        assert len(cmds) * dt < 8.0  # a short manoeuvre

    def test_already_at_goal_is_done_at_once(self):
        cmds, _, _, done, _, _ = drive(self.model, [(0.0, 0.0), (0.05, 0.0)])
        assert done and len(cmds) == 1 and np.all(cmds[0] == 0)

    def test_single_point_path_and_remaining(self):
        f = make_follower(self.model)
        f.reset(np.array([[1.0, 1.0]]))
        assert f.remaining_length_m(0.0, 1.0) == pytest.approx(1.0)
        f.reset(np.array(self.L_PATH))
        assert f.remaining_length_m(3.0, 0.2) == pytest.approx(4.2)  # to the path, then along it
        # the nearest-point search looks only a window ahead of the progress made so far
        assert f.progress_m == 0.0

    def test_bad_path_is_config_error(self):
        f = make_follower(self.model)
        for bad in (np.zeros((0, 2)), np.zeros((3, 3)), np.array([[0.0, math.nan]])):
            with pytest.raises(ConfigError, match="path_points"):
                f.reset(bad)

    def test_deterministic(self):
        a = drive(self.model, self.L_PATH)[0]
        b = drive(self.model, self.L_PATH)[0]
        assert np.array_equal(a, b)


class TestTiagoBase(FollowerSuite):
    model = load_robot_model("tiago_base")
    follower_type = PurePursuitFollower

    def test_differential_moves_only_along_its_heading(self):
        cmds, poses, *_ = drive(self.model, self.L_PATH)
        lateral = -cmds[:, 0] * np.sin(poses[:, 2]) + cmds[:, 1] * np.cos(poses[:, 2])
        assert np.abs(lateral).max() < 1e-9
        forward = cmds[:, 0] * np.cos(poses[:, 2]) + cmds[:, 1] * np.sin(poses[:, 2])
        assert forward.min() >= 0.0


class TestRidgeback(FollowerSuite):
    model = load_robot_model("ridgeback")
    follower_type = HolonomicFollower

    def test_side_step_strafes(self):
        _cmds, poses, *_ = drive(self.model, (0.0, YIELD_SIDESTEP_M), final_yaw=0.0, goto=True, max_s=20)
        assert np.abs(poses[:, 2]).max() < 1e-6  # kept its heading
        assert np.abs(poses[:, 0]).max() < 0.02  # straight sideways


class TestCoarseLidarModel(FollowerSuite):
    """A model variant (different lidar fidelity) must not change control."""

    model = load_robot_model("tiago_base").with_lidar_rays(240)
    follower_type = PurePursuitFollower


def test_a_differential_robot_sent_back_at_full_speed_brakes_straight_before_it_turns():
    """A TIAGo at 1 m/s whose new path leads back the way it came (hospital soak 20261222 #46: an
    idle one going home was told to make way behind it) brakes along its heading, and turns only
    once slower than TURN_ON_THE_SPOT_MPS: turning while braking swept an arc 0.2 m to the side,
    into a door jamb."""
    model = load_robot_model("tiago_base")
    with PhysicsWorld([]) as w:
        w.add_robot("r", model, 0.0, 0.0, 0.0)
        w.set_velocity_command("r", model.max_speed_mps, 0.0, 0.0)
        w.step()
        f = make_follower(model)
        f.reset(np.array([[0.05, 0.0], [-2.0, 0.0]]))
        poses = []
        for _ in range(int(8.0 / w.timestep_s)):
            x, y, yaw = w.pose("r")
            vx, vy, wz = w.velocity("r")
            poses.append((x, y, yaw, math.hypot(vx, vy)))
            c = f.command(x, y, yaw, vx, vy, wz, w.timestep_s)
            if c.done:
                break
            w.set_velocity_command("r", c.vx_world, c.vy_world, c.yaw_rate)
            w.step()
    p = np.array(poses)
    braked = int(np.argmax(p[:, 3] <= TURN_ON_THE_SPOT_MPS))  # the first step that slow
    assert braked > 10  # it did start at speed
    assert np.abs(p[:braked, 2]).max() < 0.1  # no turn while braking (0.71 rad when it turned as it braked)
    turned = int(np.argmax(np.abs(p[:, 2]) > math.pi - 0.3))  # faces back (then pure pursuit steers)
    assert turned > braked and np.abs(p[:turned, 1]).max() < 0.01  # no swing to the side (0.076 m)
    assert abs(abs(p[-1, 2]) - math.pi) < 0.3 and p[-1, 0] < -1.5  # turned round on the spot and went back
