"""Space claims: disjoint, granted by precedence, bodies and stopping distances first."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from sim.engine.engine import PHYSICS_DT_S, RULES_EVERY_STEPS
from sim.robots.footprint import Footprint
from sim.traffic.claims import (
    CLAIM_SAMPLE_M,
    ClaimGrid,
    ClaimRequest,
    resample_path,
    resolve_claims,
    stopping_distance_m,
)
from sim.traffic.robot_claims import _carried_to, speed_cap_mps

GRID = ClaimGrid(0.0, 0.0, 30.0, 10.0)
TIAGO = Footprint.circle(0.54)


def request(name: str, x: float, y: float, to_x: float, rank: float, *, speed: float = 0.0) -> ClaimRequest:
    path = resample_path(np.array([[x, y], [to_x, y]])) if to_x != x else np.zeros((0, 2))
    return ClaimRequest(name, (rank,), GRID.body_cells(TIAGO, x, y, 0.0), path, 0.27 + 0.06,
                        stopping_distance_m(speed, 1.0))


def test_a_robot_alone_claims_its_whole_horizon():
    (res,) = resolve_claims(GRID, [request("a", 2.0, 5.0, 20.0, 0)]).values()
    assert res.complete and res.blocked_by is None
    assert res.free_m == pytest.approx(4.0, abs=CLAIM_SAMPLE_M)


def test_head_on_the_higher_precedence_claims_first_and_the_other_waits_for_it():
    out = resolve_claims(GRID, [request("low", 9.0, 5.0, 2.0, 5), request("high", 6.0, 5.0, 20.0, 1)])
    assert out["high"].blocked_by == "low"  # it reaches the other's body
    assert out["low"].blocked_by == "high"
    # the urgent one's claim reaches up to the other's body; the other gets what is left between
    assert out["high"].free_m > out["low"].free_m


def test_nobody_claims_the_floor_another_robot_stands_on():
    out = resolve_claims(GRID, [request("mover", 2.0, 5.0, 20.0, 0), request("standing", 4.0, 5.0, 4.0, 9)])
    assert out["mover"].blocked_by == "standing"
    # its centre stops where its claim ends: more than a footprint short of the standing robot
    assert out["mover"].free_m <= 2.0 - 0.54 - 0.1


def test_claims_never_overlap_whatever_the_order():
    rng = np.random.default_rng(3)
    for _ in range(20):
        reqs = [request(f"r{i}", float(rng.uniform(1, 29)), float(rng.uniform(1, 9)), float(rng.uniform(1, 29)),
                        float(rng.uniform(0, 9)), speed=float(rng.uniform(0, 1))) for i in range(6)]
        out = resolve_claims(GRID, reqs)
        cells = {}
        for q in reqs:
            res = out[q.name]
            k = round(res.free_m / CLAIM_SAMPLE_M)
            own = set(q.body_cells.tolist())
            if len(q.path_xy) and res.free_m > 0:
                c = GRID.cells_of_points(q.path_xy[:k + 1], q.half_width_m).ravel()
                own |= set(c[c >= 0].tolist())
            cells[q.name] = own
        names = list(cells)
        for i, a in enumerate(names):
            for b in names[i + 1:]:
                # bodies may touch only if the robots were placed overlapping; paths never
                if not set(reqs[i].body_cells.tolist()) & set(reqs[names.index(b)].body_cells.tolist()):
                    assert not (cells[a] & cells[b]) or out[a].free_m == 0.0 or out[b].free_m == 0.0


def test_a_fast_robot_keeps_its_stopping_distance_even_against_a_more_urgent_one():
    fast = request("fast", 5.0, 5.0, 20.0, 9, speed=1.0)  # needs ~0.7 m to stop
    urgent = request("urgent", 7.5, 5.0, 2.0, 0)
    out = resolve_claims(GRID, [fast, urgent])
    assert out["fast"].free_m >= stopping_distance_m(1.0, 1.0) - CLAIM_SAMPLE_M


def test_resolving_leaves_the_reused_grid_clean_for_the_next_tick() -> None:
    """The owner grid is reused tick after tick: a cell claimed in one tick is free in the next."""
    resolve_claims(GRID, [request("a", 2.0, 5.0, 20.0, 0), request("b", 9.0, 5.0, 2.0, 5)])
    assert (GRID.owner == -1).all() and not GRID.mark.any()
    (res,) = resolve_claims(GRID, [request("c", 9.0, 5.0, 20.0, 0)]).values()
    assert res.complete and res.blocked_by is None


def test_distances_to_polyline_agree_with_the_one_point_form() -> None:
    from sim.traffic.geometry import distance_to_polyline, distances_to_polyline
    rng = np.random.default_rng(3)
    pts = np.array([[0.0, 0.0], [2.0, 0.0], [2.0, 3.0], [2.0, 3.0], [-1.0, 4.0]])
    xs, ys = rng.uniform(-3, 5, 200), rng.uniform(-3, 6, 200)
    for poly in (pts, pts[:1], pts[:0]):
        many = distances_to_polyline(xs, ys, poly)
        one = [distance_to_polyline(x, y, poly) for x, y in zip(xs, ys, strict=True)]
        assert np.allclose(many, one, rtol=0, atol=1e-12) or (len(poly) == 0 and np.isinf(many).all())


def test_a_robot_stepping_apart_is_not_stopped_by_the_body_beside_it_only():
    """Two robots abreast closer than the grid tells apart: the body beside a robot cuts short a
    claim along its side, unless it steps away from that very robot (`passes_beside`, checked
    exactly by the step); any other robot's body still stops it."""
    def mover(beside: str | None) -> ClaimRequest:
        path = resample_path(np.array([[5.0, 5.0], [8.0, 5.0]]))
        return ClaimRequest("mover", (1.0,), GRID.body_cells(TIAGO, 5.0, 5.0, 0.0), path, 0.27 + 0.06, 0.2, beside)
    beside = ClaimRequest("beside", (0.0,), GRID.body_cells(TIAGO, 5.3, 5.62, 0.0), np.zeros((0, 2)), 0.33, 0.2)
    ahead = ClaimRequest("ahead", (2.0,), GRID.body_cells(TIAGO, 7.5, 5.0, 0.0), np.zeros((0, 2)), 0.33, 0.2)
    assert resolve_claims(GRID, [mover(None), beside])["mover"].blocked_by == "beside"
    assert resolve_claims(GRID, [mover("beside"), beside])["mover"].complete
    assert resolve_claims(GRID, [mover("beside"), beside, ahead])["mover"].blocked_by == "ahead"


RIDGEBACK = Footprint.rect(0.96, 0.79)


def ridgeback_request(name: str, x: float, y: float, to_x: float, rank: float, yaw: float, *,
                      outline: bool) -> ClaimRequest:
    """A Ridgeback driving at 1 m/s along y = `y` from `x` to `to_x`, in line with its way."""
    path = resample_path(np.array([[x, y], [to_x, y]]))
    return ClaimRequest(name, (rank,), GRID.body_cells(RIDGEBACK, x, y, yaw), path, 0.395 + 0.06,
                        stopping_distance_m(1.0, 1.0), rect_half_m=(0.48, 0.395) if outline else None,
                        yaw_rad=yaw)


def outline_gap_m(ax: float, ay: float, bx: float, by: float) -> float:
    """Gap [m] between two Ridgebacks in line with the x axis at (ax, ay) and (bx, by)."""
    corners = [(dx, dy) for dx in (-0.48, 0.48) for dy in (-0.395, 0.395)]
    return min(min(RIDGEBACK.gap_to_m(bx, by, 0.0, ax + dx, ay + dy) for dx, dy in corners),
               min(RIDGEBACK.gap_to_m(ax, ay, 0.0, bx + dx, by + dy) for dx, dy in corners))


@pytest.mark.parametrize("outline", [False, True])
def test_two_rectangles_nearly_head_on_stop_with_their_corners_apart(outline):
    """Two Ridgebacks coming at each other on lines 0.8 m apart: each claim, discs as wide as the
    robot along its path, ends where the other's begins, and a rectangle's front corners reach up
    to 0.17 m past its last disc. Braking to the ends of their claims, the two stopped 1 cm apart
    (hospital soaks 2718 #9 and #144, 5150 #98: touching at 0.1-0.6 m/s). A rectangle that claims
    the cells its outline covers where it stops stops with its corners out of the other's claim."""
    out = resolve_claims(GRID, [ridgeback_request("a", 1.0, 5.0, 9.0, 0.0, 0.0, outline=outline),
                                ridgeback_request("b", 6.5, 5.8, 0.5, 1.0, math.pi, outline=outline)])
    assert out["a"].blocked_by == "b" and out["b"].blocked_by == "a"
    # each stops STOP_GAP_M (0.05 m) short of the end of its claim
    gap = outline_gap_m(1.0 + out["a"].free_m - 0.05, 5.0, 6.5 - out["b"].free_m + 0.05, 5.8)
    if outline:
        assert gap >= 0.06  # more than the claim margin
    else:  # the discs alone let the corners come closer than the margin: the contacts' cause
        assert gap < 0.06


TICK_S = RULES_EVERY_STEPS * PHYSICS_DT_S  # the engine's rules tick


@pytest.mark.parametrize("decel", [1.0, 1.2])
def test_at_its_speed_cap_a_robot_still_claims_the_stretch_it_needs_to_stop_a_tick_later(decel):
    for free in np.arange(0.0, 4.01, 0.05):
        v = speed_cap_mps(decel, float(free), TICK_S)
        assert v >= 0.0
        if v > 0.0:  # driven a tick at v, it needs no floor beyond the end of its claim to stop
            assert v * TICK_S + stopping_distance_m(v, decel) <= free + 1e-9
    assert speed_cap_mps(decel, 4.0, TICK_S) > 1.5  # a long claim caps nothing a robot drives at


def test_a_robot_driving_up_to_a_standing_one_slows_within_its_claim_and_is_never_cut_off():
    """Tick by tick, as the engine does: claim, cap, drive a tick. The robot's stopping stretch
    never reaches past its claim, so it never finds the other's body in it (a claim cut to 0 at
    speed: an emergency stop), and it comes to rest short of the other by the claims' margins."""
    x, v, accel = 2.0, 1.0, 0.8
    standing = request("standing", 5.0, 5.0, 5.0, 9)
    for _ in range(100):
        mover = request("mover", x, 5.0, 20.0, 0, speed=v)
        res = resolve_claims(GRID, [mover, standing])["mover"]
        assert res.blocked_by == "standing"
        assert res.free_m > 0.0, f"cut off at {v:.2f} m/s, {5.0 - x:.2f} m from the other"
        cap = speed_cap_mps(1.0, res.free_m, TICK_S)
        v = min(cap, v + accel * TICK_S, 1.0) if v <= cap else max(cap, v - 1.0 * TICK_S)
        x += v * TICK_S
    assert v < 0.05
    assert 5.0 - x >= 0.54 + 2 * 0.06 - CLAIM_SAMPLE_M


@pytest.mark.parametrize("footprint", [TIAGO, Footprint.rect(0.96, 0.79)], ids=["round", "rectangle"])
def test_a_body_by_the_grid_edge_claims_the_cells_a_body_inside_does_dropping_those_off_the_grid(footprint):
    """Body cells, counted over the whole grid cell by cell: the shortcuts for a body well inside
    the grid and the bounds-checked form by (and over) its edge give the same cells."""
    from sim.traffic.claims import CLAIM_CELL_M, CLAIM_MARGIN_M

    grid = ClaimGrid(-1.0, 2.0, 6.0, 4.0)
    iy, ix = np.divmod(np.arange(grid.nx * grid.ny), grid.nx)
    centre_x = grid.x0_m + (ix + 0.5) * CLAIM_CELL_M
    centre_y = grid.y0_m + (iy + 0.5) * CLAIM_CELL_M
    half = CLAIM_CELL_M / 2.0

    def counted(x: float, y: float, yaw: float) -> set[int]:
        if footprint.is_circle:  # from the centre's own cell (the stencil's rule)
            cx = math.floor((x - grid.x0_m) / CLAIM_CELL_M)
            cy = math.floor((y - grid.y0_m) / CLAIM_CELL_M)
            keep = np.hypot(ix - cx, iy - cy) * CLAIM_CELL_M <= footprint.radius_m + CLAIM_MARGIN_M + half
        else:
            dx, dy = centre_x - x, centre_y - y
            lx = math.cos(yaw) * dx + math.sin(yaw) * dy
            ly = -math.sin(yaw) * dx + math.cos(yaw) * dy
            keep = (np.abs(lx) <= footprint.front_m + CLAIM_MARGIN_M + half) & \
                   (np.abs(ly) <= footprint.half_width_m + CLAIM_MARGIN_M + half)
        return set(np.flatnonzero(keep).tolist())

    rng = np.random.default_rng(11)
    poses = [(2.0, 4.0, 0.3), (-0.9, 2.1, 1.0), (4.95, 5.9, -2.0), (-1.3, 4.0, 0.0), (2.0, 6.2, 0.7)]
    poses += [tuple(p) for p in rng.uniform((-1.5, 1.5, -math.pi), (5.5, 6.5, math.pi), size=(40, 3))]
    # every cell's centre across the grid, along a row and a column: each bound of each shortcut
    poses += [(grid.x0_m + (k + 0.5) * CLAIM_CELL_M, 4.0, 0.4) for k in range(-2, grid.nx + 2)]
    poses += [(2.0, grid.y0_m + (k + 0.5) * CLAIM_CELL_M, -0.4) for k in range(-2, grid.ny + 2)]
    edge = 0
    for x, y, yaw in poses:
        cells = grid._body_cells(footprint, x, y, yaw)
        assert sorted(cells.tolist()) == sorted(counted(x, y, yaw)), (x, y, yaw)
        edge += len(cells) < len(grid._body_cells(footprint, 2.0, 4.0, yaw))
    assert edge >= 5  # the edge's bounds-checked form was asked, and dropped cells


def test_where_two_robots_roll_while_braking_meets_both_brake_whatever_their_precedence():
    """Claims are made along paths; a robot driving aslant of its path rolls, while it brakes,
    over floor its path does not claim (AWS soak 20261240 #12: a TIAGo on its way out of another's
    way drove 39 degrees off its new route at 0.8 m/s and touched the one it made way for). Those
    cells are claimed right after the bodies, and where they meet another robot's body or its own
    such cells, both robots brake, the more urgent one too."""
    def rolling(name: str, x: float, rank: float, carried_to_x: float) -> ClaimRequest:
        carried = GRID.cells_of_points(np.array([[carried_to_x, 5.0]]), 0.27 + 0.06).ravel()
        return dataclasses.replace(request(name, x, 5.0, x, rank, speed=0.8), carried_cells=carried)
    # paths that lead apart (north-west and north-east, as samples along y = 5 would not), bodies
    # 1.4 m apart, each rolling 0.4 m towards the other
    out = resolve_claims(GRID, [rolling("urgent", 10.0, 0, 10.4), rolling("other", 11.4, 1, 11.0)])
    assert out["urgent"].free_m == 0.0 and out["urgent"].blocked_by == "other"
    assert out["other"].free_m == 0.0 and out["other"].blocked_by == "urgent"
    # rolling apart, nobody brakes for it
    apart = [rolling("urgent", 10.0, 0, 9.6), rolling("other", 11.4, 1, 11.8)]
    assert all(res.blocked_by is None for res in resolve_claims(GRID, apart).values())


def test_a_robot_is_carried_where_braking_strays_from_its_path_by_more_than_the_claim_margin():
    path = resample_path(np.array([[0.0, 0.0], [3.0, 0.0]]))
    braking_m = 0.32  # a TIAGo from 0.8 m/s
    along = _carried_to(0.8, 0.0, path, braking_m)
    assert along is None  # its path covers it
    # 39 degrees off its path (the old rule carried beyond 45 only): 0.21 m off where its path goes
    off = math.radians(39.0)
    carried = _carried_to(0.8 * math.cos(off), 0.8 * math.sin(off), path, braking_m)
    assert carried is not None and math.hypot(*carried) == pytest.approx(braking_m)
    assert _carried_to(0.8 * math.cos(0.1), 0.8 * math.sin(0.1), path, braking_m) is None  # 3 cm off
    # slower than CARRY_MIN_SPEED_MPS, or with nothing left to brake: never
    assert _carried_to(0.05, 0.05, np.zeros((0, 2)), 0.01) is None
