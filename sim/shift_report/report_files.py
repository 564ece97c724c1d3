"""The shift report's files: report.md (readable on its own) and tasks.csv (one row per task)."""

from __future__ import annotations

import csv
import logging
from datetime import UTC, datetime
from pathlib import Path

from sim.shift_report.shift_metrics import FLEET, ShiftSummary, TaskLine, percentile
from sim.shift_report.task_db import ShiftData

log = logging.getLogger(__name__)

REPORT_FILE = "report.md"
CSV_FILE = "tasks.csv"
CSV_COLUMNS = ("id", "robot", "goal", "task_type", "priority", "status", "reason", "secure", "schedule_id",
               "deadline_s", "assigned_s", "started_s", "arrived_s", "finished_s", "first_started_s", "wait_s",
               "assign_to_done_s", "on_time", "assigned_wall")
NO_VALUE = "\N{EN DASH}"


def _num(v: float | None, digits: int = 1, suffix: str = "") -> str:
    return NO_VALUE if v is None else f"{v:.{digits}f}{suffix}"


def _when(t: float, base: str) -> str:
    if base == FLEET:
        return f"{t:.1f} s"
    return datetime.fromtimestamp(t, UTC).isoformat(timespec="seconds")


def write_csv(summary: ShiftSummary, path: Path) -> None:
    with open(path, "w", newline="", encoding="utf-8") as handle:
        out = csv.writer(handle)
        out.writerow(CSV_COLUMNS)
        for line in summary.lines:
            t = line.task
            out.writerow([t.id, t.robot_name, t.goal_id, t.task_type, t.priority, t.status.value, t.reason or "",
                          int(t.secure), "" if t.schedule_id is None else t.schedule_id,
                          *("" if v is None else f"{v:.3f}" for v in (
                              t.deadline_s, t.assigned_at, t.started_at, t.arrived_at, t.finished_at,
                              line.first_started_s, line.wait_s, line.assign_to_done_s)),
                          "" if line.on_time is None else str(line.on_time).lower(), line.assigned_wall or ""])


def _stats_row(name: str, values: tuple[float, ...]) -> str:
    return (f"| {name} | {len(values)} | {_num(percentile(values, 50))} | {_num(percentile(values, 95))} | "
            f"{_num(max(values) if values else None)} |")


def _problem_row(line: TaskLine) -> str:
    t = line.task
    reason = (t.reason or NO_VALUE).replace("|", "\\|")
    return f"| {t.id} | {t.status.value} | {t.task_type} | {t.priority} | {t.robot_name} | {t.goal_id} | {reason} |"


def write_markdown(summary: ShiftSummary, data: ShiftData, path: Path, plots: dict[str, str]) -> None:
    w = summary.window
    counts = summary.status_counts
    total = len(summary.lines)
    on_time = summary.on_time_percent
    lines = [
        "# Shift report",
        "",
        f"Task database `{data.path}` (a consistent snapshot), window {_when(w.from_t, w.base)} to "
        f"{_when(w.to_t, w.base)} ({w.length:.0f} {'fleet' if w.base == FLEET else 'wall'} seconds). "
        f"A task is counted when it was assigned in the window: **{total} tasks** "
        f"({', '.join(f'{n} {s}' for s, n in sorted(counts.items())) or 'none'}). "
        f"Generated {datetime.now(UTC).isoformat(timespec='seconds')}.",
        "",
        "## Deliveries",
        "",
        f"**{sum(summary.deliveries.values())} deliveries** (completed tasks).",
        "",
        "| task type | deliveries |",
        "|---|---:|",
        *(f"| {k} | {n} |" for k, n in summary.deliveries_by_type().items()),
        "",
        "| priority | deliveries |",
        "|---:|---:|",
        *(f"| {k} | {n} |" for k, n in summary.deliveries_by_priority().items()),
        "",
    ]
    if "deliveries" in plots:
        lines += [f"![Deliveries by task type and priority]({plots['deliveries']})", ""]
    lines += [
        "## On time",
        "",
        (f"**{on_time:.1f}% on time**: {summary.on_time} of {summary.on_time_counted} tasks with a deadline "
         "were completed by it." if on_time is not None else "No task with a deadline ended in the window.")
        + " Counted: tasks with a deadline that completed, failed or were returned; a cancelled task and a task "
        "without a deadline are not counted.",
        "",
        "## Delivery and waiting times",
        "",
        "Fleet seconds; p50 / p95 interpolate linearly between ranks.",
        "",
        "| time | tasks | p50 [s] | p95 [s] | max [s] |",
        "|---|---:|---:|---:|---:|",
        _stats_row("assignment → completion (completed tasks)", summary.assign_to_done_s),
        _stats_row("waiting: assignment → first start", summary.wait_s),
        "",
    ]
    if "times" in plots:
        lines += [f"![Delivery and waiting times]({plots['times']})", ""]
    problems = summary.problems()
    lines += ["## Failed, returned and cancelled tasks", ""]
    if problems:
        lines += ["| id | status | type | priority | robot | station | reason |", "|---:|---|---|---:|---|---|---|",
                  *(_problem_row(p) for p in problems)]
    else:
        lines.append("None.")
    lines += [
        "",
        "## Robot utilisation",
        "",
        "The share of the window during which the robot had an ongoing task (started, not yet ended).",
        "",
        "| robot | utilisation |",
        "|---|---:|",
        *(f"| {r} | {100 * u:.1f}% |" for r, u in summary.utilisation.items()),
        "",
    ]
    if "utilisation" in plots:
        lines += [f"![Robot utilisation]({plots['utilisation']})", ""]
    lines += [f"One row per task, with its times: [{CSV_FILE}]({CSV_FILE}).", ""]
    path.write_text("\n".join(lines), encoding="utf-8")
