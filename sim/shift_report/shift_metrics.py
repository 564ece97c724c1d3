"""The numbers of a shift report, computed from a task database snapshot (`task_db.ShiftData`).

Pure: data in, numbers out. Definitions (each also stated in report.md):

* **Window.** `--from` / `--to` on the fleet clock [s] (what the task table stores), or as ISO
  times, which compare with the wall time of the audit rows. Default: from the first assignment to
  the last recorded change. A task is in the report when it was assigned inside the window (both
  ends included).
* **Deliveries**: completed tasks, by task type and by priority.
* **On time**: of the tasks with a deadline (`deadline_s`) that ended (completed, failed or
  returned; a cancelled task is not counted, nor a task without a deadline), the share completed
  no later than its deadline.
* **Assignment to completion**: `finished - assigned` of completed tasks [fleet s]; **waiting**:
  `first start - assigned` of tasks that started [fleet s]. p50 / p95 are percentiles with linear
  interpolation between ranks (numpy's default): of 10, 20, 30, 40, 50 they are 30 and 48.
* **Clock.** Without `--from` / `--to` the window is on the fleet clock, unless that clock went
  back in the audit (a console database holds several runs, each starting its sim clock at 0):
  then it is on the wall clock, where the runs follow one another.
* **Utilisation** of a robot: the share of the window during which it had an ongoing task (from
  each "started" to the task's next completed / failed / cancelled / returned / preempted /
  restored row, cut to the window; a task still ongoing counts to the window's end).
"""

from __future__ import annotations

import itertools
import math
from collections import Counter
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from datetime import UTC, datetime

import numpy as np

from fsm.task import Task, TaskStatus
from sim.shift_report.task_db import AuditEvent, ShiftData

__all__ = ["Window", "TaskLine", "ShiftSummary", "summarise", "clock_restarted", "percentile", "parse_time",
           "wall_seconds"]

FLEET = "fleet"  # times on the fleet clock [s]
WALL = "wall"  # wall-clock times (POSIX seconds), from the audit rows

_ENDS_ONGOING = frozenset({"completed", "failed", "cancelled", "returned", "preempted", "restored"})
_PROBLEMS = (TaskStatus.FAILED, TaskStatus.RETURNED, TaskStatus.CANCELLED)
_COUNTED_FOR_DEADLINE = (TaskStatus.COMPLETED, TaskStatus.FAILED, TaskStatus.RETURNED)


def parse_time(text: str) -> tuple[float, str]:
    """`--from` / `--to`: a number is fleet seconds, anything else an ISO-8601 time (no zone: UTC).
    Returns (seconds, base); `ValueError` with the reason otherwise."""
    try:
        value = float(text)
    except ValueError:
        pass
    else:
        if not math.isfinite(value):
            raise ValueError(f"must be a finite number of fleet seconds or an ISO time, got {text!r}")
        return value, FLEET
    try:
        stamp = datetime.fromisoformat(text)
    except ValueError:
        raise ValueError(f"must be fleet seconds (e.g. 3600) or an ISO time (e.g. 2026-12-15T08:00), "
                         f"got {text!r}") from None
    if stamp.tzinfo is None:
        stamp = stamp.replace(tzinfo=UTC)
    return stamp.timestamp(), WALL


def wall_seconds(iso: str) -> float:
    """An audit row's wall time (ISO-8601) as POSIX seconds."""
    return datetime.fromisoformat(iso).timestamp()


def percentile(values: Sequence[float], q: float) -> float | None:
    """The `q`-th percentile (0..100), linear between ranks; None for no values."""
    return float(np.percentile(np.asarray(values, dtype=float), q)) if len(values) else None


@dataclass(frozen=True)
class Window:
    """The report's time window, on one clock (`base`: FLEET or WALL)."""

    from_t: float
    to_t: float
    base: str

    @property
    def length(self) -> float:
        return max(0.0, self.to_t - self.from_t)

    def holds(self, t: float | None) -> bool:
        return t is not None and self.from_t <= t <= self.to_t


@dataclass(frozen=True)
class TaskLine:
    """One task of the report with what was computed from it (times on the fleet clock [s])."""

    task: Task
    first_started_s: float | None
    wait_s: float | None  # first start - assigned
    assign_to_done_s: float | None  # finished - assigned, completed tasks only
    on_time: bool | None  # None: no deadline, or not counted (cancelled, not ended)
    assigned_wall: str | None  # ISO wall time of its "assigned" audit row


@dataclass(frozen=True)
class ShiftSummary:
    window: Window
    lines: tuple[TaskLine, ...]
    status_counts: dict[str, int]
    deliveries: dict[tuple[str, int], int]  # (task type, priority) -> completed tasks
    on_time_counted: int
    on_time: int
    assign_to_done_s: tuple[float, ...]
    wait_s: tuple[float, ...]
    utilisation: dict[str, float]  # robot -> share of the window with an ongoing task

    @property
    def on_time_percent(self) -> float | None:
        return 100.0 * self.on_time / self.on_time_counted if self.on_time_counted else None

    def deliveries_by_type(self) -> dict[str, int]:
        out: Counter[str] = Counter()
        for (task_type, _p), n in self.deliveries.items():
            out[task_type] += n
        return dict(sorted(out.items()))

    def deliveries_by_priority(self) -> dict[int, int]:
        out: Counter[int] = Counter()
        for (_t, priority), n in self.deliveries.items():
            out[priority] += n
        return dict(sorted(out.items(), reverse=True))

    def problems(self) -> list[TaskLine]:
        """Failed, returned and cancelled tasks, in id order."""
        return [line for line in self.lines if line.task.status in _PROBLEMS]


def _time_of(event: AuditEvent, base: str) -> float | None:
    return event.fleet_time_s if base == FLEET else wall_seconds(event.wall_time)


def _by_task(events: Iterable[AuditEvent]) -> dict[int, list[AuditEvent]]:
    out: dict[int, list[AuditEvent]] = {}
    for e in events:
        out.setdefault(e.task_id, []).append(e)
    return out


def _busy_intervals(events: Sequence[AuditEvent], base: str, end: float) -> list[tuple[str, float, float]]:
    """(robot, start, end) of each stretch a task was ongoing, from one task's audit rows."""
    out = []
    open_at: tuple[str, float] | None = None
    for e in events:
        t = _time_of(e, base)
        if t is None:
            continue
        if e.action == "started":
            open_at = (e.robot or "?", t)
        elif e.action in _ENDS_ONGOING and open_at is not None:
            out.append((open_at[0], open_at[1], t))
            open_at = None
    if open_at is not None:
        out.append((open_at[0], open_at[1], max(end, open_at[1])))
    return out


def _default_window(data: ShiftData, base: str, from_t: float | None, to_t: float | None) -> Window:
    times = [t for t in (_time_of(e, base) for e in data.events) if t is not None]
    if base == FLEET:
        times += [t for task in data.tasks for t in (task.assigned_at, task.finished_at) if t is not None]
    lo = min(times) if times else 0.0
    hi = max(times) if times else 0.0
    return Window(lo if from_t is None else from_t, hi if to_t is None else to_t, base)


def clock_restarted(data: ShiftData) -> bool:
    """The fleet clock went back somewhere in the audit (several runs, each from sim time 0)."""
    times = [e.fleet_time_s for e in data.events if e.fleet_time_s is not None]
    return any(b < a for a, b in itertools.pairwise(times))


def summarise(data: ShiftData, from_t: float | None = None, to_t: float | None = None,
              base: str | None = None) -> ShiftSummary:
    """The report's numbers for the tasks assigned in [from_t, to_t] (on clock `base`; None: the
    fleet clock, or the wall clock if the fleet clock restarted, see `clock_restarted`)."""
    if base is None:
        base = WALL if clock_restarted(data) else FLEET
    window = _default_window(data, base, from_t, to_t)
    robots = sorted({t.robot_name for t in data.tasks})
    events = _by_task(data.events)
    lines = []
    for task in data.tasks:
        rows = events.get(task.id, [])
        assigned = next((e for e in rows if e.action == "assigned"), None)
        when = task.assigned_at if base == FLEET else (wall_seconds(assigned.wall_time) if assigned else None)
        if not window.holds(when):
            continue
        lines.append(_line(task, rows, assigned))
    busy: dict[str, float] = dict.fromkeys(robots, 0.0)
    for rows in events.values():
        for robot, start, end in _busy_intervals(rows, base, window.to_t):
            busy[robot] = busy.get(robot, 0.0) + max(0.0, min(end, window.to_t) - max(start, window.from_t))
    utilisation = {r: (b / window.length if window.length > 0 else 0.0) for r, b in sorted(busy.items())}
    deliveries: Counter[tuple[str, int]] = Counter(
        (line.task.task_type, line.task.priority) for line in lines if line.task.status is TaskStatus.COMPLETED)
    counted = [line for line in lines if line.on_time is not None]
    return ShiftSummary(
        window=window, lines=tuple(lines),
        status_counts=dict(Counter(line.task.status.value for line in lines)),
        deliveries=dict(sorted(deliveries.items())),
        on_time_counted=len(counted), on_time=sum(bool(line.on_time) for line in counted),
        assign_to_done_s=tuple(line.assign_to_done_s for line in lines if line.assign_to_done_s is not None),
        wait_s=tuple(line.wait_s for line in lines if line.wait_s is not None),
        utilisation=utilisation)


def _line(task: Task, rows: Sequence[AuditEvent], assigned: AuditEvent | None) -> TaskLine:
    first_start = next((e.fleet_time_s for e in rows if e.action == "started"), task.started_at)
    wait = first_start - task.assigned_at if first_start is not None and task.assigned_at is not None else None
    done = (task.finished_at - task.assigned_at
            if task.status is TaskStatus.COMPLETED and task.finished_at is not None and task.assigned_at is not None
            else None)
    on_time = None
    if task.deadline_s is not None and task.status in _COUNTED_FOR_DEADLINE:
        on_time = (task.status is TaskStatus.COMPLETED and task.finished_at is not None
                   and task.finished_at <= task.deadline_s)
    return TaskLine(task, first_start, wait, done, on_time, assigned.wall_time if assigned else None)
