"""TaskManager: commands, validation, robot notifications, preemption, observers, audit."""

from __future__ import annotations

import logging
import math
import sqlite3

import pytest

from fsm import task_manager as task_manager_module
from fsm.config.errors import ConfigError, TaskRejected
from fsm.config.fleet_config import FleetConfig, RobotSpec, Station
from fsm.fleet_events import EVENT_KINDS, FleetEvent
from fsm.task import TaskStatus
from fsm.task_manager import TaskManager
from fsm.task_store import TaskStore

TASK_TYPES = ("delivery", "medication", "lab_sample")


def make_config(robots=("r1", "r2")) -> FleetConfig:
    stations = {s: Station(s, float(i), 0.0, None, s.title())
                for i, s in enumerate(("pharmacy", "lab", "ward_a"))}
    return FleetConfig(stations, {r: RobotSpec(r, "tiago_base", "pharmacy") for r in robots},
                       TASK_TYPES)


class Clock:
    def __init__(self) -> None:
        self.now = 100.0

    def __call__(self) -> float:
        return self.now


@pytest.fixture
def clock() -> Clock:
    return Clock()


@pytest.fixture
def make_manager(clock):
    managers = []

    def make(**kwargs) -> TaskManager:
        kwargs.setdefault("clock", clock)
        kwargs.setdefault("operator", "alice")
        manager = TaskManager(kwargs.pop("config", make_config()), **kwargs)
        managers.append(manager)
        return manager
    yield make
    for manager in managers:
        manager.close()


@pytest.fixture
def manager(make_manager) -> TaskManager:
    return make_manager()


def record(manager: TaskManager) -> list[FleetEvent]:
    events: list[FleetEvent] = []
    manager.subscribe(events.append)
    return events


def kinds(events) -> list[tuple[str, int | None]]:
    return [(e.kind, e.task.id if e.task else None) for e in events]


# ---------------------------------------------------------------------------------- assign


def test_assign_creates_pending_task(manager, clock) -> None:
    events = record(manager)
    task = manager.assign("r1", "lab", 5, "lab_sample", wait_time=30)
    assert (task.id, task.robot_name, task.goal_id, task.priority, task.task_type) == \
        (1, "r1", "lab", 5, "lab_sample")
    assert task.wait_time == 30.0 and task.status is TaskStatus.PENDING
    assert task.assigned_at == clock.now and task.started_at is None
    assert manager.queue("r1") == [task] and manager.queue("r2") == []
    assert manager.next_task("r1") == task and manager.next_task("r2") is None
    assert kinds(events) == [("assigned", 1)] and events[0].robot == "r1"
    assert events[0].time_s == clock.now and events[0].task == task
    [row] = manager.audit_rows()
    assert (row.action, row.task_id, row.robot, row.operator, row.fleet_time_s) == \
        ("assigned", 1, "r1", "alice", clock.now)


def test_queue_order_follows_priority_then_fifo(manager) -> None:
    for station, priority in [("lab", 2), ("ward_a", 9), ("pharmacy", 2), ("lab", 9), ("lab", 0)]:
        manager.assign("r1", station, priority, "delivery")
    assert [t.id for t in manager.queue("r1")] == [2, 4, 1, 3, 5]
    assert manager.next_task("r1").id == 2


def test_wait_time_none_and_zero(manager) -> None:
    assert manager.assign("r1", "lab", 1, "delivery").wait_time is None
    assert manager.assign("r1", "lab", 1, "delivery", wait_time=0).wait_time == 0.0


ASSIGN_ERRORS = [
    (dict(robot="r9"), "robot", "unknown robot 'r9' (known: r1, r2)"),
    (dict(robot=None), "robot", "'any robot' needs travel-time estimates"),  # None: any robot
    (dict(robot=3), "robot", "unknown robot"),
    (dict(station="morgue"), "station", "unknown station 'morgue'"),
    (dict(station=3), "station", "unknown station"),
    (dict(task_type="pizza"), "task_type", "unknown task type 'pizza'"),
    (dict(priority=10), "priority", "must be an integer from 0 to 9, got 10"),
    (dict(priority=-1), "priority", "got -1"),
    (dict(priority=5.5), "priority", "got 5.5"),
    (dict(priority=5.0), "priority", "got 5.0"),
    (dict(priority="5"), "priority", "got '5'"),
    (dict(priority=True), "priority", "got True"),
    (dict(priority=None), "priority", "got None"),
    (dict(wait_time=-1), "wait_time", "must be empty or a number of seconds >= 0, got -1"),
    (dict(wait_time=math.nan), "wait_time", "got nan"),
    (dict(wait_time=math.inf), "wait_time", "got inf"),
    (dict(wait_time=True), "wait_time", "got True"),
    (dict(wait_time="10"), "wait_time", "got '10'"),
]


@pytest.mark.parametrize(("override", "field", "problem"), ASSIGN_ERRORS)
def test_assign_rejections_name_the_field_and_change_nothing(manager, override, field,
                                                             problem) -> None:
    events = record(manager)
    args = dict(robot="r1", station="lab", priority=5, task_type="delivery", wait_time=None)
    args.update(override)
    with pytest.raises(TaskRejected) as info:
        manager.assign(**args)
    assert info.value.field == field
    assert str(info.value) == f"{field}: {info.value.problem}" and problem in info.value.problem
    assert manager.tasks() == [] and manager.audit_rows() == [] and events == []
    assert manager.assign("r1", "lab", 5, "delivery").id == 1  # no id was used up


def test_store_failure_changes_nothing(manager, monkeypatch) -> None:
    manager.assign("r1", "lab", 5, "delivery")

    def broken(**kwargs):
        raise sqlite3.OperationalError("disk I/O error")
    monkeypatch.setattr(manager._store, "write", broken)
    events = record(manager)
    with pytest.raises(sqlite3.OperationalError):
        manager.assign("r1", "lab", 7, "delivery")
    with pytest.raises(sqlite3.OperationalError):
        manager.notify_started(1)
    assert [t.id for t in manager.queue("r1")] == [1] and manager.ongoing("r1") is None
    assert len(manager.tasks()) == 1 and events == []
    monkeypatch.undo()
    assert manager.assign("r1", "lab", 7, "delivery").id == 2


# ---------------------------------------------------------------------------------- robot side


def test_task_lifecycle(manager, clock) -> None:
    events = record(manager)
    task = manager.assign("r1", "lab", 5, "delivery", wait_time=3)
    clock.now = 101.0
    started = manager.notify_started(task.id)
    assert started.status is TaskStatus.ONGOING and started.is_current and started.started_at == 101
    assert manager.ongoing("r1") == started and manager.queue("r1") == []
    assert manager.next_task("r1") is None
    clock.now = 110.0
    assert manager.notify_arrived(task.id).arrived_at == 110.0
    clock.now = 113.0
    done = manager.notify_executed(task.id)
    assert done.status is TaskStatus.COMPLETED and done.is_done and done.finished_at == 113.0
    assert manager.ongoing("r1") is None and manager.finished("r1") == [done]
    assert kinds(events) == [("assigned", 1), ("started", 1), ("arrived", 1), ("completed", 1)]
    assert [(r.action, r.operator) for r in manager.audit_rows()] == [
        ("assigned", "alice"), ("started", None), ("arrived", None), ("completed", None)]


def test_notify_failed(manager) -> None:
    events = record(manager)
    task = manager.assign("r1", "lab", 5, "delivery")
    manager.notify_started(task.id)
    failed = manager.notify_failed(task.id, "path blocked")
    assert failed.status is TaskStatus.FAILED and failed.reason == "path blocked"
    assert events[-1].kind == "failed" and events[-1].detail == "path blocked"
    assert manager.ongoing("r1") is None


@pytest.mark.parametrize(("setup", "call"), [
    ("pending", lambda m, t: m.notify_arrived(t)),
    ("pending", lambda m, t: m.notify_executed(t)),
    ("pending", lambda m, t: m.notify_failed(t, "x")),
    ("ongoing", lambda m, t: m.notify_started(t)),
    ("completed", lambda m, t: m.notify_started(t)),
    ("completed", lambda m, t: m.notify_executed(t)),
    ("cancelled", lambda m, t: m.notify_arrived(t)),
    ("pending", lambda m, t: m.notify_started(999)),
    ("pending", lambda m, t: m.next_task("r9")),
])
def test_invalid_notifications_are_value_errors(manager, setup, call) -> None:
    task = manager.assign("r1", "lab", 5, "delivery")
    if setup in ("ongoing", "completed"):
        manager.notify_started(task.id)
    if setup == "completed":
        manager.notify_executed(task.id)
    if setup == "cancelled":
        manager.cancel(task.id)
    before = manager.tasks()
    with pytest.raises(ValueError):
        call(manager, task.id)
    assert manager.tasks() == before


def test_second_start_while_busy_is_refused(manager) -> None:
    first = manager.assign("r1", "lab", 5, "delivery")
    second = manager.assign("r1", "lab", 5, "delivery")
    manager.notify_started(first.id)
    with pytest.raises(ValueError, match="already running task 1"):
        manager.notify_started(second.id)


# ---------------------------------------------------------------------------------- preemption


def test_higher_priority_preempts_ongoing_task(manager) -> None:
    events = record(manager)
    low = manager.assign("r1", "lab", 3, "delivery")
    same = manager.assign("r1", "ward_a", 3, "delivery")
    manager.notify_started(low.id)
    urgent = manager.assign("r1", "pharmacy", 8, "medication")
    assert manager.ongoing("r1") is None
    assert [t.id for t in manager.queue("r1")] == [urgent.id, low.id, same.id]
    back = manager.task(low.id)
    assert back.status is TaskStatus.PENDING and back.started_at is None
    assert kinds(events)[-2:] == [("assigned", urgent.id), ("preempted", low.id)]
    assert events[-1].detail == f"preempted by task {urgent.id}"
    assert manager.next_task("r1").id == urgent.id


@pytest.mark.parametrize(("preempt", "priority", "expect_preempted"), [
    (True, 5, False),  # equal priority never preempts
    (True, 4, False),
    (True, 6, True),
    (False, 9, False),
])
def test_preemption_rule(make_manager, preempt, priority, expect_preempted) -> None:
    manager = make_manager(preempt=preempt)
    ongoing = manager.assign("r1", "lab", 5, "delivery")
    manager.notify_started(ongoing.id)
    manager.assign("r1", "lab", priority, "delivery")
    assert (manager.ongoing("r1") is None) == expect_preempted


def test_reprioritised_pending_task_can_preempt(manager) -> None:
    events = record(manager)
    running = manager.assign("r1", "lab", 5, "delivery")
    waiting = manager.assign("r1", "lab", 2, "delivery")
    manager.notify_started(running.id)
    manager.reprioritise(waiting.id, 7)
    assert manager.ongoing("r1") is None
    assert [t.id for t in manager.queue("r1")] == [waiting.id, running.id]
    assert kinds(events)[-2:] == [("reprioritised", waiting.id), ("preempted", running.id)]


def test_lowering_ongoing_priority_below_queue_preempts(manager) -> None:
    events = record(manager)
    running = manager.assign("r1", "lab", 8, "delivery")
    manager.notify_started(running.id)
    waiting = manager.assign("r1", "lab", 6, "delivery")
    updated = manager.reprioritise(running.id, 4)
    assert updated.priority == 4 and updated.status is TaskStatus.PENDING
    assert [t.id for t in manager.queue("r1")] == [waiting.id, running.id]
    assert kinds(events)[-2:] == [("reprioritised", running.id), ("preempted", running.id)]
    assert events[-2].detail == "8 -> 4" and events[-2].task.status is TaskStatus.ONGOING


def test_raising_ongoing_priority_keeps_it_running(manager) -> None:
    running = manager.assign("r1", "lab", 3, "delivery")
    manager.notify_started(running.id)
    manager.assign("r1", "lab", 3, "delivery")
    assert manager.reprioritise(running.id, 6).status is TaskStatus.ONGOING
    assert manager.ongoing("r1").priority == 6


# ---------------------------------------------------------------------------------- cancel, reprioritise


def test_cancel_pending_and_ongoing(manager, clock) -> None:
    events = record(manager)
    a = manager.assign("r1", "lab", 5, "delivery")
    b = manager.assign("r1", "lab", 5, "delivery")
    manager.notify_started(a.id)
    clock.now = 150.0
    cancelled = manager.cancel(a.id, "wrong cart")
    assert cancelled.status is TaskStatus.CANCELLED and cancelled.reason == "wrong cart"
    assert cancelled.finished_at == 150.0 and manager.ongoing("r1") is None
    assert manager.cancel(b.id).reason == "cancelled by operator"
    assert manager.queue("r1") == []
    assert kinds(events)[-2:] == [("cancelled", a.id), ("cancelled", b.id)]
    assert [t.id for t in manager.finished("r1")] == [a.id, b.id]


@pytest.mark.parametrize(("call", "field", "problem"), [
    (lambda m, t: m.cancel(t.id), "task_id", "task 1 is already completed"),
    (lambda m, t: m.cancel(42), "task_id", "no task with id 42"),
    (lambda m, t: m.cancel("1"), "task_id", "must be a task id"),
    (lambda m, t: m.cancel(True), "task_id", "must be a task id"),
    (lambda m, t: m.reprioritise(t.id, 3), "task_id", "already completed"),
    (lambda m, t: m.reprioritise(42, 3), "task_id", "no task with id 42"),
    (lambda m, t: m.task(42), "task_id", "no task with id 42"),
    (lambda m, t: m.queue("r9"), "robot", "unknown robot"),
    (lambda m, t: m.pause_robot("r9"), "robot", "unknown robot"),
    (lambda m, t: m.resume_robot(None), "robot", "unknown robot"),
])
def test_command_rejections(manager, call, field, problem) -> None:
    task = manager.assign("r1", "lab", 5, "delivery")
    manager.notify_started(task.id)
    manager.notify_executed(task.id)
    rows = len(manager.audit_rows())
    with pytest.raises(TaskRejected) as info:
        call(manager, task)
    assert info.value.field == field and problem in str(info.value)
    assert len(manager.audit_rows()) == rows


@pytest.mark.parametrize(("priority", "problem"), [
    (5, "already has priority 5"), (10, "from 0 to 9"), (2.0, "got 2.0"), ("3", "got '3'")])
def test_reprioritise_rejections(manager, priority, problem) -> None:
    task = manager.assign("r1", "lab", 5, "delivery")
    with pytest.raises(TaskRejected) as info:
        manager.reprioritise(task.id, priority)
    assert info.value.field == "priority" and problem in str(info.value)
    assert manager.task(task.id).priority == 5


@pytest.mark.parametrize("reason", ["", "   ", None, 3])
def test_cancel_reason_must_be_text(manager, reason) -> None:
    task = manager.assign("r1", "lab", 5, "delivery")
    with pytest.raises(TaskRejected) as info:
        manager.cancel(task.id, reason)
    assert info.value.field == "reason"
    assert manager.task(task.id).status is TaskStatus.PENDING


def test_reprioritise_reorders_queue(manager) -> None:
    events = record(manager)
    for priority in (5, 5, 7):
        manager.assign("r1", "lab", priority, "delivery")
    task = manager.reprioritise(1, 7)
    assert task.priority == 7
    assert [t.id for t in manager.queue("r1")] == [3, 1, 2]
    assert events[-1].kind == "reprioritised" and events[-1].detail == "5 -> 7"


# ---------------------------------------------------------------------------------- pause, e-stop


def test_pause_and_resume(manager) -> None:
    events = record(manager)
    manager.assign("r1", "lab", 5, "delivery")
    manager.pause_robot("r1")
    manager.pause_robot("r1")  # already paused: no-op
    assert manager.is_paused("r1") and not manager.is_paused("r2")
    assert manager.next_task("r1") is None and len(manager.queue("r1")) == 1
    manager.resume_robot("r1")
    manager.resume_robot("r1")
    assert manager.next_task("r1").id == 1
    assert [(e.kind, e.robot, e.task) for e in events[1:]] == [
        ("robot_paused", "r1", None), ("robot_resumed", "r1", None)]
    assert [r.action for r in manager.audit_rows()][1:] == ["robot_paused", "robot_resumed"]


def test_emergency_stop(manager) -> None:
    events = record(manager)
    manager.assign("r2", "lab", 5, "delivery")
    manager.emergency_stop()
    manager.emergency_stop()
    assert manager.emergency_stopped and manager.next_task("r2") is None
    manager.assign("r2", "lab", 6, "delivery")  # commands are still accepted
    manager.release_emergency_stop("drill over")
    manager.release_emergency_stop("drill over")
    assert not manager.emergency_stopped and manager.next_task("r2") is None  # held until resumed
    manager.resume_robot("r2")
    assert manager.next_task("r2").id == 2
    assert [e.kind for e in events] == ["assigned", "emergency_stop", "assigned", "robot_paused",
                                        "robot_paused", "emergency_released", "robot_resumed"]
    assert [(r.action, r.operator, r.detail) for r in manager.audit_rows()
            if r.task_id is None and r.robot is None] == [
        ("emergency_stop", "alice", None), ("emergency_released", "alice", "drill over")]


def test_pause_and_estop_survive_restart(tmp_path, make_manager) -> None:
    path = tmp_path / "tasks.db"
    first = make_manager(store=TaskStore(path))
    first.pause_robot("r2")
    first.emergency_stop()
    first.close()
    second = make_manager(store=TaskStore(path))
    assert second.emergency_stopped and second.is_paused("r2") and not second.is_paused("r1")


# ---------------------------------------------------------------------------------- observers


def test_unsubscribe(manager) -> None:
    events: list[FleetEvent] = []
    unsubscribe = manager.subscribe(events.append)
    manager.assign("r1", "lab", 5, "delivery")
    unsubscribe()
    unsubscribe()
    manager.assign("r1", "lab", 5, "delivery")
    assert len(events) == 1


def test_failing_observer_is_logged_and_others_still_called(manager, caplog) -> None:
    def broken(event: FleetEvent) -> None:
        raise RuntimeError("observer bug")
    manager.subscribe(broken)
    events = record(manager)
    with caplog.at_level(logging.ERROR, logger="fsm.event_outbox"):
        task = manager.assign("r1", "lab", 5, "delivery")
    assert task.id == 1 and len(events) == 1
    assert "observer" in caplog.text and "observer bug" in caplog.text


def test_events_carry_copies(manager) -> None:
    events = record(manager)
    task = manager.assign("r1", "lab", 5, "delivery")
    events[0].task.priority = 0
    task.priority = 1
    manager.tasks()[0].priority = 2
    manager.queue("r1")[0].priority = 3
    assert manager.task(1).priority == 5


def test_reentrant_observer_keeps_event_order(manager) -> None:
    """A robot-like observer starts the next task on "assigned"; everyone sees one order."""
    robot_log: list[str] = []
    console_log: list[str] = []

    def robot(event: FleetEvent) -> None:
        robot_log.append(event.kind)
        if event.kind in ("assigned", "preempted", "completed") and manager.ongoing("r1") is None:
            nxt = manager.next_task("r1")
            if nxt is not None:
                manager.notify_started(nxt.id)
    manager.subscribe(robot)
    manager.subscribe(lambda e: console_log.append(e.kind))
    first = manager.assign("r1", "lab", 3, "delivery")
    assert manager.ongoing("r1").id == first.id
    urgent = manager.assign("r1", "lab", 9, "delivery")
    assert manager.ongoing("r1").id == urgent.id
    assert robot_log == console_log == ["assigned", "started", "assigned", "preempted", "started"]
    assert [r.action for r in manager.audit_rows()] == console_log


def test_every_event_kind_is_known() -> None:
    with pytest.raises(ValueError):
        FleetEvent("exploded", 0.0, None, None)
    assert {"assigned", "preempted", "restored", "emergency_stop"} <= EVENT_KINDS


# ---------------------------------------------------------------------------------- queries, operator


def test_queries(manager) -> None:
    assert manager.robots == ("r1", "r2")
    assert manager.stations == ("pharmacy", "lab", "ward_a")
    assert manager.task_types == TASK_TYPES
    assert manager.config.robots["r1"].model == "tiago_base"
    a = manager.assign("r2", "lab", 5, "delivery")
    b = manager.assign("r1", "lab", 5, "delivery")
    assert [t.id for t in manager.tasks()] == [a.id, b.id]
    assert manager.queue_sequence(a.id) is not None
    manager.notify_started(a.id)
    assert manager.queue_sequence(a.id) is None


def test_operator_defaults_to_os_user(make_manager, monkeypatch) -> None:
    monkeypatch.setattr(task_manager_module.getpass, "getuser", lambda: "nurse_joy")
    assert make_manager(operator=None).operator == "nurse_joy"

    def no_user() -> str:
        raise OSError("no user")
    monkeypatch.setattr(task_manager_module.getpass, "getuser", no_user)
    assert make_manager(operator=None).operator == "unknown"


# ---------------------------------------------------------------------------------- restore checks


def test_restored_task_for_a_station_the_map_lacks_is_kept_as_failed(tmp_path, make_manager) -> None:
    path = tmp_path / "tasks.db"
    kitchen = make_config()
    kitchen = FleetConfig({**kitchen.stations, "kitchen": Station("kitchen", 9.0, 0.0, None, "Kitchen")},
                          kitchen.robots, kitchen.task_types)
    first = make_manager(config=kitchen, store=TaskStore(path))
    done = first.assign("r1", "kitchen", 5, "delivery")
    first.notify_started(done.id)
    first.notify_executed(done.id)
    ongoing = first.assign("r1", "kitchen", 5, "delivery")
    first.notify_started(ongoing.id)
    pending = first.assign("r2", "kitchen", 3, "delivery")
    fine = first.assign("r2", "lab", 3, "delivery")
    first.close()

    second = make_manager(store=TaskStore(path))  # the same fleet on a map without the kitchen
    by_id = {t.id: t for t in second.tasks()}
    assert len(by_id) == 4  # nothing lost
    assert by_id[done.id].status is TaskStatus.COMPLETED and by_id[done.id].reason is None
    for task_id in (ongoing.id, pending.id):
        assert by_id[task_id].status is TaskStatus.FAILED
        assert by_id[task_id].reason == "station 'kitchen' is not on this map"
    assert [t.id for t in second.queue("r2")] == [fine.id] and second.queue("r1") == []
    assert [(e.kind, e.task.id) for e in second.restored_events] == [
        ("failed", ongoing.id), ("failed", pending.id)]
    assert second.next_task("r1") is None and second.next_task("r2").id == fine.id


def test_restored_rows_are_held_to_the_input_rules(tmp_path, make_manager) -> None:
    path = tmp_path / "tasks.db"
    first = make_manager(store=TaskStore(path))
    task = first.assign("r1", "lab", 5, "delivery")
    first.close()
    conn = sqlite3.connect(path)
    conn.execute("UPDATE tasks SET priority = 99 WHERE id = ?", (task.id,))
    conn.commit()
    conn.close()
    before = path.read_bytes()
    with pytest.raises(ConfigError) as info:
        TaskStore(path)
    assert str(info.value) == (f"{path}: tasks[id={task.id}].priority: damaged task store: "
                               "must be an integer from 0 to 9, got 99")
    assert path.read_bytes() == before
