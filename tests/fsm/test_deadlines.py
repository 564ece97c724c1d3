"""Issue 13, core: deadlines, ETAs and nobody starving (max_wait_s), without the simulator."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from fsm.config.errors import TaskRejected
from fsm.config.fleet_config import FleetConfig, RobotSpec, Station
from fsm.deadlines import is_late
from fsm.dispatch import estimate_finish_s
from fsm.eta import finish_times_s, robot_etas_s
from fsm.fleet import Fleet
from fsm.queue_promotion import execution_order
from fsm.robot_states import NAVIGATE_TO_GOAL
from fsm.task import Task, TaskStatus
from fsm.task_manager import TaskManager
from fsm.task_store import TaskStore

STATIONS = ("pharmacy", "ward_a", "lab")


@pytest.fixture
def config() -> FleetConfig:
    stations = {s: Station(s, float(i), 0.0, None, s) for i, s in enumerate(STATIONS)}
    return FleetConfig(stations=stations, robots={"r1": RobotSpec("r1", "tiago_base", "pharmacy")},
                       task_types=("delivery",))


def _task(task_id: int, priority: int, assigned_at: float, goal: str = "ward_a", wait: float | None = None) -> Task:
    return Task(id=task_id, goal_id=goal, task_type="delivery", robot_name="r1", priority=priority,
                wait_time=wait, assigned_at=assigned_at)


# ---------------------------------------------------------------------------------- deadlines
def test_assign_stores_an_absolute_deadline_and_refuses_one_not_in_the_future(config: FleetConfig) -> None:
    now = [100.0]
    with TaskManager(config, clock=lambda: now[0]) as manager:
        task = manager.assign("r1", "lab", 5, "delivery", deadline_s=160.0)
        assert task.deadline_s == 160.0 and manager.task(task.id).deadline_s == 160.0
        assert task.to_json_dict()["deadline"] == 160.0
        for bad in (100.0, 99.0, math.nan, "soon", True):
            with pytest.raises(TaskRejected) as info:
                manager.assign("r1", "lab", 5, "delivery", deadline_s=bad)
            assert info.value.field == "deadline_s"
            assert "\n" not in str(info.value)
        with pytest.raises(TaskRejected, match=r"later than now \(100.0 s\)"):
            manager.assign("r1", "lab", 5, "delivery", deadline_s=50.0)
        assert len(manager.tasks()) == 1  # a refused task changes nothing


@pytest.mark.parametrize(("status", "finished_at", "now", "late"), [
    (TaskStatus.COMPLETED, 59.0, 100.0, False),
    (TaskStatus.COMPLETED, 61.0, 100.0, True),
    (TaskStatus.PENDING, None, 59.0, False),
    (TaskStatus.ONGOING, None, 60.0, True),
    (TaskStatus.CANCELLED, 30.0, 100.0, True),  # never delivered, and the deadline has passed
    (TaskStatus.FAILED, 30.0, 40.0, False),
])
def test_late_means_not_delivered_by_the_deadline(status: TaskStatus, finished_at: float | None, now: float,
                                                  late: bool) -> None:
    task = _task(1, 5, 0.0)
    task.status, task.finished_at, task.deadline_s = status, finished_at, 60.0
    assert is_late(task, now) is late
    task.deadline_s = None
    assert is_late(task, now) is None


# ---------------------------------------------------------------------------------- ETAs
def _trips(robot: str, origin: str | None, goal: str) -> float:
    """10 s per station index apart; from where the robot is (None): 5 s; the lab is unreachable."""
    if goal == "lab":
        return math.inf
    if origin is None:
        return 5.0
    return 10.0 * abs(STATIONS.index(goal) - STATIONS.index(origin))


def test_eta_of_queued_tasks_grows_with_queue_position() -> None:
    ongoing = _task(1, 5, 0.0, goal="pharmacy")
    queue = [_task(2, 5, 1.0, "ward_a", wait=3.0), _task(3, 5, 2.0, "pharmacy", wait=None),
             _task(4, 5, 3.0, "ward_a", wait=2.0)]
    etas = robot_etas_s("r1", 100.0, ongoing, 7.0, queue, _trips)
    # ongoing done at 107; then pharmacy -> ward_a 10 s + 3 s wait; back 10 s; again 10 s + 2 s
    assert etas == {1: 107.0, 2: 120.0, 3: 130.0, 4: 142.0}
    ordered = [etas[t.id] for t in queue]
    assert ordered == sorted(ordered) and len(set(ordered)) == len(ordered)


def test_an_unreachable_task_gets_no_eta_and_does_not_delay_the_next() -> None:
    queue = [_task(2, 5, 0.0, "lab", wait=30.0), _task(3, 5, 0.0, "ward_a", wait=1.0)]
    etas = robot_etas_s("r1", 0.0, None, 0.0, queue, _trips)
    assert etas == {2: math.inf, 3: 6.0}  # from where it is: 5 s trip + 1 s wait


def test_dispatch_estimates_are_the_same_chain_of_trips() -> None:
    ahead = [_task(2, 5, 0.0, "ward_a", wait=3.0), _task(3, 5, 0.0, "lab")]
    assert estimate_finish_s("r1", ahead, "pharmacy", 4.0, _trips) == 5.0 + 3.0 + 10.0 + 4.0
    assert finish_times_s("r1", [("ward_a", None)], _trips, start_s=50.0, here="pharmacy") == [60.0]


# ---------------------------------------------------------------------------------- nobody starves
def test_execution_order_puts_waiting_tasks_after_stat_and_ahead_of_the_rest() -> None:
    strict = [_task(1, 9, 50.0), _task(2, 8, 40.0), _task(3, 5, 30.0), _task(4, 2, 10.0), _task(5, 1, 5.0)]
    order = [t.id for t in execution_order(strict, now_s=100.0, max_wait_s=80.0)]
    assert order == [1, 5, 4, 2, 3]  # 9 first; promoted 5 and 4 oldest first; then the paper's order
    assert [t.id for t in execution_order(strict, 100.0, 0.0)] == [1, 2, 3, 4, 5]  # 0: off


def _run_stream(config: FleetConfig, max_wait_s: float, until_s: float, store: TaskStore | None = None,
                ) -> tuple[Fleet, int]:
    """A priority-5 task every 20 s, each taking 25 s to drive, and one priority-1 task at t=1."""
    fleet = Fleet(config, store, max_wait_s=max_wait_s)
    machine = fleet.robots["r1"]
    low = None
    started_at: dict[int, float] = {}
    t = 0.0
    while t <= until_s:
        fleet.tick(t)
        if t % 20.0 == 0.0:
            fleet.manager.assign("r1", "ward_a", 5, "delivery")
        if t == 1.0:
            low = fleet.manager.assign("r1", "lab", 1, "delivery").id
        fleet.tick(t)
        task = machine.current_task
        if task is not None and machine.state == NAVIGATE_TO_GOAL:
            started = started_at.setdefault(task.id, t)
            if t - started >= 25.0:
                machine.arrived()
                fleet.tick(t)
        t += 1.0
    assert low is not None
    return fleet, low


TASK_LENGTH_S = 25.0


def test_a_low_priority_task_starts_within_max_wait_plus_one_task_under_a_stream(config: FleetConfig) -> None:
    fleet, low = _run_stream(config, max_wait_s=120.0, until_s=400.0)
    task = fleet.manager.task(low)
    assert task.started_at is not None
    assert task.started_at - task.assigned_at <= 120.0 + TASK_LENGTH_S + 1.0
    assert task.started_at - task.assigned_at >= 120.0  # not before its wait is up: the stream goes first
    promoted = [r for r in fleet.manager.audit_rows(low) if r.action == "promoted"]
    assert len(promoted) == 1 and promoted[0].detail == "waited 120 s" and promoted[0].fleet_time_s == 121.0
    fleet.close()


def test_with_max_wait_zero_the_paper_order_starves_it(config: FleetConfig) -> None:
    fleet, low = _run_stream(config, max_wait_s=0.0, until_s=400.0)
    task = fleet.manager.task(low)
    assert task.status is TaskStatus.PENDING and task.started_at is None
    assert not [r for r in fleet.manager.audit_rows() if r.action == "promoted"]
    fleet.close()


def test_priority_nine_goes_ahead_of_a_promoted_task_and_nothing_is_preempted(config: FleetConfig) -> None:
    now = [0.0]
    with TaskManager(config, clock=lambda: now[0], max_wait_s=60.0) as manager:
        running = manager.assign("r1", "ward_a", 8, "delivery")
        manager.notify_started(running.id)
        old = manager.assign("r1", "ward_a", 2, "delivery")
        now[0] = 30.0
        mid = manager.assign("r1", "ward_a", 7, "delivery")
        now[0] = 61.0
        assert [t.id for t in manager.promote_waiting()] == [old.id]
        assert manager.promote_waiting() == []  # announced once
        assert [t.id for t in manager.queue("r1")] == [old.id, mid.id]
        assert manager.ongoing("r1").id == running.id  # promotion never preempts the task under way
        stat = manager.assign("r1", "ward_a", 9, "delivery")  # STAT preempts the p8 task, as in the paper
        # the preempted p8 task, assigned at 0, has waited 61 s too: promoted tasks run oldest first
        assert [t.id for t in manager.queue("r1")] == [stat.id, running.id, old.id, mid.id]
        assert manager.next_task("r1").id == stat.id
        assert manager.is_promoted(old.id) and not manager.is_promoted(mid.id)


def test_a_promoted_task_stays_promoted_after_a_restart(config: FleetConfig, tmp_path: Path) -> None:
    now = [0.0]
    db = tmp_path / "tasks.db"
    with TaskManager(config, TaskStore(db), clock=lambda: now[0], max_wait_s=60.0) as manager:
        old = manager.assign("r1", "ward_a", 1, "delivery")
        now[0] = 30.0
        manager.assign("r1", "ward_a", 5, "delivery")
        manager.assign("r1", "ward_a", 6, "delivery")
        now[0] = 70.0
        manager.promote_waiting()
        before = [t.id for t in manager.queue("r1")]
    assert before == [old.id, 3, 2]  # promoted, then the paper's order
    with TaskManager(config, TaskStore(db), clock=lambda: now[0], max_wait_s=60.0) as again:
        assert [t.id for t in again.queue("r1")] == before
        assert again.promote_waiting() == []  # already announced before the restart
        assert len([r for r in again.audit_rows(old.id) if r.action == "promoted"]) == 1
    now[0] = 0.0  # a new simulator run on the same database: its clock starts at 0 again
    with TaskManager(config, TaskStore(db), clock=lambda: now[0], max_wait_s=60.0) as third:
        assert [t.id for t in third.queue("r1")] == before  # still promoted
        assert third.is_promoted(old.id) and third.promote_waiting() == []
