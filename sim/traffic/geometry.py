"""Plane geometry the traffic stage needs about paths and robot discs (numpy, metres)."""

from __future__ import annotations

import math
from collections.abc import Iterable

import numpy as np

Rows = list[list[float]]  # robot poses by physics row: x [m], y [m], yaw [rad]


def distance_to_polyline(x: float, y: float, pts: np.ndarray) -> float:
    """Distance from (x, y) to the polyline `pts` (M, 2) [m]; inf for an empty one."""
    if len(pts) == 0:
        return math.inf
    if len(pts) == 1:
        return math.hypot(x - pts[0][0], y - pts[0][1])
    a, b = pts[:-1], pts[1:]
    ab = b - a
    l2 = np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-18)
    t = np.clip(((x - a[:, 0]) * ab[:, 0] + (y - a[:, 1]) * ab[:, 1]) / l2, 0.0, 1.0)
    return float(np.hypot(a[:, 0] + t * ab[:, 0] - x, a[:, 1] + t * ab[:, 1] - y).min())


def disc_clear_of(x: float, y: float, radius_m: float, others: Iterable[tuple[float, float, float]]) -> bool:
    """Whether a disc of `radius_m` at (x, y) stays off every (x, y, radius) disc in `others`."""
    return all(math.hypot(ox - x, oy - y) >= radius_m + r for ox, oy, r in others)
