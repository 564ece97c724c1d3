"""Lidar: ranges against analytic distances to walls and robots; a ray never hits its own robot."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sim.physics.lidar import LidarScanner, angles, nearest_ahead
from sim.physics.physics_world import PhysicsWorld
from sim.robots.robot_model import load_robot_model

TIAGO = load_robot_model("tiago_base")
RIDGEBACK = load_robot_model("ridgeback")
MODELS = [TIAGO, RIDGEBACK]
RES_M = 1e-3  # ray tests are exact up to float32 geometry; allow a millimetre


def test_angles_span_the_field_of_view():
    for m in MODELS:
        a = angles(m.lidar)
        assert len(a) == m.lidar.rays
        assert a[0] == pytest.approx(-0.5 * m.lidar.fov_rad) and a[-1] == pytest.approx(0.5 * m.lidar.fov_rad)
        assert np.all(np.diff(a) > 0)
    assert list(angles(TIAGO.with_lidar_rays(1).lidar)) == [0.0]


@pytest.mark.parametrize("model", MODELS, ids=lambda m: m.name)
def test_no_hit_on_own_body_in_empty_world(model):
    with PhysicsWorld([]) as w:
        w.add_robot("r", model, 0.0, 0.0, 0.7)
        (ranges,) = LidarScanner(w).scan_robots()
        assert np.all(ranges == model.lidar.range_m)


@pytest.mark.parametrize("model", MODELS, ids=lambda m: m.name)
@pytest.mark.parametrize("yaw", [0.0, 0.4, -0.9])
def test_ranges_match_wall_distance(model, yaw):
    wall_face_x = 3.0 - 0.05
    with PhysicsWorld([(3.0, 0.0, 0.05, 20.0)]) as w:
        w.add_robot("r", model, 0.0, 0.0, yaw)
        (ranges,) = LidarScanner(w).scan_robots()
    a = angles(model.lidar) + yaw
    sx = model.lidar_offset_x_m * math.cos(yaw)
    facing = np.cos(a) > 0.3
    expected = (wall_face_x - sx) / np.cos(a[facing])
    expected = np.minimum(expected, model.lidar.range_m)
    assert np.abs(ranges[facing] - expected).max() < RES_M
    assert np.all(ranges[np.cos(a) < 0] == model.lidar.range_m)


@pytest.mark.parametrize("other", MODELS, ids=lambda m: m.name)
def test_range_to_another_robot(other):
    with PhysicsWorld([]) as w:
        w.add_robot("me", TIAGO, 0.0, 0.0, 0.0)
        w.add_robot("you", other, 2.5, 0.0, 0.0)
        me, you = LidarScanner(w).scan_robots()
    a = angles(TIAGO.lidar)
    centre = np.argmin(np.abs(a))
    assert me[centre] == pytest.approx(2.5 - 0.5 * other.length_m - TIAGO.lidar_offset_x_m, abs=RES_M)
    # "you" faces away from "me": its lidar (fov < 360) sees nothing behind it
    assert np.all(you == other.lidar.range_m)


def test_batch_larger_than_pybullet_limit_matches_single_scans():
    with PhysicsWorld([(0, 6, 10, 0.1), (0, -6, 10, 0.1), (10, 0, 0.1, 6), (-10, 0, 0.1, 6)]) as w:
        names = []
        for i in range(20):  # 20 x 1081 rays > 16384
            name = f"r{i}"
            w.add_robot(name, RIDGEBACK, -8 + (i % 10) * 1.7, -2.5 + 5 * (i // 10), 0.3 * i)
            names.append(name)
        sc = LidarScanner(w)
        together = sc.scan_robots()
        single = [sc.scan_robots([n])[0] for n in names]
        assert sc.rays_cast == 2 * 20 * 1081
    for t, s in zip(together, single, strict=True):
        assert np.array_equal(t, s)
        assert np.any(t < RIDGEBACK.lidar.range_m)


def test_scan_with_explicit_specs_and_poses():
    with PhysicsWorld([(3.0, 0.0, 0.05, 20.0)]) as w:
        w.add_robot("r", TIAGO, 0.0, 0.0, 0.0)
        coarse = TIAGO.with_lidar_rays(5).lidar
        (ranges,) = LidarScanner(w).scan(["r"], [coarse], np.array([[1.0, 0.0, 0.0]]))
    assert len(ranges) == 5
    assert ranges[2] == pytest.approx(2.95 - 1.0 - TIAGO.lidar_offset_x_m, abs=RES_M)


def test_nearest_ahead_in_a_corridor():
    with PhysicsWorld([(3.0, 0.0, 0.05, 20.0), (0.0, 1.0, 20.0, 0.05)]) as w:
        w.add_robot("r", RIDGEBACK, 0.0, 0.0, 0.0)
        (ranges,) = LidarScanner(w).scan_robots()
    a = angles(RIDGEBACK.lidar)
    kw = dict(sensor_offset_x_m=RIDGEBACK.lidar_offset_x_m, max_range_m=RIDGEBACK.lidar.range_m)
    assert nearest_ahead(ranges, a, 0.4, **kw) == pytest.approx(2.95, abs=RES_M)
    # strafing left: the wall at y = 1 - 0.05
    assert nearest_ahead(ranges, a, 0.4, direction_rad=math.pi / 2, **kw) == pytest.approx(0.95, abs=RES_M)
    # to the right nothing within the 270-degree field of view of that corridor
    assert nearest_ahead(ranges, a, 0.4, direction_rad=-math.pi / 2, **kw) == math.inf


def test_nearest_ahead_ignores_misses():
    a = np.linspace(-1, 1, 5)
    assert nearest_ahead(np.full(5, 10.0), a, 0.5, max_range_m=10.0) == math.inf
    assert nearest_ahead(np.array([10, 10, 2.0, 10, 10]), a, 0.5, max_range_m=10.0) == pytest.approx(2.0)
