"""Where a point moving in a straight line first meets an axis-aligned box: the one test behind
every "how far may this footprint drive before it touches that" of the local checks."""

from __future__ import annotations

import numpy as np


def ray_box_entry_m(px: np.ndarray, py: np.ndarray, dx: np.ndarray | float, dy: np.ndarray | float,
                    half_x_m: np.ndarray | float, half_y_m: np.ndarray | float) -> np.ndarray:
    """Distance [m] along the unit direction (dx, dy) from points (px, py), given relative to a
    box's centre in its axes, to where they enter the box of half sizes (half_x_m, half_y_m);
    inf where they never do or are inside already (slab by slab)."""
    still_x, still_y = np.abs(dx) < 1e-9, np.abs(dy) < 1e-9
    with np.errstate(divide="ignore", invalid="ignore"):
        tx1, tx2 = (-half_x_m - px) / dx, (half_x_m - px) / dx
        ty1, ty2 = (-half_y_m - py) / dy, (half_y_m - py) / dy
    inside_x = np.abs(px) <= half_x_m
    inside_y = np.abs(py) <= half_y_m
    enter = np.maximum(np.where(still_x, np.where(inside_x, -np.inf, np.inf), np.minimum(tx1, tx2)),
                       np.where(still_y, np.where(inside_y, -np.inf, np.inf), np.minimum(ty1, ty2)))
    leave = np.minimum(np.where(still_x, np.inf, np.maximum(tx1, tx2)),
                       np.where(still_y, np.inf, np.maximum(ty1, ty2)))
    return np.where((enter >= 0.0) & (enter <= leave), enter, np.inf)
