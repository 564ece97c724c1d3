"""Pulling over: a footprint as circles that really cover it, and paths that keep off them."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sim.engine.engine import Engine
from sim.robots.footprint import Footprint
from sim.traffic.claims import resample_path
from sim.traffic.giving_way import GiveWayAction, GivingWay
from sim.traffic.pull_over import _keeps_off, may_go_on_beside, pass_by_circles, pull_over
from sim.traffic.refuge import Keepout
from sim.world.scenario import load_scenario
from tests.sim.scenario_factory import robot, task, write_scenario


@pytest.mark.parametrize("yaw", [0.0, 0.4, math.pi / 2, 2.5])
def test_a_ridgeback_is_covered_by_two_circles_much_narrower_than_its_circumscribed_one(yaw):
    fp = Footprint.rect(0.96, 0.79)
    circles = fp.cover_circles(3.0, 4.0, yaw)
    assert len(circles) == 2
    # every point of the rectangle lies in some circle
    u, v = np.meshgrid(np.linspace(-0.48, 0.48, 25), np.linspace(-0.395, 0.395, 21))
    c, s = math.cos(yaw), math.sin(yaw)
    xs, ys = 3.0 + c * u - s * v, 4.0 + s * u + c * v
    inside = np.zeros(xs.shape, dtype=bool)
    for cx, cy, r in circles:
        inside |= np.hypot(xs - cx, ys - cy) <= r + 1e-9
    assert inside.all()
    # across its axis they reach barely farther than its half width (its bounding circle: 0.62 m)
    across = max(abs(-s * (cx - 3.0) + c * (cy - 4.0)) + r for cx, cy, r in circles)
    assert across < 0.47 < fp.bounding_radius_m


def test_a_circle_footprint_is_its_own_cover():
    assert Footprint.circle(0.54).cover_circles(1.0, 2.0, 0.3) == [(1.0, 2.0, 0.27)]


def test_a_path_keeps_off_circles_it_passes_and_may_not_close_in_on_one_it_starts_near():
    passing = np.array([[0.0, 0.0], [10.0, 0.0]])
    assert _keeps_off(passing, [(5.0, 1.2, 0.6)], 0.5)
    assert not _keeps_off(passing, [(5.0, 0.9, 0.6)], 0.5)
    # starting 0.8 m from a circle (inside its reach): leading away is fine, passing closer is not
    assert _keeps_off(passing, [(-0.8, 0.0, 0.6)], 0.5)
    assert not _keeps_off(np.array([[0.0, 0.0], [-0.5, 1.0]]), [(-0.8, 0.0, 0.6)], 0.5)


def test_a_robot_standing_in_pass_is_given_a_way_past_when_its_path_turns_a_corner(tmp_path):
    """From a hospital soak (seed 271828, #56): a p9 TIAGo standing in PASS in the south corridor,
    its goal round the corner to the south-east, a p8 Ridgeback head-on yielding to it. Every
    spot's path past was refused as a detour: it was measured against the straight line to the
    goal (what a robot at rest reports as its remaining distance), 3.3 m shorter than any path;
    the fleet stood still for 480 s. Measured against its own path, the Ridgeback pulls over."""
    path = write_scenario(tmp_path, "pass_round_a_corner", [
        robot("tiago_7", "tiago_base", 25.58, 9.04, -0.59), robot("ridgeback_3", "ridgeback", 26.88, 8.71, 0.41)],
        stations=[])
    e = Engine(load_scenario(path))
    try:
        tiago, ridgeback = e.traffic.robots["tiago_7"], e.traffic.robots["ridgeback_3"]
        pose = e.physics.pose("tiago_7")
        assert tiago.nav.set_goal(1, (39.0, 3.5), pose, 0.0)
        tiago.nav.hold()  # PASS: at rest, the goal kept
        assert tiago.nav.remaining_m(pose) < tiago.nav.planner.plan(pose[:2], (39.0, 3.5)).length_m - 3.0
        rows = e.traffic._poses().tolist()
        over = pull_over(e.traffic._grid, ridgeback, tiago, e.traffic._order, rows, [])
        assert over is not None
        # the TIAGo's way past keeps off the Ridgeback where it will stand
        assert _keeps_off(over.path_past, over.circles, tiago.nav.planner.robot_radius_m)
    finally:
        e.physics.close()


def test_a_ridgeback_pulls_over_to_the_kerb_for_a_ridgeback_head_on_in_a_corridor(tmp_path):
    """From a hospital soak (seed 1618033, #72): a p4 Ridgeback yielding to a p9 Ridgeback head-on
    in the 2.5 m south corridor. Its spots kept room to turn on the spot, so none was near the
    wall, and past every one the p9's path had an 8 cm band that came too near it: no pull-over,
    and the p9 waited from 2 s to the end of the run. An omnidirectional robot strafes to its spot
    and back, so it may stand at the kerb: it pulls over there, and the p9's path keeps off it."""
    path = write_scenario(tmp_path, "ridgebacks_head_on", [
        robot("ridgeback_1", "ridgeback", 35.60, 8.65, 0.01), robot("ridgeback_3", "ridgeback", 36.78, 9.21, 3.11)],
        stations=[])
    e = Engine(load_scenario(path))
    try:
        urgent, other = e.traffic.robots["ridgeback_1"], e.traffic.robots["ridgeback_3"]
        assert urgent.nav.set_goal(1, (39.0, 3.5), e.physics.pose("ridgeback_1"), 0.0)
        rows = e.traffic._poses().tolist()
        over = pull_over(e.traffic._grid, other, urgent, e.traffic._order, rows, [])
        assert over is not None
        assert over.route is not None and over.route[1][1] > 9.21  # towards the north wall, the kerb
        assert _keeps_off(over.path_past, over.circles, urgent.nav.planner.robot_radius_m)
    finally:
        e.physics.close()


def test_a_robot_that_stood_in_yield_where_it_is_may_still_pull_over_there(tmp_path):
    """From a hospital soak (seed 20261220 #35): a Ridgeback in the cross corridor, yielding to a
    p9 Ridgeback coming down it, found no refuge. Standing there in YIELD (not pulled over: the
    p9 was not given the path past it) got it nowhere, so its spot was marked failed, and that
    mark kept it from pulling over where it stood: every 2 s it left YIELD and entered it again,
    and the p9 waited for it to the end of the run. Its own spot counts as failed for pulling over
    only if it stood there pulled over."""
    path = write_scenario(tmp_path, "cross_corridor_column", [
        robot("urgent", "ridgeback", 28.88, 18.22, -1.45), robot("other", "ridgeback", 28.69, 17.07, 1.54)],
        stations=[])
    e = Engine(load_scenario(path))
    try:
        stage = e.traffic
        urgent = stage.robots["urgent"]
        assert urgent.nav.set_goal(1, (32.0, 4.0), e.physics.pose("urgent"), 0.0)
        rows = stage._poses().tolist()
        here = (rows[stage.robots["other"].index][0], rows[stage.robots["other"].index][1])
        stage._failed_refuges["other"] = [(here, 30.0, False)]  # stood here in YIELD, and it did not help
        over = stage._pull_over("other", "urgent", rows)
        assert over is not None and over.route is None  # it pulls over where it stands
        assert _keeps_off(over.path_past, over.circles, urgent.nav.planner.robot_radius_m)
        stage._failed_refuges["other"] = [(here, 30.0, True)]  # stood here pulled over: no help either
        stage._found_nothing.clear()
        again = stage._pull_over("other", "urgent", rows)
        assert again is None or again.route is not None
    finally:
        e.physics.close()


def test_a_robot_does_not_pull_over_abreast_of_another_standing_aside_for_the_same_robot(tmp_path):
    """From a hospital soak (seed 77003, #91): a p9 Ridgeback coming east along the 2.3 m north
    corridor; a p6 Ridgeback pulled over for it by the south wall, and a p8 TIAGo by the north
    wall beside it. Each spot left the p9 room to pass that robot alone, and together none: each
    was given up in turn, and both moved on 0.6 m, abreast again, for 95 s. The way past a spot
    now keeps off the others standing aside for the same robot too (where they stand, or go)."""
    path = write_scenario(tmp_path, "abreast", [
        robot("urgent", "ridgeback", 17.8, 19.54, 0.0), robot("aside", "ridgeback", 18.80, 18.69, 0.0),
        robot("tiago", "tiago_base", 18.85, 20.02, 0.0)], stations=[])
    e = Engine(load_scenario(path))
    try:
        stage = e.traffic
        urgent, aside, tiago = (stage.robots[n] for n in ("urgent", "aside", "tiago"))
        assert urgent.nav.set_goal(1, (38.0, 23.5), e.physics.pose("urgent"), 0.0)
        rows = stage._poses().tolist()
        reach = urgent.nav.planner.robot_radius_m
        x, y, yaw = rows[aside.index]
        aside_circles = pass_by_circles(urgent, aside, x, y, yaw)
        alone = pull_over(stage._grid, tiago, urgent, stage._order, rows, [])
        assert alone is not None and not _keeps_off(alone.path_past, aside_circles, reach)  # the soak's case
        stage.giving["aside"] = GivingWay("urgent", GiveWayAction.YIELD, 0.0, (), (0.0,), (x, y), beside=True)
        # no spot within reach leaves the p9 a way past both here: the TIAGo looks for a refuge
        assert stage._pull_over("tiago", "urgent", rows) is None
        # with the Ridgeback standing aside 3.7 m farther along instead, the p9 slaloms past both
        stage._found_nothing.clear()
        e.physics.set_pose("aside", 22.5, 18.69, 0.0)
        rows = stage._poses().tolist()
        x, y, yaw = rows[aside.index]
        over = stage._pull_over("tiago", "urgent", rows)
        assert over is not None
        assert _keeps_off(over.path_past, pass_by_circles(urgent, aside, x, y, yaw), reach)
    finally:
        e.physics.close()


def _corridor_ahead(x0: float, x1: float, y: float = 6.5) -> np.ndarray:
    """The other robot's path ahead: from x0 to x1 along y, sampled as the claims sample paths."""
    return resample_path(np.array([[x0, y], [x1, y]]), math.inf)


def test_a_robot_pulled_over_beside_a_path_goes_on_once_the_other_has_gone_by_it_not_while_it_comes():
    keepout_m = 1.04
    spot = (31.6, 4.8)  # 1.7 m beside the path: just beyond the keep-out and the 0.6 m it is passed by
    coming = Keepout(_corridor_ahead(27.0, 37.0), keepout_m)
    assert not may_go_on_beside(*spot, coming)  # the other is 4.6 m off and heads past it
    gone = Keepout(_corridor_ahead(33.0, 43.0), keepout_m)
    assert may_go_on_beside(*spot, gone)  # 1.4 m beyond it, driving away
    # a path that keeps well clear of it frees it wherever the other is
    assert may_go_on_beside(31.6, 3.8, coming)
    # one that passes it closer than the keep-out and 0.6 m keeps it there, even once past it
    assert not may_go_on_beside(33.5, 5.2, gone)


def _status(e: Engine, robot_name: str) -> str | None:
    """The status of the robot's one task (None before it is assigned)."""
    tasks = [t.status.value for t in e.all_tasks() if t.robot_name == robot_name]
    return tasks[0] if tasks else None


def test_two_p9_ridgebacks_head_on_do_not_take_turns_giving_way(random_floor, tmp_path):
    """From a soak of a random floor nobody drew (`random_floor.py --seed 1`, soak seed 20261236
    #9): two p9 Ridgebacks head-on in its 2.0 m corridor. ridgeback_1 pulled over 1.64 m beside
    ridgeback_2's way and went on at 32.5 s while ridgeback_2 still came towards it (the keep-out
    narrowed as ridgeback_2's bend fell off its 10 m); head-on again, ridgeback_2 gave way to it
    in turn, four times, and its task took 93 s instead of its 60 s alone. Now the one pulled
    over waits till the other has gone by, and the other never gives way."""
    path = write_scenario(tmp_path, "two_p9_ridgebacks", [
        robot("ridgeback_1", "ridgeback", 39.62, 6.43, 2.486), robot("ridgeback_2", "ridgeback", 21.62, 11.33, -1.477)],
        [task("ridgeback_1", "ward_1", 9, at=8.25, wait_time=3.75),
         task("ridgeback_2", "elevator_1", 9, at=1.11, wait_time=4.97)],
        map_name=str(random_floor(1)), stations=[], traffic_rules=True)
    e = Engine(load_scenario(path))
    try:
        while e.sim_time_s < 70.0 and _status(e, "ridgeback_2") != "completed":
            e.step(1.0)
        yields = [(ev["robot"], ev["other"]) for ev in e.events_log
                  if ev["event"] == "state" and ev["to"] == "YIELD"]
        assert yields == [("ridgeback_1", "ridgeback_2")]
        assert _status(e, "ridgeback_2") == "completed" and e.sim_time_s < 66.0  # alone: 60 s from 1.1 s
    finally:
        e.close()
