"""Two robots jammed against each other: one straight step that takes one away from the other.

Two Ridgebacks side by side in a corridor, each inside the other's turning circle, may neither
turn nor claim the floor their ways out sweep (hospital soak 5150 #50: an idle one making way for
a p8 and the p8 asked to make it room stood so for 450 s). Neither needs a refuge: a short straight
move, away from the other, parts their turning circles, and then both can go their ways. An
omnidirectional robot strafes the step at its heading; a differential one (round) turns first,
which a round robot may do anywhere; a rectangular differential one steps only along its heading.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from scipy import ndimage

from sim.maps.occupancy_grid import OccupancyGrid
from sim.motion.sim_robot import SimRobot
from sim.robots.footprint import Drive, Footprint
from sim.traffic.refuge import StrafingRect

STEP_LENGTHS_M = (0.3, 0.5, 0.8, 1.1)  # the straight steps tried, shortest first [m]
STEP_DIRECTIONS = 16  # headings tried, evenly round the circle
STEP_MIN_GAIN_M = 0.1  # a step must take the robot at least this much farther from the other [m]
STEP_GAP_M = 0.1  # ... keep its outline this far off the other's all along (or as far as at its start, if
# nearer), and its bounding
# circle this far off any third robot's (the claims keep it off those as it drives) [m]
STEP_CLEAR_M = 0.15  # the pair counts as parted this much beyond their turning circles [m]


def step_apart_route(grid: OccupancyGrid, rb: SimRobot, pose_b: Sequence[float], ra: SimRobot,
                     pose_a: Sequence[float], others: Sequence[tuple[float, float, float]]) -> np.ndarray | None:
    """(2, 2) a straight step for `rb` away from `ra`, which stands: the shortest that parts their
    turning circles, else the one that takes it farthest; None where no step fits (`others`:
    third robots as (x, y, bounding radius)). The step may pass closer beside `ra` than the claim
    grid can tell apart, so its outline's gap to `ra`'s is checked exactly, all along it."""
    bx, by, yaw = float(pose_b[0]), float(pose_b[1]), float(pose_b[2])
    ax, ay, ayaw = float(pose_a[0]), float(pose_a[1]), float(pose_a[2])
    fp, fa = rb.nav.footprint, ra.nav.footprint
    radius = fp.bounding_radius_m
    parted_m = radius + fa.bounding_radius_m + STEP_CLEAR_M
    d0 = math.hypot(bx - ax, by - ay)
    if not fp.is_circle and rb.nav.model.drive is not Drive.OMNIDIRECTIONAL:
        headings = [yaw, yaw + math.pi]  # a rectangle that cannot strafe steps along its heading
    else:
        headings = [2.0 * math.pi * k / STEP_DIRECTIONS for k in range(STEP_DIRECTIONS)]
    mine = _outline(fp, yaw)
    theirs = _outline(fa, ayaw) + np.array([ax, ay])
    # pairs already closer than STEP_GAP_M (claims let robots stand closer than their margins) may
    # step if the gap never shrinks: at least as wide all along as where the step starts
    need_m = min(STEP_GAP_M, _gap_along_m(fp, yaw, mine, fa, (ax, ay, ayaw), theirs, (bx, by), (bx, by)))
    # and one that stands closer to a wall than its margin (turned at a corridor's side) may step
    # if it never comes closer (hospital soak 20261224 #68: an idle Ridgeback turned 43 degrees
    # beside the wall had no step at all, and the p1 beside it stood 280 s)
    # (to sub-cell precision, so that "never nearer" cannot hide a few centimetres within a cell)
    at_start_m = _wall_gap_along_m(grid, fp, mine, bx, by, bx, by)
    if at_start_m <= 0.0:
        return None  # on a wall's cell, or off the map: nothing to judge a step by
    margin_m = _wall_margin_m(grid, fp)
    tight = at_start_m < margin_m
    fine_start_m = _wall_gap_fine_m(grid, fp, yaw, bx, by, bx, by) if tight else 0.0
    best: tuple[float, float, float] | None = None  # (-distance after, x, y) of the farthest step
    for length in STEP_LENGTHS_M:
        for h in headings:
            x, y = bx + length * math.cos(h), by + length * math.sin(h)
            d = math.hypot(x - ax, y - ay)
            if d < d0 + STEP_MIN_GAIN_M:
                continue
            cells_m = _wall_gap_along_m(grid, fp, mine, bx, by, x, y)
            if (cells_m <= 0.0 or _wall_gap_fine_m(grid, fp, yaw, bx, by, x, y) < fine_start_m - 1e-3) if tight \
                    else cells_m < margin_m - 1e-9:
                continue
            if any(math.hypot(x - ox, y - oy) < radius + orr + STEP_GAP_M and
                   math.hypot(x - ox, y - oy) < math.hypot(bx - ox, by - oy) for ox, oy, orr in others):
                continue  # towards a third robot it is already near
            if _gap_along_m(fp, yaw, mine, fa, (ax, ay, ayaw), theirs, (bx, by), (x, y)) < need_m - 1e-9:
                continue
            if d >= parted_m:
                return np.array([[bx, by], [x, y]])
            if best is None or -d < best[0]:
                best = (-d, x, y)
    return None if best is None else np.array([[bx, by], [best[1], best[2]]])


def _outline(fp: Footprint, yaw_rad: float) -> np.ndarray:
    """(P, 2) points round the footprint's outline relative to its centre, world frame [m]."""
    if fp.is_circle:
        a = np.linspace(0.0, 2.0 * math.pi, 24, endpoint=False)
        return np.column_stack([fp.radius_m * np.cos(a), fp.radius_m * np.sin(a)])
    return StrafingRect(fp.length_m, fp.width_m, yaw_rad).outline()


def _gap_along_m(fp: Footprint, yaw_rad: float, mine: np.ndarray, fa: Footprint, pose_a: tuple[float, float, float],
                 theirs: np.ndarray, start: tuple[float, float], end: tuple[float, float]) -> float:
    """The smallest gap between the two outlines while one moves from `start` to `end` [m]."""
    n = max(2, int(math.hypot(end[0] - start[0], end[1] - start[1]) / 0.05) + 1)
    gap = math.inf
    for f in np.linspace(0.0, 1.0, n).tolist():
        cx, cy = start[0] + f * (end[0] - start[0]), start[1] + f * (end[1] - start[1])
        for px, py in (mine + np.array([cx, cy])).tolist():
            gap = min(gap, fa.gap_to_m(*pose_a, px, py))
        for px, py in theirs.tolist():
            gap = min(gap, fp.gap_to_m(cx, cy, yaw_rad, px, py))
    return gap


def _wall_margin_m(grid: OccupancyGrid, fp: Footprint) -> float:
    """The wall gap a step keeps where the robot starts clear of it (as `StrafingRect.free` and
    the grid's inflation measure it: outline, or disc rim, to blocked cell centres) [m]."""
    margin = 0.0 if fp.is_circle else StrafingRect.margin_m
    return margin + 0.5 * grid.resolution_m


def _swept_points(fp: Footprint, outline: np.ndarray, x0: float, y0: float, x1: float, y1: float,
                  spacing_m: float) -> np.ndarray:
    """(P, 2) the footprint's outline points (a circle's centre), keeping its heading, every
    `spacing_m` along the straight line from (x0, y0) to (x1, y1), ends included [m]."""
    n = max(2, int(math.hypot(x1 - x0, y1 - y0) / spacing_m) + 1)
    f = np.linspace(0.0, 1.0, n)[:, None]
    centres = np.column_stack([x0 + f[:, 0] * (x1 - x0), y0 + f[:, 0] * (y1 - y0)])
    return centres if fp.is_circle else (centres[:, None, :] + outline[None, :, :]).reshape(-1, 2)


def _wall_gap_along_m(grid: OccupancyGrid, fp: Footprint, outline: np.ndarray, x0: float, y0: float,
                      x1: float, y1: float) -> float:
    """The smallest gap between the footprint, keeping its heading, and the walls' cell centres
    along the straight line from (x0, y0) to (x1, y1), ends included; -inf off the map [m]."""
    pts = _swept_points(fp, outline, x0, y0, x1, y1, 0.05)
    ix, iy = grid.world_to_cell_many(pts[:, 0], pts[:, 1])
    if not grid.in_bounds_many(ix, iy).all():
        return -math.inf
    gap = float(grid.distance_to_obstacle_m()[iy, ix].min())
    return gap - fp.radius_m if fp.is_circle else gap


def _wall_gap_fine_m(grid: OccupancyGrid, fp: Footprint, yaw_rad: float, x0: float, y0: float,
                     x1: float, y1: float) -> float:
    """`_wall_gap_along_m` to sub-cell precision: the distance map interpolated between cell
    centres, at outline points 2 cm apart every 2 cm along (call it where that is in bounds) [m]."""
    outline = np.zeros((1, 2)) if fp.is_circle else StrafingRect(fp.length_m, fp.width_m, yaw_rad).outline(0.02)
    pts = _swept_points(fp, outline, x0, y0, x1, y1, 0.02)
    res = grid.resolution_m
    coords = np.vstack([(pts[:, 1] - grid.origin_y_m) / res - 0.5, (pts[:, 0] - grid.origin_x_m) / res - 0.5])
    gap = float(ndimage.map_coordinates(grid.distance_to_obstacle_m(), coords, order=1, mode="nearest").min())
    return gap - fp.radius_m if fp.is_circle else gap

