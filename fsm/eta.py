"""ETAs (issue 13): when each of a robot's tasks will be done, from its queue and travel times.

Pure arithmetic; the caller supplies trips through a `fsm.dispatch.TravelTime` callback
(`travel_s(robot, from_station, to_station)` [s], `from_station` None: from where the robot is;
`math.inf`: it cannot get there). The robot first finishes its ongoing task (the caller says how
long that still takes: remaining travel plus remaining wait), then each queued task in queue
order: the trip from the previous task's station plus the task's `wait_time`. A task that cannot
be reached gets an infinite ETA (it will fail) and does not delay the tasks behind it.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

from fsm.task import Task

__all__ = ["Stop", "TravelTime", "finish_times_s", "robot_etas_s"]

Stop = tuple[str, float | None]
"""(station, wait there [s] or None) of one task."""
TravelTime = Callable[[str, str | None, str], float]
"""(robot, from station or None for its current position, to station) -> seconds (inf: no path)."""


def finish_times_s(robot: str, stops: Sequence[Stop], travel_s: TravelTime, *, start_s: float = 0.0,
                   here: str | None = None) -> list[float]:
    """For each stop in order, the time [s] the robot is done there: `start_s` plus every trip
    and wait so far, starting at station `here` (None: where the robot is). An unreachable stop
    is `inf` and is skipped for the ones behind it."""
    total = start_s
    out = []
    for station, wait_s in stops:
        trip = travel_s(robot, here, station)
        if not math.isfinite(trip):
            out.append(math.inf)
            continue
        total += trip + (wait_s or 0.0)
        here = station
        out.append(total)
    return out


def robot_etas_s(robot: str, now_s: float, ongoing: Task | None, ongoing_remaining_s: float,
                 queue: Sequence[Task], travel_s: TravelTime) -> dict[int, float]:
    """Task id -> ETA (absolute fleet time [s]) for the robot's ongoing task (done in
    `ongoing_remaining_s` from `now_s`) and each of its queued tasks (`queue`, execution order)."""
    etas: dict[int, float] = {}
    start_s, here = now_s, None
    if ongoing is not None:
        start_s = now_s + ongoing_remaining_s
        etas[ongoing.id] = start_s
        if math.isfinite(start_s):
            here = ongoing.goal_id
        else:
            start_s = now_s  # it will fail; the queue starts from where the robot is
    stops = [(t.goal_id, t.wait_time) for t in queue]
    for task, eta in zip(queue, finish_times_s(robot, stops, travel_s, start_s=start_s, here=here),
                         strict=True):
        etas[task.id] = eta
    return etas
