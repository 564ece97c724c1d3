"""What happened during a run, as typed, frozen events, and their one serialisation to events.jsonl.

Each event carries its own sim time `t_s`. `to_record()` gives the events.jsonl record (the keys
`t`, `event`, `robot`, ... that tools and the console read); nothing else writes those records.
"""

from __future__ import annotations

import enum
import json
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any, ClassVar, TextIO


class EventKind(enum.StrEnum):
    """The `event` field of an events.jsonl record."""

    STATE = "state"  # a robot's state machine changed state
    TASK = "task"  # a task's status changed
    COLLISION = "collision"  # a contact episode began
    MAKE_WAY = "make_way"  # an idle robot moves off a busy robot's path
    YIELD_BLOCKED = "yield_blocked"  # a robot told to YIELD found no room to step aside
    DEADLOCK = "deadlock"  # robots waited for each other in a cycle; one backs out
    REJECTED = "task_rejected"  # a scenario's task was refused at assignment (the run goes on)
    FLEET = "fleet"  # a robot paused/resumed or out of/back in service, the emergency stop engaged/released
    SCHEDULE = "schedule"  # a recurring schedule added, paused, resumed or deleted, or one of its runs skipped
    LATE_WARNING = "late_warning"  # a task's ETA passed its deadline while the deadline was still ahead
    CUSTODY = "custody"  # a step in the chain of custody of a secure task (fsm.custody.CustodyAction)


def _t(t_s: float) -> float:
    return round(t_s, 6)


@dataclass(frozen=True)
class StateEvent:
    """Robot `robot` went from `source` to `dest` (leaf names) on `trigger`."""

    kind: ClassVar[EventKind] = EventKind.STATE
    t_s: float
    robot: str
    source: str
    dest: str
    other: str | None  # the robot given way to, on entering YIELD or PASS
    trigger: str

    def to_record(self) -> dict[str, Any]:
        return {"t": _t(self.t_s), "robot": self.robot, "event": self.kind.value, "from": self.source,
                "to": self.dest, "other": self.other, "trigger": self.trigger}


@dataclass(frozen=True)
class TaskEvent:
    """Task `task_id` of `robot` changed (`change`: the fleet event kind) to `status`; `detail`
    says why when the fleet says ("preempted by task 7", "5 -> 8", a failure's reason)."""

    kind: ClassVar[EventKind] = EventKind.TASK
    t_s: float
    robot: str
    task_id: int
    status: str
    change: str
    detail: str | None = None

    def to_record(self) -> dict[str, Any]:
        record: dict[str, Any] = {"t": _t(self.t_s), "robot": self.robot, "event": self.kind.value,
                                  "task": self.task_id, "status": self.status, "kind": self.change}
        if self.detail:
            record["detail"] = self.detail
        return record


@dataclass(frozen=True)
class FleetChangeEvent:
    """A change with no task: `change` (the fleet event kind) of `robot` (None: the whole fleet)."""

    kind: ClassVar[EventKind] = EventKind.FLEET
    t_s: float
    robot: str | None
    change: str

    def to_record(self) -> dict[str, Any]:
        return {"t": _t(self.t_s), "robot": self.robot, "event": self.kind.value, "kind": self.change}


@dataclass(frozen=True)
class CustodyEvent:
    """Step `action` (loaded, awaiting_recipient, pin_rejected, authenticated, delivered, returned)
    in the chain of custody of secure task `task_id`, carried by `robot`, at `station`, by `who`."""

    kind: ClassVar[EventKind] = EventKind.CUSTODY
    t_s: float
    robot: str
    task_id: int
    action: str
    station: str | None
    who: str | None

    def to_record(self) -> dict[str, Any]:
        return {"t": _t(self.t_s), "event": self.kind.value, "task": self.task_id, "action": self.action,
                "robot": self.robot, "station": self.station, "who": self.who}


@dataclass(frozen=True)
class CollisionEvent:
    """A contact episode began between `robots` (two), or one robot and a wall."""

    kind: ClassVar[EventKind] = EventKind.COLLISION
    t_s: float
    robots: tuple[str, ...]
    wall: bool = False

    @property
    def robot(self) -> str:
        return self.robots[0]

    def to_record(self) -> dict[str, Any]:
        record: dict[str, Any] = {"t": _t(self.t_s), "event": self.kind.value, "robots": list(self.robots)}
        if self.wall:
            record["wall"] = True
        return record


@dataclass(frozen=True)
class MakeWayEvent:
    """Idle robot `robot` moves to `to_xy` (None: found no free spot) for busy robot `other`."""

    kind: ClassVar[EventKind] = EventKind.MAKE_WAY
    t_s: float
    robot: str
    other: str
    to_xy: tuple[float, float] | None

    def to_record(self) -> dict[str, Any]:
        to = None if self.to_xy is None else [round(self.to_xy[0], 3), round(self.to_xy[1], 3)]
        return {"t": _t(self.t_s), "robot": self.robot, "event": self.kind.value, "other": self.other, "to": to}


@dataclass(frozen=True)
class YieldBlockedEvent:
    """Robot `robot`, told to YIELD to `other`, found no room to step aside."""

    kind: ClassVar[EventKind] = EventKind.YIELD_BLOCKED
    t_s: float
    robot: str
    other: str

    def to_record(self) -> dict[str, Any]:
        return {"t": self.t_s, "robot": self.robot, "event": self.kind.value, "other": self.other}


@dataclass(frozen=True)
class DeadlockEvent:
    """`robots` waited for each other in a cycle (each for the next); `resolved_by` backs out."""

    kind: ClassVar[EventKind] = EventKind.DEADLOCK
    t_s: float
    robots: tuple[str, ...]
    resolved_by: str
    # "backs out" ("no refuge": it found nowhere to go), "steps apart" ("has no room to step apart"),
    # or "goes on" (it stood aside in a ring of robots waiting for each other)
    resolution: str

    @property
    def robot(self) -> str:
        return self.resolved_by

    def to_record(self) -> dict[str, Any]:
        return {"t": _t(self.t_s), "robot": self.resolved_by, "event": self.kind.value, "robots": list(self.robots),
                "resolution": self.resolution}


@dataclass(frozen=True)
class RejectedEvent:
    """A scenario task for `robot` ("any": any robot) to `goal` was refused at assignment (e.g. the
    robot does not fit there); it never became a task, and the run goes on."""

    kind: ClassVar[EventKind] = EventKind.REJECTED
    t_s: float
    robot: str
    goal: str
    priority: int
    reason: str
    line: int | None  # the task's line in the scenario file

    def to_record(self) -> dict[str, Any]:
        return {"t": _t(self.t_s), "robot": self.robot, "event": self.kind.value, "goal": self.goal,
                "priority": self.priority, "reason": self.reason, "line": self.line}


@dataclass(frozen=True)
class ScheduleEvent:
    """Schedule `schedule_id` changed: `change` is the fleet event kind (schedule_added, ...);
    `detail` describes it ("schedule 2: every 120 s from 0 s, any -> ward_a, ...")."""

    kind: ClassVar[EventKind] = EventKind.SCHEDULE
    t_s: float
    schedule_id: int
    change: str
    detail: str | None = None

    def to_record(self) -> dict[str, Any]:
        record: dict[str, Any] = {"t": _t(self.t_s), "event": self.kind.value, "schedule": self.schedule_id,
                                  "kind": self.change}
        if self.detail:
            record["detail"] = self.detail
        return record


@dataclass(frozen=True)
class LateWarningEvent:
    """Task `task_id` of `robot` will be late: its ETA `eta_s` is past its deadline `deadline_s`
    (both absolute sim time [s]), which is still ahead at `t_s`. Raised once per task."""

    kind: ClassVar[EventKind] = EventKind.LATE_WARNING
    t_s: float
    robot: str
    task_id: int
    eta_s: float
    deadline_s: float

    def to_record(self) -> dict[str, Any]:
        return {"t": _t(self.t_s), "robot": self.robot, "event": self.kind.value, "task": self.task_id,
                "eta_s": _t(self.eta_s), "deadline_s": _t(self.deadline_s)}


EngineEvent = (DeadlockEvent | StateEvent | TaskEvent | CollisionEvent | MakeWayEvent | YieldBlockedEvent
               | FleetChangeEvent | RejectedEvent | ScheduleEvent | LateWarningEvent | CustodyEvent)


def write_jsonl(events: Iterable[EngineEvent], fh: TextIO) -> None:
    """events.jsonl: one compact JSON record per line, in the order the events happened."""
    for event in events:
        fh.write(json.dumps(event.to_record(), separators=(",", ":")) + "\n")
