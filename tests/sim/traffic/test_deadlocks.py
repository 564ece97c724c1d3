"""Deadlocks: cycles in the wait-for graph, detected and resolved by priority."""

from __future__ import annotations

import math

from sim.contract.events import DeadlockEvent
from sim.engine.engine import Engine
from sim.motion.navigation import Velocity
from sim.traffic.giving_way import GiveWayAction
from sim.traffic.traffic_stage import PAIR_DEADLOCK_S
from sim.world.scenario import load_scenario
from tests.sim.scenario_factory import robot, task, write_scenario


def test_a_pair_that_stands_waiting_for_each_other_is_a_deadlock_the_more_urgent_one_backs_out(tmp_path):
    """Two robots head-on in the south corridor, each waiting for the other, the less urgent one
    having found no refuge (it stands in YIELD). For a moment that is the YIELD doing its work;
    after PAIR_DEADLOCK_S standing so it is a deadlock: the more urgent robot backs out of the
    other's way (a deadlock event names it), and the other is released to drive on."""
    robots = [robot("urgent", "ridgeback", 20.0, 8.8, 0.0), robot("low", "ridgeback", 24.0, 8.8, math.pi)]
    tasks = [task("urgent", "lab", 8), task("low", "ward_d", 2)]
    e = Engine(load_scenario(write_scenario(tmp_path, "pair", robots, tasks, stations=[])))
    try:
        e.step(0.05)
        stage = e.traffic
        emitted = []
        stage._emit = emitted.append
        rows = stage._poses().tolist()
        ranks = stage._ranks(rows)
        stage._give_way("low", "urgent", e.sim_time_s, rows, ranks, (stage._keepout("urgent", "low", rows),),
                        lambda _name: None)
        stage.yield_blocked.add("low")  # it found no refuge
        for r in stage.robots.values():  # both at rest
            r.nav.hold()
            r.nav.velocity = Velocity()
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
