"""Recurring runs (issue 13): a `Schedule` ("pharmacy -> ward_a every 120 s from 0 s"), which of
its runs are due at a clock reading, and the checks of its fields (each a one-line problem).

A schedule's runs are at ``from_s + k * every_s`` (k = 0, 1, ...) on the fleet clock [s], up to
and including `until_s` (None: for ever). `next_at_s` is the next run not yet created (None: the
schedule has run its last). Runs are computed from their index, never by adding `every_s` again
and again, so a schedule does not drift.

Pure data and functions: the task manager (`fsm.schedule_book`) creates the tasks and stores the
schedules.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
from dataclasses import dataclass
from typing import Any

from fsm.config.limits import MAX_SIM_TIME_S
from fsm.task_fields import describe, name_problem, priority_problem, time_problem, wait_time_problem

__all__ = [
    "ANY_ROBOT",
    "MIN_EVERY_S",
    "SCHEDULE_ROW_CHECKS",
    "Schedule",
    "every_problem",
    "from_problem",
    "run_at_or_after",
    "run_after",
    "until_problem",
]

ANY_ROBOT = "any"
"""`robot: any` in a scenario or the console: each run goes to the robot that would finish it
soonest (`fsm.dispatch`); a `Schedule` holds it as `robot=None`."""

MIN_EVERY_S = 1.0
"""The shortest period [s]: a finer one would only flood the queues (a real run is minutes apart)."""

_EPS_S = 1e-9  # clock readings that differ by less are the same instant


@dataclass(frozen=True)
class Schedule:
    """A recurring run: every `every_s` seconds from `from_s` until `until_s`, a task for `robot`
    (None: any robot) to `goal_id` with `priority`, `task_type` and `wait_time` [s]."""

    id: int
    every_s: float  # period [s], at least MIN_EVERY_S
    from_s: float  # fleet time of the first run [s]
    until_s: float | None  # no run after this fleet time [s]; None: for ever
    robot: str | None  # None: any robot
    goal_id: str
    priority: int
    task_type: str
    wait_time: float | None = None  # seconds to wait at the station; None: complete at once
    paused: bool = False  # a paused schedule creates no task; runs that fall in a pause are skipped
    next_at_s: float | None = None  # fleet time of the next run not yet created; None: no more runs

    @property
    def robot_label(self) -> str:
        """The robot's name, or "any"."""
        return self.robot if self.robot is not None else ANY_ROBOT

    @property
    def active(self) -> bool:
        """Not paused and a run still to come."""
        return not self.paused and self.next_at_s is not None

    def is_due(self, now_s: float) -> bool:
        """Its next run has come (and it is not paused)."""
        return self.active and self.next_at_s is not None and self.next_at_s <= now_s + _EPS_S

    def label(self) -> str:
        """Short, for a table cell or an audit detail: "every 120 s (schedule 2)"."""
        return f"every {self.every_s:g} s (schedule {self.id})"

    def run_detail(self) -> str:
        """What the "assigned" event of a task it made says: "schedule 2, every 120 s"."""
        return f"schedule {self.id}, every {self.every_s:g} s"

    def describe(self) -> str:
        """One line with every field, for the audit: "schedule 2: every 120 s from 0 s until 3600 s,
        any -> ward_a, priority 5, delivery, wait 10 s"."""
        until = f" until {self.until_s:g} s" if self.until_s is not None else ""
        wait = f", wait {self.wait_time:g} s" if self.wait_time is not None else ""
        return (f"schedule {self.id}: every {self.every_s:g} s from {self.from_s:g} s{until}, "
                f"{self.robot_label} -> {self.goal_id}, priority {self.priority}, {self.task_type}{wait}")

    def with_next(self, next_at_s: float | None) -> Schedule:
        return dataclasses.replace(self, next_at_s=next_at_s)


def _index_at_or_after(schedule: Schedule, t_s: float) -> int:
    """The smallest k with ``from_s + k * every_s >= t_s`` (k >= 0)."""
    if t_s <= schedule.from_s + _EPS_S:
        return 0
    k = math.ceil((t_s - schedule.from_s) / schedule.every_s - _EPS_S)
    return max(k, 0)


def _run(schedule: Schedule, k: int) -> float | None:
    at = schedule.from_s + k * schedule.every_s
    return None if schedule.until_s is not None and at > schedule.until_s + _EPS_S else at


def run_at_or_after(schedule: Schedule, t_s: float) -> float | None:
    """The first run at or after fleet time `t_s` [s]; None when it would be past `until_s`."""
    return _run(schedule, _index_at_or_after(schedule, t_s))


def run_after(schedule: Schedule, t_s: float) -> float | None:
    """The first run strictly after fleet time `t_s` [s] (the run after the one at `t_s`); None
    when it would be past `until_s`."""
    if t_s < schedule.from_s - _EPS_S:
        return _run(schedule, 0)
    return _run(schedule, math.floor((t_s - schedule.from_s) / schedule.every_s + _EPS_S) + 1)


def _number(value: Any) -> bool:
    return (not isinstance(value, bool) and isinstance(value, numbers.Real)
            and math.isfinite(float(value)))


def every_problem(value: Any) -> str | None:
    """A period is a finite number of seconds from MIN_EVERY_S to MAX_SIM_TIME_S."""
    if not _number(value) or not MIN_EVERY_S <= float(value) <= MAX_SIM_TIME_S:
        return (f"must be a number of seconds from {MIN_EVERY_S:g} to {MAX_SIM_TIME_S:g}, "
                f"got {describe(value)}")
    return None


def from_problem(value: Any) -> str | None:
    """A start is a finite fleet time >= 0 [s]."""
    if not _number(value) or float(value) < 0:
        return f"must be a fleet time of 0 s or more, got {describe(value)}"
    return None


def until_problem(value: Any, from_s: float) -> str | None:
    """An end is empty (None) or a fleet time no earlier than the start [s]."""
    problem = time_problem(value)
    if problem:
        return problem
    if value is not None and float(value) < from_s:
        return f"must not be before from_s ({from_s:g} s), got {describe(value)}"
    return None


SCHEDULE_ROW_CHECKS = {
    "goal_id": name_problem,
    "task_type": name_problem,
    "priority": priority_problem,
    "wait_time": wait_time_problem,
    "every_s": every_problem,
    "from_s": from_problem,
    "next_at_s": time_problem,
}
"""Checks of a stored schedule's fields (the store holds a row to the same rules as input)."""
