"""Checks of an operator command's arguments against the fleet configuration: each returns the
checked value or raises `TaskRejected` naming the field, so a bad command changes nothing."""

from __future__ import annotations

import numbers
from collections.abc import Callable, Collection, Iterable, Mapping
from typing import Any

from fsm.config.errors import TaskRejected
from fsm.config.fleet_config import FleetConfig
from fsm.task import Task, TaskStatus
from fsm.task_fields import priority_problem, wait_time_problem

__all__ = ["known", "check_robot", "check_station", "check_task_type", "check_priority",
           "check_wait_time", "check_task_id", "check_in_service", "check_notified", "ReachCheck",
           "check_reachable"]

ReachCheck = Callable[[str, str], "str | None"]
"""(robot, station) -> None if the robot fits all the way to the station, else one line saying why
not (its width, where the narrowest passage is): the world's geometry, supplied by the simulator."""


def known(names: Iterable[Any]) -> str:
    """The first dozen of `names` for a message ("a, b, ..."), or "none"."""
    names = list(names)
    shown = ", ".join(str(n) for n in names[:12])
    return shown + (", ..." if len(names) > 12 else "") if names else "none"


def check_robot(config: FleetConfig, robot: Any, field: str = "robot") -> str:
    if not isinstance(robot, str) or robot not in config.robots:
        raise TaskRejected(f"unknown robot {robot!r} (known: {known(config.robots)})",
                           field=field)
    return robot


def check_station(config: FleetConfig, station: Any) -> str:
    if not isinstance(station, str) or station not in config.stations:
        raise TaskRejected(f"unknown station {station!r} "
                           f"(known: {known(config.stations)})", field="station")
    return station


def check_task_type(config: FleetConfig, task_type: Any) -> str:
    if not isinstance(task_type, str) or task_type not in config.task_types:
        raise TaskRejected(f"unknown task type {task_type!r} "
                           f"(known: {known(config.task_types)})", field="task_type")
    return task_type


def check_priority(priority: Any) -> int:
    problem = priority_problem(priority)
    if problem:
        raise TaskRejected(problem, field="priority")
    return int(priority)


def check_wait_time(wait_time: Any) -> float | None:
    problem = wait_time_problem(wait_time)
    if problem:
        raise TaskRejected(problem, field="wait_time")
    return None if wait_time is None else float(wait_time)


def check_task_id(tasks: Mapping[int, Task], task_id: Any) -> Task:
    if isinstance(task_id, bool) or not isinstance(task_id, numbers.Integral):
        raise TaskRejected(f"must be a task id (an integer), got {task_id!r}", field="task_id")
    task = tasks.get(int(task_id))
    if task is None:
        raise TaskRejected(f"no task with id {task_id}", field="task_id")
    return task


def check_in_service(out_of_service: Collection[str], robot: str) -> str:
    if robot in out_of_service:
        raise TaskRejected(f"{robot} is out of service; put it back in service first", field="robot")
    return robot


def check_notified(tasks: Mapping[int, Task], task_id: Any, *allowed: TaskStatus) -> Task:
    """The task a robot notification is about; a wrong id or status is a programming error
    (`ValueError`), not an operator's mistake."""
    task = tasks.get(task_id) if isinstance(task_id, int) else None
    if task is None:
        raise ValueError(f"no task with id {task_id!r}")
    if task.status not in allowed:
        raise ValueError(f"task {task.id} is {task.status.value}, expected "
                         f"{' or '.join(s.value for s in allowed)}")
    return task


def check_reachable(reach: ReachCheck | None, robot: str, station: str) -> None:
    """Refuse a task whose station the robot's footprint cannot reach (issue 10), in one line."""
    problem = reach(robot, station) if reach is not None else None
    if problem is not None:
        raise TaskRejected(f"{robot} cannot reach station {station!r}: {problem}", field="station")
