"""The one place that reads engine events (`Snapshot.events`, typed frozen dataclasses of
`sim.contract.events`) and turns each into what the operator sees: a notification, an alert, a
timeline transition, or a note for the Reason column.

Every entry carries the event's own sim time (`t_s`), never the time of the snapshot that brought
it. When the contract grows an event kind, only this module changes.
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from typing import assert_never

from console.notifications import NoticeKind
from console.task_table_model import format_time_s
from fsm.custody import CustodyAction
from fsm.fleet_events import FleetEventKind as K
from fsm.robot_states import RobotState
from fsm.task import Task
from sim.contract.events import (
    CollisionEvent,
    CustodyEvent,
    DeadlockEvent,
    EngineEvent,
    FleetChangeEvent,
    LateWarningEvent,
    MakeWayEvent,
    RejectedEvent,
    ScheduleEvent,
    StateEvent,
    TaskEvent,
    YieldBlockedEvent,
)
from sim.contract.snapshot import Snapshot

log = logging.getLogger(__name__)

TaskLookup = Callable[[int], Task | None]


@dataclass(frozen=True)
class Notice:
    """One line of the Notifications log."""

    time_s: float  # sim time of the event [s]
    kind: NoticeKind  # its colour class
    text: str
    robot: str | None = None
    task_id: int | None = None


@dataclass(frozen=True)
class Alert:
    """Something the operator must acknowledge (see console.alerts)."""

    time_s: float  # sim time of the event [s]
    robot: str | None
    task_id: int | None
    reason: str
    key: str  # identifies the problem, so the same one is not raised twice


@dataclass(frozen=True)
class StateChange:
    """A robot entered `state` at `time_s` (for its timeline)."""

    robot: str
    time_s: float
    state: RobotState


@dataclass
class FeedBatch:
    """What one batch of events means for the console."""

    notices: list[Notice] = field(default_factory=list)
    alerts: list[Alert] = field(default_factory=list)
    states: list[StateChange] = field(default_factory=list)
    reasons: dict[int, str] = field(default_factory=dict)  # task id -> why it was preempted/failed/...
    emergency_stop: bool | None = None  # the last stop/release in the batch, None: neither


_SCHEDULE_VERBS = {K.SCHEDULE_ADDED: "added", K.SCHEDULE_PAUSED: "paused", K.SCHEDULE_RESUMED: "resumed",
                   K.SCHEDULE_DELETED: "deleted"}


def schedule_notice(event: ScheduleEvent) -> Notice:
    """"Schedule 2 added: every 120 s from 0 s, any -> ward_a, ...", "Schedule 2 paused" (a
    skipped run is a warning, with its reason)."""
    if event.change == K.SCHEDULE_SKIPPED:
        detail = event.detail or f"schedule {event.schedule_id}: a run was skipped"
        return Notice(event.t_s, NoticeKind.WARNING, detail[:1].upper() + detail[1:])
    verb = _SCHEDULE_VERBS.get(K(event.change), event.change)
    prefix = f"schedule {event.schedule_id}: "
    what = event.detail[len(prefix):] if event.detail and event.detail.startswith(prefix) else ""
    text = f"Schedule {event.schedule_id} {verb}"
    return Notice(event.t_s, NoticeKind.INFO, f"{text}: {what}" if what and verb == "added" else text)


def out_of_service_robots(snapshot: Snapshot) -> frozenset[str]:
    """The robots a snapshot says are out of service (`extra["out_of_service"]`)."""
    return frozenset(snapshot.extra.get("out_of_service", ()))


class EventFeed:
    """Reads engine events in order (stateless today; a class so that a kind that needs memory
    across batches has a place to keep it)."""

    def read(self, events: Iterable[EngineEvent], tasks: TaskLookup, now_s: float) -> FeedBatch:
        """Turn `events` into a `FeedBatch`; `tasks(id)` gives the latest record of a task;
        `now_s` is the snapshot's time (for what has no time of its own)."""
        batch = FeedBatch()
        for event in events:
            if isinstance(event, StateEvent):
                self._state(event, batch)
            elif isinstance(event, TaskEvent):
                self._task(event, tasks, batch)
            elif isinstance(event, FleetChangeEvent):
                self._fleet(event, batch)
            elif isinstance(event, CollisionEvent):
                who = " and ".join(event.robots) or "a robot"
                what = f"{who} touched a wall" if event.wall else f"collision between {who}"
                batch.notices.append(Notice(event.t_s, NoticeKind.FAILED, what.capitalize()))
            elif isinstance(event, MakeWayEvent):
                batch.notices.append(Notice(event.t_s, NoticeKind.INFO,
                                            f"{event.robot} moves out of {event.other}'s way", event.robot))
            elif isinstance(event, YieldBlockedEvent):
                batch.notices.append(Notice(event.t_s, NoticeKind.WARNING,
                                            f"{event.robot} cannot step aside for {event.other}", event.robot))
            elif isinstance(event, DeadlockEvent):
                self._deadlock(event, batch)
            elif isinstance(event, RejectedEvent):
                batch.notices.append(Notice(event.t_s, NoticeKind.FAILED,
                                            f"Task for {event.robot} to {event.goal} rejected: {event.reason}",
                                            None if event.robot == "any" else event.robot))
            elif isinstance(event, ScheduleEvent):
                batch.notices.append(schedule_notice(event))
            elif isinstance(event, LateWarningEvent):
                self._late(event, tasks, batch)
            elif isinstance(event, CustodyEvent):
                self._custody(event, batch)
            else:  # a kind added to the contract: mypy says so here
                assert_never(event)
        return batch

    # --- per kind ------------------------------------------------------------------------------
    def _state(self, event: StateEvent, batch: FeedBatch) -> None:
        batch.states.append(StateChange(event.robot, event.t_s, RobotState(event.dest)))

    def _deadlock(self, event: DeadlockEvent, batch: FeedBatch) -> None:
        robots, by, how = ", ".join(event.robots), event.resolved_by, event.resolution or "backs out"
        batch.alerts.append(Alert(event.t_s, by, None, f"deadlock resolved: {robots} waited for each other; "
                                                       f"{by} {how}", key=f"deadlock:{by}:{event.t_s:.3f}"))
        batch.notices.append(Notice(event.t_s, NoticeKind.WARNING, f"Deadlock between {robots}: {by} {how}", by))

    def _late(self, event: LateWarningEvent, tasks: TaskLookup, batch: FeedBatch) -> None:
        task = tasks(event.task_id)
        where = f"{event.robot} → {task.goal_id}" if task is not None else event.robot
        when = f"ETA {format_time_s(event.eta_s)}, due {format_time_s(event.deadline_s)}"
        batch.alerts.append(Alert(event.t_s, event.robot, event.task_id, f"task {event.task_id} will be late: {when}",
                                  key=f"late:{event.task_id}"))
        batch.notices.append(Notice(event.t_s, NoticeKind.WARNING,
                                    f"Task {event.task_id} ({where}) will be late: {when}", event.robot, event.task_id))

    def _task(self, event: TaskEvent, tasks: TaskLookup, batch: FeedBatch) -> None:
        task_id, t = event.task_id, event.t_s
        task = tasks(task_id)
        kind, detail = event.change, event.detail
        robot = event.robot or (task.robot_name if task else None)
        where = f"{robot} → {task.goal_id}" if task is not None else str(robot)
        at = format_time_s(t)
        text: str | None
        colour = NoticeKind.INFO
        if kind == K.ASSIGNED:
            prio = f", priority {task.priority}" if task is not None else ""
            text = f"Task {task_id} assigned: {where}{prio}"
            if detail:
                text += f" ({detail})"
        elif kind == K.STARTED:
            text = f"Task {task_id} started: {where}"
        elif kind == K.ARRIVED:
            text = f"Task {task_id}: {robot} arrived at {task.goal_id if task else 'its station'}"
        elif kind == K.COMPLETED:
            colour, text = NoticeKind.COMPLETED, f"Task {task_id} completed: {where}"
        elif kind == K.FAILED:
            reason = detail or (task.reason if task else None) or "no reason given"
            colour, text = NoticeKind.FAILED, f"Task {task_id} FAILED ({where}): {reason}"
            batch.reasons[task_id] = reason
            batch.alerts.append(Alert(t, robot, task_id, f"task failed: {reason}", key=f"failed:{task_id}"))
        elif kind == K.CANCELLED:
            reason = detail or (task.reason if task else None) or "cancelled"
            colour, text = NoticeKind.CANCELLED, f"Task {task_id} cancelled ({where}): {reason}"
            batch.reasons[task_id] = reason
        elif kind == K.PREEMPTED:
            cause = detail or "preempted"
            colour, text = NoticeKind.WARNING, f"Task {task_id} back to pending ({where}): {cause}"
            batch.reasons[task_id] = f"{cause} at {at}"
        elif kind == K.REPRIORITISED:
            text = f"Task {task_id} priority {detail or 'changed'} ({where})"
        elif kind == K.RESTORED:
            colour, text = NoticeKind.WARNING, f"Task {task_id} pending again after a restart ({where})"
            batch.reasons[task_id] = detail or "was ongoing when the console stopped"
        elif kind == K.PROMOTED:
            note = f"promoted: {detail or 'waited too long'}"
            colour, text = NoticeKind.WARNING, f"Task {task_id} {note}; it now goes ahead ({where})"
            batch.reasons[task_id] = note
        elif kind == K.RETURNING:
            reason = detail or "returning"
            colour, text = NoticeKind.WARNING, f"Task {task_id} goes back ({robot}): {reason}"
            batch.reasons[task_id] = reason
            batch.alerts.append(Alert(t, robot, task_id, f"secure task {reason}", key=f"returning:{task_id}"))
        elif kind == K.RETURNED:
            colour, text = NoticeKind.CANCELLED, f"Task {task_id} returned ({robot}): drawer locked"
        elif kind == K.REASSIGNED:
            colour, text = NoticeKind.WARNING, f"Task {task_id} moved to {robot}" + (f": {detail}" if detail else "")
        else:
            text = None
        if text is not None:
            batch.notices.append(Notice(t, colour, text, robot, task_id))

    def _custody(self, event: CustodyEvent, batch: FeedBatch) -> None:
        task_id, robot, station, who = event.task_id, event.robot, event.station, event.who
        texts = {
            CustodyAction.LOADED: (NoticeKind.INFO, f"Task {task_id}: loaded into {robot}'s drawer at {station}"),
            CustodyAction.AWAITING_RECIPIENT: (NoticeKind.INFO, f"Task {task_id}: {robot} awaiting recipient "
                                                                f"at {station}"),
            CustodyAction.PIN_REJECTED: (NoticeKind.WARNING, f"Task {task_id}: wrong PIN entered at {robot} "
                                                             f"({station}) by {who}"),
            CustodyAction.AUTHENTICATED: (NoticeKind.INFO, f"Task {task_id}: {who} authenticated at {robot}"),
            CustodyAction.DELIVERED: (NoticeKind.COMPLETED, f"Task {task_id}: delivered to {who} at {station}"),
            CustodyAction.RETURNED: (NoticeKind.WARNING, f"Task {task_id}: back at {station}, drawer locked"),
        }
        colour, text = texts.get(CustodyAction(event.action), (NoticeKind.INFO, f"Task {task_id}: {event.action}"))
        batch.notices.append(Notice(event.t_s, colour, text, robot, task_id))

    def _fleet(self, event: FleetChangeEvent, batch: FeedBatch) -> None:
        kind, robot, t = event.change, event.robot, event.t_s
        if kind == K.EMERGENCY_STOP:
            batch.emergency_stop = True
            batch.notices.append(Notice(t, NoticeKind.ESTOP, "EMERGENCY STOP engaged: every robot halted, "
                                                    "no task starts until it is released"))
        elif kind == K.EMERGENCY_RELEASED:
            batch.emergency_stop = False
            batch.notices.append(Notice(t, NoticeKind.ESTOP, "Emergency stop released: robots carry on"))
        elif kind == K.ROBOT_PAUSED:
            batch.notices.append(Notice(t, NoticeKind.WARNING, f"{robot} paused by the operator", robot))
        elif kind == K.ROBOT_RESUMED:
            batch.notices.append(Notice(t, NoticeKind.INFO, f"{robot} resumed", robot))
        elif kind == K.OUT_OF_SERVICE:
            batch.notices.append(Notice(t, NoticeKind.WARNING, f"{robot} out of service: it takes no new tasks", robot))
        elif kind == K.BACK_IN_SERVICE:
            batch.notices.append(Notice(t, NoticeKind.INFO, f"{robot} back in service", robot))
        else:
            log.debug("fleet event not shown: %r", event)
