"""A robot's footprint as a value: a circle or a rectangle centred on the robot, length along +x."""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass


class FootprintKind(enum.StrEnum):
    CIRCLE = "circle"
    RECT = "rect"


class Drive(enum.StrEnum):
    DIFFERENTIAL = "differential"  # speed along the heading plus a yaw rate
    OMNIDIRECTIONAL = "omnidirectional"  # any planar velocity


@dataclass(frozen=True)
class Footprint:
    """The robot's outline in its own frame; a circle has length = width = its diameter."""

    kind: FootprintKind
    length_m: float
    width_m: float

    @classmethod
    def circle(cls, diameter_m: float) -> Footprint:
        return cls(FootprintKind.CIRCLE, diameter_m, diameter_m)

    @classmethod
    def rect(cls, length_m: float, width_m: float) -> Footprint:
        return cls(FootprintKind.RECT, length_m, width_m)

    @property
    def is_circle(self) -> bool:
        return self.kind is FootprintKind.CIRCLE

    @property
    def radius_m(self) -> float:
        """A circle's radius; a rectangle's half diagonal [m]."""
        return 0.5 * self.length_m if self.is_circle else self.bounding_radius_m

    @property
    def bounding_radius_m(self) -> float:
        """Circumscribed radius [m]."""
        return 0.5 * self.length_m if self.is_circle else 0.5 * math.hypot(self.length_m, self.width_m)

    @property
    def inscribed_radius_m(self) -> float:
        """Largest circle inside the footprint [m]."""
        return 0.5 * min(self.length_m, self.width_m)

    @property
    def half_width_m(self) -> float:
        """Half the extent across the robot's x axis [m]."""
        return 0.5 * self.width_m

    @property
    def front_m(self) -> float:
        """Extent ahead of the centre along the robot's x axis [m]."""
        return 0.5 * self.length_m

    def extent(self, direction_rad: float) -> tuple[float, float]:
        """(half width across, extent ahead) for motion at `direction_rad` in the robot frame [m]."""
        if self.is_circle:
            r = 0.5 * self.length_m
            return r, r
        c, s = abs(math.cos(direction_rad)), abs(math.sin(direction_rad))
        hl, hw = 0.5 * self.length_m, 0.5 * self.width_m
        return s * hl + c * hw, c * hl + s * hw

    def gap_to_m(self, x_m: float, y_m: float, yaw_rad: float, px_m: float, py_m: float) -> float:
        """Distance [m] from the point (px, py) to the footprint standing at (x, y, yaw); 0 inside."""
        dx, dy = px_m - x_m, py_m - y_m
        if self.is_circle:
            return max(0.0, math.hypot(dx, dy) - self.radius_m)
        c, s = math.cos(yaw_rad), math.sin(yaw_rad)
        lx, ly = abs(c * dx + s * dy), abs(-s * dx + c * dy)
        return math.hypot(max(0.0, lx - 0.5 * self.length_m), max(0.0, ly - 0.5 * self.width_m))

    def cover_circles(self, x_m: float, y_m: float, yaw_rad: float) -> list[tuple[float, float, float]]:
        """Circles (x, y, radius) [m] that together cover the footprint standing at (x, y, yaw):
        one for a circle; for a rectangle, one per width-sized stretch of its length, along its
        axis (a rectangle beside a corridor then leaves the corridor as wide as it really does,
        where its circumscribed circle would close it)."""
        if self.is_circle:
            return [(x_m, y_m, self.radius_m)]
        long_m, short_m, axis = ((self.length_m, self.width_m, yaw_rad) if self.length_m >= self.width_m
                                 else (self.width_m, self.length_m, yaw_rad + 0.5 * math.pi))
        n = max(1, math.ceil(long_m / short_m - 1e-9))
        step = long_m / n
        r = math.hypot(0.5 * step, 0.5 * short_m)
        c, s = math.cos(axis), math.sin(axis)
        offsets = [(k + 0.5) * step - 0.5 * long_m for k in range(n)]
        return [(x_m + o * c, y_m + o * s, r) for o in offsets]

    def as_tuple(self) -> tuple[str, float, float]:
        """("circle", radius, radius) or ("rect", length, width): the snapshot's wire form."""
        if self.is_circle:
            return (self.kind.value, self.radius_m, self.radius_m)
        return (self.kind.value, self.length_m, self.width_m)
