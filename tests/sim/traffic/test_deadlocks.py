"""Deadlocks: cycles in the wait-for graph, detected and resolved by priority."""

from __future__ import annotations

import math

from sim.contract.events import DeadlockEvent
from sim.engine.engine import Engine
from sim.motion.navigation import NavMode, Velocity
from sim.traffic.giving_way import GiveWayAction
from sim.traffic.traffic_stage import PAIR_DEADLOCK_S, STUCK_YIELD_DEADLOCK_S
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
