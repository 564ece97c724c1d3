"""Chains of robots giving way: a robot stands aside for one that moves on, not for one that
stands aside itself."""

from __future__ import annotations

import math

import pytest

from fsm.robot_states import RobotState
from sim.engine.engine import Engine
from sim.motion.navigation import NavMode, Velocity
from sim.traffic.giving_way import GiveWayAction, GivingWay
from sim.world.scenario import load_scenario
from tests.sim.scenario_factory import CORRIDOR_STATIONS, CROSS_CORRIDOR_X, robot, task, write_scenario
from tests.sim.traffic.stage_setup import DOOR_PAIR, after_one_step, no_one_giving_way

pytestmark = pytest.mark.slow


def standing_aside_chain(tmp_path) -> Engine:
    """At the foot of the cross corridor, three Ridgebacks: "mid" (p7) stands aside for "urgent"
    (p9), and "low" (p7), in the p9's way, stands aside for "mid"."""
    x = CROSS_CORRIDOR_X
    robots = [robot("urgent", "ridgeback", x - 0.35, 11.6, -math.pi / 2),
              robot("mid", "ridgeback", x + 0.6, 10.3, math.pi / 2),
              robot("low", "ridgeback", x - 0.55, 10.1, -math.pi / 2)]
    tasks = [task("urgent", "lab", 9), task("mid", "ward_a", 7), task("low", "ward_c", 7)]
    e = Engine(load_scenario(write_scenario(tmp_path, "chain", robots, tasks, stations=[], max_sim_time=300)))
    e.step(0.05)
    no_one_giving_way(e)  # the chain is set up below
    stage = e.traffic
    rows = stage._poses().tolist()
    for b, a in (("mid", "urgent"), ("low", "mid")):  # each stands aside where it is
        stage._give_way(b, a, e.sim_time_s, rows, stage._ranks(rows), (stage._keepout(a, b, rows),),
                        lambda _name: None)
        stage.giving[b].beside = True
        stage.robots[b].nav.hold()
        stage.robots[b].nav.velocity = Velocity()
    assert stage.robots["low"].machine.giving_way_to == "mid"
    return e


def test_a_robot_standing_aside_for_one_that_stands_aside_gives_way_to_the_robot_it_blocks(tmp_path):
    """From a hospital soak (seed 20261220 #35): at the foot of the cross corridor a p7 Ridgeback
    ("low") stood aside for another p7 ("mid"), which had itself stood aside for a p9 ("urgent");
    "low" stood in the p9's way, and as it gave way to a robot that was going nowhere, nothing
    moved it: the p9 waited for it for 200 s. It now gives way to the p9 instead, and every task
    arrives without contact."""
    e = standing_aside_chain(tmp_path)
    try:
        stage = e.traffic
        rows = stage._poses().tolist()
        ranks = stage._ranks(rows)

        stage._clear_the_way("urgent", "low", e.sim_time_s, rows, stage._ranks(rows), lambda _name: None)

        gw = stage.giving["low"]
        assert gw.for_robot == "urgent" and gw.action is GiveWayAction.YIELD
        assert stage.robots["low"].machine.state == RobotState.YIELD
        assert stage.robots["low"].machine.giving_way_to == "urgent"
        assert stage.giving["mid"].for_robot == "urgent"  # the robot it stood aside for is left as it was
        assert ranks["urgent"] < ranks["low"]

        e.run()
        assert e.finished
        assert [(t.robot_name, t.status.value) for t in e.all_tasks() if t.status.value != "completed"] == []
        assert e.metrics.robot_robot_collisions == 0 and e.metrics.robot_wall_collisions == 0
    finally:
        e.physics.close()


def test_a_robot_that_yields_again_to_another_robot_at_once_looks_for_its_way_out(tmp_path):
    """From a hospital soak (seed 90210 #135): a p9 Ridgeback pulled over for one robot was told,
    in the same tick, to yield to another p9 instead. Its drive saw YIELD before and after, so it
    never looked for a way out of the new robot's way: it held where it stood, in YIELD, for the
    60 s a give-way may last, five times over, and five robots stood round it from 180 s to 570 s.
    Its drive now sees the new yield and starts it: a way out, a spot beside the other's path, or,
    where it finds neither, a yield known to be blocked, which the deadlock watch resolves."""
    e = standing_aside_chain(tmp_path)
    try:
        stage = e.traffic
        sync = e._navigation.sync
        sync("low", stage._poses(), e.sim_time_s)  # its drive has seen it in YIELD (for "mid")
        low = stage.robots["low"]
        low.nav.hold()
        rows = stage._poses().tolist()

        stage._clear_the_way("urgent", "low", e.sim_time_s, rows, stage._ranks(rows),
                             lambda name: sync(name, stage._poses(), e.sim_time_s))

        gw = stage.giving["low"]
        assert gw.for_robot == "urgent" and low.machine.state == RobotState.YIELD
        assert low.nav.mode is NavMode.SIDESTEP or gw.beside or "low" in stage.yield_blocked
    finally:
        e.physics.close()


def column(tmp_path, lead: int, follower: int, urgent: int) -> Engine:
    """Two Ridgebacks one behind the other going down the cross corridor to the lab ("lead" in
    front), a third ("urgent") at its foot, about to come up it; nobody giving way yet."""
    x = CROSS_CORRIDOR_X
    robots = [robot("lead", "ridgeback", x, 11.2, -math.pi / 2), robot("follower", "ridgeback", x, 12.6, -math.pi / 2),
              robot("urgent", "ridgeback", x + 1.2, 8.6, math.pi)]
    tasks = [task("lead", "lab", lead), task("follower", "lab", follower), task("urgent", "ward_a", urgent)]
    e = Engine(load_scenario(write_scenario(tmp_path, "column", robots, tasks, stations=[])))
    e.step(0.05)
    for r in e.traffic.robots.values():  # whatever the first step decided: back on their paths
        if r.machine.state in (RobotState.YIELD, RobotState.PASS):
            r.machine.clear()
            x_m, y_m, yaw = e.physics.pose(r.name)
            r.nav.resume_goal((x_m, y_m, yaw), e.sim_time_s)
    e.traffic.giving.clear()
    return e


def test_a_robot_follows_one_that_leads_its_way_at_the_same_priority(tmp_path):
    """From a hospital soak (seed 424243 #42): two p4 Ridgebacks went down the cross corridor one
    behind the other; the one in front, held at the corridor's foot, yielded to the one behind it,
    in the mouth a p8 had to come in by, and the run ran out of time. The follower now follows."""
    e = column(tmp_path, lead=4, follower=4, urgent=8)
    try:
        stage = e.traffic
        rows = stage._poses().tolist()
        ranks = stage._ranks(rows)
        assert ranks["follower"] < ranks["lead"]  # more path left: it would go first
        stage.waits_for = {"follower": "lead"}
        stage._clear_the_way("follower", "lead", e.sim_time_s, rows, ranks, lambda _name: None)
        assert "lead" not in stage.giving
        assert stage.robots["lead"].machine.state == RobotState.NAVIGATE_TO_GOAL
    finally:
        e.physics.close()


def test_a_more_urgent_robot_behind_still_has_the_one_in_front_give_way(tmp_path):
    e = column(tmp_path, lead=3, follower=9, urgent=1)
    try:
        stage = e.traffic
        rows = stage._poses().tolist()
        stage.waits_for = {"follower": "lead"}
        stage._clear_the_way("follower", "lead", e.sim_time_s, rows, stage._ranks(rows), lambda _name: None)
        assert stage.giving["lead"].for_robot == "follower"
        assert stage.robots["lead"].machine.state == RobotState.YIELD
    finally:
        e.physics.close()


def test_a_robot_behind_one_that_waits_for_a_more_urgent_robot_waits_behind_it(tmp_path):
    """A p5 behind a p3 that waits for a p8: the p5 waits behind the p3, as priority inheritance
    has it (the p8 is ahead of both), rather than have the p3 step aside into the p8's way
    (without it, hospital soak 20261220 #35 ran out of time in a jam in the cross corridor)."""
    e = column(tmp_path, lead=3, follower=5, urgent=8)
    try:
        stage = e.traffic
        rows = stage._poses().tolist()
        ranks = stage._ranks(rows)
        assert ranks["urgent"] < ranks["follower"] < ranks["lead"]
        stage.waits_for = {"follower": "lead", "lead": "urgent"}
        stage._clear_the_way("follower", "lead", e.sim_time_s, rows, ranks, lambda _name: None)
        assert "lead" not in stage.giving
        assert stage.robots["lead"].machine.state == RobotState.NAVIGATE_TO_GOAL
        assert stage.waiting_chain("follower") == ["follower", "lead", "urgent"]
    finally:
        e.physics.close()



def test_a_yield_is_not_over_while_the_robot_yielded_to_still_waits_for_it(tmp_path):
    """AWS soak 20261223 #59: a TIAGo yielded to a p8 Ridgeback at a double door from a spot
    beside the door, out of the Ridgeback's keep-out but not of its claims. Released as soon as it
    stood, because the Ridgeback's path no longer came by where it had left its way, it went on,
    was told to yield again, and shuttled between two spots 0.3 m apart for 550 s while the
    Ridgeback waited for it. A yield is over only once the robot yielded to no longer waits for it."""
    tasks = [task("ridgeback", "ward_e1", 8)]
    with after_one_step(tmp_path, "door_pair", DOOR_PAIR, tasks) as e:
        stage = e.traffic
        tiago = e.robots["tiago"]
        tiago.nav.hold()
        tiago.nav.sidestep_done = True
        rows = stage._poses().tolist()
        yielding = GivingWay("ridgeback", GiveWayAction.YIELD, 0.0, (), (0.0,), (5.74, -10.10))
        stage.giving["tiago"] = yielding
        stage.waits_for = {}
        assert stage._may_go_on("tiago", yielding, 1.0, rows)  # the keep-out alone would release it
        stage.waits_for = {"ridgeback": "tiago"}
        assert not stage._may_go_on("tiago", yielding, 1.0, rows)


@pytest.mark.parametrize(("third", "asked"), [(2, True), (3, False)])
def test_a_robot_making_way_has_one_less_urgent_than_the_robot_it_makes_way_for_make_it_room(tmp_path, third, asked):
    """From a hospital soak (seed 20261228, #111): an idle Ridgeback making way for a p3 Ridgeback
    had a p2 Ridgeback across its way out, in PASS for it, and no room to step apart from it; the
    p2 stood there 494 s, to the end of the run. On its way out a robot has a robot less urgent
    than the one it gives way to make it room (priority inheritance, after PIBT); one as urgent as
    that is not asked (hospital soak 1618033 #13: a p9 so made to yield to another's way out stood
    aside for good)."""
    robots = [robot("idle", "ridgeback", 15.79, 9.15, -1.54), robot("p3", "ridgeback", 14.43, 8.99, -0.62),
              robot("third", "ridgeback", 17.35, 8.67, -3.13)]
    tasks = [task("p3", "ward_d", 3), task("third", "ward_d", third)]
    with after_one_step(tmp_path, "making_way_out", robots, tasks, map_name="hospital") as e:
        no_one_giving_way(e)
        stage = e.traffic
        rows = stage._poses().tolist()
        # the precedence it borrows, just before the p3's (as if the p3 had 100 m left: ahead of
        # the third robot by rank in both cases, so only the urgency rule decides)
        stage.giving["idle"] = GivingWay("p3", GiveWayAction.MAKE_WAY, e.sim_time_s, (), (-3.0, -100.0, -1.0, 1.0),
                                         (15.79, 9.15))
        stage.robots["idle"].nav.mode = NavMode.SIDESTEP
        ranks = stage._ranks(rows)
        assert ranks["third"] > ranks["idle"]  # the one making way goes first
        stage._clear_the_way_out("idle", "third", e.sim_time_s, rows, ranks, lambda _name: None)
        gw = stage.giving.get("third")
        assert (gw is not None and gw.for_robot == "idle") is asked


@pytest.mark.parametrize("low_priority", [3, 4])
def test_the_robot_given_way_to_is_asked_to_make_room_in_turn_only_once_it_stands(tmp_path, low_priority):
    """From an AWS soak (seed 20261240, #12): a p3 TIAGo on its way out of a p4 TIAGo's way was
    blocked by that very robot, which drove on at 0.9 m/s and waited for it; the p4 was told to
    give way to the p3 in turn, turned onto a way out of its own at speed while the p3 drove
    towards it, and they touched. The robot it gives way to makes it room (priority inheritance,
    after PIBT) only once it stands; at equal priority too."""
    robots = [robot("urgent", "tiago_base", 20.0, 19.25, 0.0), robot("low", "tiago_base", 21.6, 19.25, math.pi)]
    tasks = [task("urgent", "north_east_end", 4), task("low", "north_west_end", low_priority)]
    with after_one_step(tmp_path, "way_out_into_the_urgent", robots, tasks, map_name="hospital",
                        stations=CORRIDOR_STATIONS) as e:
        no_one_giving_way(e)
        stage = e.traffic
        rows = stage._poses().tolist()
        ranks = stage._ranks(rows)
        stage.giving["low"] = GivingWay("urgent", GiveWayAction.YIELD, e.sim_time_s, (),
                                        (*ranks["urgent"][:2], -1.0, ranks["urgent"][3]), (21.6, 19.25))
        stage.robots["low"].nav.mode = NavMode.SIDESTEP
        stage.waits_for = {"urgent": "low"}
        urgent = stage.robots["urgent"]
        urgent.nav.velocity = Velocity(0.9, 0.0, 0.0)
        ranks = stage._ranks(rows)
        assert ranks["urgent"] > ranks["low"]  # the one on its way out goes first
        stage._clear_the_way_out("low", "urgent", e.sim_time_s, rows, ranks, lambda _name: None)
        assert "urgent" not in stage.giving and urgent.machine.state == RobotState.NAVIGATE_TO_GOAL
        urgent.nav.velocity = Velocity()  # it stands: now it makes room
        stage._clear_the_way_out("low", "urgent", e.sim_time_s, rows, ranks, lambda _name: None)
        assert stage.giving["urgent"].for_robot == "low"
