"""What the task manager tells its observers: one immutable `FleetEvent` per change.

Every event is delivered after its change is committed to the task store, in commit order, on
the thread that made the change. `task` is a copy taken at that moment (never the manager's own
object). The same kinds name the rows of the audit table.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass

from fsm.schedules import Schedule
from fsm.task import Task

__all__ = [
    "FleetEvent",
    "FleetEventKind",
    "EVENT_KINDS",
    "TASK_EVENT_KINDS",
    "ROBOT_EVENT_KINDS",
    "FLEET_EVENT_KINDS",
    "SCHEDULE_EVENT_KINDS",
    "CUSTODY_EVENT_KINDS",
]



class FleetEventKind(enum.StrEnum):
    """What changed; the values name the rows of the audit table."""

    # About one task (`task` and `robot` are set).
    ASSIGNED = "assigned"  # operator assigned a new task; it is pending in its robot's queue
    STARTED = "started"  # robot began the task (pending -> ongoing)
    ARRIVED = "arrived"  # robot reached the task's station (may wait there for wait_time)
    COMPLETED = "completed"  # robot finished the task (ongoing -> completed)
    CANCELLED = "cancelled"  # operator cancelled a pending or ongoing task
    FAILED = "failed"  # robot gave up on the task (ongoing -> failed; `detail` is the reason)
    PREEMPTED = "preempted"  # an ongoing task went back to pending (front of its priority) for a more urgent one
    REPRIORITISED = "reprioritised"  # operator changed a task's priority (`detail`: "old -> new")
    RESTORED = "restored"  # on startup, a task that was ongoing when the manager stopped is pending again
    REASSIGNED = "reassigned"  # a pending task moved to another robot (`robot`: the new one; `detail`: why)
    PROMOTED = "promoted"  # a pending task waited max_wait_s: it now runs ahead of every task below 9 (issue 13)
    RETURNED = "returned"  # the returning task's item is back at its origin (ongoing -> returned)
    RETURNING = "returning"  # a loaded secure task goes back to its origin (`detail`: why); see fsm.custody
    # Chain of custody (fsm.custody.CustodyAction): one per step, `station` and `who` set.
    CUSTODY_LOADED = "custody.loaded"
    CUSTODY_AWAITING_RECIPIENT = "custody.awaiting_recipient"
    CUSTODY_PIN_REJECTED = "custody.pin_rejected"
    CUSTODY_AUTHENTICATED = "custody.authenticated"
    CUSTODY_DELIVERED = "custody.delivered"
    CUSTODY_RETURNED = "custody.returned"
    # About one robot (`robot` set, `task` None).
    ROBOT_PAUSED = "robot_paused"
    ROBOT_RESUMED = "robot_resumed"
    OUT_OF_SERVICE = "out_of_service"  # the robot takes no new task; its queue went to the others
    BACK_IN_SERVICE = "back_in_service"
    # About the whole fleet (`robot` and `task` None).
    EMERGENCY_STOP = "emergency_stop"
    EMERGENCY_RELEASED = "emergency_released"
    # About one recurring schedule (`schedule` set, `task` None; `robot` the schedule's or None for any).
    SCHEDULE_ADDED = "schedule_added"
    SCHEDULE_PAUSED = "schedule_paused"
    SCHEDULE_RESUMED = "schedule_resumed"
    SCHEDULE_DELETED = "schedule_deleted"
    SCHEDULE_SKIPPED = "schedule_skipped"  # a due run could not be assigned (`detail`: why); the next one comes


K = FleetEventKind
TASK_EVENT_KINDS: frozenset[str] = frozenset({K.ASSIGNED, K.STARTED, K.ARRIVED, K.COMPLETED, K.CANCELLED, K.FAILED,
                                             K.PREEMPTED, K.REPRIORITISED, K.RESTORED, K.REASSIGNED,
                                             K.PROMOTED, K.RETURNING, K.RETURNED})
CUSTODY_EVENT_KINDS: frozenset[str] = frozenset({K.CUSTODY_LOADED, K.CUSTODY_AWAITING_RECIPIENT, K.CUSTODY_PIN_REJECTED,
                                                K.CUSTODY_AUTHENTICATED, K.CUSTODY_DELIVERED, K.CUSTODY_RETURNED})
ROBOT_EVENT_KINDS: frozenset[str] = frozenset({K.ROBOT_PAUSED, K.ROBOT_RESUMED, K.OUT_OF_SERVICE, K.BACK_IN_SERVICE})
FLEET_EVENT_KINDS: frozenset[str] = frozenset({K.EMERGENCY_STOP, K.EMERGENCY_RELEASED})
SCHEDULE_EVENT_KINDS: frozenset[str] = frozenset({K.SCHEDULE_ADDED, K.SCHEDULE_PAUSED, K.SCHEDULE_RESUMED,
                                                 K.SCHEDULE_DELETED, K.SCHEDULE_SKIPPED})
del K
EVENT_KINDS: frozenset[str] = (TASK_EVENT_KINDS | CUSTODY_EVENT_KINDS | ROBOT_EVENT_KINDS | FLEET_EVENT_KINDS
                              | SCHEDULE_EVENT_KINDS)


@dataclass(frozen=True)
class FleetEvent:
    """One change in the fleet, as observers and the audit table see it."""

    kind: str  # one of EVENT_KINDS
    time_s: float  # fleet clock when it happened [s]
    robot: str | None  # robot concerned; None for fleet-wide events
    task: Task | None  # copy of the task after the change; None for robot/fleet events
    detail: str | None = None  # reason, "preempted by task 7", "5 -> 8", ...
    schedule: Schedule | None = None  # the schedule after the change, for schedule events
    station: str | None = None  # custody records: the station where it happened
    who: str | None = None  # custody records: the recipient, the operator or the robot

    def __post_init__(self) -> None:
        if self.kind not in EVENT_KINDS:
            raise ValueError(f"unknown fleet event kind {self.kind!r}")
