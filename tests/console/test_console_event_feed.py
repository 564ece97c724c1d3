"""console.event_feed: engine event records -> notices, alerts, timeline entries and reasons."""

from __future__ import annotations

from fakes import snapshot, task

from console.event_feed import EventFeed, out_of_service_robots
from fsm.task import TaskStatus

TASKS = {1: task(1, goal_id="lab"), 2: task(2, status=TaskStatus.CANCELLED, reason="cancelled by operator")}


def read(*events, now=50.0):
    return EventFeed().read(events, TASKS.get, now)


def test_each_notice_keeps_its_event_time_and_a_record_without_one_gets_now():
    batch = read({"event": "task", "t": 12.5, "robot": "tiago_1", "task": 1, "status": "ongoing", "kind": "started"},
                 {"event": "task", "robot": "tiago_1", "task": 1, "status": "ongoing", "kind": "arrived"})
    assert [(n.time_s, n.text) for n in batch.notices] == [
        (12.5, "Task 1 started: tiago_1 → lab"), (50.0, "Task 1: tiago_1 arrived at lab")]


def test_a_final_status_without_a_kind_is_read_from_the_status():
    batch = read({"event": "task", "t": 3.0, "task": 2, "status": "cancelled"})
    (notice,) = batch.notices
    assert notice.kind == "cancelled" and "cancelled by operator" in notice.text
    assert batch.reasons == {2: "cancelled by operator"}


def test_any_robot_detail_fleet_events_collisions_and_the_stop():
    batch = read({"event": "task", "t": 1.0, "robot": "tiago_1", "task": 1, "status": "pending", "kind": "assigned",
                  "detail": "any robot: tiago_1 finishes soonest (12 s; tiago_2 30 s)"},
                 {"event": "fleet", "t": 2.0, "robot": None, "kind": "emergency_stop"},
                 {"event": "collision", "t": 2.5, "robots": ["tiago_1", "tiago_2"]},
                 {"event": "fleet", "t": 3.0, "robot": None, "kind": "emergency_released"},
                 {"event": "fleet", "t": 4.0, "robot": "tiago_2", "kind": "out_of_service"})
    texts = [n.text for n in batch.notices]
    assert "(any robot: tiago_1 finishes soonest (12 s; tiago_2 30 s))" in texts[0]
    assert texts[1].startswith("EMERGENCY STOP engaged") and texts[3].startswith("Emergency stop released")
    assert texts[2] == "Collision between tiago_1 and tiago_2" and "tiago_2 out of service" in texts[4]
    assert batch.emergency_stop is False  # the last of the two


def test_state_events_feed_the_timeline_and_a_yield_that_ends_is_a_resolved_deadlock():
    feed = EventFeed()
    first = feed.read([{"event": "state", "t": 5.0, "robot": "tiago_2", "from": "NAVIGATE_TO_GOAL", "to": "YIELD",
                        "other": "tiago_1"}], TASKS.get, 5.0)
    assert [(s.robot, s.time_s, s.state) for s in first.states] == [("tiago_2", 5.0, "YIELD")] and not first.alerts
    later = feed.read([{"event": "state", "t": 9.5, "robot": "tiago_2", "from": "YIELD", "to": "NAVIGATE_TO_GOAL"}],
                      TASKS.get, 10.0)
    (alert,) = later.alerts
    assert alert.time_s == 9.5 and alert.reason == "deadlock with tiago_1 resolved: tiago_2 yielded for 4.5 s, then went on"


def test_out_of_service_robots_come_from_the_snapshot():
    assert out_of_service_robots(snapshot(extra={"out_of_service": ("tiago_1",)})) == {"tiago_1"}
    assert out_of_service_robots(snapshot()) == frozenset()
