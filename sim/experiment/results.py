"""An experiment's result: summary.json's contents, the runs.csv rows and the run records; and their files.

`summarise` builds summary.json (every key the report reads); `write_results` writes DIR/runs.csv,
DIR/summary.json and DIR/trajectories.json (the report and its plots: `sim.experiment.report`).
"""

from __future__ import annotations

import csv
import json
import os
import platform
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from sim.experiment.aggregation import CONDITIONS, aggregate
from sim.experiment.records import CSV_COLUMNS, CSV_EXTRA_COLUMNS, RunRecord, TaskRow

if TYPE_CHECKING:
    from sim.maps.occupancy_grid import OccupancyGrid
    from sim.world.scenario import Scenario

DEFINITIONS = {
    "task_time_s": "finished - started (the task's start to its finish, incl. waiting at the goal)",
    "arrival_time_s": "arrived - started",
    "yields/passes": "YIELD/PASS entries of the task's robot during the whole run",
    "robot_collisions": "robot-robot contact episodes in the whole run",
    "ratio_to_free_flow": "per task, matched to free_flow by seed and scenario task index, then aggregated; "
                          "only completed tasks, and none started after an earlier task of the same robot "
                          "failed or was cancelled (after_unfinished_task = 1: it starts elsewhere)",
}
"""summary.json's `definitions`: what the columns mean."""


@dataclass
class ExperimentResult:
    summary: dict[str, Any]
    rows: list[TaskRow]
    runs: list[RunRecord]
    grid: OccupancyGrid | None = None
    """The map's OccupancyGrid under the trajectory plot (None: no trajectory, or the map did not load)."""


def machine_info() -> dict[str, Any]:
    return {"platform": platform.platform(), "machine": platform.machine(), "processor": platform.processor(),
            "python": platform.python_version(), "cpu_count": os.cpu_count()}


def summarise(scenario: Scenario, scenario_file: str, seeds: list[int], *, jobs: int, simulations: int, wall_s: float,
              records: Sequence[RunRecord], runs: list[RunRecord], rows: list[TaskRow],
              max_sim_time_s: float | None, run_timeout_s: float) -> dict[str, Any]:
    """summary.json. `records`: every simulation (for the CPU time); `runs`: free flow merged per seed."""
    from sim.engine.task_schedule import RELEASE_JITTER_S
    from sim.engine.world_setup import START_JITTER_M

    return {
        "scenario": scenario.name,
        "scenario_file": scenario_file,
        "seeds": seeds,
        "conditions_run": list(CONDITIONS),
        "jobs": jobs,
        "simulations": simulations,
        "wall_time_s": round(wall_s, 2),
        "cpu_time_s": round(sum(r.wall_time_s or 0.0 for r in records), 2),
        "machine": machine_info(),
        "seed_jitter": {"start_pose_m": START_JITTER_M, "release_time_s": RELEASE_JITTER_S,
                        "note": "seed 0 is nominal; seeds 1..N jitter starts and task releases"},
        "max_sim_time_s": max_sim_time_s or scenario.options.max_sim_time_s,
        "run_timeout_s": run_timeout_s,
        "definitions": DEFINITIONS,
        "runs": [r.to_row() for r in runs],
        "not_finished": [{"condition": r.condition, "seed": r.seed, "status": r.status, "reason": r.reason}
                         for r in runs if r.failed],
        "conditions": aggregate(rows, runs),
    }


def write_results(result: ExperimentResult, out_dir: str | os.PathLike[str]) -> Path:
    """DIR/runs.csv, DIR/summary.json, DIR/trajectories.json (report: sim.experiment.report)."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    columns = CSV_COLUMNS + CSV_EXTRA_COLUMNS
    with open(out / "runs.csv", "w", newline="", encoding="utf-8") as fh:
        w = csv.DictWriter(fh, fieldnames=columns)
        w.writeheader()
        for row in result.rows:
            w.writerow({k: _csv_value(v) for k, v in row.to_row().items()})
    (out / "summary.json").write_text(json.dumps(result.summary, indent=2) + "\n", encoding="utf-8")
    traj = {r.condition: {"seed": r.seed, **r.trajectory.to_row()} for r in result.runs if r.trajectory}
    (out / "trajectories.json").write_text(json.dumps(traj) + "\n", encoding="utf-8")
    return out


def _csv_value(v: Any) -> Any:
    if v is None:
        return ""
    if isinstance(v, float):
        return f"{v:.4f}"
    return v
