"""Pulling over: giving way beside the other robot's corridor, where no refuge out of it exists.

A 2.5 m hospital corridor has no spot a Ridgeback can stand in that keeps a passing Ridgeback's
whole planned corridor free (`sim.traffic.refuge` looks for those first), yet two of them pass
each other there with room to spare when each keeps to a side. So a robot with no refuge pulls
over: it stays where it is, or moves to a spot near by, such that the robot it gives way to can
plan a path past it that is not much longer (its footprint as circles that really cover it, not
its circumscribed disc; `Footprint.cover_circles`). That robot then drives the path round it.
Ours, in the spirit of lane discipline: the paper leaves passing to move_base.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from sim.maps.occupancy_grid import OccupancyGrid
from sim.motion.sim_robot import SimRobot
from sim.traffic.claims import CLAIM_MARGIN_M
from sim.traffic.geometry import Rows, distances_to_polyline
from sim.traffic.refuge import StrafingRect, spot_candidates, straight_free
from sim.traffic.way_out import KEEPOUT_QUANTUM_M, corridor_keepout, may_strafe

PULL_OVER_REACH_M = 1.5  # spots up to this far from where the robot stands [m]
PULL_OVER_TRIES = 6  # ... at most this many, each a planner search for the other robot
PULL_OVER_DETOUR_M = 3.0  # the other's path past it may be this much longer than its path now [m]

Circle = tuple[float, float, float]


@dataclass(frozen=True)
class PullOver:
    """Where the robot pulls over, and the other robot's path past it."""

    route: np.ndarray | None  # (2, 2) the robot's straight move [m]; None: it stays where it is
    circles: list[Circle]  # its footprint at the spot, grown for the other's planner [m]
    path_past: np.ndarray  # (N, 2) the other robot's path past it [m]


def pass_by_circles(ra: SimRobot, rb: SimRobot, x_m: float, y_m: float, yaw_rad: float) -> list[Circle]:
    """`rb`'s footprint at (x, y, yaw) as circles for `ra`'s planner: grown so that `ra`'s body,
    driving along a path that keeps its planning disc off them, stays as far from `rb` as their
    claims need (each claim's margin, and one claim cell). `ra`'s claim is as wide as its
    footprint across its motion, its length where it moves sideways (a jog in its path)."""
    fa = ra.nav.footprint
    across = max(fa.half_width_m, fa.front_m)
    grow = across + 2.0 * CLAIM_MARGIN_M + KEEPOUT_QUANTUM_M - ra.nav.planner.robot_radius_m
    return [(cx, cy, r + max(0.0, grow)) for cx, cy, r in rb.nav.footprint.cover_circles(x_m, y_m, yaw_rad)]


def pull_over(grid: OccupancyGrid, rb: SimRobot, ra: SimRobot, robots: Sequence[SimRobot], rows: Rows,
              failed: Sequence[tuple[float, float]]) -> PullOver | None:
    """Where `rb` can stand so that `ra` drives past it to its goal: where it stands, else a spot
    within PULL_OVER_REACH_M it reaches in a straight line, those farthest to the side of `ra`'s
    path first; None when there is none."""
    goal = ra.nav.goal_xy
    if goal is None:
        return None
    pa, pb = rows[ra.index], rows[rb.index]
    reach_a = ra.nav.planner.robot_radius_m
    remaining = ra.nav.remaining_m((pa[0], pa[1], pa[2]))
    radius = rb.nav.planner.robot_radius_m + 0.5 * rb.nav.planner.margin_m
    others = [(rows[o.index][0], rows[o.index][1], o.nav.footprint.bounding_radius_m)
              for o in robots if o.name not in (ra.name, rb.name)]
    avoid = (pa[0], pa[1], ra.nav.footprint.bounding_radius_m + 2.0 * CLAIM_MARGIN_M + KEEPOUT_QUANTUM_M)
    near = [c for c in spot_candidates(grid, pb[0], pb[1], radius, (), others, failed) if c[0] <= PULL_OVER_REACH_M]
    if near:  # the spots farthest to the side of the other's path first (the kerb), nearest on a tie
        ahead = corridor_keepout(ra, rb, rows).path_xy
        side = distances_to_polyline(np.array([c[1] for c in near]), np.array([c[2] for c in near]), ahead)
        near = [near[i] for i in np.lexsort((np.array([c[0] for c in near]), -np.round(side, 1)))]
    spots = [(0.0, pb[0], pb[1]), *near]
    tries = 0
    for ring, x, y in spots:
        route = None if ring == 0.0 else np.array([[pb[0], pb[1]], [x, y]])
        if route is not None and not straight_free(grid, pb[0], pb[1], x, y, radius, avoid):
            continue
        yaw = _yaw_at_spot(grid, rb, pb, route)
        if yaw is None:
            continue
        circles = pass_by_circles(ra, rb, x, y, yaw)
        if any(math.hypot(cx - goal[0], cy - goal[1]) < cr + reach_a for cx, cy, cr in circles):
            continue  # it would stand on the other's goal
        tries += 1
        if tries > PULL_OVER_TRIES:
            break
        # The planner ignores a circle that holds its start: one `ra` stands in (they are that
        # close) is planned round shrunk, and the path must then lead no nearer to it.
        shrunk = [(cx, cy, min(cr, math.hypot(cx - pa[0], cy - pa[1]) - reach_a - 0.02)) for cx, cy, cr in circles]
        path = ra.nav.planner.plan((pa[0], pa[1]), goal, blocked=[c for c in shrunk if c[2] > 0.0] or None)
        if path is not None and path.length_m <= remaining + PULL_OVER_DETOUR_M and \
                _keeps_off(path.points, circles, reach_a):
            return PullOver(route, circles, path.points)
    return None


def _keeps_off(path: np.ndarray, circles: Sequence[Circle], reach_m: float) -> bool:
    """Whether a disc of `reach_m` along `path` keeps off the circles, or, off one it starts
    nearer to, gets no nearer than it starts."""
    seg = np.hypot(*np.diff(path, axis=0).T)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    ts = np.arange(0.0, s[-1] + 1e-9, 0.1)
    xs, ys = np.interp(ts, s, path[:, 0]), np.interp(ts, s, path[:, 1])
    for cx, cy, cr in circles:
        d = np.hypot(xs - cx, ys - cy)
        if d.min() < min(cr + reach_m, float(d[0])) - 0.05:
            return False
    return True


def _yaw_at_spot(grid: OccupancyGrid, rb: SimRobot, pose: Sequence[float], route: np.ndarray | None) -> float | None:
    """`rb`'s heading once at the spot: its own if it stays or strafes there, else the route's;
    None when a rectangle standing there at that heading would touch a wall."""
    fp = rb.nav.footprint
    if route is None or fp.is_circle or may_strafe(grid, rb, pose, route):
        return float(pose[2])
    yaw = math.atan2(route[1][1] - route[0][1], route[1][0] - route[0][0])
    x, y = route[1]
    return yaw if StrafingRect(fp.length_m, fp.width_m, yaw).free(grid, x, y, x, y) else None
