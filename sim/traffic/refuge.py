"""Where a robot in another's way can go: the nearest free spot off that robot's corridor.

Used for every kind of giving way: a YIELD (paper Sect. 4.2; ours: only where the spot is out of
the other's swept corridor), an idle robot making way, and the robot that backs out of a deadlock.
Where no spot nearby can be reached in a straight line, the planner finds one farther away (out
of a doorway back into the room, out of a narrow passage), never through the other robot.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from sim.maps.occupancy_grid import OccupancyGrid
from sim.motion.path_planner import GridPlanner
from sim.traffic.geometry import distances_to_polyline

REFUGE_GAP_M = 0.25  # room between the refuge's footprint and other robots' [m]
REFUGE_ARRIVAL_M = 0.1  # a robot stops within this of its refuge (the followers' arrival tolerance) [m]
REFUGE_RING_STEP_M = 0.3
REFUGE_FAR_M = 8.0  # spots up to this far: in a straight line where one is free, else through the planner
REFUGE_PLANNED_TRIES = 16
REFUGE_FAILED_M = 0.6  # a spot this near one the robot just failed to reach is not tried again [m]
REFUGE_DETOUR_FACTOR = 3.0  # a planned route to a spot may be this much longer than the straight line
# A robot that already stands nearer the other than their two discs may get this much nearer on its
# way out (claims keep the bodies apart; without it, two robots side by side could never part) [m]
REFUGE_APPROACH_SLACK_M = 0.1


@dataclass(frozen=True)
class Keepout:
    """A corridor to stay out of: a path and how far from it a footprint's centre must stay."""

    path_xy: np.ndarray  # (M, 2) [m]
    clearance_m: float


def find_refuge(grid: OccupancyGrid, planner: GridPlanner, start_xy: tuple[float, float], radius_m: float,
                keepouts: Sequence[Keepout], robots: Sequence[tuple[float, float, float]],
                avoid: tuple[float, float, float] | None,
                failed: Sequence[tuple[float, float]] = (), spot_radius_m: float | None = None) -> np.ndarray | None:
    """A route (N, 2) from `start_xy` to the nearest spot where a disc of `radius_m` is free on the
    map, clear of every keep-out corridor and of the discs `robots` (x, y, r); the route keeps off
    `avoid` (the robot it makes way for) and leads to none of the `failed` spots (ones this robot
    could not reach a moment ago). The spot itself keeps `spot_radius_m` (default `radius_m`) off
    walls: a rectangular robot must be able to turn there. None when there is no such spot within
    REFUGE_FAR_M."""
    spot_r = radius_m if spot_radius_m is None else spot_radius_m
    sx, sy = start_xy
    candidates = spot_candidates(grid, sx, sy, spot_r, keepouts, robots, failed)
    planned = 0
    for r, x, y in candidates:
        # a spot in a straight line is taken however far (within REFUGE_FAR_M), without a planner
        # search: with straight lines only up to 3 m, the 16 searches went on spots behind the
        # walls of a 1.9 m corridor (rooms a door away, 10 m round), and two Ridgebacks head-on in
        # it stood 500 s, each told in turn to back out with no refuge, 4.6 m from a free stretch
        # of their own corridor (random floor 4, soak 20261241 #16)
        if straight_free(grid, sx, sy, x, y, radius_m, avoid):
            return np.array([[sx, sy], [x, y]])
        if planned < REFUGE_PLANNED_TRIES and r > REFUGE_RING_STEP_M:
            planned += 1
            # the planner keeps the route's centre line off the circle: grow it by this robot's radius
            keep_off = None if avoid is None else [(avoid[0], avoid[1], avoid[2] + radius_m)]
            path = planner.plan((sx, sy), (x, y), blocked=keep_off)
            if path is not None and path.length_m <= REFUGE_DETOUR_FACTOR * r + 1.0 and \
                    not _approaches(path.points, avoid, radius_m):
                return path.points
    return None


def _approaches(route: np.ndarray, avoid: tuple[float, float, float] | None, radius_m: float) -> bool:
    """Whether the route leads nearer to `avoid` than where it starts, or passes it closer than
    their two discs (towards the robot it should get away from: they would block each other)."""
    if avoid is None or len(route) < 2:
        return False
    seg = np.hypot(*np.diff(route, axis=0).T)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    ts = np.arange(0.0, s[-1], 0.2)
    xs, ys = np.interp(ts, s, route[:, 0]), np.interp(ts, s, route[:, 1])
    d = np.hypot(xs - avoid[0], ys - avoid[1])
    return bool(d.min() < d[0] - 0.3 or d[1:].min(initial=np.inf) < _keep_off_m(float(d[0]), avoid, radius_m))


def _keep_off_m(start_d_m: float, avoid: tuple[float, float, float], radius_m: float) -> float:
    """How near `avoid`'s centre a route out may come: their two discs apart, or, for a robot that
    already stands nearer, a little nearer than it starts."""
    return min(avoid[2] + radius_m, start_d_m - REFUGE_APPROACH_SLACK_M)


def spot_candidates(grid: OccupancyGrid, sx: float, sy: float, radius_m: float, keepouts: Sequence[Keepout],
                    robots: Sequence[tuple[float, float, float]],
                    failed: Sequence[tuple[float, float]]) -> list[tuple[float, float, float]]:
    """(ring radius, x, y) of the spots on rings REFUGE_RING_STEP_M apart around (sx, sy), nearest
    ring first, where a disc of `radius_m` is free on the map, clear of every keep-out corridor and
    of the discs `robots`, and not near a `failed` spot: all rings at once (one numpy pass)."""
    rings = REFUGE_RING_STEP_M * np.arange(1, int(REFUGE_FAR_M / REFUGE_RING_STEP_M + 1e-9) + 1)
    r, a = np.meshgrid(rings, np.arange(24) * (math.pi / 12.0), indexing="ij")
    r, a = r.ravel(), a.ravel()
    xs, ys = sx + r * np.cos(a), sy + r * np.sin(a)
    ix, iy = grid.world_to_cell_many(xs, ys)
    ok = grid.in_bounds_many(ix, iy)
    ok[ok] = ~grid.inflated(radius_m)[iy[ok], ix[ok]]
    for ko in keepouts:
        ok[ok] = distances_to_polyline(xs[ok], ys[ok], ko.path_xy) >= ko.clearance_m + REFUGE_ARRIVAL_M
    for ox, oy, orr in robots:
        ok &= np.hypot(ox - xs, oy - ys) >= radius_m + orr + REFUGE_GAP_M
    for fx, fy in failed:
        ok &= np.hypot(xs - fx, ys - fy) > REFUGE_FAILED_M
    return list(zip(r[ok].tolist(), xs[ok].tolist(), ys[ok].tolist(), strict=True))


@dataclass(frozen=True)
class StrafingRect:
    """A rectangular footprint that keeps its heading while it strafes a straight line."""

    length_m: float
    width_m: float
    yaw_rad: float
    margin_m: float = 0.03  # its outline keeps this off the walls [m]

    def outline(self, spacing_m: float = 0.1) -> np.ndarray:
        """(P, 2) points every `spacing_m` or closer round the outline, corners included, relative to
        the centre, in the world frame [m]."""
        hl, hw = 0.5 * self.length_m, 0.5 * self.width_m
        nl = max(2, math.ceil(self.length_m / spacing_m) + 1)
        nw = max(2, math.ceil(self.width_m / spacing_m) + 1)
        xs, ys = np.linspace(-hl, hl, nl), np.linspace(-hw, hw, nw)
        local = np.vstack([np.column_stack([xs, np.full(nl, -hw)]), np.column_stack([xs, np.full(nl, hw)]),
                           np.column_stack([np.full(nw, -hl), ys]), np.column_stack([np.full(nw, hl), ys])])
        c, s = math.cos(self.yaw_rad), math.sin(self.yaw_rad)
        world: np.ndarray = local @ np.array([[c, s], [-s, c]])
        return world

    def free(self, grid: OccupancyGrid, x0: float, y0: float, x1: float, y1: float) -> bool:
        """Whether the outline stays off the walls (grown by `margin_m`) from (x0, y0) to (x1, y1)."""
        n = max(2, int(math.hypot(x1 - x0, y1 - y0) / 0.1) + 1)
        f = np.linspace(0.0, 1.0, n)[1:, None]
        centres = np.column_stack([x0 + f[:, 0] * (x1 - x0), y0 + f[:, 0] * (y1 - y0)])
        pts = (centres[:, None, :] + self.outline()[None, :, :]).reshape(-1, 2)
        ix, iy = grid.world_to_cell_many(pts[:, 0], pts[:, 1])
        ok = grid.in_bounds_many(ix, iy)
        if not ok.all():
            return False
        return not bool(grid.inflated(self.margin_m)[iy, ix].any())


def straight_free(grid: OccupancyGrid, x0: float, y0: float, x1: float, y1: float, radius_m: float,
                  avoid: tuple[float, float, float] | None) -> bool:
    """Whether a disc of `radius_m` driven straight from (x0, y0) to (x1, y1) stays off the walls,
    and off the disc `avoid` (x, y, r) as far as `_keep_off_m` asks."""
    n = max(2, int(math.hypot(x1 - x0, y1 - y0) / 0.1) + 1)
    keep_off = math.inf if avoid is None else _keep_off_m(math.hypot(avoid[0] - x0, avoid[1] - y0), avoid, radius_m)
    for f in np.linspace(0.0, 1.0, n)[1:]:
        x, y = x0 + f * (x1 - x0), y0 + f * (y1 - y0)
        if not grid.footprint_free(x, y, radius_m):
            return False
        if avoid is not None and math.hypot(avoid[0] - x, avoid[1] - y) < keep_off:
            return False
    return True
