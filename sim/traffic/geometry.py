"""Plane geometry the traffic stage needs about paths and robot discs (numpy, metres)."""

from __future__ import annotations

import math
from collections.abc import Iterable

import numpy as np

Rows = list[list[float]]  # robot poses by physics row: x [m], y [m], yaw [rad]


def distance_to_polyline(x: float, y: float, pts: np.ndarray) -> float:
    """Distance from (x, y) to the polyline `pts` (M, 2) [m]; inf for an empty one."""
    return float(distances_to_polyline(np.array([x]), np.array([y]), pts)[0])


def distances_to_polyline(xs: np.ndarray, ys: np.ndarray, pts: np.ndarray) -> np.ndarray:
    """`distance_to_polyline` for many points at once: (P,) distances [m] (inf for an empty polyline)."""
    xs, ys = np.asarray(xs, dtype=float), np.asarray(ys, dtype=float)
    d: np.ndarray
    if len(pts) == 0:
        d = np.full(xs.shape, math.inf)
        return d
    if len(pts) == 1:
        d = np.asarray(np.hypot(xs - pts[0][0], ys - pts[0][1]))
        return d
    a, b = pts[:-1], pts[1:]
    ab = b - a
    l2 = np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-18)
    px, py = xs[:, None], ys[:, None]
    t = np.clip(((px - a[:, 0]) * ab[:, 0] + (py - a[:, 1]) * ab[:, 1]) / l2, 0.0, 1.0)
    d = np.asarray(np.hypot(a[:, 0] + t * ab[:, 0] - px, a[:, 1] + t * ab[:, 1] - py).min(axis=1))
    return d


def unit(dx: float, dy: float) -> tuple[float, float] | None:
    """(dx, dy) scaled to length 1; None for a (near) zero vector."""
    n = math.hypot(dx, dy)
    return None if n < 1e-6 else (dx / n, dy / n)


def disc_clear_of(x: float, y: float, radius_m: float, others: Iterable[tuple[float, float, float]]) -> bool:
    """Whether a disc of `radius_m` at (x, y) stays off every (x, y, radius) disc in `others`."""
    return all(math.hypot(ox - x, oy - y) >= radius_m + r for ox, oy, r in others)


def direction_ahead(path_xy: np.ndarray, x: float, y: float, reach_m: float) -> tuple[float, float] | None:
    """The unit direction from (x, y) to the point `reach_m` along `path_xy` (M, 2), or to its end
    if shorter; None for an empty path or one that ends where it starts."""
    if len(path_xy) == 0:
        return None
    seg = np.hypot(*np.diff(path_xy, axis=0).T) if len(path_xy) > 1 else np.zeros(0)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    t = min(reach_m, float(s[-1]))
    px, py = float(np.interp(t, s, path_xy[:, 0])), float(np.interp(t, s, path_xy[:, 1]))
    return unit(px - x, py - y)
