"""Robot models: drive type, footprint, motion limits and lidar, read from ``resources/robots/*.yaml``.

A model is a frozen value; every bad field in its YAML raises ``fsm.config.errors.ConfigError`` naming the
file, the field and the problem. Units are in the names (``_m``, ``_mps``, ``_rad``, ``_hz``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from fsm.config.errors import ConfigError
from fsm.config.yaml_source import load_yaml
from resources.robots import ROBOTS_DIR
from sim.robots.footprint import Drive, Footprint, FootprintKind

DRIVES = tuple(d.value for d in Drive)
FOOTPRINT_KINDS = tuple(k.value for k in FootprintKind)


@dataclass(frozen=True)
class LidarSpec:
    """A planar scanning lidar."""

    model: str
    """Sensor name, e.g. "Hokuyo UST-10LX"."""
    fov_rad: float
    """Total field of view, centred on the robot's +x axis [rad]."""
    range_m: float
    """Maximum range; a ray that hits nothing reports this value [m]."""
    rate_hz: float
    """Scans per second of the real sensor [Hz]."""
    full_rays: int
    """Beams of the real sensor over ``fov_rad``."""
    rays: int
    """Beams actually cast in simulation (``full_rays`` for full fidelity, fewer for coarse scans)."""


@dataclass(frozen=True)
class RobotModel:
    """One robot type: drive, footprint, limits, lidar."""

    name: str
    drive: Drive
    """Differential (v along heading + yaw rate) or omnidirectional (any planar velocity)."""
    footprint: Footprint
    max_speed_mps: float
    max_accel_mps2: float
    max_decel_mps2: float
    max_yaw_rate_radps: float
    max_yaw_accel_radps2: float
    height_m: float
    mass_kg: float
    lidar: LidarSpec
    lidar_offset_x_m: float
    """Lidar position ahead of the robot centre along its x axis [m]."""

    @property
    def radius_m(self) -> float:
        """Circle radius; for a rect, half its diagonal (= ``bounding_radius_m``) [m]."""
        return self.footprint.radius_m

    @property
    def length_m(self) -> float:
        """Extent along the robot's x axis; a circle's diameter [m]."""
        return self.footprint.length_m

    @property
    def width_m(self) -> float:
        """Extent along the robot's y axis; a circle's diameter [m]."""
        return self.footprint.width_m

    @property
    def bounding_radius_m(self) -> float:
        """Circumscribed radius of the footprint: the inflation radius for planning [m]."""
        return self.footprint.bounding_radius_m

    @property
    def inscribed_radius_m(self) -> float:
        """Largest circle inside the footprint [m]."""
        return self.footprint.inscribed_radius_m

    def with_lidar_rays(self, n: int) -> RobotModel:
        """The same model casting ``n`` rays per scan over the same field of view."""
        if isinstance(n, bool) or not isinstance(n, int) or n < 1:
            raise ConfigError(f"must be a positive integer, got {n!r}", field="lidar.rays")
        return replace(self, lidar=replace(self.lidar, rays=n))


def bundled_model_names() -> list[str]:
    """Names of the robot models shipped in ``resources/robots`` (sorted)."""
    return sorted(p.stem for p in ROBOTS_DIR.glob("*.yaml"))


def load_robot_model(name_or_path: str | Path) -> RobotModel:
    """A bundled model by name (``"tiago_base"``) or a model YAML file by path."""
    text = str(name_or_path)
    if text in bundled_model_names():
        path = ROBOTS_DIR / f"{text}.yaml"
    else:
        path = Path(text)
        if not path.is_file():
            raise ConfigError(
                f"no such robot model file or bundled model (bundled: {', '.join(bundled_model_names())})",
                file=text)
    data = load_yaml(path)  # bounded like every input: size, aliases, depth (fsm.config.limits)
    return robot_model_from_dict(data, source=str(path))


# --------------------------------------------------------------------------------------- parsing

_TOP_KEYS = {"name", "drive", "footprint", "limits", "height_m", "mass_kg", "lidar"}
_LIMIT_KEYS = ("max_speed_mps", "max_accel_mps2", "max_decel_mps2", "max_yaw_rate_radps",
               "max_yaw_accel_radps2")
_LIDAR_KEYS = {"model", "fov_deg", "range_m", "rate_hz", "full_rays", "rays", "offset_x_m"}


class _Reader:
    def __init__(self, source: str) -> None:
        self.source = source

    def fail(self, field: str | None, problem: str) -> ConfigError:
        return ConfigError(problem, file=self.source, field=field)

    def mapping(self, value: Any, field: str | None, allowed: set[str], required: set[str]) -> dict[str, Any]:
        if not isinstance(value, dict):
            raise self.fail(field, f"must be a mapping, got {type(value).__name__}")
        prefix = f"{field}." if field else ""
        for key in value:
            if key not in allowed:
                raise self.fail(f"{prefix}{key}", f"unknown key (allowed: {', '.join(sorted(allowed))})")
        for key in sorted(required):
            if key not in value:
                raise self.fail(f"{prefix}{key}", "missing")
        return value

    def number(self, value: Any, field: str, *, positive: bool = True, minimum: float | None = None,
               maximum: float | None = None) -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise self.fail(field, f"must be a finite number, got {value!r}")
        number = float(value)
        if positive and number <= 0:
            raise self.fail(field, f"must be > 0, got {number:g}")
        if minimum is not None and number < minimum:
            raise self.fail(field, f"must be >= {minimum:g}, got {number:g}")
        if maximum is not None and number > maximum:
            raise self.fail(field, f"must be <= {maximum:g}, got {number:g}")
        return number

    def integer(self, value: Any, field: str) -> int:
        if isinstance(value, bool) or not isinstance(value, int) or value < 1:
            raise self.fail(field, f"must be a positive integer, got {value!r}")
        return value

    def text(self, value: Any, field: str) -> str:
        if not isinstance(value, str) or not value.strip():
            raise self.fail(field, f"must be a non-empty string, got {value!r}")
        return value.strip()


def robot_model_from_dict(data: Any, source: str = "<robot model>") -> RobotModel:
    """Validate a parsed robot-model mapping (the YAML layout of ``resources/robots``)."""
    r = _Reader(source)
    top = r.mapping(data, None, _TOP_KEYS, _TOP_KEYS)
    name = r.text(top["name"], "name")
    drive = top["drive"]
    if drive not in DRIVES:
        raise r.fail("drive", f"must be one of {', '.join(DRIVES)}, got {drive!r}")

    fp = top["footprint"]
    if not isinstance(fp, dict):
        raise r.fail("footprint", "must be a mapping")
    kind = fp.get("kind")
    if kind == FootprintKind.CIRCLE:
        r.mapping(fp, "footprint", {"kind", "diameter_m"}, {"kind", "diameter_m"})
        footprint = Footprint.circle(r.number(fp["diameter_m"], "footprint.diameter_m"))
    elif kind == FootprintKind.RECT:
        r.mapping(fp, "footprint", {"kind", "length_m", "width_m"}, {"kind", "length_m", "width_m"})
        footprint = Footprint.rect(r.number(fp["length_m"], "footprint.length_m"),
                                   r.number(fp["width_m"], "footprint.width_m"))
    else:
        raise r.fail("footprint.kind", f"must be one of {', '.join(FOOTPRINT_KINDS)}, got {kind!r}")

    lim = r.mapping(top["limits"], "limits", set(_LIMIT_KEYS), set(_LIMIT_KEYS))
    limits = {k: r.number(lim[k], f"limits.{k}") for k in _LIMIT_KEYS}

    li = r.mapping(top["lidar"], "lidar", _LIDAR_KEYS, _LIDAR_KEYS - {"rays"})
    fov_deg = r.number(li["fov_deg"], "lidar.fov_deg", maximum=360.0)
    full_rays = r.integer(li["full_rays"], "lidar.full_rays")
    rays = r.integer(li.get("rays", full_rays), "lidar.rays")
    lidar = LidarSpec(
        model=r.text(li["model"], "lidar.model"),
        fov_rad=math.radians(fov_deg),
        range_m=r.number(li["range_m"], "lidar.range_m"),
        rate_hz=r.number(li["rate_hz"], "lidar.rate_hz"),
        full_rays=full_rays,
        rays=rays,
    )
    offset = r.number(li["offset_x_m"], "lidar.offset_x_m", positive=False)
    if abs(offset) >= footprint.front_m:
        raise r.fail("lidar.offset_x_m", f"must lie inside the footprint (|x| < {footprint.front_m:g}), got {offset:g}")

    return RobotModel(
        name=name, drive=Drive(drive), footprint=footprint,
        height_m=r.number(top["height_m"], "height_m"), mass_kg=r.number(top["mass_kg"], "mass_kg"),
        lidar=lidar, lidar_offset_x_m=offset, **limits)
