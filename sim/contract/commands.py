"""Operator commands queued to the engine from any thread and applied at its next step."""

from __future__ import annotations

from dataclasses import dataclass, field


@dataclass(frozen=True)
class AssignTask:
    robot: str | None  # None: any robot (the one that would finish it soonest, by the planner's trips)
    station: str
    priority: int
    task_type: str
    wait_time_s: float | None = None
    deadline_in_s: float | None = None  # due this many seconds after the engine applies it; None: no deadline
    secure: bool | None = None  # None: as the task type says (fsm.custody)
    pin: str | None = field(default=None, repr=False)  # a secure task's recipient PIN (never shown)


@dataclass(frozen=True)
class EnterPin:
    """A recipient enters a PIN on the touch screen of `robot`, which awaits a recipient at its
    station; the result is an `fsm.custody.PinResult` (accepted, tries left, returning)."""

    robot: str
    pin: str = field(repr=False)
    who: str | None = None  # the recipient's name (None: the operator)


@dataclass(frozen=True)
class CancelTask:
    task_id: int


@dataclass(frozen=True)
class Reprioritise:
    task_id: int
    priority: int


@dataclass(frozen=True)
class PauseRobot:
    robot: str


@dataclass(frozen=True)
class ResumeRobot:
    robot: str


@dataclass(frozen=True)
class ReassignTask:
    """Give a pending task to another robot."""

    task_id: int
    robot: str


@dataclass(frozen=True)
class SetOutOfService:
    """Take a robot out of service (its pending tasks are offered to the others) or back."""

    robot: str
    out_of_service: bool


@dataclass(frozen=True)
class AcknowledgeAlert:
    """Record in the audit that the operator acknowledged an alert; the result is the operator's name."""

    reason: str
    robot: str | None = None
    task_id: int | None = None


@dataclass(frozen=True)
class EmergencyStop:
    pass


@dataclass(frozen=True)
class ReleaseEmergencyStop:
    """Release the emergency stop (supervisors only); every robot stays paused until resumed."""

    reason: str  # why it is safe to go on: logged and audited


@dataclass(frozen=True)
class ChangeRoles:
    """Replace the roles and save the roles file (supervisors only); the result is the new `fsm.roles.Roles`."""

    supervisors: tuple[str, ...]
    operators: tuple[str, ...]


@dataclass(frozen=True)
class AddSchedule:
    """A recurring run (`fsm.schedules`): a task like `AssignTask` every `every_s` from `from_s`
    (None: now) until `until_s` (None: for ever); the result is the new `Schedule`."""

    robot: str | None  # None: any robot, chosen at each run
    station: str
    priority: int
    task_type: str
    every_s: float
    wait_time_s: float | None = None
    from_s: float | None = None
    until_s: float | None = None


@dataclass(frozen=True)
class SetSchedulePaused:
    """Pause a schedule (True) or resume it (False); the result is the `Schedule`."""

    schedule_id: int
    paused: bool


@dataclass(frozen=True)
class DeleteSchedule:
    """Remove a schedule (its tasks stay); the result is the `Schedule` as it was."""

    schedule_id: int


Command = (AssignTask | CancelTask | Reprioritise | ReassignTask | PauseRobot | ResumeRobot | SetOutOfService
           | AcknowledgeAlert | EmergencyStop | ReleaseEmergencyStop | AddSchedule | SetSchedulePaused
           | DeleteSchedule | ChangeRoles | EnterPin)
