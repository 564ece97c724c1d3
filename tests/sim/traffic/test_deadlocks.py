"""Deadlocks: cycles in the wait-for graph, detected and resolved by priority."""

from __future__ import annotations

import math

import numpy as np

from sim.contract.events import DeadlockEvent
from sim.engine.engine import Engine
from sim.motion.navigation import NavMode, Velocity
from sim.traffic.deadlock_watch import PAIR_DEADLOCK_S, STUCK_YIELD_DEADLOCK_S
from sim.traffic.giving_way import GiveWayAction
from sim.world.scenario import load_scenario
from tests.sim.scenario_factory import robot, task, write_scenario


def head_on_pair_stuck_in_yield(tmp_path) -> tuple[Engine, list]:
    """Two Ridgebacks head-on in the south corridor, the p2 ("low") yielding to the p8 ("urgent")
    with no refuge found (it stands in YIELD), both at rest; with the list its events go to."""
    robots = [robot("urgent", "ridgeback", 20.0, 8.8, 0.0), robot("low", "ridgeback", 24.0, 8.8, math.pi)]
    tasks = [task("urgent", "lab", 8), task("low", "ward_d", 2)]
    e = Engine(load_scenario(write_scenario(tmp_path, "pair", robots, tasks, stations=[])))
    e.step(0.05)
    stage = e.traffic
    emitted: list = []
    stage._emit = emitted.append
    rows = stage._poses().tolist()
    stage._give_way("low", "urgent", e.sim_time_s, rows, stage._ranks(rows), (stage._keepout("urgent", "low", rows),),
                    lambda _name: None)
    stage.yield_blocked.add("low")  # it found no refuge
    for r in stage.robots.values():  # both at rest
        r.nav.hold()
        r.nav.velocity = Velocity()
    return e, emitted


def test_a_pair_that_stands_waiting_for_each_other_is_a_deadlock_the_more_urgent_one_backs_out(tmp_path):
    """Two robots head-on in the south corridor, each waiting for the other, the less urgent one
    having found no refuge (it stands in YIELD). For a moment that is the YIELD doing its work;
    after PAIR_DEADLOCK_S standing so it is a deadlock: the more urgent robot backs out of the
    other's way (a deadlock event names it), and the other is released to drive on."""
    e, emitted = head_on_pair_stuck_in_yield(tmp_path)
    try:
        stage = e.traffic
        rows = stage._poses().tolist()
        stage.waits_for = {"urgent": "low", "low": "urgent"}
        now = e.sim_time_s
        stage._resolve_deadlocks(now, rows, stage._ranks(rows), lambda _name: None)
        assert emitted == [] and "urgent" not in stage.giving  # not yet: the yield may still work
        stage._resolve_deadlocks(now + PAIR_DEADLOCK_S + 0.1, rows, stage._ranks(rows), lambda _name: None)
        assert emitted == [DeadlockEvent(now + PAIR_DEADLOCK_S + 0.1, ("low", "urgent"), "urgent", "backs out")]
        assert stage.giving["urgent"].for_robot == "low" and stage.giving["urgent"].action is GiveWayAction.YIELD
        assert "low" not in stage.giving and "low" not in stage.yield_blocked
    finally:
        e.physics.close()


def test_a_yield_with_no_way_out_that_the_other_waits_for_is_a_deadlock_after_a_while(tmp_path):
    """From hospital soaks (seeds 60221 #97, 20261220 #35): a robot yields to a more urgent one and
    finds no way out, so it stands in YIELD and asks for no floor: it waits for nobody in the
    wait-for graph, while the urgent robot waits for it. That is a deadlock of two as well. The
    yielding robot looks again every few seconds, so it is given STUCK_YIELD_DEADLOCK_S, then the
    more urgent robot backs out, the other is released, and it is not asked at once to make room
    for the robot backing out of its way (which undid the resolution in the same tick)."""
    e, emitted = head_on_pair_stuck_in_yield(tmp_path)
    try:
        stage = e.traffic
        rows = stage._poses().tolist()
        stage.waits_for = {"urgent": "low"}  # "low" asks for no floor
        now = e.sim_time_s
        stage._resolve_deadlocks(now, rows, stage._ranks(rows), lambda _name: None)
        later = now + PAIR_DEADLOCK_S + 0.1
        stage._resolve_deadlocks(later, rows, stage._ranks(rows), lambda _name: None)
        assert emitted == [] and "urgent" not in stage.giving  # not yet: it may still find a way out
        late = now + STUCK_YIELD_DEADLOCK_S + 0.1
        stage._resolve_deadlocks(late, rows, stage._ranks(rows), lambda _name: None)
        assert emitted == [DeadlockEvent(late, ("low", "urgent"), "urgent", "backs out")]
        gw = stage.giving["urgent"]
        assert gw.for_robot == "low" and gw.backs_out
        assert "low" not in stage.giving and "low" not in stage.yield_blocked

        # the robot backing out, blocked by the one it backs out for, does not make it give way
        stage.robots["urgent"].nav.mode = NavMode.SIDESTEP
        ranks = stage._ranks(rows)
        assert ranks["low"] > ranks["urgent"]
        stage._clear_the_way_out("urgent", "low", late, rows, ranks, lambda _name: None)
        assert "low" not in stage.giving
    finally:
        e.physics.close()


def test_two_ridgebacks_jammed_side_by_side_part_with_one_straight_step(tmp_path):
    """From hospital soak 5150 #50: an idle Ridgeback and a p8 one stand side by side in the
    south corridor, heading opposite ways, 1.03 m apart: each inside the other's turning circle,
    so neither may turn, and the 0.24 m between them is finer than the claim grid tells, so
    neither may claim its way out. The idle one makes way, the p8 is asked to make it room, and
    (before this rule) the pair stood so to the end of the run. Now, standing so for
    PAIR_DEADLOCK_S, the less urgent one takes one straight step away from the other, and the p8
    delivers; the two never touch."""
    robots = [robot("urgent", "ridgeback", 20.55, 9.27, 3.11), robot("idle", "ridgeback", 20.70, 8.24, -0.04)]
    e = Engine(load_scenario(write_scenario(tmp_path, "jam", robots, [task("urgent", "reception", 8)], stations=[])))
    try:
        while not e.finished and e.sim_time_s < 60.0:
            e.step(0.5)
        assert e.finished, "the p8 never got out of the jam"
        (t,) = e.all_tasks()
        assert t.status.value == "completed"
        steps = [x for x in e.events_log if x.get("event") == "deadlock"]
        assert steps and steps[0]["robot"] == "idle" and steps[0]["resolution"] == "steps apart"
        assert e.metrics.robot_robot_collisions == 0 and e.metrics.robot_wall_collisions == 0
    finally:
        e.physics.close()


def test_a_robot_standing_aside_in_a_cycle_of_waits_and_holds_goes_on(tmp_path):
    """From hospital soak 5150 #6: a p8 stood aside for a p6, the p6 stood aside for a p7, and the
    p7 waited for the p8. Nobody in that ring will come by the robots standing aside; it is a
    deadlock the wait-for graph alone does not show. After PAIR_DEADLOCK_S the most urgent robot
    standing aside (the p8) goes on: its YIELD ends and a deadlock event names it."""
    robots = [robot("p8", "tiago_base", 14.0, 19.25), robot("p6", "tiago_base", 20.0, 19.25),
              robot("p7", "tiago_base", 26.0, 19.25)]
    tasks = [task("p8", "north_east_end", 8), task("p6", "north_west_end", 6), task("p7", "north_west_end", 7)]
    e = Engine(load_scenario(write_scenario(tmp_path, "ring", robots, tasks)))
    try:
        e.step(0.05)
        stage = e.traffic
        emitted: list = []
        stage._emit = emitted.append
        rows = stage._poses().tolist()
        for b, a in (("p8", "p6"), ("p6", "p7")):
            stage._give_way(b, a, e.sim_time_s, rows, stage._ranks(rows), (stage._keepout(a, b, rows),),
                            lambda _name: None)
        for r in stage.robots.values():
            r.nav.hold()
            r.nav.velocity = Velocity()
        stage.waits_for = {"p7": "p8"}
        now = e.sim_time_s
        stage._resolve_deadlocks(now, rows, stage._ranks(rows), lambda _name: None)
        assert emitted == [] and "p8" in stage.giving  # not yet
        later = now + PAIR_DEADLOCK_S + 0.1
        stage._resolve_deadlocks(later, rows, stage._ranks(rows), lambda _name: None)
        assert emitted == [DeadlockEvent(later, ("p6", "p7", "p8"), "p8", "goes on")]
        assert "p8" not in stage.giving and stage.robots["p8"].machine.state.name == "NAVIGATE_TO_GOAL"
        assert stage.giving["p6"].for_robot == "p7"  # the less urgent one still stands aside
    finally:
        e.physics.close()


def test_a_robot_that_made_room_for_another_s_way_out_of_its_own_way_goes_on_once_that_is_out(tmp_path):
    """From hospital soak 5150 #6: a p6 yielding to a p8 was blocked on its way out by the p8, so
    the p8 was asked to make it room (priority inheritance) and yielded to the p6 in turn. Each
    then stood aside for the other, so for nobody who moves, for a whole minute. Once the p6 has
    stopped moving out, the p8's give-way (the later one) ends, and the p6's stays."""
    robots = [robot("p8", "tiago_base", 14.0, 19.25), robot("p6", "tiago_base", 14.6, 19.25, math.pi)]
    tasks = [task("p8", "north_east_end", 8), task("p6", "north_west_end", 6)]
    e = Engine(load_scenario(write_scenario(tmp_path, "mutual", robots, tasks)))
    try:
        e.step(0.05)
        stage = e.traffic
        rows = stage._poses().tolist()
        now = e.sim_time_s
        stage._give_way("p6", "p8", now, rows, stage._ranks(rows), (stage._keepout("p8", "p6", rows),),
                        lambda _name: None)
        stage._give_way("p8", "p6", now + 1.0, rows, stage._ranks(rows), (stage._keepout("p6", "p8", rows),),
                        lambda _name: None)
        for r in stage.robots.values():
            r.nav.hold()
            r.nav.velocity = Velocity()
        stage.waits_for = {}
        stage._release(now + 2.0, rows, lambda _name: None)
        assert "p8" not in stage.giving and stage.robots["p8"].machine.state.name == "NAVIGATE_TO_GOAL"
        assert stage.giving["p6"].for_robot == "p8"
    finally:
        e.physics.close()


def test_a_robot_steps_past_the_other_s_body_only_along_the_step_not_along_its_next_route(tmp_path):
    """Safety, from hospital soak 77003 #82 (on a branch): a Ridgeback stepping apart from another
    may claim through that one's body, the step being checked exactly. The exemption held as
    long as the robot stayed in SIDESTEP, so the way out it took after the step (a new route, the
    same mode) ran diagonally past the standing one's corner unclaimed and touched it. The
    exemption now holds along the step's own route only: on a new route the other's body stops
    the robot's claim again."""
    robots = [robot("urgent", "ridgeback", 20.55, 9.27, 3.11), robot("idle", "ridgeback", 20.70, 8.24, -0.04)]
    e = Engine(load_scenario(write_scenario(tmp_path, "jam", robots, [task("urgent", "reception", 8)], stations=[])))
    try:
        stage = e.traffic
        while not any(x.get("event") == "deadlock" for x in e.events_log) and e.sim_time_s < 30.0:
            e.step(0.05)
        idle = stage.robots["idle"]
        assert idle.nav.mode is NavMode.SIDESTEP and stage._stepping_from("idle") == "urgent"
        # its way out after the step: a new route in the same mode, past the standing one's corner
        x, y, _ = stage._poses()[idle.index]
        idle.nav.start_route(np.array([[x, y], [x - 0.6, y + 0.5], [x - 1.5, y + 0.6]]))
        assert idle.nav.mode is NavMode.SIDESTEP and "idle" in stage.giving
        # no longer exempt: its claims are stopped by the other's body like anyone's (what the
        # exemption does to the claims: test_claims.py, the robot stepping apart)
        assert stage._stepping_from("idle") is None
    finally:
        e.physics.close()


def test_two_ridgebacks_head_on_in_a_corridor_too_narrow_to_pass_get_through(random_floor, tmp_path):
    """From a soak of a random floor nobody drew (`random_floor.py --seed 4`, soak seed 20261241
    #16): two Ridgebacks head-on in its 1.9 m corridor, where they cannot pass. The p1 yielded and
    found no refuge: its 16 planner searches went on spots behind the corridor's walls (rooms a
    door away, 10 m round), and a spot farther than 3 m was tried through the planner only. As a
    deadlock each was told in turn to back out, with no refuge either, for 500 s; 4.6 m behind
    the p1 its own corridor is free. A spot in a straight line is taken however far (up to 8 m)."""
    robots = [robot("ridgeback_3", "ridgeback", 1.73, 25.83, -2.111),
              robot("ridgeback_4", "ridgeback", 23.68, 13.83, -2.049)]
    tasks = [task("ridgeback_3", "ward_9", 1, at=22.01, wait_time=3.08),
             task("ridgeback_3", "lab_1", 0, at=57.05, wait_time=2.23),
             task("ridgeback_4", "ward_7", 2, at=38.83, wait_time=0.15)]
    path = write_scenario(tmp_path, "two_in_a_1_9_m_corridor", robots, tasks, map_name=str(random_floor(4)),
                          stations=[], traffic_rules=True, max_sim_time=300)
    e = Engine(load_scenario(path))
    try:
        e.run()
        assert [t.status.value for t in e.fleet.manager.tasks()] == ["completed"] * 3
        assert e.sim_time_s < 240.0  # 204 s: the p2's task done at 91 s, the p1's two at 133 s and 204 s
        assert e.robot_robot_collisions == 0
    finally:
        e.close()
