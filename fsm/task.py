"""A transport task (paper Table 1) and its JSON form.

Python attributes are snake_case; the JSON form uses the paper's field names
(`id, isDone, isCurrent, goalId, taskType, robotName, waitTime`) plus `priority, status,
reason, assignedAt, startedAt, arrivedAt, finishedAt` and the hospital-operations fields
`deadline, secure, origin, scheduleId` (issue 13). Times are seconds on the fleet clock
(sim seconds when a simulation drives the fleet).
"""

from __future__ import annotations

import dataclasses
import enum
import json
from dataclasses import dataclass
from typing import Any


class TaskStatus(str, enum.Enum):  # noqa: UP042 - StrEnum changes str(); the StrEnum move is issue 9 item 3
    PENDING = "pending"
    ONGOING = "ongoing"
    COMPLETED = "completed"
    CANCELLED = "cancelled"
    FAILED = "failed"
    RETURNED = "returned"  # a secure task whose item went back to where it was loaded (issue 13)

    @property
    def is_final(self) -> bool:
        return self in (TaskStatus.COMPLETED, TaskStatus.CANCELLED, TaskStatus.FAILED,
                        TaskStatus.RETURNED)


# snake_case attribute -> paper / JSON field name
_JSON_NAMES: dict[str, str] = {
    "id": "id",
    "goal_id": "goalId",
    "task_type": "taskType",
    "robot_name": "robotName",
    "wait_time": "waitTime",
    "priority": "priority",
    "status": "status",
    "reason": "reason",
    "assigned_at": "assignedAt",
    "started_at": "startedAt",
    "arrived_at": "arrivedAt",
    "finished_at": "finishedAt",
    "deadline_s": "deadline",
    "secure": "secure",
    "origin": "origin",
    "schedule_id": "scheduleId",
}
# `pin_hash` is stored but never in the JSON form: nobody outside the store sees even the hash.
_DERIVED_JSON = ("isDone", "isCurrent")


@dataclass
class Task:
    """One transport task. `is_done` and `is_current` (paper Table 1) derive from `status`."""

    id: int
    goal_id: str
    task_type: str
    robot_name: str
    priority: int
    wait_time: float | None = None  # seconds to wait at the station; None: complete at once
    status: TaskStatus = TaskStatus.PENDING
    reason: str | None = None  # why it was cancelled or failed
    assigned_at: float | None = None
    started_at: float | None = None
    arrived_at: float | None = None
    finished_at: float | None = None
    deadline_s: float | None = None  # absolute fleet time [s] it is due by; None: no deadline
    secure: bool = False  # chain of custody: handed over only to a recipient with the PIN
    pin_hash: str | None = None  # salted hash of the recipient PIN (never the PIN itself)
    origin: str | None = None  # station the item was loaded at (where a returned item goes)
    schedule_id: int | None = None  # the recurring schedule that created it, if any

    @property
    def is_done(self) -> bool:
        """Paper `isDone`: set to true when the task is completed."""
        return self.status is TaskStatus.COMPLETED

    @property
    def is_current(self) -> bool:
        """Paper `isCurrent`: true while the task is being executed."""
        return self.status is TaskStatus.ONGOING

    def copy(self) -> Task:
        return dataclasses.replace(self)

    def to_json_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {"id": self.id, "isDone": self.is_done, "isCurrent": self.is_current}
        for attr, name in _JSON_NAMES.items():
            if attr == "id":
                continue
            value = getattr(self, attr)
            out[name] = value.value if isinstance(value, TaskStatus) else value
        return out

    def to_json(self) -> str:
        return json.dumps(self.to_json_dict(), sort_keys=False)

    @classmethod
    def from_json_dict(cls, data: dict[str, Any]) -> Task:
        unknown = set(data) - set(_JSON_NAMES.values()) - set(_DERIVED_JSON)
        if unknown:
            raise ValueError(f"unknown task field(s): {', '.join(sorted(unknown))}")
        kwargs = {attr: data[name] for attr, name in _JSON_NAMES.items() if name in data}
        kwargs["status"] = TaskStatus(kwargs.get("status", TaskStatus.PENDING))
        task = cls(**kwargs)
        for name, value in (("isDone", task.is_done), ("isCurrent", task.is_current)):
            if name in data and bool(data[name]) != value:
                raise ValueError(f"{name}={data[name]!r} contradicts status {task.status.value!r}")
        return task

    @classmethod
    def from_json(cls, text: str) -> Task:
        return cls.from_json_dict(json.loads(text))
