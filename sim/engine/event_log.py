"""The events stage: turns state-machine changes, fleet events and contacts into typed events,
keeps the run's full log, and tracks which tasks changed since the last drain."""

from __future__ import annotations

import logging
from collections.abc import Callable

from fsm.custody import AUDIT_PREFIX
from fsm.fleet_events import CUSTODY_EVENT_KINDS, FleetEvent, FleetEventKind
from fsm.state_change import StateChange
from fsm.task import Task
from sim.contract.events import (
    CollisionEvent,
    CustodyEvent,
    EngineEvent,
    FleetChangeEvent,
    ScheduleEvent,
    StateEvent,
    TaskEvent,
)
from sim.contract.snapshot import Changes
from sim.physics.physics_world import Contact

log = logging.getLogger(__name__)

# The fleet events that become `task` records in events.jsonl.
_TASK_RECORD_KINDS = frozenset({
    FleetEventKind.ASSIGNED, FleetEventKind.STARTED, FleetEventKind.COMPLETED, FleetEventKind.CANCELLED,
    FleetEventKind.FAILED, FleetEventKind.PREEMPTED, FleetEventKind.RESTORED, FleetEventKind.ARRIVED,
    FleetEventKind.REPRIORITISED, FleetEventKind.REASSIGNED, FleetEventKind.PROMOTED,
    FleetEventKind.RETURNING, FleetEventKind.RETURNED})


class EventLog:
    """Collects events in the order they happen; `drain()` hands out what is new exactly once."""

    def __init__(self, clock: Callable[[], float], task_lookup: Callable[[int], Task]) -> None:
        self._clock = clock
        self._task = task_lookup
        self.events: list[EngineEvent] = []  # everything, for events.jsonl
        self._pending: list[EngineEvent] = []
        self._changed_task_ids: set[int] = set()
        self.open_task_ids: set[int] = set()  # tasks not yet completed, cancelled or failed
        self.emergency_stop = False
        self.on_state_entry: Callable[[str, str], None] | None = None  # (robot, state), for the metrics

    def emit(self, event: EngineEvent) -> None:
        self.events.append(event)
        self._pending.append(event)

    def track_tasks(self, tasks: list[Task]) -> None:
        """Tasks known at start (restored from a store): shown once, open ones awaited."""
        for task in tasks:
            self._changed_task_ids.add(task.id)
            if not task.status.is_final:
                self.open_task_ids.add(task.id)

    def drain(self) -> Changes:
        """The task updates and events since the previous drain (each handed out once)."""
        updates = tuple(self._task(i) for i in sorted(self._changed_task_ids))
        events = tuple(self._pending)
        self._changed_task_ids.clear()
        self._pending = []
        return Changes(updates, events)

    # ---- listeners ---------------------------------------------------------------------------
    def state_changed(self, robot: str, change: StateChange, giving_way_to: str | None) -> None:
        if self.on_state_entry is not None:
            self.on_state_entry(robot, change.dest)
        other = giving_way_to if change.dest in ("YIELD", "PASS") else None
        self.emit(StateEvent(self._clock(), robot, change.source, change.dest, other, change.trigger))

    def fleet_event(self, event: FleetEvent) -> None:
        if event.kind == FleetEventKind.EMERGENCY_STOP:
            self.emergency_stop = True
        elif event.kind == FleetEventKind.EMERGENCY_RELEASED:
            self.emergency_stop = False
        if event.schedule is not None:  # a schedule added, paused, resumed, deleted, or a run skipped
            self.emit(ScheduleEvent(self._clock(), event.schedule.id, event.kind, event.detail))
            return
        if event.task is None:  # robot paused/resumed, out of/back in service, e-stop/release
            self.emit(FleetChangeEvent(self._clock(), event.robot, event.kind))
            return
        self._changed_task_ids.add(event.task.id)
        if event.task.status.is_final:
            self.open_task_ids.discard(event.task.id)
        else:
            self.open_task_ids.add(event.task.id)
        if event.kind in CUSTODY_EVENT_KINDS:
            self.emit(CustodyEvent(self._clock(), event.task.robot_name, event.task.id,
                                   event.kind.removeprefix(AUDIT_PREFIX), event.station, event.who))
        elif event.kind in _TASK_RECORD_KINDS:
            self.emit(TaskEvent(self._clock(), event.task.robot_name, event.task.id, event.task.status.value,
                                event.kind, event.detail))

    def contact(self, contact: Contact) -> None:
        """A new contact episode from the physics: between two robots, or a robot and a wall."""
        if contact.kind == "robot" and contact.b is not None:
            self.emit(CollisionEvent(self._clock(), (contact.a, contact.b)))
        else:
            self.emit(CollisionEvent(self._clock(), (contact.a,), wall=True))
