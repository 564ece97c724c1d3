"""`StateChange`: one recorded change of a robot's state machine, as its listeners are told."""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["StateChange"]


@dataclass(frozen=True)
class StateChange:
    """One recorded state change.

    time_s: machine time (last tick) [s]
    source, dest: leaf state names
    trigger: the transitions event that caused it
    cause: the other robot and its priority for YIELD/PASS, the reason for fail, the task for
        start / complete / drop, or None
    """

    time_s: float
    source: str
    dest: str
    trigger: str
    cause: str | None = None
