"""`TaskChange`: one transaction the task manager is planning (task versions to write, audit
events, in-memory steps), and `copy_fields`, which applies a planned version to the live task."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any

from fsm.custody import CustodyAction
from fsm.fleet_events import FleetEvent
from fsm.schedules import Schedule
from fsm.task import Task
from fsm.task_store import AuditEntry

__all__ = ["TaskChange", "copy_fields"]


class TaskChange:
    """One transaction being planned: task versions to write, events, and in-memory steps."""

    def __init__(self, time_s: float, operator: str | None, role: str | None = None) -> None:
        self.time_s = time_s
        self.operator = operator
        self.role = role  # the operator's role, written with each audit row the operator caused
        self.inserts: dict[int, tuple[Task, int | None]] = {}
        self.updates: dict[int, tuple[Task, int | None]] = {}
        self.events: list[FleetEvent] = []
        self.operators: list[str | None] = []
        self.apply: list[Callable[[], object]] = []  # run in order; what each returns is ignored
        self.state: dict[str, Any] | None = None
        self.schedules: dict[int, Schedule | None] = {}  # schedule id -> its new version; None: deleted

    def event(self, kind: str, robot: str | None, task: Task | None, detail: str | None = None,
              *, operator: str | bool | None = True) -> None:
        self.events.append(FleetEvent(kind, self.time_s, robot, task.copy() if task else None,
                                      detail))
        self.operators.append(self.operator if operator is True else operator or None)

    def schedule_event(self, kind: str, schedule: Schedule, detail: str | None = None) -> None:
        """An event about `schedule` (added, paused, resumed, deleted, a run skipped)."""
        self.events.append(FleetEvent(kind, self.time_s, schedule.robot, None, detail, schedule=schedule))
        self.operators.append(self.operator)

    def custody(self, action: CustodyAction, task: Task, station: str | None, who: str | None,
                detail: str | None = None) -> None:
        """A custody record: audit action "custody.<action>", `who` as its operator, the station
        (and `detail`) in its detail; observers get `station` and `who` on the event."""
        text = f"station {station}" + (f": {detail}" if detail else "")
        self.events.append(FleetEvent(action.audit, self.time_s, task.robot_name, task.copy(), text,
                                      station=station, who=who))
        self.operators.append(who)

    def audit(self) -> list[AuditEntry]:
        return [AuditEntry(e.kind, e.time_s, e.task.id if e.task else None, e.robot, op, e.detail,
                           self.role if op is not None and op == self.operator else None)
                for e, op in zip(self.events, self.operators, strict=True)]


def copy_fields(source: Task, target: Task) -> None:
    """Make `target` (the live task) equal to `source` (its committed version), field by field."""
    for field in dataclasses.fields(Task):
        setattr(target, field.name, getattr(source, field.name))
