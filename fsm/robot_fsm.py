"""One robot's behaviour: the hierarchical state machine of Safin et al. 2021, Sect. 4.1 / Table 2.

```
WAIT_FOR_GOAL --start_next--> TASK/NAVIGATE_TO_GOAL --arrived--> TASK/EXECUTING_GOAL
      ^                          |  ^        |  ^                      |
      |                  yield_to|  |clear   |  |clear                 | complete (after waitTime)
      |                          v  |        v  |                      v
      |                       TASK/YIELD   TASK/PASS        next task: NAVIGATE_TO_GOAL
      +------------- complete / fail / drop_task (no next task) -------+
PAUSED, EMERGENCY_STOP: entered from any of the above, left to exactly the state they came from.
```

States (leaf names are the paper's; `TASK` is the nested machine of Sect. 5):
- `WAIT_FOR_GOAL`: idle, waiting for a task (initial).
- `TASK`, nesting `NAVIGATE_TO_GOAL` (initial), `YIELD`, `PASS`, `EXECUTING_GOAL`.
- `PAUSED` (ours): the operator paused this robot. It keeps its task.
- `EMERGENCY_STOP` (ours): the operator stopped the whole fleet. It keeps its task.
  Both remember the working state they interrupted (`resume_state`); `resume()` / `release()`
  return to exactly that leaf, YIELD and PASS included (with the robot given way to). Paused and
  then e-stopped, release returns to PAUSED; e-stopped and then paused, release goes to PAUSED.
  The EXECUTING_GOAL wait is frozen while suspended: it resumes with the time it had left.

The machine is built with `transitions.extensions.HierarchicalMachine` from the plain data
`STATES` and `TRANSITIONS` below, `queued=True` (a trigger fired inside a callback runs after the
current transition), nested names joined with "/" (state names contain "_"), one
`after_state_change` hook that records and publishes every change. Time is the simulation
clock: `tick(now_s)`; nothing here starts a thread or a timer.

The task manager (fsm/task_manager.py) owns the tasks; this machine only asks it for the next
task and notifies it (`notify_started`, `notify_arrived`, `notify_executed`, `notify_failed`).
Operator commands reach the machine as manager events (`robot_paused`, `cancelled`, ...), so
they are persisted there first.

Invalid triggers are ignored (logged at debug level only): the simulator may fire `clear()` or
`arrived()` a step late without harm. With several higher-priority robots, the machine keeps the
first one it gave way to until `clear()` (paper Sect. 4.2); `yield_to`/`pass_for` while already
in YIELD or PASS are ignored.
"""

from __future__ import annotations

import enum
import logging
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol

from transitions.core import EventData
from transitions.extensions import HierarchicalMachine
from transitions.extensions.nesting import NestedState

from fsm.fleet_events import FleetEvent
from fsm.task import Task

__all__ = [
    "RobotStateMachine",
    "RobotState",
    "StateChange",
    "TaskManagerPort",
    "STATES",
    "TRANSITIONS",
    "SEPARATOR",
    "WAIT_FOR_GOAL",
    "TASK",
    "NAVIGATE_TO_GOAL",
    "YIELD",
    "PASS",
    "EXECUTING_GOAL",
    "PAUSED",
    "EMERGENCY_STOP",
    "LEAF_STATES",
]

_LOGGER = logging.getLogger(__name__)

SEPARATOR = "/"



class RobotState(enum.StrEnum):
    """A state by its paper name; a `str`, so JSON, events and the audit keep the paper's names."""

    # Table 2 (paper names)
    WAIT_FOR_GOAL = "WAIT_FOR_GOAL"
    NAVIGATE_TO_GOAL = "NAVIGATE_TO_GOAL"
    YIELD = "YIELD"
    PASS = "PASS"
    EXECUTING_GOAL = "EXECUTING_GOAL"
    # Sect. 5: "NAVIGATE_TO_GOAL of the nested TASK state machine"
    TASK = "TASK"
    # ours: operator pause and fleet emergency stop
    PAUSED = "PAUSED"
    EMERGENCY_STOP = "EMERGENCY_STOP"

    @property
    def in_task(self) -> bool:
        """A sub-state of TASK: the robot holds a task it is working on."""
        return self in _TASK_LEAVES

    @property
    def gives_way(self) -> bool:
        """YIELD or PASS: standing aside or waiting for another robot."""
        return self is RobotState.YIELD or self is RobotState.PASS


_TASK_LEAVES = frozenset({RobotState.NAVIGATE_TO_GOAL, RobotState.YIELD, RobotState.PASS, RobotState.EXECUTING_GOAL})

# The machine's data below is built from the plain names (transitions would treat enum members as
# enum states, with other naming rules for nested states).
WAIT_FOR_GOAL = RobotState.WAIT_FOR_GOAL.value
NAVIGATE_TO_GOAL = RobotState.NAVIGATE_TO_GOAL.value
YIELD = RobotState.YIELD.value
PASS = RobotState.PASS.value
EXECUTING_GOAL = RobotState.EXECUTING_GOAL.value
TASK = RobotState.TASK.value
PAUSED = RobotState.PAUSED.value
EMERGENCY_STOP = RobotState.EMERGENCY_STOP.value

LEAF_STATES = (WAIT_FOR_GOAL, NAVIGATE_TO_GOAL, YIELD, PASS, EXECUTING_GOAL, PAUSED, EMERGENCY_STOP)


def _in_task(leaf: str) -> str:
    return f"{TASK}{SEPARATOR}{leaf}"


_NAV = _in_task(NAVIGATE_TO_GOAL)
_YIELD = _in_task(YIELD)
_PASS = _in_task(PASS)
_EXEC = _in_task(EXECUTING_GOAL)
# The states a pause or an emergency stop can interrupt and later return to.
_WORKING = (WAIT_FOR_GOAL, _NAV, _YIELD, _PASS, _EXEC)

STATES: list[dict[str, Any]] = [
    {"name": WAIT_FOR_GOAL, "on_enter": "_on_enter_wait_for_goal"},
    {"name": TASK, "initial": NAVIGATE_TO_GOAL, "children": [
        {"name": NAVIGATE_TO_GOAL},
        {"name": YIELD},
        {"name": PASS},
        {"name": EXECUTING_GOAL, "on_enter": "_on_enter_executing", "on_exit": "_on_exit_executing"},
    ]},
    {"name": PAUSED},
    {"name": EMERGENCY_STOP},
]

# Where several transitions share a trigger and a source, the first whose conditions hold wins.
# dest None: an internal transition (no state change, not recorded in the history).
TRANSITIONS: list[dict[str, Any]] = [
    # Fig. 4 flow: a task appears, the robot navigates, executes, and takes the next one.
    {"trigger": "start_next", "source": WAIT_FOR_GOAL, "dest": _NAV,
     "conditions": "_has_next", "before": "_begin_next_task"},
    {"trigger": "arrived", "source": _NAV, "dest": _EXEC, "before": "_on_arrived"},
    {"trigger": "complete", "source": _EXEC, "dest": _NAV,
     "conditions": "_has_next", "before": ["_finish_executed", "_begin_next_task"]},
    {"trigger": "complete", "source": _EXEC, "dest": WAIT_FOR_GOAL, "before": "_finish_executed"},
    # Sect. 4.2 movement rules
    {"trigger": "yield_to", "source": _NAV, "dest": _YIELD, "before": "_set_giving_way"},
    {"trigger": "pass_for", "source": _NAV, "dest": _PASS, "before": "_set_giving_way"},
    {"trigger": "clear", "source": [_YIELD, _PASS], "dest": _NAV, "before": "_clear_giving_way"},
    # The robot gave up (navigation failed): from any TASK sub-state.
    {"trigger": "fail", "source": TASK, "dest": _NAV,
     "conditions": "_has_next", "before": ["_finish_failed", "_begin_next_task"]},
    {"trigger": "fail", "source": TASK, "dest": WAIT_FOR_GOAL, "before": "_finish_failed"},
    # The manager took the ongoing task away (cancelled or preempted).
    {"trigger": "drop_task", "source": TASK, "dest": _NAV,
     "conditions": "_has_next", "before": ["_finish_dropped", "_begin_next_task"]},
    {"trigger": "drop_task", "source": TASK, "dest": WAIT_FOR_GOAL, "before": "_finish_dropped"},
    # While suspended the task can still end; the robot then resumes to WAIT_FOR_GOAL.
    {"trigger": "fail", "source": [PAUSED, EMERGENCY_STOP], "dest": None,
     "conditions": "_holds_task", "before": "_finish_failed_suspended"},
    {"trigger": "drop_task", "source": [PAUSED, EMERGENCY_STOP], "dest": None,
     "conditions": "_holds_task", "before": "_finish_dropped_suspended"},
    # Operator pause (ours)
    {"trigger": "pause", "source": [WAIT_FOR_GOAL, TASK], "dest": PAUSED, "before": "_suspend_pause"},
    {"trigger": "pause", "source": EMERGENCY_STOP, "dest": None, "before": "_mark_paused"},
    *[{"trigger": "resume", "source": PAUSED, "dest": dest, "conditions": "_is_resume_target",
       "before": "_unmark_paused"} for dest in _WORKING],
    {"trigger": "resume", "source": EMERGENCY_STOP, "dest": None, "before": "_unmark_paused"},
    # Fleet emergency stop (ours)
    {"trigger": "emergency_stop", "source": [WAIT_FOR_GOAL, TASK, PAUSED], "dest": EMERGENCY_STOP,
     "before": "_suspend_estop"},
    {"trigger": "release", "source": EMERGENCY_STOP, "dest": PAUSED, "conditions": "_still_paused",
     "before": "_note_release"},
    *[{"trigger": "release", "source": EMERGENCY_STOP, "dest": dest,
       "conditions": "_is_resume_target", "unless": "_still_paused", "before": "_note_release"}
      for dest in _WORKING],
]


def _valid_triggers() -> dict[str, frozenset[str]]:
    """For each leaf (full name): the triggers with a transition from it or from its parent."""
    leaves = [WAIT_FOR_GOAL, *(_in_task(c["name"]) for c in STATES[1]["children"]), PAUSED,
              EMERGENCY_STOP]
    valid: dict[str, set[str]] = {leaf: set() for leaf in leaves}
    for t in TRANSITIONS:
        for source in t["source"] if isinstance(t["source"], list) else [t["source"]]:
            for leaf in leaves:
                if leaf == source or leaf.startswith(source + SEPARATOR):
                    valid[leaf].add(t["trigger"])
    return {leaf: frozenset(triggers) for leaf, triggers in valid.items()}


_VALID_TRIGGERS = _valid_triggers()


class TaskManagerPort(Protocol):
    """What the machine needs of the task manager (fsm.task_manager.TaskManager provides it)."""

    @property
    def emergency_stopped(self) -> bool: ...

    def next_task(self, robot: str) -> Task | None: ...
    def ongoing(self, robot: str) -> Task | None: ...
    def notify_started(self, task_id: int) -> object: ...
    def notify_arrived(self, task_id: int) -> object: ...
    def notify_executed(self, task_id: int) -> object: ...
    def notify_failed(self, task_id: int, reason: str) -> object: ...
    def is_paused(self, robot: str) -> bool: ...
    def subscribe(self, callback: Callable[[FleetEvent], None]) -> object: ...


@dataclass(frozen=True)
class StateChange:
    """One recorded state change.

    time_s: machine time (last tick) [s]
    source, dest: leaf state names
    trigger: the transitions event that caused it
    cause: the other robot and its priority for YIELD/PASS, the reason for fail, the task for
        start / complete / drop, or None
    """

    time_s: float
    source: str
    dest: str
    trigger: str
    cause: str | None = None


class _SlashState(NestedState):
    """Nested state whose path separator is "/": the paper's state names contain "_"."""

    separator = SEPARATOR


class _Machine(HierarchicalMachine):
    state_cls = _SlashState

    def _checked_assignment(self, model: Any, name: str, func: Any) -> None:
        # RobotStateMachine defines its public triggers itself (typed and documented); keep
        # them silently instead of logging a "skip binding" warning per trigger.
        if getattr(model, name, None) is None:
            setattr(model, name, func)


def _leaf(full_state: str) -> str:
    return full_state.rsplit(SEPARATOR, 1)[-1]


class RobotStateMachine:
    """The state machine of robot `name`, coupled to `manager` (see the module docstring)."""

    def __init__(self, name: str, manager: TaskManagerPort) -> None:
        self.name = name
        self.manager = manager
        self.full_state = WAIT_FOR_GOAL  # set by transitions (model_attribute)
        self.history: list[StateChange] = []
        self.state_since_s = 0.0
        self._now_s = 0.0
        self._task: Task | None = None
        self._giving_way_to: str | None = None
        self._giving_way_priority: int | None = None
        self._resume_to: str = WAIT_FOR_GOAL  # working state a pause / e-stop returns to
        self._paused = False  # paused by the operator (also while EMERGENCY_STOP)
        self._seen_paused = False  # manager flags as last acted upon
        self._seen_estopped = False
        self._exec_remaining_s = 0.0
        self._exec_deadline_s = 0.0
        self._source_state = WAIT_FOR_GOAL
        self._cause: str | None = None
        self._listeners: list[Callable[[StateChange], None]] = []
        self._firing = False
        self._machine = _Machine(
            model=self, states=STATES, transitions=TRANSITIONS, initial=WAIT_FOR_GOAL,
            model_attribute="full_state", auto_transitions=False, queued=True, send_event=True,
            ignore_invalid_triggers=True, prepare_event="_prepare_event",
            after_state_change="_publish", name=name)
        manager.subscribe(self._on_fleet_event)

    # ---- what the simulator reads --------------------------------------------------------
    @property
    def full_state(self) -> str:
        """The full (nested) state, e.g. "TASK/YIELD"; set by transitions (model_attribute)."""
        return self._full_state

    @full_state.setter
    def full_state(self, value: str) -> None:
        self._full_state = value
        self._leaf_state = RobotState(_leaf(value))  # the simulator asks for the leaf many times a step

    @property
    def state(self) -> RobotState:
        """The current leaf state by its paper name, e.g. "YIELD"."""
        return self._leaf_state

    @property
    def now_s(self) -> float:
        """The machine's time: the last `tick(now_s)` [s]."""
        return self._now_s

    @property
    def current_task(self) -> Task | None:
        """A copy of the ongoing task, kept while PAUSED / EMERGENCY_STOP; None when idle."""
        return None if self._task is None else self._task.copy()

    @property
    def current_task_id(self) -> int | None:
        """The ongoing task's id without copying the task (the simulator asks every step)."""
        return None if self._task is None else self._task.id

    @property
    def current_goal_id(self) -> str | None:
        """The ongoing task's station id; None when idle."""
        return None if self._task is None else self._task.goal_id

    @property
    def priority(self) -> int | None:
        """Priority of the ongoing task; None when idle."""
        return None if self._task is None else self._task.priority

    @property
    def giving_way_to(self) -> str | None:
        """The robot this one yields to / waits for (YIELD, PASS), else None."""
        return self._giving_way_to

    @property
    def giving_way_priority(self) -> int | None:
        """That robot's priority when the rule fired (None: it was idle)."""
        return self._giving_way_priority

    @property
    def resume_state(self) -> str | None:
        """While PAUSED / EMERGENCY_STOP: the leaf state that resume / release returns to."""
        return _leaf(self._resume_to) if self.state in (PAUSED, EMERGENCY_STOP) else None

    @property
    def execution_remaining_s(self) -> float | None:
        """In EXECUTING_GOAL: sim seconds left to wait at the station; else None."""
        if self.full_state != _EXEC:
            return None
        return max(0.0, self._exec_deadline_s - self._now_s)

    def time_in_state(self, now_s: float) -> float:
        """Seconds spent in the current state at time `now_s`."""
        return now_s - self.state_since_s

    def add_listener(self, callback: Callable[[StateChange], None]) -> None:
        """Call `callback(StateChange)` after every state change."""
        self._listeners.append(callback)

    def remove_listener(self, callback: Callable[[StateChange], None]) -> None:
        self._listeners.remove(callback)

    def graph(self) -> dict[str, list[dict[str, Any]]]:
        """The machine's structure as plain data for a live diagram.

        `states`: [{name, parent (or None), initial}] with leaf names; `transitions`:
        [{source, dest, trigger}] with leaf names (a source "TASK" means any TASK sub-state);
        internal transitions (no state change) are left out.
        """
        states: list[dict[str, Any]] = []

        def walk(defs: list[dict[str, Any]], parent: str | None, initial: str) -> None:
            for d in defs:
                states.append({"name": d["name"], "parent": parent, "initial": d["name"] == initial})
                if "children" in d:
                    walk(d["children"], d["name"], d["initial"])

        walk(STATES, None, WAIT_FOR_GOAL)
        seen: set[tuple[str, str, str]] = set()
        transitions: list[dict[str, Any]] = []
        for t in TRANSITIONS:
            if t["dest"] is None:
                continue
            sources = t["source"] if isinstance(t["source"], list) else [t["source"]]
            for source in sources:
                key = (_leaf(source), _leaf(t["dest"]), t["trigger"])
                if key not in seen:
                    seen.add(key)
                    transitions.append({"source": key[0], "dest": key[1], "trigger": key[2]})
        return {"states": states, "transitions": transitions}

    # ---- time ----------------------------------------------------------------------------
    def tick(self, now_s: float) -> None:
        """Advance the machine to sim time `now_s` [s]: follow the manager's pause / e-stop
        flags, start a pending task when idle, finish EXECUTING_GOAL once waitTime has passed."""
        if now_s < self._now_s:
            raise ValueError(f"{self.name}: time went backwards ({now_s} < {self._now_s})")
        self._now_s = now_s
        self._sync_estop()
        self._sync_pause()
        if self.full_state == WAIT_FOR_GOAL:
            if self.manager.next_task(self.name) is not None:  # cheap check before the machine
                self._fire("start_next")
        elif self.full_state == _EXEC and now_s >= self._exec_deadline_s:
            self._fire("complete")

    # ---- triggers ------------------------------------------------------------------------
    def start_next(self) -> None:
        """If idle and the manager has a next task: notify_started, go to NAVIGATE_TO_GOAL."""
        self._fire("start_next")

    def arrived(self) -> None:
        """NAVIGATE_TO_GOAL -> EXECUTING_GOAL at the task's station (notify_arrived)."""
        self._fire("arrived")

    def yield_to(self, other: str, other_priority: int | None) -> None:
        """Rule 1: NAVIGATE_TO_GOAL -> YIELD, giving way to robot `other`."""
        self._fire("yield_to", other, other_priority)

    def pass_for(self, other: str, other_priority: int | None) -> None:
        """Rule 2: NAVIGATE_TO_GOAL -> PASS, stopping for robot `other`."""
        self._fire("pass_for", other, other_priority)

    def clear(self) -> None:
        """YIELD / PASS -> NAVIGATE_TO_GOAL: the robot given way to has passed."""
        self._fire("clear")

    def fail(self, reason: str) -> None:
        """Give up the ongoing task (notify_failed with `reason`), then the next task or idle."""
        self._fire("fail", reason)

    def pause(self) -> None:
        """Operator pause: -> PAUSED, remembering the current state."""
        self._fire("pause")

    def resume(self) -> None:
        """PAUSED -> the state the pause interrupted."""
        self._fire("resume")

    def emergency_stop(self) -> None:
        """Fleet emergency stop: -> EMERGENCY_STOP, remembering the current state."""
        self._fire("emergency_stop")

    def release(self) -> None:
        """EMERGENCY_STOP -> PAUSED if paused meanwhile, else the state it interrupted."""
        self._fire("release")

    def _fire(self, trigger: str, *args: Any) -> None:
        # queued=True: inside a callback this only enqueues, so there is no useful result.
        if self._firing:  # nested: the state may change before it runs; let transitions decide
            self._machine.trigger_event(self, trigger, *args)
            return
        if trigger not in _VALID_TRIGGERS[self.full_state]:
            # transitions would log a warning for every ignored trigger; the simulator may fire
            # clear() / arrived() a step late, which is normal.
            _LOGGER.debug("%s: %s ignored in %s", self.name, trigger, self.state)
            return
        self._firing = True
        try:
            self._machine.trigger_event(self, trigger, *args)
        finally:
            self._firing = False

    # ---- manager events ------------------------------------------------------------------
    def _on_fleet_event(self, event: FleetEvent) -> None:
        if event.kind in ("emergency_stop", "emergency_released"):
            self._sync_estop()
            return
        if event.robot != self.name:
            return
        if event.kind in ("robot_paused", "robot_resumed"):
            self._sync_pause()
            return
        mine = (self._task is not None and event.task is not None
                and event.task.id == self._task.id)
        if event.kind in ("preempted", "cancelled") and mine:
            self._fire("drop_task", event.kind, event.detail)
        elif mine:  # started / arrived / reprioritised: keep the copy fresh
            live = self.manager.ongoing(self.name)
            if live is not None and self._task is not None and live.id == self._task.id:
                self._task = live
        if event.kind in ("assigned", "restored", "preempted", "cancelled"):
            self._fire("start_next")  # ignored unless idle

    def _sync_estop(self) -> None:
        stopped = bool(self.manager.emergency_stopped)
        if stopped != self._seen_estopped:
            self._seen_estopped = stopped
            self._fire("emergency_stop" if stopped else "release")

    def _sync_pause(self) -> None:
        paused = bool(self.manager.is_paused(self.name))
        if paused != self._seen_paused:
            self._seen_paused = paused
            self._fire("pause" if paused else "resume")

    # ---- transitions callbacks (send_event=True: each gets the EventData) ----------------
    def _prepare_event(self, event: EventData) -> None:
        self._source_state = self.full_state
        self._cause = None

    def _publish(self, event: EventData) -> None:
        if event.transition is None or event.transition.dest is None:
            return  # internal transition: no state change
        change = StateChange(self._now_s, _leaf(self._source_state), self.state,
                             event.event.name, self._cause)
        self.state_since_s = self._now_s
        self.history.append(change)
        _LOGGER.debug("%s: %s -> %s (%s) %s", self.name, change.source, change.dest,
                      change.trigger, change.cause or "")
        for listener in list(self._listeners):
            listener(change)

    def _has_next(self, event: EventData) -> bool:
        return self.manager.next_task(self.name) is not None

    def _holds_task(self, event: EventData) -> bool:
        return self._task is not None

    def _is_resume_target(self, event: EventData) -> bool:
        return event.transition is not None and event.transition.dest == self._resume_to

    def _still_paused(self, event: EventData) -> bool:
        return self._paused

    def _begin_next_task(self, event: EventData) -> None:
        task = self.manager.next_task(self.name)
        if task is None:  # guarded by _has_next
            raise RuntimeError(f"{self.name}: no next task to start")
        self.manager.notify_started(task.id)
        self._task = self.manager.ongoing(self.name) or task
        started = f"task {task.id}"
        self._cause = f"{self._cause}; {started}" if self._cause else started

    def _release_task(self) -> Task | None:
        task, self._task = self._task, None
        self._giving_way_to = None
        self._giving_way_priority = None
        self._exec_remaining_s = 0.0
        return task

    def _finish_executed(self, event: EventData) -> None:
        task = self._release_task()
        if task is not None:
            self.manager.notify_executed(task.id)
            self._cause = f"task {task.id} completed"

    def _finish_failed(self, event: EventData) -> None:
        args = tuple(event.args)
        reason = str(args[0]) if args else "failed"
        task = self._release_task()
        if task is not None:
            self.manager.notify_failed(task.id, reason)
        self._cause = reason

    def _finish_dropped(self, event: EventData) -> None:
        args = tuple(event.args)
        kind = args[0] if args else "dropped"
        detail = args[1] if len(args) > 1 else None
        task = self._release_task()
        tid = task.id if task is not None else "?"
        self._cause = f"task {tid} {kind}" + (f" ({detail})" if detail else "")

    def _finish_failed_suspended(self, event: EventData) -> None:
        self._finish_failed(event)
        self._resume_to = WAIT_FOR_GOAL

    def _finish_dropped_suspended(self, event: EventData) -> None:
        self._finish_dropped(event)
        self._resume_to = WAIT_FOR_GOAL
        _LOGGER.info("%s: %s while %s", self.name, self._cause, self.state)

    def _on_arrived(self, event: EventData) -> None:
        assert self._task is not None
        self.manager.notify_arrived(self._task.id)
        self._exec_remaining_s = float(self._task.wait_time or 0.0)
        self._cause = f"task {self._task.id} at {self._task.goal_id}"

    def _on_enter_executing(self, event: EventData) -> None:
        self._exec_deadline_s = self._now_s + self._exec_remaining_s
        if self._exec_remaining_s <= 0.0:
            self._fire("complete")  # queued: runs right after this transition

    def _on_exit_executing(self, event: EventData) -> None:
        self._exec_remaining_s = max(0.0, self._exec_deadline_s - self._now_s)

    def _on_enter_wait_for_goal(self, event: EventData) -> None:
        self._fire("start_next")  # queued; back from a pause with a task waiting

    def _set_giving_way(self, event: EventData) -> None:
        args = tuple(event.args)
        other, other_priority = args[0], args[1] if len(args) > 1 else None
        self._giving_way_to = str(other)
        self._giving_way_priority = other_priority
        self._cause = f"{other} (priority {other_priority})"

    def _clear_giving_way(self, event: EventData) -> None:
        self._cause = f"{self._giving_way_to} passed"
        self._giving_way_to = None
        self._giving_way_priority = None

    def _suspend_pause(self, event: EventData) -> None:
        self._resume_to = self.full_state
        self._paused = True
        self._cause = "operator pause"

    def _mark_paused(self, event: EventData) -> None:
        self._paused = True

    def _unmark_paused(self, event: EventData) -> None:
        self._paused = False
        self._cause = "operator resume"

    def _suspend_estop(self, event: EventData) -> None:
        if self.full_state != PAUSED:  # from PAUSED: keep what the pause interrupted
            self._resume_to = self.full_state
        self._cause = "emergency stop"

    def _note_release(self, event: EventData) -> None:
        self._cause = "emergency stop released"
