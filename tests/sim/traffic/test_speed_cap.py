"""The speed a claim allows: a robot can stop with all of its body inside the floor it claimed."""

from __future__ import annotations

import math

import pytest

from sim.engine.engine import Engine
from sim.motion.navigation import Velocity
from sim.traffic.robot_claims import BRAKING_FRACTION, STOP_GAP_M, speed_cap_mps
from sim.world.scenario import load_scenario
from tests.sim.scenario_factory import robot, write_scenario


@pytest.fixture(scope="module")
def engine(tmp_path_factory):
    robots = [robot("rb", "ridgeback", 14.0, 19.25, 0.0), robot("ti", "tiago_base", 20.0, 19.25, 0.0)]
    e = Engine(load_scenario(write_scenario(tmp_path_factory.mktemp("caps"), "caps", robots, [])))
    yield e
    e.physics.close()


@pytest.mark.parametrize("direction_rad", [0.0, math.pi / 4, -math.pi / 6])
@pytest.mark.parametrize("free_m", [0.3, 0.6, 1.5])
def test_a_rectangle_stops_with_its_front_inside_its_last_claimed_disc(engine, direction_rad, free_m):
    """From hospital soak 5150 #98: a claim is discs along the path as wide as the robot is across
    its motion, so it ends that far past the last sample the robot may reach; a Ridgeback is longer
    than that, and two braking head-on at the ends of their claims touched fronts. Capped, its
    front at rest stays within the claim, driving straight or strafing."""
    r = engine.traffic.robots["rb"]
    r.nav.velocity = Velocity(0.5 * math.cos(direction_rad), 0.5 * math.sin(direction_rad), 0.0)
    pose = (14.0, 19.25, 0.0)
    v = speed_cap_mps(r, free_m, pose)
    stop_m = v * v / (2.0 * BRAKING_FRACTION * r.nav.model.max_decel_mps2)
    across, ahead = r.nav.footprint.extent(direction_rad)
    disc_m = max(r.nav.footprint.half_width_m, across)
    assert stop_m + ahead <= free_m + disc_m - STOP_GAP_M + 1e-9
    assert v > 0.0


def test_a_round_robot_may_use_its_whole_claim(engine):
    r = engine.traffic.robots["ti"]
    decel = r.nav.model.max_decel_mps2
    assert speed_cap_mps(r, 1.0, (20.0, 19.25, 0.0)) == pytest.approx(math.sqrt(2 * BRAKING_FRACTION * decel * 0.95))
