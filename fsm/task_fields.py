"""What each field of a task may hold: one set of checks for the task manager (an operator's
command) and the task store (a row read back from disk), so restored data is held to the same
rules as input. Each check returns None when the value is fine, else the problem in words
(``"must be an integer from 0 to 9, got 99"``); the caller raises its own error type."""

from __future__ import annotations

import math
import numbers
from typing import Any

from fsm.config.errors import clip
from fsm.config.limits import MAX_WAIT_TIME_S
from fsm.constants import PRIORITY_MAX, PRIORITY_MIN

__all__ = ["name_problem", "priority_problem", "time_problem", "wait_time_problem"]


def describe(value: Any) -> str:
    """The value as Python writes it (these values come from code or a database), cut short."""
    return clip(repr(value))


def priority_problem(value: Any) -> str | None:
    """A priority is an integer from PRIORITY_MIN to PRIORITY_MAX (paper Sect. 3)."""
    if (isinstance(value, bool) or not isinstance(value, numbers.Integral)
            or not PRIORITY_MIN <= int(value) <= PRIORITY_MAX):
        return f"must be an integer from {PRIORITY_MIN} to {PRIORITY_MAX}, got {describe(value)}"
    return None


def wait_time_problem(value: Any) -> str | None:
    """A wait time is empty (None) or a finite number of seconds from 0 to MAX_WAIT_TIME_S."""
    if value is None:
        return None
    if (isinstance(value, bool) or not isinstance(value, numbers.Real)
            or not math.isfinite(value) or float(value) < 0):
        return f"must be empty or a number of seconds >= 0, got {describe(value)}"
    if float(value) > MAX_WAIT_TIME_S:
        return f"must be at most {MAX_WAIT_TIME_S:g} s (24 h), got {describe(value)}"
    return None


def name_problem(value: Any) -> str | None:
    """A station id, robot name or task type is a non-empty string."""
    if not isinstance(value, str) or not value.strip():
        return f"must be a non-empty text, got {describe(value)}"
    return None


def time_problem(value: Any) -> str | None:
    """A fleet time [s] is empty (None) or a finite number."""
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, numbers.Real) or not math.isfinite(value):
        return f"must be empty or a finite number of seconds, got {describe(value)}"
    return None
