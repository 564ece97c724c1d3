"""A snapshot's footprint, read as a value: the one place that knows its wire form.

`RobotSnapshot.footprint` stays a plain tuple on the wire, ("circle", radius_m, radius_m) or
("rect", length_m, width_m) (`Footprint.as_tuple`); the console reads it back as a
`sim.robots.footprint.Footprint` and asks it for radii and extents instead of branching on the kind.
"""

from __future__ import annotations

import functools

from sim.robots.footprint import Footprint, FootprintKind


@functools.lru_cache(maxsize=256)
def footprint_of(wire: tuple[str, float, float]) -> Footprint:
    """The `Footprint` a snapshot's footprint tuple stands for (the inverse of `Footprint.as_tuple`)."""
    kind, a, b = wire
    if FootprintKind(kind) is FootprintKind.CIRCLE:
        return Footprint.circle(2.0 * a)
    return Footprint.rect(a, b)
