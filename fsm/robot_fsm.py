"""One robot's behaviour: the hierarchical state machine of Safin et al. 2021, Sect. 4.1 / Table 2.

```
WAIT_FOR_GOAL --start_next--> TASK/NAVIGATE_TO_GOAL --arrived--> TASK/EXECUTING_GOAL
      ^                          |  ^        |  ^                      |
      |                  yield_to|  |clear   |  |clear                 | complete (after waitTime)
      |                          v  |        v  |                      v
      |                       TASK/YIELD   TASK/PASS        next task: NAVIGATE_TO_GOAL
      +------------- complete / fail / drop_task (no next task) -------+
PAUSED, EMERGENCY_STOP: entered from any of the above, left to exactly the state they came from.
TASK --return_item--> TASK/NAVIGATE_TO_GOAL (to the origin of a loaded secure task, fsm.custody)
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

Chain of custody (`fsm.custody`): at the station of a secure task the robot waits in
EXECUTING_GOAL "awaiting recipient" (`custody_status`) until the manager records the right PIN
(then its wait_time runs), or until `custody_timeout_s` has passed, when it tells the manager
(`notify_return`). A task the manager sends back ("returning": the timeout, three wrong PINs, a
cancel once loaded) makes the robot drive to the task's origin (`current_goal_id`); arriving
there it reports `notify_returned`; it stays there (`holds_returned_item`, the drawer still
locked; the simulator does not send it home) until its next task.

The machine is built with `transitions.extensions.HierarchicalMachine` from the plain data
`STATES` and `TRANSITIONS` of `fsm.robot_states`, `queued=True` (a trigger fired inside a
callback runs after the current transition), nested names joined with "/" (state names contain
"_"), one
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

import logging
from collections.abc import Callable
from typing import Any, Protocol

from transitions.core import EventData
from transitions.extensions import HierarchicalMachine
from transitions.extensions.nesting import NestedState

from fsm.custody import DEFAULT_CUSTODY_TIMEOUT_S, is_returning
from fsm.fleet_events import FleetEvent, FleetEventKind
from fsm.robot_states import (
    EMERGENCY_STOP,
    EXECUTING_GOAL,
    NAVIGATE_TO_GOAL,
    PAUSED,
    SEPARATOR,
    STATES,
    TASK,
    TRANSITIONS,
    VALID_TRIGGERS,
    WAIT_FOR_GOAL,
    RobotState,
    in_task,
    leaf_of,
    state_graph,
)
from fsm.state_change import StateChange
from fsm.task import Task

__all__ = ["RobotStateMachine", "TaskManagerPort"]

_LOGGER = logging.getLogger(__name__)

_EXEC = in_task(EXECUTING_GOAL)
_NAV_FULL = in_task(NAVIGATE_TO_GOAL)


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
    def notify_return(self, task_id: int, reason: str) -> object: ...
    def notify_returned(self, task_id: int) -> object: ...
    def is_paused(self, robot: str) -> bool: ...
    def subscribe(self, callback: Callable[[FleetEvent], None]) -> object: ...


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


class RobotStateMachine:
    """The state machine of robot `name`, coupled to `manager` (see the module docstring)."""

    def __init__(self, name: str, manager: TaskManagerPort,
                 custody_timeout_s: float = DEFAULT_CUSTODY_TIMEOUT_S) -> None:
        self.name = name
        self.manager = manager
        self.custody_timeout_s = custody_timeout_s
        self._awaiting_since_s: float | None = None  # at the station of a secure task, no PIN yet
        self._returned: Task | None = None  # the returned task whose item it holds (until its next task)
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
        self._leaf_state = RobotState(leaf_of(value))  # the simulator asks for the leaf many times a step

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
        """Where the ongoing task takes the robot: its station, or for a secure task going back,
        its origin; None when idle."""
        if self._task is None:
            return None
        return self._task.origin if is_returning(self._task) and self._task.origin else self._task.goal_id

    @property
    def awaiting_recipient(self) -> bool:
        """At the station of its secure task, waiting for the recipient's PIN."""
        return self._awaiting_since_s is not None

    @property
    def holds_returned_item(self) -> bool:
        """Back at the origin of a returned task, drawer locked: it stays there until its next task."""
        return self._returned is not None

    @property
    def custody_status(self) -> str | None:
        """What the robot's secure task waits for or does, for the operator; None: nothing."""
        task = self._task
        if task is None and self._returned is not None:
            return f"task {self._returned.id} returned to {self._returned.origin}, drawer locked"
        if task is None or not task.secure:
            return None
        if self._awaiting_since_s is not None:
            left_s = max(0.0, self._awaiting_since_s + self.custody_timeout_s - self._now_s)
            return f"awaiting recipient (task {task.id}, {left_s:.0f} s left)"
        if is_returning(task):
            return f"taking task {task.id} back, drawer locked ({task.reason})"
        return None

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
        return leaf_of(self._resume_to) if self.state in (PAUSED, EMERGENCY_STOP) else None

    @property
    def execution_remaining_s(self) -> float | None:
        """In EXECUTING_GOAL: sim seconds left to wait at the station; else None."""
        if self.full_state != _EXEC or self._awaiting_since_s is not None:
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
        """The machine's structure as plain data for a live diagram (`fsm.robot_states.state_graph`)."""
        return state_graph()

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
        elif self.full_state == _EXEC and self._awaiting_since_s is not None:
            if now_s >= self._awaiting_since_s + self.custody_timeout_s and self._task is not None:
                self.manager.notify_return(self._task.id, f"no recipient within {self.custody_timeout_s:g} s")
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
        if trigger not in VALID_TRIGGERS[self.full_state]:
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
        elif event.kind == FleetEventKind.CUSTODY_AUTHENTICATED and mine:
            self._authenticated()
        elif event.kind == FleetEventKind.RETURNING and mine:
            self._awaiting_since_s = None
            self._task = self.manager.ongoing(self.name) or self._task
            self._fire("return_item", event.detail)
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
        change = StateChange(self._now_s, leaf_of(self._source_state), self.state,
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
        self._returned = None  # the next task: whoever unloads the returned item has done so
        self._task = self.manager.ongoing(self.name) or task
        started = f"task {task.id}"
        self._cause = f"{self._cause}; {started}" if self._cause else started

    def _authenticated(self) -> None:
        """The recipient entered the right PIN: the wait at the station starts now."""
        self._awaiting_since_s = None
        if self.full_state == _EXEC:
            self._exec_deadline_s = self._now_s + self._exec_remaining_s

    def _release_task(self) -> Task | None:
        self._awaiting_since_s = None
        task, self._task = self._task, None
        self._giving_way_to = None
        self._giving_way_priority = None
        self._exec_remaining_s = 0.0
        return task

    def _finish_executed(self, event: EventData) -> None:
        task = self._release_task()
        if task is not None and is_returning(task):
            self.manager.notify_returned(task.id)
            self._returned = task
            self._cause = f"task {task.id} returned to {task.origin}, drawer locked"
        elif task is not None:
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
        if is_returning(self._task):  # back at the origin: hand the task back at once
            self._exec_remaining_s = 0.0
            self._cause = f"task {self._task.id} back at {self._task.origin}"
            return
        self.manager.notify_arrived(self._task.id)
        self._exec_remaining_s = float(self._task.wait_time or 0.0)
        self._cause = f"task {self._task.id} at {self._task.goal_id}"
        if self._task.secure:
            self._awaiting_since_s = self._now_s
            self._cause += ", awaiting recipient"

    def _on_enter_executing(self, event: EventData) -> None:
        if self._awaiting_since_s is not None:
            return  # no wait until the recipient has entered the PIN
        self._exec_deadline_s = self._now_s + self._exec_remaining_s
        if self._exec_remaining_s <= 0.0:
            self._fire("complete")  # queued: runs right after this transition

    def _on_exit_executing(self, event: EventData) -> None:
        if self._awaiting_since_s is None:
            self._exec_remaining_s = max(0.0, self._exec_deadline_s - self._now_s)

    def _start_return(self, event: EventData) -> None:
        self._awaiting_since_s = None
        self._giving_way_to = None
        self._giving_way_priority = None
        task = self._task
        self._cause = f"task {task.id} {task.reason}" if task is not None else "returning"

    def _start_return_suspended(self, event: EventData) -> None:
        self._start_return(event)
        if self._resume_to.startswith(TASK + SEPARATOR):
            self._resume_to = _NAV_FULL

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
