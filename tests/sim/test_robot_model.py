"""Robot models: bundled values from the paper's robots, and one-line errors for bad YAML."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from fsm.config.errors import ConfigError
from sim.robots.robot_model import bundled_model_names, load_robot_model

GOOD = """\
name: test_bot
drive: differential
footprint: {kind: circle, diameter_m: 0.5}
limits: {max_speed_mps: 1.0, max_accel_mps2: 0.5, max_decel_mps2: 1.0, max_yaw_rate_radps: 1.0,
         max_yaw_accel_radps2: 2.0}
height_m: 0.3
mass_kg: 30
lidar: {model: X, fov_deg: 180, range_m: 5, rate_hz: 10, full_rays: 181, offset_x_m: 0.1}
"""


def test_bundled_names():
    assert {"tiago_base", "ridgeback"} <= set(bundled_model_names())


def test_tiago_base_values():
    m = load_robot_model("tiago_base")
    assert (m.drive, m.footprint.kind) == ("differential", "circle")
    assert m.radius_m == pytest.approx(0.27) and m.length_m == m.width_m == pytest.approx(0.54)
    assert m.bounding_radius_m == pytest.approx(0.27)
    assert m.max_speed_mps == pytest.approx(1.0)
    assert m.lidar.model == "Hokuyo URG-04LX-UG01"
    assert math.degrees(m.lidar.fov_rad) == pytest.approx(240)
    assert (m.lidar.range_m, m.lidar.rate_hz, m.lidar.full_rays, m.lidar.rays) == (5.6, 10.0, 683, 683)


def test_ridgeback_values():
    m = load_robot_model("ridgeback")
    assert (m.drive, m.footprint.kind) == ("omnidirectional", "rect")
    assert (m.length_m, m.width_m) == (pytest.approx(0.96), pytest.approx(0.79))
    assert m.bounding_radius_m == pytest.approx(0.5 * math.hypot(0.96, 0.79))
    assert m.max_speed_mps == pytest.approx(1.1)
    assert m.lidar.model == "Hokuyo UST-10LX"
    assert math.degrees(m.lidar.fov_rad) == pytest.approx(270)
    assert (m.lidar.range_m, m.lidar.rate_hz, m.lidar.full_rays) == (10.0, 40.0, 1081)


def test_with_lidar_rays_and_frozen():
    m = load_robot_model("ridgeback")
    coarse = m.with_lidar_rays(271)
    assert coarse.lidar.rays == 271 and coarse.lidar.full_rays == 1081 and m.lidar.rays == 1081
    with pytest.raises(AttributeError):
        m.max_speed_mps = 3.0  # type: ignore[misc]
    with pytest.raises(ConfigError):
        m.with_lidar_rays(0)


def test_load_by_path(tmp_path: Path):
    p = tmp_path / "bot.yaml"
    p.write_text(GOOD)
    m = load_robot_model(p)
    assert m.name == "test_bot" and m.lidar.rays == 181


@pytest.mark.parametrize("old, new, field", [
    ("mass_kg: 30", "mass_kg: 30\ncolour: red", "colour"),
    ("drive: differential", "drive: tracked", "drive"),
    ("diameter_m: 0.5", "diameter_m: -0.5", "footprint.diameter_m"),
    ("kind: circle, diameter_m: 0.5", "kind: rect, length_m: 1", "footprint.width_m"),
    ("max_speed_mps: 1.0", "max_speed_mps: fast", "limits.max_speed_mps"),
    ("max_speed_mps: 1.0, ", "", "limits.max_speed_mps"),
    ("full_rays: 181", "full_rays: 18.5", "lidar.full_rays"),
    ("fov_deg: 180", "fov_deg: 400", "lidar.fov_deg"),
    ("offset_x_m: 0.1", "offset_x_m: 0.4", "lidar.offset_x_m"),
    ("offset_x_m: 0.1", "offset_x_m: 0.1, spin: 3", "lidar.spin"),
])
def test_bad_values_are_one_line_config_errors(tmp_path: Path, old: str, new: str, field: str):
    p = tmp_path / "bot.yaml"
    assert old in GOOD
    p.write_text(GOOD.replace(old, new))
    with pytest.raises(ConfigError) as info:
        load_robot_model(p)
    msg = str(info.value)
    assert "\n" not in msg and str(p) in msg and field in msg
    assert info.value.field == field


def test_unknown_name_and_bad_yaml(tmp_path: Path):
    with pytest.raises(ConfigError, match="bundled"):
        load_robot_model("no_such_robot")
    p = tmp_path / "broken.yaml"
    p.write_text("name: [unclosed\n")
    with pytest.raises(ConfigError) as info:
        load_robot_model(p)
    assert "\n" not in str(info.value) and str(p) in str(info.value)
    p.write_text("- just a list\n")
    with pytest.raises(ConfigError, match="mapping"):
        load_robot_model(p)
