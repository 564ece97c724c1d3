"""The reason a robot waits, in the console's words."""

from __future__ import annotations

from sim.contract.snapshot import Snapshot
from sim.traffic.explain import waiting_reason
from sim.traffic.giving_way import GiveWayAction, GivingWay
from tests.sim.scenario_factory import task
from tests.sim.traffic.stage_setup import DOOR_PAIR, after_one_step, no_one_giving_way

PRIORITIES = {"tiago_1": 4, "tiago_2": 8, "tiago_5": 4, "tiago_8": 4, "idle": None}


def _queue(holder: str) -> GivingWay:
    return GivingWay(holder, GiveWayAction.QUEUE, 0.0, (), (0.0,), (0.0, 0.0), "office_e")


def test_a_queueing_robot_names_the_robot_it_waits_for_now_not_the_one_it_first_queued_behind():
    """In AWS soak 20261226 #67 tiago_5 said "occupied by tiago_8" long after tiago_8 had itself
    queued: the robot ahead is asked afresh each tick."""
    queues = {"tiago_5": _queue("tiago_8"), "tiago_8": _queue("tiago_1")}
    assert waiting_reason("tiago_5", queues["tiago_5"], [], PRIORITIES, queues, {"tiago_5": "tiago_1"}) == \
        "waiting for station office_e (occupied by tiago_1)"
    assert waiting_reason("tiago_5", queues["tiago_5"], [], PRIORITIES, queues, {"tiago_5": "tiago_8"}) == \
        "waiting for station office_e (after tiago_8)"
    # nobody ahead (it goes this tick): the holder it queued for
    assert waiting_reason("tiago_8", queues["tiago_8"], [], PRIORITIES, queues, {}) == \
        "waiting for station office_e (occupied by tiago_1)"


def test_a_chain_of_waits_ends_at_the_station_its_last_robot_queues_for():
    queues = {"tiago_5": _queue("tiago_8")}
    assert waiting_reason("tiago_1", None, ["tiago_1", "tiago_2", "tiago_5"], PRIORITIES, queues, {}) == \
        "waiting for tiago_2 (p8), which waits for tiago_5 (p4), which waits for station office_e"
    assert waiting_reason("tiago_1", None, ["tiago_1", "idle"], PRIORITIES, {}, {}) == "waiting for idle"
    assert waiting_reason("tiago_1", None, ["tiago_1"], PRIORITIES, {}, {}) is None


def test_giving_way_names_the_robot_and_its_priority():
    yielding = GivingWay("tiago_2", GiveWayAction.YIELD, 0.0, (), (0.0,), (0.0, 0.0))
    making_way = GivingWay("tiago_2", GiveWayAction.MAKE_WAY, 0.0, (), (0.0,), (0.0, 0.0))
    assert waiting_reason("idle", yielding, [], PRIORITIES, {}, {}) == "yielding to tiago_2 (p8)"
    assert waiting_reason("idle", making_way, [], PRIORITIES, {}, {}) == "making way for tiago_2 (p8)"


def test_a_chain_that_ends_at_a_robot_the_operator_holds_says_so():
    held = {"tiago_5": "paused by the operator"}
    assert waiting_reason("tiago_1", None, ["tiago_1", "tiago_2", "tiago_5"], PRIORITIES, {}, {}, held) == \
        "waiting for tiago_2 (p8), which waits for tiago_5 (p4), which is paused by the operator"
    assert waiting_reason("tiago_1", None, ["tiago_1", "tiago_2"], PRIORITIES, {}, {}, held) == \
        "waiting for tiago_2 (p8)"  # held further down nobody's chain: not named
    yielding = GivingWay("tiago_5", GiveWayAction.YIELD, 0.0, (), (0.0,), (0.0, 0.0))
    assert waiting_reason("tiago_1", yielding, [], PRIORITIES, {}, {}, held) == \
        "yielding to tiago_5 (p4), which is paused by the operator"


def test_the_snapshot_names_the_robot_each_one_waits_for(tmp_path):
    tasks = [task("ridgeback", "ward_e1", 8), task("tiago", "ward_e1", 2)]
    with after_one_step(tmp_path, "waits", DOOR_PAIR, tasks) as e:
        no_one_giving_way(e)
        e.traffic.waits_for = {"tiago": "ridgeback"}
        snap: Snapshot = e.snapshot()
        assert snap.robot("tiago").waiting_for == "ridgeback"
        assert snap.robot("tiago").waiting_reason == "waiting for ridgeback (p8)"
        assert snap.robot("ridgeback").waiting_for is None
        e.traffic.giving["ridgeback"] = GivingWay("tiago", GiveWayAction.YIELD, 0.0, (), (0.0,), (5.25, -8.81))
        assert e.snapshot().robot("ridgeback").waiting_for == "tiago"  # giving way comes first
