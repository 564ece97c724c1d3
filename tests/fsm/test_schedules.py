"""Recurring runs (issue 13): due times, the task manager's schedules, the store, restarts."""

from __future__ import annotations

import sqlite3

import pytest

from fsm.config.errors import ConfigError, TaskRejected
from fsm.config.fleet_config import FleetConfig, RobotSpec, Station
from fsm.schedules import Schedule, run_after, run_at_or_after
from fsm.task import TaskStatus
from fsm.task_manager import TaskManager
from fsm.task_store import TaskStore

TASK_TYPES = ("delivery", "medication")


def make_config(robots=("r1", "r2")) -> FleetConfig:
    stations = {s: Station(s, float(i), 0.0, None, s.title())
                for i, s in enumerate(("pharmacy", "lab", "ward_a"))}
    return FleetConfig(stations, {r: RobotSpec(r, "tiago_base", "pharmacy") for r in robots}, TASK_TYPES)


class Clock:
    def __init__(self) -> None:
        self.now = 0.0

    def __call__(self) -> float:
        return self.now


def make_manager(clock: Clock, store: TaskStore | None = None, **kwargs) -> TaskManager:
    return TaskManager(make_config(), store, clock=clock, operator="alice", **kwargs)


def run_until(manager: TaskManager, clock: Clock, end_s: float, step_s: float = 1.0, travel_s=None) -> list:
    made = []
    while clock.now <= end_s:
        made += manager.run_due_schedules(travel_s)
        clock.now += step_s
    return made


def sched(**kw) -> Schedule:
    base = dict(id=1, every_s=30.0, from_s=0.0, until_s=100.0, robot="r1", goal_id="lab", priority=5,
                task_type="delivery")
    return Schedule(**{**base, **kw})


# -- pure -----------------------------------------------------------------------------------------
def test_runs_are_from_plus_multiples_of_every_up_to_until_inclusive():
    s = sched()
    assert run_at_or_after(s, 0.0) == 0.0
    assert run_at_or_after(s, 0.5) == 30.0
    assert run_at_or_after(s, 90.0) == 90.0
    assert run_at_or_after(s, 90.1) is None  # 120 > until 100
    assert run_after(s, 0.0) == 30.0 and run_after(s, 60.0) == 90.0 and run_after(s, 90.0) is None
    assert run_after(sched(from_s=50.0), 10.0) == 50.0
    assert run_after(sched(until_s=120.0), 90.0) == 120.0  # until is inclusive
    assert run_after(sched(until_s=None), 3000.0) == 3030.0
    # computed from the index, so a tenth-of-a-second period does not drift over a day
    assert run_after(sched(every_s=0.1 * 10, until_s=None), 86399.0) == 86400.0


def test_describe_and_label_name_every_field():
    s = sched(robot=None, wait_time=5.0)
    assert s.label() == "every 30 s (schedule 1)"
    assert s.describe() == ("schedule 1: every 30 s from 0 s until 100 s, any -> lab, priority 5, "
                            "delivery, wait 5 s")


# -- the manager ----------------------------------------------------------------------------------
def test_every_30_s_from_0_to_100_makes_exactly_the_tasks_at_0_30_60_90_each_an_ordinary_task():
    clock = Clock()
    manager = make_manager(clock)
    schedule = manager.add_schedule("r1", "lab", 5, "delivery", 2.0, every_s=30, from_s=0, until_s=100)
    made = run_until(manager, clock, 200.0)
    assert [t.assigned_at for t in made] == [0.0, 30.0, 60.0, 90.0]
    assert all(t.schedule_id == schedule.id and t.robot_name == "r1" and t.goal_id == "lab"
               and t.priority == 5 and t.wait_time == 2.0 and t.status is TaskStatus.PENDING for t in made)
    assert manager.schedule(schedule.id).next_at_s is None and not manager.schedules_active
    # ordinary tasks: they can be re-prioritised and cancelled
    assert manager.reprioritise(made[1].id, 8).priority == 8
    assert manager.queue("r1")[0].id == made[1].id
    assert manager.cancel(made[2].id).status is TaskStatus.CANCELLED
    # the audit: the schedule added, and each task it made, naming the schedule
    rows = manager.audit_rows()
    added = [r for r in rows if r.action == "schedule_added"]
    assert len(added) == 1 and added[0].operator == "alice" and "every 30 s from 0 s until 100 s" in added[0].detail
    assigned = [r for r in rows if r.action == "assigned"]
    assert [r.task_id for r in assigned] == [t.id for t in made]
    assert all(r.detail == "schedule 1, every 30 s" and r.operator == "schedule 1" for r in assigned)
    manager.close()


def test_a_paused_schedule_makes_nothing_until_resumed_and_skips_the_runs_of_the_pause():
    clock = Clock()
    manager = make_manager(clock)
    schedule = manager.add_schedule("r1", "lab", 5, "delivery", every_s=30, from_s=0, until_s=300)
    assert len(run_until(manager, clock, 10.0)) == 1  # the run at 0
    manager.pause_schedule(schedule.id)
    assert manager.pause_schedule(schedule.id).paused  # no-op when paused
    assert run_until(manager, clock, 100.0) == []
    assert not manager.schedules_active
    clock.now = 101.0
    resumed = manager.resume_schedule(schedule.id)
    assert resumed.next_at_s == 120.0  # not the 30, 60 and 90 of the pause
    assert [t.assigned_at for t in run_until(manager, clock, 150.0)] == [120.0, 150.0]
    actions = [r.action for r in manager.audit_rows() if r.action.startswith("schedule_")]
    assert actions == ["schedule_added", "schedule_paused", "schedule_resumed"]
    manager.close()


def test_a_deleted_schedule_makes_no_more_tasks_keeps_its_tasks_and_its_id_is_never_reused():
    clock = Clock()
    manager = make_manager(clock)
    first = manager.add_schedule(None, "lab", 5, "delivery", every_s=30, from_s=0, until_s=None)
    made = manager.run_due_schedules(travel_s=lambda robot, a, b: 1.0)
    manager.delete_schedule(first.id)
    clock.now = 500.0
    assert manager.run_due_schedules() == [] and manager.schedules() == []
    assert manager.task(made[0].id).schedule_id == first.id
    assert manager.add_schedule("r1", "lab", 5, "delivery", every_s=30).id == first.id + 1
    assert [r.action for r in manager.audit_rows() if r.action == "schedule_deleted"] == ["schedule_deleted"]
    with pytest.raises(TaskRejected, match="schedule_id: no schedule with id 1"):
        manager.pause_schedule(first.id)
    manager.close()


def test_any_goes_to_the_robot_dispatch_picks():
    clock = Clock()
    manager = make_manager(clock)
    manager.assign("r1", "ward_a", 5, "delivery")  # r1 is busy: r2 finishes a new task sooner

    def travel(robot, origin, goal):
        return 10.0
    manager.add_schedule(None, "lab", 5, "delivery", every_s=60, from_s=0, until_s=0)
    picked = manager.choose_robot("lab", 5, None, travel).robot
    (task,) = manager.run_due_schedules(travel)
    assert task.robot_name == picked == "r2" and task.schedule_id == 1
    row = next(r for r in manager.audit_rows(task.id) if r.action == "assigned")
    assert row.detail.startswith("schedule 1, every 60 s; any robot: r2 finishes soonest")
    manager.close()


def test_a_run_no_robot_can_take_is_skipped_and_audited_and_the_next_run_still_comes():
    clock = Clock()
    manager = make_manager(clock)
    manager.add_schedule("r1", "lab", 5, "delivery", every_s=30, from_s=0, until_s=30)
    manager.set_out_of_service("r1", True)
    assert manager.run_due_schedules() == []
    skipped = [r for r in manager.audit_rows() if r.action == "schedule_skipped"]
    assert len(skipped) == 1 and "r1 is out of service" in skipped[0].detail
    manager.set_out_of_service("r1", False)
    clock.now = 30.0
    assert [t.assigned_at for t in manager.run_due_schedules()] == [30.0]
    manager.close()


@pytest.mark.parametrize(("kwargs", "message"), [
    (dict(every_s=0), "every_s: must be a number of seconds from 1 to 604800, got 0"),
    (dict(every_s=float("nan")), "every_s: must be a number of seconds from 1"),
    (dict(every_s=30, from_s=-1), "from_s: must be a fleet time of 0 s or more, got -1"),
    (dict(every_s=30, from_s=50, until_s=10), "until_s: must not be before from_s (50 s), got 10"),
    (dict(every_s=30, robot="r9"), "robot: unknown robot 'r9'"),
    (dict(every_s=30, station="roof"), "station: unknown station 'roof'"),
    (dict(every_s=30, priority=12), "priority: must be an integer from 0 to 9, got 12"),
])
def test_a_bad_schedule_is_refused_in_one_line_naming_the_field_and_nothing_is_stored(kwargs, message):
    manager = make_manager(Clock())
    args = {"robot": "r1", "station": "lab", "priority": 5, "task_type": "delivery", **kwargs}
    with pytest.raises(TaskRejected) as info:
        manager.add_schedule(args.pop("robot"), args.pop("station"), args.pop("priority"),
                             args.pop("task_type"), **args)
    assert message in str(info.value) and "\n" not in str(info.value)
    assert manager.schedules() == [] and manager.audit_rows() == []
    manager.close()


# -- restart ---------------------------------------------------------------------------------------
def test_a_restart_in_the_middle_neither_repeats_nor_skips_a_run(tmp_path):
    db = tmp_path / "tasks.db"
    clock = Clock()
    manager = make_manager(clock, TaskStore(db))
    manager.add_schedule("r1", "lab", 5, "delivery", every_s=30, from_s=0, until_s=100)
    first = run_until(manager, clock, 45.0)  # the runs at 0 and 30
    manager.close()
    clock.now = 75.0  # the manager was down while the run at 60 fell due
    again = make_manager(clock, TaskStore(db))
    (schedule,) = again.schedules()
    assert schedule.next_at_s == 60.0 and schedule.until_s == 100.0 and not schedule.paused
    second = run_until(again, clock, 200.0)
    assert [t.assigned_at for t in first] == [0.0, 30.0]
    assert [t.assigned_at for t in second] == [75.0, 90.0]  # the missed run at 60 is made at once
    assert sorted(t.id for t in again.tasks()) == [t.id for t in first + second]
    assert all(t.schedule_id == 1 for t in again.tasks())
    again.close()


def test_the_run_and_its_next_time_are_one_transaction(tmp_path, monkeypatch):
    """A failed commit leaves neither the task nor the advanced next run behind."""
    db = tmp_path / "tasks.db"
    clock = Clock()
    store = TaskStore(db)
    manager = make_manager(clock, store)
    manager.add_schedule("r1", "lab", 5, "delivery", every_s=30, from_s=0, until_s=100)
    real_write = store.write

    def failing_write(**kwargs):
        if kwargs.get("insert"):
            raise sqlite3.OperationalError("disk I/O error")
        return real_write(**kwargs)
    monkeypatch.setattr(store, "write", failing_write)
    with pytest.raises(sqlite3.OperationalError):
        manager.run_due_schedules()
    assert manager.tasks() == [] and manager.schedule(1).next_at_s == 0.0
    monkeypatch.setattr(store, "write", real_write)
    manager.close()
    again = make_manager(clock, TaskStore(db))
    assert again.schedule(1).next_at_s == 0.0 and [t.assigned_at for t in again.run_due_schedules()] == [0.0]
    again.close()


def test_a_paused_schedule_stays_paused_after_a_restart(tmp_path):
    db = tmp_path / "tasks.db"
    clock = Clock()
    manager = make_manager(clock, TaskStore(db))
    schedule = manager.add_schedule(None, "ward_a", 7, "medication", 4.0, every_s=120, from_s=10)
    manager.pause_schedule(schedule.id)
    manager.close()
    again = make_manager(clock, TaskStore(db))
    assert again.schedules() == [manager.schedule(schedule.id)]
    assert again.schedule(schedule.id).paused and again.schedule(schedule.id).robot is None
    again.close()


def test_a_damaged_schedule_row_is_refused_in_one_line_naming_it(tmp_path):
    db = tmp_path / "tasks.db"
    manager = make_manager(Clock(), TaskStore(db))
    manager.add_schedule("r1", "lab", 5, "delivery", every_s=30)
    manager.close()
    with sqlite3.connect(db) as conn:
        conn.execute("UPDATE schedules SET every_s = -5")
    with pytest.raises(ConfigError) as info:
        TaskStore(db)
    assert str(info.value) == (f"{db}: schedules[id=1].every_s: damaged task store: must be a number of "
                               "seconds from 1 to 604800, got -5.0")
