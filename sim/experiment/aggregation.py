"""From run records to runs.csv rows (each task against its free-flow counterpart) and to statistics.

`task_rows` gives one `TaskRow` per task per run, a crashed run one `not_run` row per scenario task
it owed; `aggregate` gives summary.json's `conditions`: per condition and priority class (and
"all") the counts, the mean / median / p95 of times, paths and ratios to free flow.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from sim.experiment.records import RunRecord, RunStatus, TaskRecord, TaskRow

if TYPE_CHECKING:
    from sim.world.scenario import Scenario

CONDITIONS = ("rules", "no_rules", "free_flow")
_UNMATCHED = 1 << 30  # sorts tasks without a scenario index last


def _stats(values: Sequence[float | None]) -> dict[str, Any]:
    v = np.asarray([x for x in values if x is not None and math.isfinite(x)], dtype=float)
    if v.size == 0:
        return {"n": 0, "mean": None, "median": None, "p95": None}
    return {"n": int(v.size), "mean": round(float(v.mean()), 4), "median": round(float(np.median(v)), 4),
            "p95": round(float(np.percentile(v, 95)), 4)}


def _with_owed_tasks(run: RunRecord, scenario: Scenario) -> list[TaskRecord]:
    """The run's tasks, plus a `not_run` task for each scenario task it never produced."""
    have = {t.task_index for t in run.tasks}
    owed = [TaskRecord.not_run(i, st, run.reason) for i, st in enumerate(scenario.tasks) if i not in have]
    return [*run.tasks, *owed]


def _ratios(task: TaskRecord, ref: TaskRecord | None) -> tuple[float | None, float | None]:
    """(time, path) of `task` relative to its free-flow counterpart `ref`; None where not comparable."""
    time_ratio = path_ratio = None
    if ref is not None and task.task_time_s is not None and ref.task_time_s:
        time_ratio = task.task_time_s / ref.task_time_s
    if ref is not None and task.completed and ref.completed and ref.path_length_m and task.path_length_m is not None:
        path_ratio = task.path_length_m / ref.path_length_m
    return time_ratio, path_ratio


def task_rows(runs: list[RunRecord], scenario: Scenario) -> list[TaskRow]:
    """runs.csv rows: one per task per run (a crashed run: one `not_run` row per scenario task it owed)."""
    ff: dict[tuple[int, int | None], TaskRecord] = {}
    for run in runs:
        if run.condition == "free_flow":
            ff.update(((run.seed, t.task_index), t) for t in run.tasks if t.task_index is not None)
    rows = []
    for run in runs:
        tasks = _with_owed_tasks(run, scenario)
        # A task started after an earlier task of its robot ended unfinished (failed, cancelled) starts
        # somewhere else than its free-flow counterpart: no ratio for it (it could be below 1).
        broken_after: dict[str, float] = {}
        for t in tasks:
            if t.status in ("failed", "cancelled") and t.finished_s is not None:
                broken_after[t.robot] = min(broken_after.get(t.robot, math.inf), t.finished_s)
        for t in sorted(tasks, key=lambda t: (t.task_index if t.task_index is not None else _UNMATCHED,
                                              t.task_id or 0)):
            after = t.started_s is not None and t.started_s >= broken_after.get(t.robot, math.inf) - 1e-9
            ref = None if after else ff.get((run.seed, t.task_index))
            time_ratio, path_ratio = _ratios(t, ref)
            rows.append(TaskRow(
                condition=run.condition, seed=run.seed, task=t, yields=run.yields.get(t.robot),
                passes=run.passes.get(t.robot),
                robot_collisions=run.robot_collisions if run.status != RunStatus.CRASHED else None,
                run_status=run.status, after_unfinished_task=int(after),
                time_ratio_to_free_flow=time_ratio, path_ratio_to_free_flow=path_ratio))
    return rows


def _class_stats(rows: list[TaskRow]) -> dict[str, Any]:
    completed = [r for r in rows if r.task.completed]
    return {
        "tasks": len(rows),
        "completed": len(completed),
        "task_time_s": _stats([r.task.task_time_s for r in completed]),
        "arrival_time_s": _stats([r.task.arrival_time_s for r in completed]),
        "path_length_m": _stats([r.task.path_length_m for r in completed]),
        "time_ratio_to_free_flow": _stats([r.time_ratio_to_free_flow for r in rows]),
        "path_ratio_to_free_flow": _stats([r.path_ratio_to_free_flow for r in rows]),
    }


def _run_counts(runs: list[RunRecord]) -> dict[str, Any]:
    ran = [r for r in runs if r.status != RunStatus.CRASHED]
    collisions = sum(r.robot_collisions for r in ran)
    return {
        "runs": len(runs),
        "runs_finished": sum(r.status == RunStatus.FINISHED for r in runs),
        "runs_timeout": sum(r.status == RunStatus.TIMEOUT for r in runs),
        "runs_crashed": sum(r.status == RunStatus.CRASHED for r in runs),
        "robot_collisions": {"total": collisions,
                             "mean_per_run": round(collisions / len(ran), 3) if ran else None,
                             "runs_with_collisions": sum(r.robot_collisions > 0 for r in ran)},
        "robot_wall_collisions": {"total": sum(r.wall_collisions for r in ran)},
        "yields": sum(sum(r.yields.values()) for r in ran),
        "passes": sum(sum(r.passes.values()) for r in ran),
    }


def aggregate(rows: list[TaskRow], runs: list[RunRecord]) -> dict[str, Any]:
    """summary.json's `conditions`: per condition and priority class (and "all")."""
    out: dict[str, Any] = {}
    for cond in CONDITIONS:
        crow = [r for r in rows if r.condition == cond]
        classes: dict[str, list[TaskRow]] = {"all": crow}
        for p in sorted({r.task.priority for r in crow}, reverse=True):
            classes[str(p)] = [r for r in crow if r.task.priority == p]
        out[cond] = _run_counts([r for r in runs if r.condition == cond]) \
            | {"by_priority": {key: _class_stats(rs) for key, rs in classes.items()}}
    return out
