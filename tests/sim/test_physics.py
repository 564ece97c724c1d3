"""PhysicsWorld: walls stop robots, contact episodes are counted once, runs are deterministic."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fsm.config.errors import ConfigError
from sim.physics.physics_world import Contact, PhysicsWorld
from sim.robots.robot_model import load_robot_model

TIAGO = load_robot_model("tiago_base")
RIDGEBACK = load_robot_model("ridgeback")
WALL_X = 3.0
WALL_HALF = 0.05


@pytest.fixture
def wall_world():
    with PhysicsWorld([(WALL_X, 0.0, WALL_HALF, 4.0)]) as world:
        yield world


@pytest.mark.parametrize("model", [TIAGO, RIDGEBACK], ids=lambda m: m.name)
def test_robot_driven_into_wall_stops_and_counts_one_episode(wall_world, model):
    w = wall_world
    w.add_robot("r", model, 0.0, 0.0, 0.0)
    w.set_velocity_command("r", 0.8, 0.0, 0.0)
    contacts = []
    for _ in range(int(8.0 / w.timestep_s)):  # 8 s: reaches the wall after ~3 s, keeps pushing
        w.step()
        contacts += w.new_contacts()
    x, y, yaw = w.pose("r")
    assert x == pytest.approx(WALL_X - WALL_HALF - 0.5 * model.length_m, abs=0.01)
    assert abs(y) < 1e-3 and abs(yaw) < 1e-2  # head-on: no sideways drift, no spin
    assert contacts == [Contact("wall", "r")]
    assert w.robot_wall_contacts == 1 and w.robot_robot_contacts == 0
    assert np.hypot(*w.velocity("r")[:2]) < 0.01


def test_wall_contact_again_after_backing_off_is_a_new_episode(wall_world):
    w = wall_world
    w.add_robot("r", TIAGO, 2.0, 0.0, 0.0)
    for vx, steps in ((0.5, 120), (-0.5, 60), (0.5, 120)):
        w.set_velocity_command("r", vx, 0.0, 0.0)
        for _ in range(steps):
            w.step()
    assert w.robot_wall_contacts == 2
    assert len(w.new_contacts()) == 2 and w.new_contacts() == []


@pytest.mark.parametrize("models", [(TIAGO, TIAGO), (TIAGO, RIDGEBACK)], ids=["tiago-tiago", "tiago-ridgeback"])
def test_two_robots_driven_into_each_other_count_one_episode(models):
    with PhysicsWorld([]) as w:
        w.add_robot("a", models[0], 0.0, 0.0, 0.0)
        w.add_robot("b", models[1], 3.0, 0.0, math.pi)
        w.set_velocity_command("a", 0.6, 0.0, 0.0)
        w.set_velocity_command("b", -0.6, 0.0, 0.0)
        contacts = []
        for _ in range(300):
            w.step()
            contacts += w.new_contacts()
        assert contacts == [Contact("robot", "a", "b")]
        assert w.robot_robot_contacts == 1 and w.robot_wall_contacts == 0
        (ax, _, _), (bx, _, _) = w.pose("a"), w.pose("b")
        gap = bx - ax - 0.5 * models[0].length_m - 0.5 * models[1].length_m
        assert gap == pytest.approx(0.0, abs=0.01)  # equal and opposite pushes: they stand still


def _run(seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    boxes = [(0, 5, 6, 0.1), (0, -5, 6, 0.1), (6, 0, 0.1, 5), (-6, 0, 0.1, 5), (0, 0, 0.5, 0.5)]
    with PhysicsWorld(boxes) as w:
        for i in range(8):
            w.add_robot(f"r{i}", TIAGO if i % 2 else RIDGEBACK, -4.5 + 1.3 * i, 2.5 * (-1) ** i, 0.3 * i)
        out = []
        for step in range(400):
            if step % 40 == 0:
                w.set_velocity_commands(rng.uniform(-1, 1, size=(8, 3)))
            w.step()
            out.append(w.pose_array())
        assert w.robot_robot_contacts + w.robot_wall_contacts > 0  # the run exercises contacts
        return np.array(out)


def test_determinism_bit_identical():
    a, b = _run(7), _run(7)
    assert np.array_equal(a, b)


def test_several_worlds_in_one_process_are_independent():
    with PhysicsWorld([]) as w1, PhysicsWorld([(1, 0, 0.1, 1)]) as w2:
        assert w1.client_id != w2.client_id
        w1.add_robot("r", TIAGO, 0, 0, 0)
        w2.add_robot("r", TIAGO, 0, 0, 0)
        for w in (w1, w2):
            w.set_velocity_command("r", 1.0, 0.0, 0.0)
        for _ in range(120):
            w1.step()
            w2.step()
        assert w1.pose("r")[0] == pytest.approx(2.0, abs=1e-6)
        assert w2.pose("r")[0] == pytest.approx(1 - 0.1 - 0.27, abs=0.01)


def test_velocity_commands_move_exactly_without_contacts():
    with PhysicsWorld([]) as w:
        w.add_robot("r", RIDGEBACK, 1.0, 2.0, 0.5)
        w.set_velocity_command("r", 0.3, -0.6, 0.9)
        for _ in range(60):
            w.step()
        x, y, yaw = w.pose("r")
        assert (x, y, yaw) == pytest.approx((1.3, 1.4, 1.4), abs=1e-6)
        assert w.velocity("r") == pytest.approx((0.3, -0.6, 0.9), abs=1e-6)
        assert w.time_s == pytest.approx(1.0)
        assert set(w.poses()) == {"r"}


def test_bad_inputs_raise_config_error():
    with pytest.raises(ConfigError, match=r"wall_boxes\[1\]"):
        PhysicsWorld([(0, 0, 1, 1), (0, 0, -1, 1)])
    with pytest.raises(ConfigError, match="wall_boxes"):
        PhysicsWorld([(0, 0, 1)])
    with pytest.raises(ConfigError, match="timestep_s"):
        PhysicsWorld([], timestep_s=0)
    with PhysicsWorld([]) as w:
        w.add_robot("r", TIAGO, 0, 0, 0)
        with pytest.raises(ConfigError, match="already exists"):
            w.add_robot("r", TIAGO, 1, 0, 0)
        with pytest.raises(ConfigError, match="unknown robot"):
            w.set_velocity_command("nobody", 0, 0, 0)
        with pytest.raises(ConfigError, match="finite"):
            w.set_velocity_command("r", math.nan, 0, 0)


def test_many_wall_boxes_load(tmp_path):
    boxes = [(i * 0.5, j * 0.5, 0.2, 0.2) for i in range(50) for j in range(40)]  # 2000 boxes
    with PhysicsWorld(boxes) as w:
        assert w.wall_box_count == 2000 and len(w.wall_body_ids) == 125
