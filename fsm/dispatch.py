"""'Any robot': which robot would finish a new task soonest (pure; the caller supplies travel times).

A robot's estimate is the time to finish what runs before the new task (its ongoing task, then
every queued task of the same or a higher priority: a new task goes to the back of its priority,
as `RobotQueue` puts it), plus the trip from the last of those stations to the new one, plus the
new task's wait. Trips come from `travel_s(robot, from_station, to_station)` [s]: `from_station`
None means from where the robot is now; `math.inf` means it cannot get there. Ties go to the robot
listed first.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from fsm.eta import TravelTime, finish_times_s
from fsm.task import Task

__all__ = ["DispatchChoice", "TravelTime", "choose_robot", "estimate_finish_s"]


@dataclass(frozen=True)
class DispatchChoice:
    """The chosen robot and every candidate's estimate, for the log and the audit."""

    robot: str
    finish_s: float  # estimated time until the new task is done [s]
    estimates: tuple[tuple[str, float], ...]  # (robot, estimate [s]) in candidate order

    def explanation(self) -> str:
        """One line: why this robot, e.g. "any robot: tiago_1 finishes soonest (41 s; tiago_2 58 s)"."""
        others = "; ".join(f"{name} {_seconds(est)}" for name, est in self.estimates if name != self.robot)
        return (f"any robot: {self.robot} finishes soonest ({_seconds(self.finish_s)}"
                + (f"; {others}" if others else "") + ")")


def _seconds(value: float) -> str:
    return "no path" if math.isinf(value) else f"{value:.0f} s"


def tasks_ahead(ongoing: Task | None, queue: Sequence[Task], priority: int) -> list[Task]:
    """What a robot runs before a new task of `priority`: its ongoing task, then its queued
    tasks of the same or higher priority (in execution order)."""
    ahead = [ongoing] if ongoing is not None else []
    return ahead + [t for t in queue if t.priority >= priority]


def estimate_finish_s(robot: str, ahead: Sequence[Task], station: str, wait_s: float | None,
                      travel_s: TravelTime) -> float:
    """Seconds until `robot` would finish a new task at `station` after the tasks `ahead`."""
    stops = [*((t.goal_id, t.wait_time) for t in ahead), (station, wait_s)]
    return finish_times_s(robot, stops, travel_s)[-1]


def choose_robot(candidates: Mapping[str, tuple[Task | None, Sequence[Task]]], station: str, priority: int,
                 wait_s: float | None, travel_s: TravelTime) -> DispatchChoice | None:
    """The candidate (name -> (ongoing, queue in execution order)) that would finish soonest;
    None when no candidate can reach `station`."""
    estimates = tuple((name, estimate_finish_s(name, tasks_ahead(ongoing, queue, priority), station, wait_s,
                                               travel_s))
                      for name, (ongoing, queue) in candidates.items())
    reachable = [(est, i) for i, (_, est) in enumerate(estimates) if math.isfinite(est)]
    if not reachable:
        return None
    est, i = min(reachable)
    return DispatchChoice(estimates[i][0], est, estimates)
