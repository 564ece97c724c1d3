"""Fleet: the real TaskManager wired to one RobotStateMachine per robot."""

from __future__ import annotations

import logging
import random
import sqlite3
from collections.abc import Iterator
from pathlib import Path

import pytest

from fsm.config.fleet_config import FleetConfig, RobotSpec, Station
from fsm.fleet import Fleet, RobotStateChange
from fsm.robot_fsm import RobotStateMachine
from fsm.robot_states import EMERGENCY_STOP, EXECUTING_GOAL, NAVIGATE_TO_GOAL, PASS, PAUSED, WAIT_FOR_GOAL, YIELD
from fsm.task import TaskStatus
from fsm.task_store import TaskStore

ROBOTS = ("tiago_1", "tiago_2", "ridgeback")


@pytest.fixture(autouse=True)
def _no_swallowed_observer_errors(caplog: pytest.LogCaptureFixture) -> Iterator[None]:
    """The manager logs (and swallows) an exception raised by an observer: fail on any."""
    yield
    errors = [r for r in caplog.records if r.levelno >= logging.ERROR]
    assert not errors, errors[0].getMessage()


@pytest.fixture
def config() -> FleetConfig:
    stations = {s: Station(s, float(i), 0.0, None, s)
                for i, s in enumerate(("pharmacy", "ward_a", "lab"))}
    robots = {r: RobotSpec(r, "tiago_base", "pharmacy") for r in ROBOTS}
    return FleetConfig(stations=stations, robots=robots, task_types=("delivery", "pickup"))


@pytest.fixture
def fleet(config: FleetConfig) -> Iterator[Fleet]:
    with Fleet(config) as f:
        yield f


def _assign(fleet: Fleet, robot: str, priority: int, wait: float | None = None) -> int:
    return fleet.manager.assign(robot, "ward_a", priority, "delivery", wait_time=wait).id


def _current_id(fsm: RobotStateMachine) -> int | None:
    return fsm.current_task.id if fsm.current_task else None


def test_builds_one_machine_per_robot_in_config_order(fleet: Fleet) -> None:
    assert list(fleet.robots) == list(ROBOTS)
    assert all(fsm.manager is fleet.manager for fsm in fleet.robots.values())
    assert fleet.states() == {r: WAIT_FOR_GOAL for r in ROBOTS}
    assert fleet.now_s == 0.0


def test_table2_flow_with_wait_time_on_the_sim_clock(fleet: Fleet) -> None:
    fsm = fleet.robots["tiago_1"]
    fleet.tick(2.0)
    tid = _assign(fleet, "tiago_1", 5, wait=3.0)
    assert fsm.state == NAVIGATE_TO_GOAL
    task = fleet.manager.task(tid)
    assert task.status is TaskStatus.ONGOING and task.assigned_at == 2.0 and task.started_at == 2.0
    fleet.tick(10.0)
    fsm.arrived()
    assert fsm.state == EXECUTING_GOAL and fleet.manager.task(tid).arrived_at == 10.0
    fleet.tick(12.99)
    assert fsm.state == EXECUTING_GOAL
    fleet.tick(13.0)
    assert fsm.state == WAIT_FOR_GOAL
    done = fleet.manager.task(tid)
    assert done.status is TaskStatus.COMPLETED and done.is_done and done.finished_at == 13.0
    changes = fleet.state_changes()
    assert [(c.robot, c.change.dest) for c in changes] == [
        ("tiago_1", NAVIGATE_TO_GOAL), ("tiago_1", EXECUTING_GOAL), ("tiago_1", WAIT_FOR_GOAL)]
    assert all(isinstance(c, RobotStateChange) for c in changes)
    assert fleet.state_changes() == []


def test_task_without_wait_time_completes_on_arrival(fleet: Fleet) -> None:
    tid = _assign(fleet, "ridgeback", 1)
    fleet.robots["ridgeback"].arrived()
    assert fleet.robots["ridgeback"].state == WAIT_FOR_GOAL
    assert fleet.manager.task(tid).status is TaskStatus.COMPLETED


def test_three_priorities_run_highest_first(fleet: Fleet) -> None:
    fleet.manager.pause_robot("tiago_2")
    low, high, mid = (_assign(fleet, "tiago_2", p) for p in (1, 9, 4))
    fsm = fleet.robots["tiago_2"]
    assert fsm.state == PAUSED
    fleet.manager.resume_robot("tiago_2")
    order = []
    while fsm.current_task is not None:
        order.append(fsm.current_task.id)
        fsm.arrived()
    assert order == [high, mid, low]


def test_later_higher_priority_task_preempts(fleet: Fleet) -> None:
    fsm = fleet.robots["tiago_1"]
    first = _assign(fleet, "tiago_1", 3)
    same = _assign(fleet, "tiago_1", 3)
    fsm.pass_for("ridgeback", 6)
    urgent = _assign(fleet, "tiago_1", 8)
    assert fsm.state == NAVIGATE_TO_GOAL and _current_id(fsm) == urgent
    assert fleet.manager.task(first).status is TaskStatus.PENDING
    assert [t.id for t in fleet.manager.queue("tiago_1")] == [first, same]
    fsm.arrived()
    assert _current_id(fsm) == first


def test_preempt_false_keeps_the_ongoing_task(config: FleetConfig) -> None:
    with Fleet(config, preempt=False) as fleet:
        fsm = fleet.robots["tiago_1"]
        first = _assign(fleet, "tiago_1", 3)
        urgent = _assign(fleet, "tiago_1", 8)
        assert _current_id(fsm) == first
        fsm.arrived()
        assert _current_id(fsm) == urgent


def test_reprioritise_updates_the_machine_and_may_preempt(fleet: Fleet) -> None:
    fsm = fleet.robots["tiago_1"]
    first = _assign(fleet, "tiago_1", 3)
    other = _assign(fleet, "tiago_1", 2)
    fleet.manager.reprioritise(first, 6)
    assert fsm.priority == 6
    fleet.manager.reprioritise(other, 9)
    assert _current_id(fsm) == other and fsm.priority == 9


@pytest.mark.parametrize("leaf", [NAVIGATE_TO_GOAL, YIELD, PASS, EXECUTING_GOAL])
def test_cancel_ongoing_starts_the_next(fleet: Fleet, leaf: str) -> None:
    fsm = fleet.robots["tiago_2"]
    first = _assign(fleet, "tiago_2", 5, wait=50.0)
    nxt = _assign(fleet, "tiago_2", 2)
    {YIELD: lambda: fsm.yield_to("tiago_1", 7), PASS: lambda: fsm.pass_for("tiago_1", 7),
     EXECUTING_GOAL: fsm.arrived, NAVIGATE_TO_GOAL: lambda: None}[leaf]()
    assert fsm.state == leaf
    fleet.manager.cancel(first)
    assert fsm.state == NAVIGATE_TO_GOAL and _current_id(fsm) == nxt
    assert fleet.manager.task(first).status is TaskStatus.CANCELLED
    assert fsm.giving_way_to is None


@pytest.mark.parametrize("leaf", [WAIT_FOR_GOAL, NAVIGATE_TO_GOAL, YIELD, PASS, EXECUTING_GOAL])
def test_pause_and_estop_return_to_the_exact_state(fleet: Fleet, leaf: str) -> None:
    fsm = fleet.robots["ridgeback"]
    if leaf != WAIT_FOR_GOAL:
        _assign(fleet, "ridgeback", 5, wait=50.0)
    {YIELD: lambda: fsm.yield_to("tiago_1", 7), PASS: lambda: fsm.pass_for("tiago_1", 7),
     EXECUTING_GOAL: fsm.arrived}.get(leaf, lambda: None)()
    assert fsm.state == leaf
    fleet.manager.pause_robot("ridgeback")
    assert fsm.state == PAUSED
    fleet.manager.resume_robot("ridgeback")
    assert fsm.state == leaf
    fleet.manager.emergency_stop()
    assert set(fleet.states().values()) == {EMERGENCY_STOP}
    fleet.manager.release_emergency_stop("test")
    assert set(fleet.states().values()) == {PAUSED}  # nothing restarts by itself (ISO 3691-4)
    fleet.manager.resume_robot("ridgeback")
    fleet.manager.resume_robot("tiago_1")
    assert fsm.state == leaf
    assert fleet.states()["tiago_1"] == WAIT_FOR_GOAL


def test_no_task_starts_during_an_emergency_stop(fleet: Fleet) -> None:
    fleet.manager.emergency_stop()
    tid = _assign(fleet, "tiago_1", 5)
    fleet.tick(1.0)
    assert fleet.robots["tiago_1"].state == EMERGENCY_STOP
    assert fleet.manager.task(tid).status is TaskStatus.PENDING
    fleet.manager.release_emergency_stop("test")
    fleet.tick(2.0)
    assert fleet.robots["tiago_1"].state == PAUSED
    assert fleet.manager.task(tid).status is TaskStatus.PENDING
    fleet.manager.resume_robot("tiago_1")
    assert fleet.robots["tiago_1"].state == NAVIGATE_TO_GOAL


def test_fail_is_recorded_by_the_manager(fleet: Fleet) -> None:
    tid = _assign(fleet, "tiago_1", 5)
    fleet.robots["tiago_1"].fail("no path to ward_a")
    task = fleet.manager.task(tid)
    assert task.status is TaskStatus.FAILED and task.reason == "no path to ward_a"
    assert fleet.robots["tiago_1"].history[-1].cause == "no path to ward_a"


def test_close_closes_the_task_store(config: FleetConfig, tmp_path: Path) -> None:
    """Fleet.close() -> TaskManager.close() -> TaskStore.close(): what an owner of a fleet calls."""
    store = TaskStore(tmp_path / "tasks.sqlite")
    fleet = Fleet(config, store)
    assert store.journal_mode() == "wal"
    fleet.close()
    with pytest.raises(sqlite3.ProgrammingError, match="closed database"):
        store.journal_mode()
    fleet.close()  # idempotent


def test_restart_restores_pending_tasks_and_pause(config: FleetConfig, tmp_path: Path) -> None:
    path = tmp_path / "tasks.sqlite"
    with Fleet(config, TaskStore(path)) as fleet:
        running = _assign(fleet, "tiago_1", 5)
        queued = _assign(fleet, "tiago_1", 2)
        paused_task = _assign(fleet, "tiago_2", 4)
        fleet.robots["tiago_1"].yield_to("tiago_2", 4)
        fleet.manager.pause_robot("tiago_2")
    with Fleet(config, TaskStore(path)) as fleet:
        assert fleet.states() == {r: WAIT_FOR_GOAL for r in ROBOTS}  # nothing before a tick
        assert [t.id for t in fleet.manager.queue("tiago_1")] == [running, queued]
        fleet.tick(0.0)
        assert fleet.robots["tiago_1"].state == NAVIGATE_TO_GOAL
        assert _current_id(fleet.robots["tiago_1"]) == running
        assert fleet.robots["tiago_2"].state == PAUSED
        fleet.manager.resume_robot("tiago_2")
        assert _current_id(fleet.robots["tiago_2"]) == paused_task


def test_tick_rejects_time_going_backwards(fleet: Fleet) -> None:
    fleet.tick(1.0)
    with pytest.raises(ValueError, match="backwards"):
        fleet.tick(0.5)


def _check_invariants(fleet: Fleet) -> None:
    tasks = fleet.manager.tasks()
    holders: dict[int, str] = {}
    for name, fsm in fleet.robots.items():
        ongoing = fleet.manager.ongoing(name)
        assert _current_id(fsm) == (ongoing.id if ongoing else None), name
        if fsm.current_task is not None:
            assert fsm.current_task.id not in holders
            holders[fsm.current_task.id] = name
        if ongoing is None:
            assert fsm.state in (WAIT_FOR_GOAL, PAUSED, EMERGENCY_STOP)
    queued = [t.id for r in ROBOTS for t in fleet.manager.queue(r)]
    assert len(queued) == len(set(queued))
    for task in tasks:
        places = (task.id in queued) + (task.id in holders) + task.status.is_final
        assert places == 1, task
        assert (task.status is TaskStatus.ONGOING) == (task.id in holders)


@pytest.mark.parametrize("seed", range(4))
def test_random_commands_lose_or_duplicate_no_task(config: FleetConfig, seed: int) -> None:
    rng = random.Random(seed)
    with Fleet(config, preempt=seed % 2 == 0) as fleet:
        m = fleet.manager
        now = 0.0
        for _ in range(300):
            name = rng.choice(ROBOTS)
            fsm = fleet.robots[name]
            op = rng.random()
            if op < 0.22:
                m.assign(name, rng.choice(["ward_a", "lab"]), rng.randint(0, 9), "pickup",
                         wait_time=rng.choice([None, 0.0, 1.5]))
            elif op < 0.28:
                live = [t for t in m.tasks() if not t.status.is_final]
                if live:
                    m.cancel(rng.choice(live).id)
            elif op < 0.32:
                live = [t for t in m.tasks() if not t.status.is_final]
                if live:
                    task = rng.choice(live)
                    new = rng.randint(0, 9)
                    if new != task.priority:
                        m.reprioritise(task.id, new)
            elif op < 0.44:
                fsm.arrived()
            elif op < 0.50:
                fsm.yield_to(rng.choice(ROBOTS), rng.randint(0, 9))
            elif op < 0.54:
                fsm.pass_for(rng.choice(ROBOTS), None)
            elif op < 0.60:
                fsm.clear()
            elif op < 0.63:
                fsm.fail("random failure")
            elif op < 0.68:
                (m.pause_robot if rng.random() < 0.5 else m.resume_robot)(name)
            elif op < 0.71:
                m.emergency_stop() if rng.random() < 0.4 else m.release_emergency_stop("random release")
            else:
                now += rng.choice([0.1, 0.5, 1.0])
                fleet.tick(now)
            _check_invariants(fleet)
        m.release_emergency_stop("end of the random walk")
        for name in ROBOTS:
            m.resume_robot(name)
        for _ in range(200):
            if all(t.status.is_final for t in m.tasks()):
                break
            now += 1.0
            for fsm in fleet.robots.values():
                fsm.clear()
                fsm.arrived()
            fleet.tick(now)
            _check_invariants(fleet)
        assert all(t.status.is_final for t in m.tasks())
        assert set(fleet.states().values()) == {WAIT_FOR_GOAL}
        changes = fleet.state_changes()
        assert sum(len(f.history) for f in fleet.robots.values()) == len(changes)
