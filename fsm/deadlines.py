"""Deadlines (issue 13): checking a task's deadline, and whether a task was late.

A deadline is an absolute fleet time [s] (`Task.deadline_s`) by which the task should be done;
None means no deadline. "Late" means not delivered by the deadline: completed after it, or not
completed (still open, failed, cancelled, returned) once it has passed.
"""

from __future__ import annotations

import math
import numbers
from typing import Any

from fsm.config.errors import TaskRejected
from fsm.task import Task, TaskStatus
from fsm.task_fields import describe

__all__ = ["deadline_problem", "check_deadline", "is_late"]


def deadline_problem(value: Any, now_s: float) -> str | None:
    """None when `value` is empty or a finite fleet time after `now_s` [s]; else the problem."""
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, numbers.Real) or not math.isfinite(value):
        return f"must be empty or a fleet time in seconds, got {describe(value)}"
    if float(value) <= now_s:
        return f"must be later than now ({now_s:.1f} s), got {float(value):g}"
    return None


def check_deadline(value: Any, now_s: float) -> float | None:
    """The checked deadline [s], or `TaskRejected` (field deadline_s) naming what is wrong."""
    problem = deadline_problem(value, now_s)
    if problem:
        raise TaskRejected(problem, field="deadline_s")
    return None if value is None else float(value)


def is_late(task: Task, now_s: float) -> bool | None:
    """Whether `task` missed its deadline as of fleet time `now_s` [s]; None when it has none.

    Completed: late if it finished after the deadline. Not completed: late once the deadline has
    passed (an undelivered item is late whatever the reason); False while it is still ahead."""
    if task.deadline_s is None:
        return None
    if task.status is TaskStatus.COMPLETED and task.finished_at is not None:
        return task.finished_at > task.deadline_s + 1e-9
    return now_s >= task.deadline_s - 1e-9
