"""Where a robot in another's way may go: the other's corridor to keep out of, and the route out."""

from __future__ import annotations

import itertools
from collections.abc import Sequence

import numpy as np

from sim.maps.occupancy_grid import OccupancyGrid
from sim.motion.local_obstacles import STOP_GAP_M
from sim.motion.sim_robot import SimRobot
from sim.robots.footprint import Drive
from sim.traffic.claims import CLAIM_MARGIN_M, resample_path
from sim.traffic.geometry import Rows, distance_to_polyline, unit
from sim.traffic.refuge import Keepout, StrafingRect, find_refuge

KEEPOUT_AHEAD_M = 10.0  # a refuge keeps out of this much of the other robot's path [m]
KEEPOUT_QUANTUM_M = 0.1  # claim cells are this coarse: refuges keep this much more away [m]
RECT_TURN_ROOM_M = 0.05  # a rectangular robot's refuge leaves it this much room to turn [m]



def corridor_keepout(ra: SimRobot, rb: SimRobot, rows: Rows) -> Keepout:
    """`ra`'s corridor ahead, and how far from it `rb`'s centre must stay for their claims to part."""
    pa = rows[ra.index]
    path = ra.nav.remaining_path(pa[0], pa[1]) if ra.nav.path is not None else np.zeros((0, 2))
    pts = np.vstack([[pa[0], pa[1]], path]) if len(path) else np.array([[pa[0], pa[1]]])
    pts = resample_path(pts, KEEPOUT_AHEAD_M) if len(pts) > 1 else pts
    pts = _past_the_end(pts, ra.nav.footprint.front_m - ra.nav.footprint.half_width_m)
    clearance = ra.nav.footprint.half_width_m + _across_m(rb, rows[rb.index][2], pts) + \
        2.0 * CLAIM_MARGIN_M + KEEPOUT_QUANTUM_M
    return Keepout(pts, clearance)


def _past_the_end(pts: np.ndarray, extra_m: float) -> np.ndarray:
    """`pts` with its last point moved `extra_m` further on: the robot stops at the end of its
    path with its front, longer than its half width, beyond it (where a refuge must not be)."""
    u = unit(*(pts[-1] - pts[-2])) if len(pts) >= 2 and extra_m > 0.0 else None
    if u is None:
        return pts
    out = pts.copy()
    out[-1] = pts[-1] + np.array(u) * extra_m
    return out


def _across_m(rb: SimRobot, yaw_rad: float, pts: np.ndarray) -> float:
    """How far `rb`'s footprint, keeping its heading `yaw_rad`, reaches across the path `pts`:
    its radius if round; a rectangle's largest half width across any of the path's headings (a
    Ridgeback standing crosswise to a corridor sticks out by more than its half width)."""
    fb = rb.nav.footprint
    if fb.is_circle:
        return fb.radius_m
    if len(pts) < 2:
        return fb.bounding_radius_m
    d = np.diff(pts, axis=0)
    rel = np.arctan2(d[:, 1], d[:, 0]) - yaw_rad
    across = np.abs(np.sin(rel)) * (0.5 * fb.length_m) + np.abs(np.cos(rel)) * fb.half_width_m
    return float(across.max())


def in_corridor(ra: SimRobot, rb: SimRobot, rows: Rows) -> bool:
    """Whether `ra` stands in `rb`'s corridor ahead (it would block it, head-on or from behind)."""
    ko = corridor_keepout(rb, ra, rows)
    p = rows[ra.index]
    return len(ko.path_xy) > 1 and distance_to_polyline(p[0], p[1], ko.path_xy) < ko.clearance_m


def refuge_route(grid: OccupancyGrid, rb: SimRobot, ra: SimRobot, robots: Sequence[SimRobot], rows: Rows,
                 keepouts: tuple[Keepout, ...], failed: Sequence[tuple[float, float]]) -> np.ndarray | None:
    """`rb`'s route to a refuge out of the keep-outs, keeping off `ra`, the other robots and the
    spots it `failed` to reach a moment ago; None when there is none."""
    pa, pb = rows[ra.index], rows[rb.index]
    others = [(rows[o.index][0], rows[o.index][1], o.nav.footprint.bounding_radius_m)
              for o in robots if o.name not in (ra.name, rb.name)]
    # the route keeps as far from the other's body as their claims need to stay apart
    avoid = (pa[0], pa[1], ra.nav.footprint.bounding_radius_m + 2.0 * CLAIM_MARGIN_M + KEEPOUT_QUANTUM_M)
    # the refuge keeps half the planner's margin off walls too: a robot parked against a corner
    # could not leave it again without its lidar stopping it
    radius = rb.nav.planner.robot_radius_m + 0.5 * rb.nav.planner.margin_m
    fp = rb.nav.footprint
    spot = radius if fp.is_circle else max(radius, fp.bounding_radius_m + RECT_TURN_ROOM_M)
    return find_refuge(grid, rb.nav.planner, (pb[0], pb[1]), radius, keepouts, others, avoid, failed,
                       spot_radius_m=spot)


def may_strafe(grid: OccupancyGrid, rb: SimRobot, pose: Sequence[float], route: np.ndarray) -> bool:
    """Whether `rb` may drive `route` strafing, without turning: an omnidirectional robot whose
    outline, at its heading, stays off the walls along the route (a Ridgeback strafing
    diagonally sticks its corners out past its planning disc). A straight route (one leg) is
    strafed wherever it fits; a route of several legs only by a robot that may not turn now
    (another robot is inside its turning circle): a Ridgeback standing askew in a doorway, with
    the robot it gives way to beside it, cannot turn into line with the door, but may well fit
    through it as it stands (where it can turn, it does: strafing round a door jamb's corner
    brings the wall close ahead, and its obstacle check stops it)."""
    fp = rb.nav.footprint
    if rb.nav.model.drive is not Drive.OMNIDIRECTIONAL or len(route) < 2 or \
            (len(route) > 2 and not rb.nav.turn_blocked):
        return False
    if fp.is_circle:
        return True
    rect = StrafingRect(fp.length_m, fp.width_m, pose[2])
    legs = list(itertools.pairwise(route))
    for k, (a, b) in enumerate(legs):
        ux, uy = unit(b[0] - a[0], b[1] - a[1]) or (0.0, 0.0)
        # past a bend the obstacle check still looks STOP_GAP_M on the way it came: a wall there
        # stops the robot before it turns the corner
        over = STOP_GAP_M if k < len(legs) - 1 else 0.0
        if not rect.free(grid, a[0], a[1], b[0] + over * ux, b[1] + over * uy):
            return False
    return True
