"""One robot at a station at a time: who the station is for, and who queues for it."""

from __future__ import annotations

import math

from fsm.robot_states import RobotState
from sim.contract.events import DeadlockEvent
from sim.engine.engine import Engine
from sim.traffic.giving_way import GiveWayAction, GivingWay
from sim.world.scenario import load_scenario
from tests.sim.scenario_factory import robot, task, write_scenario
from tests.sim.traffic.stage_setup import after_one_step

RECEPTION = (1.80, 8.00)  # the AWS map's reception station [m]


def test_a_robot_giving_way_to_a_more_urgent_one_does_not_take_the_station_from_it(tmp_path):
    """From a hospital soak (seed 1618033, #48): a p3 TIAGo yielding to a p8 Ridgeback in the
    pharmacy's doorway, both bound for the pharmacy. Yielding, it borrowed the p8's precedence, so
    the station was counted as the p3's and the p8 queued for it; the robots leaving the room
    waited for the p8 and the p3 for them, to the end of the run. The station goes by the robots'
    own priorities: the p8 holds it, and the p3 queues."""
    robots = [robot("urgent", "ridgeback", 31.0, 21.2, math.pi / 2), robot("low", "tiago_base", 30.05, 21.47, 2.97)]
    tasks = [task("urgent", "pharmacy", 8), task("low", "pharmacy", 3)]
    e = Engine(load_scenario(write_scenario(tmp_path, "pharmacy_door", robots, tasks, stations=[])))
    try:
        e.step(0.1)
        stage = e.traffic
        rows = stage._poses().tolist()
        assert stage._give_way("low", "urgent", e.sim_time_s, rows, stage._ranks(rows),
                               (stage._keepout("urgent", "low", rows),), lambda _name: None)
        e.step(1.0)  # the p8 drives on, 2.6 m from the station: the p3 still borrows its precedence
        gw = stage.giving.get("urgent")
        assert gw is None or gw.station is None, "the p8 queues for the robot yielding to it"
    finally:
        e.physics.close()



def test_a_robot_that_waits_for_another_does_not_hold_the_station(tmp_path):
    """From AWS soaks (seeds 5150 #127, 424243 #75): robots for one station came near it; the
    station went to the one with more path left, which was waiting for another robot (behind the
    one in front, or in PASS for a p9 that the queueing robot stood in the way of). The others
    queued for it, and each waited for another, none at the station, to the end of the run. A
    robot that waits for another does not hold the station: the next one near it does."""
    robots = [robot("front", "tiago_base", 31.0, 22.0, math.pi / 2),
              robot("behind", "tiago_base", 31.0, 21.2, math.pi / 2)]
    tasks = [task("front", "pharmacy", 5), task("behind", "pharmacy", 5)]
    e = Engine(load_scenario(write_scenario(tmp_path, "pharmacy_pair", robots, tasks, stations=[])))
    try:
        e.step(0.05)
        stage = e.traffic
        rows = stage._poses().tolist()
        own = stage._own_rank_by_name(rows)
        assert own("behind") < own("front")  # more path left: first in an encounter
        holder = stage._queues.holder("pharmacy", rows, own, {})
        assert holder is not None and holder.name == "behind"
        holder = stage._queues.holder("pharmacy", rows, own, {}, waiting={"behind"})
        assert holder is not None and holder.name == "front"
        assert stage._queues.holder("pharmacy", rows, own, {}, waiting={"behind", "front"}) is None
    finally:
        e.physics.close()


def test_two_robots_of_one_priority_for_one_station_do_not_wait_for_each_other(tmp_path):
    """From an AWS soak (seed 20261222, #23): two p9s for reception. The Ridgeback, 1.3 m from it,
    yielded to the TIAGo (more path left goes first); the TIAGo, come nearer, queued for the
    Ridgeback (its own path left now the shorter); each waited for the other for the 60 s a yield
    lasts, 84 s for a task that takes 11 s alone. A robot yielding to one that queues for it goes
    on (the release on its own: the next test)."""
    robots = [robot("tiago_1", "tiago_base", 1.38, 15.83, -0.377), robot("ridgeback_6", "ridgeback", 7.08, 9.58, 3.01)]
    tasks = [task("tiago_1", "operating_room_e", 1, 19.11, 0.12, "linen"),
             task("ridgeback_6", "elevator_lobby", 5, 21.88, 2.64, "lab_sample"),
             task("ridgeback_6", "reception", 9, 32.87, 0.56),
             task("tiago_1", "reception", 9, 35.55, 1.92, "meals")]
    e = Engine(load_scenario(write_scenario(tmp_path, "reception_p9s", robots, tasks, map_name="aws_hospital",
                                            stations=[])), seed=0, traffic_rules=True)
    try:
        def p9s() -> list:
            return [t for t in e.all_tasks() if t.priority == 9]

        while e.sim_time_s < 150.0 and sum(t.finished_at is not None for t in p9s()) < 2:
            e.step(1.0)
        urgent = p9s()
        assert len(urgent) == 2 and all(t.status.value == "completed" for t in urgent)
        took = {t.robot_name: t.finished_at - t.assigned_at for t in urgent}
        # on the old rule: 84 s and 76 s; alone, each takes 11-15 s
        assert took["ridgeback_6"] < 45.0 and took["tiago_1"] < 45.0, took
        assert e.metrics.robot_robot_collisions == 0
    finally:
        e.physics.close()


def test_a_robot_yielding_to_one_that_queues_for_it_goes_on(tmp_path):
    """The release behind #23 on its own: the Ridgeback yields to the TIAGo, which then queues for
    the Ridgeback at reception. The yield is over whatever the TIAGo's path: the station's order,
    not the yield, says who goes first. A yield to a robot that yields back is not released so."""
    robots = [robot("ridgeback", "ridgeback", 2.2, 9.27, -1.57), robot("tiago", "tiago_base", 2.9, 6.6, 2.3)]
    tasks = [task("ridgeback", "reception", 9), task("tiago", "reception", 9)]
    with after_one_step(tmp_path, "reception_pair", robots, tasks) as e:
        stage = e.traffic
        e.robots["ridgeback"].nav.hold()
        rows = stage._poses().tolist()
        # it left its way at the station itself, so the TIAGo's path still comes by there
        yielding = GivingWay("tiago", GiveWayAction.YIELD, 0.0, (), (0.0,), RECEPTION)
        stage.giving["ridgeback"] = yielding
        for action, goes_on in ((GiveWayAction.QUEUE, True), (GiveWayAction.YIELD, False)):
            back = GivingWay("ridgeback", action, 1.0, (), (0.0,), (2.9, 6.6),
                             "reception" if action is GiveWayAction.QUEUE else None)
            stage.giving["tiago"] = back
            assert stage._may_go_on("ridgeback", yielding, 2.0, rows) is goes_on, action


def test_a_queue_spot_in_the_way_of_the_robot_ahead_is_a_deadlock_its_robot_backs_out(tmp_path):
    """From an AWS soak (seed 20261226, #67; the whole run is kept in data/): three p4 TIAGos for
    office_e. From 115 s tiago_1, heading in, waited in PASS for tiago_5, queueing 1.2 m from the
    station in its way (tiago_5 queued behind tiago_8, tiago_8 behind tiago_1, each lending the
    precedence it had then); tiago_5 waited for the station, so for tiago_1. A station queue was no
    edge of the wait-for graph, so nothing saw the ring, and the three stood to the end of the run
    (500 s). The queue is an edge now: the ring is a deadlock, tiago_5 leaves its queue spot, and
    tiago_1 gets to the station."""
    robots = [robot("tiago_1", "tiago_base", 2.72, -0.56, -1.58), robot("tiago_5", "tiago_base", 2.27, -1.35, 0.69),
              robot("tiago_8", "tiago_base", 0.55, -3.86, -1.48)]
    tasks = [task(name, "office_e", 4, wait_time=1.5) for name in ("tiago_1", "tiago_5", "tiago_8")]
    with after_one_step(tmp_path, "office_e_ring", robots, tasks) as e:
        stage = e.traffic
        e.robots["tiago_1"].machine.clear()  # (the first step had it yield to tiago_5, a robot not yet queueing)
        for name, ahead, lent in (("tiago_8", "tiago_1", (-4.0, -30.0, -1.0, 0.0)),
                                  ("tiago_5", "tiago_8", (-4.0, -31.0, -1.0, 7.0))):
            e.robots[name].machine.yield_to(ahead, 4)
            e.robots[name].nav.hold()
            at = tuple(e.physics.pose_array()[e.robots[name].index][:2])
            stage.giving[name] = GivingWay(ahead, GiveWayAction.QUEUE, 0.0, (), lent, at, "office_e")
        e.step(1.0)
        assert stage.waits_for.get("tiago_1") == "tiago_5"  # in PASS for the robot queueing in its way
        assert stage.queue_waits == {"tiago_5": "tiago_1", "tiago_8": "tiago_1"}
        while e.sim_time_s < 40.0 and e.robots["tiago_1"].machine.state != RobotState.EXECUTING_GOAL:
            e.step(0.5)
        assert e.robots["tiago_1"].machine.state == RobotState.EXECUTING_GOAL, stage.reason("tiago_1")
        ring = [d for d in e.events if isinstance(d, DeadlockEvent)]
        assert [(d.robots, d.resolved_by, d.resolution) for d in ring][:1] == \
            [(("tiago_1", "tiago_5"), "tiago_5", "backs out")]
        assert e.metrics.robot_robot_collisions == 0 and e.metrics.robot_wall_collisions == 0
