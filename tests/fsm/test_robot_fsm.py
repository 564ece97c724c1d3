"""RobotStateMachine against a small fake task manager (the real one is used in test_fleet.py)."""

from __future__ import annotations

import logging
import random
from collections import deque
from collections.abc import Callable, Iterator

import pytest

from fsm.fleet_events import FleetEvent
from fsm.robot_fsm import RobotStateMachine
from fsm.robot_states import EMERGENCY_STOP, EXECUTING_GOAL, NAVIGATE_TO_GOAL, PASS, PAUSED, TASK, WAIT_FOR_GOAL, YIELD
from fsm.state_change import StateChange
from fsm.task import Task, TaskStatus


class FakeManager:
    """The manager API the machine uses, with the real one's semantics in miniature: changes are
    applied before their events are delivered; events raised while delivering are queued behind;
    `next_task` is None while paused or emergency-stopped; preemption re-queues the ongoing task
    at the front of its priority and follows the "assigned" event with "preempted"."""

    def __init__(self, robots: tuple[str, ...] = ("r1",), preempt: bool = True) -> None:
        self.robots = robots
        self.preempt = preempt
        self.tasks: dict[int, Task] = {}
        self.queues: dict[str, list[Task]] = {r: [] for r in robots}
        self._ongoing: dict[str, Task | None] = {r: None for r in robots}
        self.paused: set[str] = set()
        self.emergency_stopped = False
        self.calls: list[tuple] = []
        self.observers: list[Callable[[FleetEvent], None]] = []
        self._outbox: deque[FleetEvent] = deque()
        self._dispatching = False
        self._next_id = 1
        self.now_s = 0.0

    # plumbing
    def subscribe(self, callback: Callable[[FleetEvent], None]) -> None:
        self.observers.append(callback)

    def _emit(self, kind: str, robot: str | None, task: Task | None = None,
              detail: str | None = None) -> None:
        self._outbox.append(FleetEvent(kind, self.now_s, robot, task.copy() if task else None,
                                       detail))
        if self._dispatching:
            return
        self._dispatching = True
        try:
            while self._outbox:
                event = self._outbox.popleft()
                for callback in list(self.observers):
                    callback(event)
        finally:
            self._dispatching = False

    def _enqueue(self, task: Task, front: bool = False) -> None:
        queue = self.queues[task.robot_name]
        same = [i for i, t in enumerate(queue) if t.priority == task.priority]
        if front:
            index = same[0] if same else sum(t.priority > task.priority for t in queue)
        else:
            index = same[-1] + 1 if same else sum(t.priority > task.priority for t in queue)
        queue.insert(index, task)

    # operator side
    def assign(self, robot: str, priority: int, wait_time: float | None = None,
               goal: str = "ward") -> Task:
        task = Task(self._next_id, goal, "delivery", robot, priority, wait_time,
                    assigned_at=self.now_s)
        self._next_id += 1
        self.tasks[task.id] = task
        self._enqueue(task)
        ongoing = self._ongoing[robot]
        preempted = self.preempt and ongoing is not None and priority > ongoing.priority
        if preempted:
            assert ongoing is not None
            ongoing.status = TaskStatus.PENDING
            self._ongoing[robot] = None
            self._enqueue(ongoing, front=True)
        self._emit("assigned", robot, task)
        if preempted:
            self._emit("preempted", robot, ongoing, f"preempted by task {task.id}")
        return task.copy()

    def cancel(self, task_id: int) -> None:
        task = self.tasks[task_id]
        assert not task.status.is_final
        if task in self.queues[task.robot_name]:
            self.queues[task.robot_name].remove(task)
        if self._ongoing[task.robot_name] is task:
            self._ongoing[task.robot_name] = None
        task.status = TaskStatus.CANCELLED
        self._emit("cancelled", task.robot_name, task, "cancelled by operator")

    def pause_robot(self, robot: str) -> None:
        if robot not in self.paused:
            self.paused.add(robot)
            self._emit("robot_paused", robot)

    def resume_robot(self, robot: str) -> None:
        if robot in self.paused:
            self.paused.discard(robot)
            self._emit("robot_resumed", robot)

    def estop(self) -> None:
        if not self.emergency_stopped:
            self.emergency_stopped = True
            self._emit("emergency_stop", None)

    def release_estop(self) -> None:
        if self.emergency_stopped:
            self.emergency_stopped = False
            self._emit("emergency_released", None)

    # robot side (the API RobotStateMachine uses)
    def next_task(self, robot: str) -> Task | None:
        if self.emergency_stopped or robot in self.paused or not self.queues[robot]:
            return None
        return self.queues[robot][0].copy()

    def ongoing(self, robot: str) -> Task | None:
        task = self._ongoing[robot]
        return task.copy() if task else None

    def is_paused(self, robot: str) -> bool:
        return robot in self.paused

    def _expect(self, task_id: int, status: TaskStatus) -> Task:
        task = self.tasks[task_id]
        if task.status is not status:
            raise ValueError(f"task {task_id} is {task.status.value}, expected {status.value}")
        return task

    def notify_started(self, task_id: int) -> Task:
        task = self._expect(task_id, TaskStatus.PENDING)
        if self._ongoing[task.robot_name] is not None:
            raise ValueError(f"{task.robot_name} already runs a task")
        self.calls.append(("started", task_id))
        self.queues[task.robot_name].remove(task)
        task.status = TaskStatus.ONGOING
        self._ongoing[task.robot_name] = task
        self._emit("started", task.robot_name, task)
        return task.copy()

    def notify_arrived(self, task_id: int) -> Task:
        task = self._expect(task_id, TaskStatus.ONGOING)
        self.calls.append(("arrived", task_id))
        self._emit("arrived", task.robot_name, task)
        return task.copy()

    def notify_executed(self, task_id: int) -> Task:
        task = self._expect(task_id, TaskStatus.ONGOING)
        self.calls.append(("executed", task_id))
        task.status = TaskStatus.COMPLETED
        self._ongoing[task.robot_name] = None
        self._emit("completed", task.robot_name, task)
        return task.copy()

    def notify_failed(self, task_id: int, reason: str) -> Task:
        task = self._expect(task_id, TaskStatus.ONGOING)
        self.calls.append(("failed", task_id, reason))
        task.status = TaskStatus.FAILED
        task.reason = reason
        self._ongoing[task.robot_name] = None
        self._emit("failed", task.robot_name, task, reason)
        return task.copy()


@pytest.fixture(autouse=True)
def _no_warnings_from_transitions(caplog: pytest.LogCaptureFixture) -> Iterator[None]:
    """Ignored triggers are normal; they must not flood the log with transitions' warnings."""
    yield
    noisy = [r for r in caplog.records
             if r.name.startswith("transitions") and r.levelno >= logging.WARNING]
    assert not noisy, noisy[0].getMessage()


def test_resume_and_release_causes(robot: RobotStateMachine, mgr: FakeManager) -> None:
    mgr.pause_robot("r1")
    mgr.resume_robot("r1")
    mgr.estop()
    mgr.release_estop()
    assert [c.cause for c in robot.history] == [
        "operator pause", "operator resume", "emergency stop", "emergency stop released"]


@pytest.fixture
def mgr() -> FakeManager:
    return FakeManager()


@pytest.fixture
def robot(mgr: FakeManager) -> RobotStateMachine:
    return RobotStateMachine("r1", mgr)


def _dests(robot: RobotStateMachine) -> list[str]:
    return [c.dest for c in robot.history]


def _drive_to(robot: RobotStateMachine, mgr: FakeManager, leaf: str) -> None:
    """Bring an idle robot into `leaf` (a working state)."""
    if leaf == WAIT_FOR_GOAL:
        return
    mgr.assign("r1", 5, wait_time=100.0)
    assert robot.state == NAVIGATE_TO_GOAL
    if leaf == YIELD:
        robot.yield_to("r2", 7)
    elif leaf == PASS:
        robot.pass_for("r2", 7)
    elif leaf == EXECUTING_GOAL:
        robot.arrived()
    assert robot.state == leaf


# --- Table 2 flow ---------------------------------------------------------------------------

def test_starts_idle(robot: RobotStateMachine) -> None:
    assert robot.state == WAIT_FOR_GOAL
    assert robot.current_task is None and robot.priority is None
    assert robot.giving_way_to is None and robot.giving_way_priority is None


def test_task_without_wait_time_runs_table2_in_order(robot: RobotStateMachine,
                                                      mgr: FakeManager) -> None:
    task = mgr.assign("r1", 4)
    assert robot.state == NAVIGATE_TO_GOAL
    assert robot.full_state == f"{TASK}/{NAVIGATE_TO_GOAL}"
    assert robot.current_task is not None and robot.current_task.id == task.id
    assert robot.priority == 4
    robot.arrived()  # no waitTime: EXECUTING_GOAL completes at once
    assert _dests(robot) == [NAVIGATE_TO_GOAL, EXECUTING_GOAL, WAIT_FOR_GOAL]
    assert [c.source for c in robot.history] == [WAIT_FOR_GOAL, NAVIGATE_TO_GOAL, EXECUTING_GOAL]
    assert mgr.calls == [("started", task.id), ("arrived", task.id), ("executed", task.id)]
    assert robot.current_task is None and robot.priority is None


def test_executing_goal_lasts_exactly_wait_time(robot: RobotStateMachine,
                                                mgr: FakeManager) -> None:
    t, w = 10.0, 5.0
    mgr.assign("r1", 4, wait_time=w)
    robot.tick(t)
    robot.arrived()
    assert robot.state == EXECUTING_GOAL
    assert robot.execution_remaining_s == pytest.approx(w)
    robot.tick(t + w - 0.01)
    assert robot.state == EXECUTING_GOAL
    assert ("executed", 1) not in mgr.calls
    robot.tick(t + w)
    assert robot.state == WAIT_FOR_GOAL
    assert mgr.calls[-1] == ("executed", 1)
    assert robot.history[-1].time_s == t + w
    assert _dests(robot) == [NAVIGATE_TO_GOAL, EXECUTING_GOAL, WAIT_FOR_GOAL]


def test_completion_goes_straight_to_the_next_task(robot: RobotStateMachine,
                                                   mgr: FakeManager) -> None:
    mgr.assign("r1", 4, wait_time=1.0)
    second = mgr.assign("r1", 4)
    robot.arrived()
    robot.tick(1.0)
    assert robot.state == NAVIGATE_TO_GOAL
    assert robot.current_task is not None and robot.current_task.id == second.id
    assert robot.history[-1].source == EXECUTING_GOAL
    assert robot.history[-1].dest == NAVIGATE_TO_GOAL
    assert "completed" in (robot.history[-1].cause or "")


def test_queue_of_three_priorities_runs_highest_first(mgr: FakeManager) -> None:
    low, high, mid = mgr.assign("r1", 2), mgr.assign("r1", 8), mgr.assign("r1", 5)
    robot = RobotStateMachine("r1", mgr)  # built after the tasks: picks up on the first tick
    robot.tick(0.0)
    order = []
    for _ in range(3):
        assert robot.current_task is not None
        order.append(robot.current_task.id)
        robot.arrived()
    assert order == [high.id, mid.id, low.id]
    assert robot.state == WAIT_FOR_GOAL


def test_higher_priority_task_preempts(robot: RobotStateMachine, mgr: FakeManager) -> None:
    first = mgr.assign("r1", 3)
    other_same = mgr.assign("r1", 3)
    robot.yield_to("r9", 5)
    urgent = mgr.assign("r1", 8)
    assert robot.state == NAVIGATE_TO_GOAL
    assert robot.current_task is not None and robot.current_task.id == urgent.id
    assert robot.giving_way_to is None
    assert mgr.tasks[first.id].status is TaskStatus.PENDING
    assert [t.id for t in mgr.queues["r1"]] == [first.id, other_same.id]  # first of its priority
    robot.arrived()
    assert robot.current_task is not None and robot.current_task.id == first.id


def test_no_preemption_keeps_the_ongoing_task() -> None:
    mgr = FakeManager(preempt=False)
    robot = RobotStateMachine("r1", mgr)
    first = mgr.assign("r1", 3)
    urgent = mgr.assign("r1", 8)
    assert robot.current_task is not None and robot.current_task.id == first.id
    robot.arrived()
    assert robot.current_task is not None and robot.current_task.id == urgent.id


# --- cancel ---------------------------------------------------------------------------------

@pytest.mark.parametrize("leaf", [NAVIGATE_TO_GOAL, YIELD, PASS, EXECUTING_GOAL])
def test_cancel_ongoing_starts_the_next(robot: RobotStateMachine, mgr: FakeManager,
                                        leaf: str) -> None:
    _drive_to(robot, mgr, leaf)
    current = robot.current_task
    assert current is not None
    nxt = mgr.assign("r1", 1)
    mgr.cancel(current.id)
    assert robot.state == NAVIGATE_TO_GOAL
    assert robot.current_task is not None and robot.current_task.id == nxt.id
    assert robot.giving_way_to is None
    assert robot.history[-1].trigger == "drop_task"
    assert f"task {current.id} cancelled" in (robot.history[-1].cause or "")
    assert ("executed", current.id) not in mgr.calls


@pytest.mark.parametrize("leaf", [NAVIGATE_TO_GOAL, YIELD, EXECUTING_GOAL])
def test_cancel_last_task_goes_idle(robot: RobotStateMachine, mgr: FakeManager,
                                    leaf: str) -> None:
    _drive_to(robot, mgr, leaf)
    assert robot.current_task is not None
    mgr.cancel(robot.current_task.id)
    assert robot.state == WAIT_FOR_GOAL and robot.current_task is None


def test_cancel_pending_task_keeps_the_ongoing(robot: RobotStateMachine,
                                               mgr: FakeManager) -> None:
    first = mgr.assign("r1", 5)
    pending = mgr.assign("r1", 5)
    mgr.cancel(pending.id)
    assert robot.state == NAVIGATE_TO_GOAL
    assert robot.current_task is not None and robot.current_task.id == first.id


def test_cancel_while_paused_resumes_to_the_next(robot: RobotStateMachine,
                                                 mgr: FakeManager) -> None:
    _drive_to(robot, mgr, YIELD)
    nxt = mgr.assign("r1", 2)
    mgr.pause_robot("r1")
    assert robot.current_task is not None
    mgr.cancel(robot.current_task.id)
    assert robot.state == PAUSED and robot.current_task is None
    assert robot.resume_state == WAIT_FOR_GOAL
    mgr.resume_robot("r1")
    assert robot.state == NAVIGATE_TO_GOAL
    assert robot.current_task is not None and robot.current_task.id == nxt.id


# --- pause / emergency stop ----------------------------------------------------------------

WORKING = [WAIT_FOR_GOAL, NAVIGATE_TO_GOAL, YIELD, PASS, EXECUTING_GOAL]


@pytest.mark.parametrize("leaf", WORKING)
def test_pause_resume_returns_to_the_exact_state(robot: RobotStateMachine, mgr: FakeManager,
                                                 leaf: str) -> None:
    _drive_to(robot, mgr, leaf)
    task = robot.current_task
    mgr.pause_robot("r1")
    assert robot.state == PAUSED and robot.resume_state == leaf
    assert robot.current_task == task
    mgr.resume_robot("r1")
    assert robot.state == leaf
    assert robot.current_task == task
    if leaf in (YIELD, PASS):
        assert robot.giving_way_to == "r2" and robot.giving_way_priority == 7
    assert robot.history[-1].source == PAUSED and robot.history[-1].dest == leaf


@pytest.mark.parametrize("leaf", WORKING)
def test_estop_release_returns_to_the_exact_state(robot: RobotStateMachine, mgr: FakeManager,
                                                  leaf: str) -> None:
    _drive_to(robot, mgr, leaf)
    mgr.estop()
    assert robot.state == EMERGENCY_STOP and robot.resume_state == leaf
    mgr.release_estop()
    assert robot.state == leaf


def test_paused_then_estopped_releases_to_paused(robot: RobotStateMachine,
                                                 mgr: FakeManager) -> None:
    _drive_to(robot, mgr, PASS)
    mgr.pause_robot("r1")
    mgr.estop()
    assert robot.state == EMERGENCY_STOP and robot.resume_state == PASS
    mgr.release_estop()
    assert robot.state == PAUSED
    mgr.resume_robot("r1")
    assert robot.state == PASS


def test_estopped_then_paused_releases_to_paused(robot: RobotStateMachine,
                                                 mgr: FakeManager) -> None:
    _drive_to(robot, mgr, YIELD)
    mgr.estop()
    mgr.pause_robot("r1")
    assert robot.state == EMERGENCY_STOP
    mgr.release_estop()
    assert robot.state == PAUSED and robot.resume_state == YIELD
    mgr.resume_robot("r1")
    assert robot.state == YIELD


def test_estopped_paused_and_resumed_releases_to_working(robot: RobotStateMachine,
                                                         mgr: FakeManager) -> None:
    _drive_to(robot, mgr, NAVIGATE_TO_GOAL)
    mgr.estop()
    mgr.pause_robot("r1")
    mgr.resume_robot("r1")
    mgr.release_estop()
    assert robot.state == NAVIGATE_TO_GOAL


def test_execution_wait_is_frozen_while_paused(robot: RobotStateMachine,
                                               mgr: FakeManager) -> None:
    mgr.assign("r1", 5, wait_time=5.0)
    robot.arrived()  # t = 0: done at 5 if not paused
    robot.tick(2.0)
    mgr.pause_robot("r1")
    robot.tick(10.0)
    assert robot.state == PAUSED
    mgr.resume_robot("r1")  # 3 s left
    robot.tick(12.99)
    assert robot.state == EXECUTING_GOAL
    robot.tick(13.0)
    assert robot.state == WAIT_FOR_GOAL


def test_task_assigned_while_paused_starts_after_resume(robot: RobotStateMachine,
                                                        mgr: FakeManager) -> None:
    mgr.pause_robot("r1")
    mgr.assign("r1", 5)
    robot.tick(1.0)
    assert robot.state == PAUSED and robot.current_task is None
    mgr.resume_robot("r1")
    assert robot.state == NAVIGATE_TO_GOAL


def test_manager_flags_set_before_construction_apply_on_first_tick(mgr: FakeManager) -> None:
    mgr.assign("r1", 5)
    mgr.paused.add("r1")
    robot = RobotStateMachine("r1", mgr)
    robot.tick(0.0)
    assert robot.state == PAUSED and robot.resume_state == WAIT_FOR_GOAL
    mgr.resume_robot("r1")
    assert robot.state == NAVIGATE_TO_GOAL


def test_direct_pause_and_resume(robot: RobotStateMachine, mgr: FakeManager) -> None:
    _drive_to(robot, mgr, EXECUTING_GOAL)
    robot.pause()
    robot.pause()  # ignored while paused
    assert robot.state == PAUSED
    robot.resume()
    assert robot.state == EXECUTING_GOAL


# --- movement rules -------------------------------------------------------------------------

def test_yield_to_second_robot_is_ignored(robot: RobotStateMachine, mgr: FakeManager) -> None:
    _drive_to(robot, mgr, YIELD)
    robot.yield_to("r3", 9)
    robot.pass_for("r4", 9)
    assert robot.state == YIELD
    assert robot.giving_way_to == "r2" and robot.giving_way_priority == 7
    assert _dests(robot).count(YIELD) == 1
    robot.clear()
    assert robot.state == NAVIGATE_TO_GOAL
    assert robot.giving_way_to is None and robot.giving_way_priority is None


def test_pass_for_then_yield_is_ignored(robot: RobotStateMachine, mgr: FakeManager) -> None:
    _drive_to(robot, mgr, PASS)
    robot.yield_to("r3", 9)
    assert robot.state == PASS and robot.giving_way_to == "r2"


def test_history_records_cause(robot: RobotStateMachine, mgr: FakeManager) -> None:
    mgr.assign("r1", 5)
    robot.tick(3.0)
    robot.yield_to("r2", 7)
    robot.tick(4.0)
    robot.clear()
    robot.pass_for("r3", None)
    robot.fail("path blocked")
    changes = robot.history
    assert changes[1] == StateChange(3.0, NAVIGATE_TO_GOAL, YIELD, "yield_to", "r2 (priority 7)")
    assert changes[2].dest == NAVIGATE_TO_GOAL and changes[2].time_s == 4.0
    assert changes[3].dest == PASS and "r3" in (changes[3].cause or "")
    assert changes[4] == StateChange(4.0, PASS, WAIT_FOR_GOAL, "fail", "path blocked")
    assert mgr.calls[-1] == ("failed", 1, "path blocked")


@pytest.mark.parametrize("leaf", [NAVIGATE_TO_GOAL, YIELD, PASS, EXECUTING_GOAL])
def test_fail_from_any_task_state_starts_the_next(robot: RobotStateMachine, mgr: FakeManager,
                                                  leaf: str) -> None:
    _drive_to(robot, mgr, leaf)
    nxt = mgr.assign("r1", 1)
    robot.fail("stuck")
    assert robot.state == NAVIGATE_TO_GOAL
    assert robot.current_task is not None and robot.current_task.id == nxt.id
    assert mgr.tasks[1].status is TaskStatus.FAILED and mgr.tasks[1].reason == "stuck"


def test_fail_while_paused_ends_the_task(robot: RobotStateMachine, mgr: FakeManager) -> None:
    _drive_to(robot, mgr, NAVIGATE_TO_GOAL)
    mgr.pause_robot("r1")
    robot.fail("battery")
    assert robot.state == PAUSED and robot.current_task is None
    assert mgr.tasks[1].status is TaskStatus.FAILED
    mgr.resume_robot("r1")
    assert robot.state == WAIT_FOR_GOAL


def test_invalid_triggers_are_ignored(robot: RobotStateMachine, mgr: FakeManager) -> None:
    robot.arrived()
    robot.clear()
    robot.yield_to("r2", 3)
    robot.fail("nothing to fail")
    robot.resume()
    robot.release()
    assert robot.state == WAIT_FOR_GOAL and robot.history == []
    assert mgr.calls == []


def test_tick_rejects_time_going_backwards(robot: RobotStateMachine) -> None:
    robot.tick(5.0)
    with pytest.raises(ValueError, match="backwards"):
        robot.tick(4.0)


# --- introspection --------------------------------------------------------------------------

def test_graph_nests_the_paper_states_in_task(robot: RobotStateMachine) -> None:
    g = robot.graph()
    parents = {s["name"]: s["parent"] for s in g["states"]}
    assert {n for n, p in parents.items() if p == TASK} == {
        NAVIGATE_TO_GOAL, YIELD, PASS, EXECUTING_GOAL}
    assert parents[WAIT_FOR_GOAL] is None and parents[TASK] is None
    assert parents[PAUSED] is None and parents[EMERGENCY_STOP] is None
    initial = {s["name"] for s in g["states"] if s["initial"]}
    assert initial == {WAIT_FOR_GOAL, NAVIGATE_TO_GOAL}
    edges = {(t["source"], t["dest"], t["trigger"]) for t in g["transitions"]}
    for edge in [(WAIT_FOR_GOAL, NAVIGATE_TO_GOAL, "start_next"),
                 (NAVIGATE_TO_GOAL, EXECUTING_GOAL, "arrived"),
                 (NAVIGATE_TO_GOAL, YIELD, "yield_to"), (NAVIGATE_TO_GOAL, PASS, "pass_for"),
                 (YIELD, NAVIGATE_TO_GOAL, "clear"), (PASS, NAVIGATE_TO_GOAL, "clear"),
                 (EXECUTING_GOAL, WAIT_FOR_GOAL, "complete"), (TASK, WAIT_FOR_GOAL, "fail"),
                 (PAUSED, YIELD, "resume"), (EMERGENCY_STOP, PAUSED, "release")]:
        assert edge in edges
    names = set(parents)
    assert all(s in names and d in names for s, d, _ in edges)
    assert len(edges) == len(g["transitions"])  # no duplicates


def test_state_is_the_leaf_name_and_listeners_hear_changes(robot: RobotStateMachine,
                                                            mgr: FakeManager) -> None:
    heard: list[StateChange] = []
    robot.add_listener(heard.append)
    mgr.assign("r1", 5)
    robot.tick(2.0)
    robot.yield_to("r2", 6)
    assert robot.state == YIELD and robot.full_state == f"{TASK}/{YIELD}"
    assert "/" not in robot.state
    assert heard == robot.history and len(heard) == 2
    assert robot.state_since_s == 2.0
    assert robot.time_in_state(3.5) == pytest.approx(1.5)
    robot.remove_listener(heard.append)
    robot.clear()
    assert len(heard) == 2


def test_other_robots_events_are_ignored(mgr: FakeManager) -> None:
    mgr = FakeManager(robots=("r1", "r2"))
    r1 = RobotStateMachine("r1", mgr)
    r2 = RobotStateMachine("r2", mgr)
    task = mgr.assign("r2", 5)
    assert r1.state == WAIT_FOR_GOAL and r2.state == NAVIGATE_TO_GOAL
    mgr.pause_robot("r2")
    assert r1.state == WAIT_FOR_GOAL and r2.state == PAUSED
    mgr.estop()
    assert r1.state == EMERGENCY_STOP and r2.state == EMERGENCY_STOP
    mgr.release_estop()
    assert r1.state == WAIT_FOR_GOAL and r2.state == PAUSED
    assert r2.current_task is not None and r2.current_task.id == task.id


# --- invariants over random command sequences ----------------------------------------------

def _check_invariants(mgr: FakeManager, robots: dict[str, RobotStateMachine]) -> None:
    holders: dict[int, str] = {}
    for name, fsm in robots.items():
        task = fsm.current_task
        ongoing = mgr.ongoing(name)
        assert (task.id if task else None) == (ongoing.id if ongoing else None), name
        if task is not None:
            assert task.id not in holders
            holders[task.id] = name
            assert fsm.state not in (WAIT_FOR_GOAL,)
        else:
            assert fsm.state in (WAIT_FOR_GOAL, PAUSED, EMERGENCY_STOP)
        if fsm.state in (YIELD, PASS):
            assert fsm.giving_way_to is not None
    for task in mgr.tasks.values():
        queued = sum(task in q for q in mgr.queues.values())
        is_ongoing = any(mgr._ongoing[r] is task for r in mgr.robots)
        assert queued + is_ongoing + task.status.is_final == 1, task


@pytest.mark.parametrize("seed", range(6))
def test_random_commands_lose_or_duplicate_no_task(seed: int) -> None:
    rng = random.Random(seed)
    names = ("r1", "r2", "r3")
    mgr = FakeManager(robots=names, preempt=seed % 2 == 0)
    robots = {n: RobotStateMachine(n, mgr) for n in names}
    now = 0.0
    for _ in range(400):
        name = rng.choice(names)
        fsm = robots[name]
        op = rng.random()
        if op < 0.25:
            mgr.assign(name, rng.randint(0, 9), rng.choice([None, 0.0, 1.0, 2.5]))
        elif op < 0.32:
            live = [t for t in mgr.tasks.values() if not t.status.is_final]
            if live:
                mgr.cancel(rng.choice(live).id)
        elif op < 0.45:
            fsm.arrived()
        elif op < 0.52:
            fsm.yield_to(rng.choice(names), rng.randint(0, 9))
        elif op < 0.57:
            fsm.pass_for(rng.choice(names), None)
        elif op < 0.64:
            fsm.clear()
        elif op < 0.67:
            fsm.fail("random failure")
        elif op < 0.72:
            (mgr.pause_robot if rng.random() < 0.5 else mgr.resume_robot)(name)
        elif op < 0.75:
            mgr.estop() if rng.random() < 0.4 else mgr.release_estop()
        else:
            now += rng.choice([0.1, 0.5, 1.0])
            for r in robots.values():
                r.tick(now)
        _check_invariants(mgr, robots)
    mgr.release_estop()
    for n in names:
        mgr.resume_robot(n)
    for _ in range(200):  # drain: everything left must eventually complete
        now += 1.0
        for r in robots.values():
            if r.state in (YIELD, PASS):
                r.clear()
            r.arrived()
            r.tick(now)
        _check_invariants(mgr, robots)
        if all(t.status.is_final for t in mgr.tasks.values()):
            break
    assert all(t.status.is_final for t in mgr.tasks.values())
    assert all(r.state == WAIT_FOR_GOAL for r in robots.values())
