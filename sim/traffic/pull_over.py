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
from sim.robots.footprint import Drive
from sim.traffic.claims import CLAIM_MARGIN_M, resample_path
from sim.traffic.geometry import Rows, distance_to_polyline, distances_to_polyline, unit
from sim.traffic.refuge import REFUGE_FAILED_M, Keepout, StrafingRect, spot_candidates, straight_free
from sim.traffic.way_out import KEEPOUT_QUANTUM_M, RECT_TURN_ROOM_M, corridor_keepout, may_strafe

PULL_OVER_REACH_M = 1.5  # spots up to this far from where the robot stands [m]
PULL_OVER_TRIES = 6  # ... at most this many, each a planner search for the other robot
PULL_OVER_DETOUR_M = 3.0  # the other's path past it may be this much longer than its path now [m]
# A robot pulled over goes on once the other's path ahead passes it this much farther than its keep-out
# and the other has gone by it ... [m]
PULLED_OVER_PASSED_M = 0.6
# ... or once that path passes it farther still by this, wherever the other is (it does not come by) [m]
PULLED_OVER_APART_M = 1.0
GONE_BY_TOLERANCE_M = 0.02  # the other has gone by where no point of its path ahead is nearer than it [m]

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
    claims need (each claim's margin, and one claim cell)."""
    grow = ra.nav.footprint.half_width_m + 2.0 * CLAIM_MARGIN_M + KEEPOUT_QUANTUM_M - ra.nav.planner.robot_radius_m
    return [(cx, cy, r + max(0.0, grow)) for cx, cy, r in rb.nav.footprint.cover_circles(x_m, y_m, yaw_rad)]


def for_planner(circles: Sequence[Circle], start_xy: tuple[float, float], reach_m: float) -> list[Circle] | None:
    """`circles` as blocked circles for a planner whose disc of `reach_m` starts at `start_xy`:
    the planner ignores a circle that holds its start, so one the robot already stands in (they
    are that close) is shrunk to just leave the start out; its path then leads no nearer to it."""
    out = [(cx, cy, min(cr, math.hypot(cx - start_xy[0], cy - start_xy[1]) - reach_m - 0.02))
           for cx, cy, cr in circles]
    return [c for c in out if c[2] > 0.0] or None


def pull_over(grid: OccupancyGrid, rb: SimRobot, ra: SimRobot, robots: Sequence[SimRobot], rows: Rows,
              failed: Sequence[tuple[float, float]], aside: Sequence[Circle] = ()) -> PullOver | None:
    """Where `rb` can stand so that `ra` drives past it to its goal: where it stands, else a spot
    within PULL_OVER_REACH_M it reaches in a straight line, those farthest to the side of `ra`'s
    path first; None when there is none. `aside`: the other robots standing aside for `ra`, as
    circles for its planner (`pass_by_circles`): its path passes them too."""
    goal = ra.nav.goal_xy
    if goal is None:
        return None
    pa, pb = rows[ra.index], rows[rb.index]
    reach_a = ra.nav.planner.robot_radius_m
    # at its goal the other stands, and may turn there: its whole circumscribed disc stays off the
    # spot (its planning disc alone let a Ridgeback pull over 6 mm from the goal of the one it
    # gave way to, whose claim then met it there: it waited, and the pull-over was given up)
    at_goal_a = max(reach_a, ra.nav.footprint.bounding_radius_m)
    # the other's path from where it stands, as the detour's yardstick: its remaining_m is the
    # straight line while it stands in PASS, and every path round a corner came out too long
    direct = ra.nav.planner.plan((pa[0], pa[1]), goal)
    remaining = direct.length_m if direct is not None else ra.nav.remaining_m((pa[0], pa[1], pa[2]))
    radius = rb.nav.planner.robot_radius_m + 0.5 * rb.nav.planner.margin_m
    fb = rb.nav.footprint
    # A rectangle that must turn to go on keeps room to turn at the spot. An omnidirectional one
    # strafes there and back out, so it may stand at the kerb: two Ridgebacks head-on in a 2.5 m
    # corridor found no spot otherwise (the path past left an 8 cm band), and stood there.
    turns = not fb.is_circle and rb.nav.model.drive is not Drive.OMNIDIRECTIONAL
    spot_r = max(radius, fb.bounding_radius_m + RECT_TURN_ROOM_M) if turns else radius
    others = [(rows[o.index][0], rows[o.index][1], o.nav.footprint.bounding_radius_m)
              for o in robots if o.name not in (ra.name, rb.name)]
    avoid = (pa[0], pa[1], ra.nav.footprint.bounding_radius_m + 2.0 * CLAIM_MARGIN_M + KEEPOUT_QUANTUM_M)
    near = [c for c in spot_candidates(grid, pb[0], pb[1], spot_r, (), others, failed) if c[0] <= PULL_OVER_REACH_M]
    ahead = corridor_keepout(ra, rb, rows).path_xy
    if near:  # the spots farthest to the side of the other's path first (the kerb), nearest on a tie
        side = distances_to_polyline(np.array([c[1] for c in near]), np.array([c[2] for c in near]), ahead)
        near = [near[i] for i in np.lexsort((np.array([c[0] for c in near]), -np.round(side, 1)))]
    stay = [] if any(math.hypot(fx - pb[0], fy - pb[1]) <= REFUGE_FAILED_M for fx, fy in failed) else \
        [(0.0, pb[0], pb[1])]
    spots = [*stay, *near]
    tries = 0
    for ring, x, y in spots:
        route = None if ring == 0.0 else np.array([[pb[0], pb[1]], [x, y]])
        if route is not None and not straight_free(grid, pb[0], pb[1], x, y, radius, avoid):
            continue
        yaw = _yaw_at_spot(grid, rb, pb, route)
        if yaw is None:
            continue
        circles = pass_by_circles(ra, rb, x, y, yaw)
        if any(math.hypot(cx - goal[0], cy - goal[1]) < cr + at_goal_a for cx, cy, cr in circles):
            continue  # it would stand on the other's goal, or beside it where the other cannot stand
        if not _gap_beside(grid, ahead, circles, reach_a):
            continue  # no room to pass it at all: not worth a planner search
        tries += 1
        if tries > PULL_OVER_TRIES:
            break
        # Past the others standing aside for `ra` too: two robots pulled over abreast, one by
        # each wall, each left room to pass it alone, and together none (hospital soak 77003
        # #91: a p8 TIAGo and a p6 Ridgeback in the 2.3 m north corridor, a p9 Ridgeback
        # behind them; each spot given up in turn, both moved on 0.6 m, abreast again, for 95 s)
        past = [*circles, *aside]
        # a way past that costs more than the bounded search reaches is a detour far beyond
        # PULL_OVER_DETOUR_M: the search of the whole map for it was a third of the pull-overs'
        # planner time (30 robots, 60 s: 20 such searches, none of their paths taken)
        path = ra.nav.planner.plan((pa[0], pa[1]), goal, blocked=for_planner(past, (pa[0], pa[1]), reach_a),
                                   within_bound=True)
        if path is not None and path.length_m <= remaining + PULL_OVER_DETOUR_M and \
                _keeps_off(path.points, past, reach_a):
            return PullOver(route, circles, path.points)
    return None


def may_go_on_beside(x_m: float, y_m: float, keepout: Keepout) -> bool:
    """Whether a robot pulled over at (x, y) beside the corridor `keepout` of the robot it gives
    way to may go on: that robot has gone by it (no point of its path ahead is nearer than where it
    is now), or its path ahead does not come by (passes farther than PULLED_OVER_APART_M more).
    Either way that path keeps PULLED_OVER_PASSED_M beyond the keep-out. The robot pulled over
    just beyond the keep-out and went on while the other still came towards it, as soon as the
    keep-out narrowed a little (its widest part, a bend, fell off the 10 m the keep-out reaches):
    back on its way, head-on again, the other gave way to it in turn (two p9 Ridgebacks on a random
    floor: 15 s for one, then 32 s for the other)."""
    pts = keepout.path_xy
    d = distance_to_polyline(x_m, y_m, pts)
    reach = keepout.clearance_m + PULLED_OVER_PASSED_M
    if d < reach:
        return False
    if d >= reach + PULLED_OVER_APART_M:  # (an empty path is infinitely far)
        return True
    return d >= math.hypot(x_m - pts[0][0], y_m - pts[0][1]) - GONE_BY_TOLERANCE_M


def _gap_beside(grid: OccupancyGrid, path: np.ndarray, circles: Sequence[Circle], reach_m: float) -> bool:
    """Whether, across the point of `path` nearest the circles, some spot keeps a disc of `reach_m`
    off them and off the walls (a quick look before a planner search: no such spot, no way past)."""
    if len(path) < 2:
        return True
    cx = float(np.mean([c[0] for c in circles]))
    cy = float(np.mean([c[1] for c in circles]))
    k = int(np.argmin(np.hypot(path[:, 0] - cx, path[:, 1] - cy)))
    t = unit(*(path[min(len(path) - 1, k + 1)] - path[max(0, k - 1)]))
    if t is None:
        return True
    nx, ny = -t[1], t[0]
    offsets = np.arange(-2.0, 2.0 + 1e-9, 0.05)
    xs, ys = path[k][0] + offsets * nx, path[k][1] + offsets * ny
    ok = np.ones(len(offsets), dtype=bool)
    for ox, oy, r in circles:
        ok &= np.hypot(xs - ox, ys - oy) >= r + reach_m
    ix, iy = grid.world_to_cell_many(xs, ys)
    inb = grid.in_bounds_many(ix, iy)
    ok &= inb
    ok[inb] &= ~grid.inflated(reach_m)[iy[inb], ix[inb]]
    return bool(ok.any())


def _keeps_off(path: np.ndarray, circles: Sequence[Circle], reach_m: float) -> bool:
    """Whether a disc of `reach_m` along `path` keeps off the circles, or, off one it starts
    nearer to, gets no nearer than it starts."""
    pts = resample_path(path, math.inf)
    xs, ys = pts[:, 0], pts[:, 1]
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
