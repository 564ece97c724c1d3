"""Operator commands queued to the engine from any thread and applied at its next step."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class AssignTask:
    robot: str
    station: str
    priority: int
    task_type: str
    wait_time_s: float | None = None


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
class EmergencyStop:
    pass


@dataclass(frozen=True)
class ReleaseEmergencyStop:
    pass


Command = AssignTask | CancelTask | Reprioritise | PauseRobot | ResumeRobot | EmergencyStop | ReleaseEmergencyStop
