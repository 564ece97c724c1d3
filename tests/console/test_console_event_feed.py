"""console.event_feed: engine events -> notices, alerts, timeline entries and reasons."""

from __future__ import annotations

from fakes import snapshot, task

from console.event_feed import EventFeed, out_of_service_robots
from fsm.task import TaskStatus
from sim.contract.events import CollisionEvent, DeadlockEvent, FleetChangeEvent, StateEvent, TaskEvent

TASKS = {1: task(1, goal_id="lab"), 2: task(2, status=TaskStatus.CANCELLED, reason="cancelled by operator")}


def read(*events, now=50.0):
    return EventFeed().read(events, TASKS.get, now)


def test_each_notice_keeps_its_event_time():
    batch = read(TaskEvent(12.5, "tiago_1", 1, "ongoing", "started"),
                 TaskEvent(14.0, "tiago_1", 1, "ongoing", "arrived"))
    assert [(n.time_s, n.text) for n in batch.notices] == [
        (12.5, "Task 1 started: tiago_1 → lab"), (14.0, "Task 1: tiago_1 arrived at lab")]


def test_a_cancelled_task_notes_its_reason():
    batch = read(TaskEvent(3.0, "tiago_1", 2, "cancelled", "cancelled", "cancelled by operator"))
    (notice,) = batch.notices
    assert notice.kind == "cancelled" and "cancelled by operator" in notice.text
    assert batch.reasons == {2: "cancelled by operator"}


def test_any_robot_detail_fleet_events_collisions_and_the_stop():
    why = "any robot: tiago_1 finishes soonest (12 s; tiago_2 30 s)"
    batch = read(TaskEvent(1.0, "tiago_1", 1, "pending", "assigned", why),
                 FleetChangeEvent(2.0, None, "emergency_stop"),
                 CollisionEvent(2.5, ("tiago_1", "tiago_2")),
                 FleetChangeEvent(3.0, None, "emergency_released"),
                 FleetChangeEvent(4.0, "tiago_2", "out_of_service"))
    texts = [n.text for n in batch.notices]
    assert "(any robot: tiago_1 finishes soonest (12 s; tiago_2 30 s))" in texts[0]
    assert texts[1].startswith("EMERGENCY STOP engaged") and texts[3].startswith("Emergency stop released")
    assert texts[2] == "Collision between tiago_1 and tiago_2" and "tiago_2 out of service" in texts[4]
    assert batch.emergency_stop is False  # the last of the two


def test_state_events_feed_the_timeline_and_a_deadlock_is_an_alert():
    batch = read(StateEvent(5.0, "tiago_2", "NAVIGATE_TO_GOAL", "YIELD", "tiago_1", "yield_to"),
                 DeadlockEvent(9.5, ("tiago_1", "tiago_2"), "tiago_2", "backs out"))
    assert [(s.robot, s.time_s, s.state) for s in batch.states] == [("tiago_2", 5.0, "YIELD")]
    (alert,) = batch.alerts
    assert alert.time_s == 9.5 and alert.robot == "tiago_2"
    assert alert.reason == "deadlock resolved: tiago_1, tiago_2 waited for each other; tiago_2 backs out"


def test_out_of_service_robots_come_from_the_snapshot():
    assert out_of_service_robots(snapshot(extra={"out_of_service": ("tiago_1",)})) == {"tiago_1"}
    assert out_of_service_robots(snapshot()) == frozenset()
