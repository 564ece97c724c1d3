"""Repeated experiments: one scenario, N seeds, three conditions, run on a process pool.

Conditions (`CONDITIONS`):

* ``rules``     -- traffic rules on (paper Sect. 4.2);
* ``no_rules``  -- rules off: robots rely on local obstacle handling alone (slow down, stop, replan);
* ``free_flow`` -- each robot alone on the map with its own tasks: the physical bound on each task's
  time and path. One engine per robot (``dataclasses.replace(scenario, robots=(robot,),
  tasks=its tasks)``); the per-robot runs of a seed are merged into one run record.

Seeds are 1..N. For any seed != 0 the engine jitters each start pose by up to
`sim.engine.world_setup.START_JITTER_M` and delays each task's release by up to `sim.engine.task_schedule.RELEASE_JITTER_S`.
The free-flow runs get exactly the jittered starts and release times of the full scenario for that
seed (read from an engine built for the full scenario, stepped until the robot's tasks are
released), then run with seed 0 (no further jitter), so each free-flow task is the same problem as
its counterpart minus the other robots.

A job is plain data (scenario path, condition, seed, robot): each worker process loads the scenario
itself and returns plain dicts. A run that raises is ``crashed``; one whose engine reaches
max_sim_time unfinished, or whose wall clock passes ``run_timeout_s``, is ``timeout``. Neither is
dropped: they are counted and listed in the summary and report.

Tasks are matched across conditions by their scenario task index (task ids differ between the
full and the per-robot runs): a run's tasks are matched to scenario tasks by (robot, goal,
priority, task type), in release order.
"""

from __future__ import annotations

import dataclasses
import logging
import math
import multiprocessing
import os
import platform
import sys
import time
import traceback
from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

log = logging.getLogger(__name__)

CONDITIONS = ("rules", "no_rules", "free_flow")
DEFAULT_SEEDS = 10
QUICK_SEEDS = 2
DEFAULT_RUN_TIMEOUT_S = 900.0
TRAJECTORY_SAMPLE_S = 0.25
FAIL_ENV = "HOSPITAL_FLEET_EXPERIMENT_FAIL"
"""Test hook: "condition:seed[,condition:seed...]" makes those runs raise (to test failure reports)."""

RUN_FINISHED, RUN_TIMEOUT, RUN_CRASHED = "finished", "timeout", "crashed"

# runs.csv: the documented leading columns, then extras.
CSV_COLUMNS = ("condition", "seed", "robot", "task_id", "priority", "status", "task_time_s", "arrival_time_s",
               "path_length_m", "yields", "passes", "robot_collisions")
CSV_EXTRA_COLUMNS = ("task_index", "goal", "task_type", "run_status", "released_s", "started_s", "arrived_s",
                     "finished_s", "task_yields", "task_passes", "after_unfinished_task", "time_ratio_to_free_flow",
                     "path_ratio_to_free_flow", "reason")


@dataclass(frozen=True)
class Job:
    """One simulation: picklable, so it crosses to a worker process."""

    scenario_path: str
    condition: str
    seed: int
    robot: str | None = None  # free_flow: the one robot on the map
    max_sim_time_s: float | None = None
    run_timeout_s: float = DEFAULT_RUN_TIMEOUT_S
    record_trajectory: bool = False

    @property
    def label(self) -> str:
        return f"{self.condition} seed {self.seed}" + (f" ({self.robot})" if self.robot else "")


class RunTimeout(Exception):
    """The run's wall-clock limit passed."""


# ---------------------------------------------------------------------------------------------- matching
def _task_key(robot: str, goal: str, priority: int, task_type: str) -> tuple:
    return (robot, goal, int(priority), task_type)


def match_scenario_indices(tasks: Sequence[Any], scheduled: Sequence[tuple[int, Any]]) -> dict[int, int]:
    """task id -> scenario task index. `scheduled`: (scenario index, ScheduledTask) pairs.

    Identical tasks (same robot, goal, priority, type) are interchangeable; they are paired in
    release order with the scenario order, so the matching is stable across conditions.
    """
    pool: dict[tuple, list[int]] = {}
    for index, st in sorted(scheduled, key=lambda p: (p[1].at_s, p[0])):
        pool.setdefault(_task_key(st.robot, st.goal, st.priority, st.task_type), []).append(index)
    out: dict[int, int] = {}
    for t in sorted(tasks, key=lambda t: (t.assigned_at if t.assigned_at is not None else math.inf, t.id)):
        candidates = pool.get(_task_key(t.robot_name, t.goal_id, t.priority, t.task_type))
        if candidates:
            out[t.id] = candidates.pop(0)
    return out


# ---------------------------------------------------------------------------------------------- one run
def _failures_from_env() -> set[tuple[str, int]]:
    spec = os.environ.get(FAIL_ENV, "").strip()
    out = set()
    for item in filter(None, (s.strip() for s in spec.split(","))):
        cond, _, seed = item.partition(":")
        try:
            out.add((cond, int(seed)))
        except ValueError:
            log.warning("%s: ignoring %r (expected CONDITION:SEED)", FAIL_ENV, item)
    return out


def _free_flow_scenario(scenario, robot: str, seed: int):
    """The scenario reduced to `robot` and its tasks, with the full run's jittered start and releases."""
    from fsm.config.fleet_config import StartPose
    from sim.engine.engine import Engine

    indices = [i for i, t in enumerate(scenario.tasks) if t.robot == robot]
    spec = next(r for r in scenario.robots if r.name == robot)
    probe = Engine(scenario, seed=seed, traffic_rules=False)
    try:
        x, y, yaw = probe.world.start_poses[robot]
        # Step the full scenario until this robot's tasks are all released, to read the jittered
        # release times (Task.assigned_at); nothing else of this probe run is used.
        scheduled = [(i, scenario.tasks[i]) for i in indices]
        last_at = max((scenario.tasks[i].at_s for i in indices), default=0.0)
        released: dict[int, float] = {}
        while True:
            mine = [t for t in probe.fleet.manager.tasks() if t.robot_name == robot]
            if len(mine) >= len(indices) or probe.sim_time_s > last_at + 5.0:
                break
            probe.step(0.5)
        for task_id, index in match_scenario_indices(mine, scheduled).items():
            task = next(t for t in mine if t.id == task_id)
            released[index] = float(task.assigned_at)
    finally:
        probe.close()
    tasks = tuple(dataclasses.replace(scenario.tasks[i], at_s=released.get(i, scenario.tasks[i].at_s))
                  for i in indices)
    robot_spec = dataclasses.replace(spec, start=StartPose(float(x), float(y), float(yaw)))
    reduced = dataclasses.replace(scenario, robots=(robot_spec,), tasks=tasks)
    return reduced, indices


def _state_entries(events: list[dict], robot: str, state: str) -> list[float]:
    return [e["t"] for e in events if e.get("event") == "state" and e.get("robot") == robot and e.get("to") == state]


def run_job(job: Job) -> dict[str, Any]:
    """Run one simulation in this process and return a plain-data record (never raises)."""
    t0 = time.perf_counter()
    record: dict[str, Any] = {"condition": job.condition, "seed": job.seed, "robot": job.robot,
                              "status": RUN_CRASHED, "reason": None, "tasks": [], "sim_time_s": None,
                              "wall_time_s": None, "robot_collisions": 0, "wall_collisions": 0,
                              "yields": {}, "passes": {}, "trajectory": None}
    engine = None
    try:
        from sim.engine.engine import Engine
        from sim.world.scenario import load_scenario

        if (job.condition, job.seed) in _failures_from_env():
            raise RuntimeError(f"deliberate failure ({FAIL_ENV})")
        scenario = load_scenario(job.scenario_path)
        if job.condition == "free_flow":
            scenario, indices = _free_flow_scenario(scenario, job.robot, job.seed)
            engine = Engine(scenario, seed=0, traffic_rules=False, max_sim_time_s=job.max_sim_time_s)
        elif job.condition in ("rules", "no_rules"):
            indices = list(range(len(scenario.tasks)))
            engine = Engine(scenario, seed=job.seed, traffic_rules=job.condition == "rules",
                            max_sim_time_s=job.max_sim_time_s)
        else:
            raise ValueError(f"unknown condition {job.condition!r}")

        def check_wall(_engine=None) -> None:
            if time.perf_counter() - t0 > job.run_timeout_s:
                raise RunTimeout(f"wall-clock limit of {job.run_timeout_s:g} s passed at sim "
                                 f"{engine.sim_time_s:.1f} s")

        trajectory = None
        try:
            if job.record_trajectory:
                trajectory = _run_recording(engine, check_wall)
            else:
                engine.run(progress=check_wall, progress_every_s=2.0)
        except RunTimeout as exc:
            record["status"], record["reason"] = RUN_TIMEOUT, str(exc)
        else:
            if engine.finished:
                record["status"] = RUN_FINISHED
            else:
                record["status"] = RUN_TIMEOUT
                record["reason"] = f"max sim time {engine.scenario.options.max_sim_time_s:g} s reached unfinished"
        record.update(_collect(engine, scenario, indices))
        record["trajectory"] = trajectory
    except Exception as exc:  # reported, never dropped
        record["status"] = RUN_CRASHED
        record["reason"] = f"{type(exc).__name__}: {exc}"
        record["traceback"] = traceback.format_exc(limit=8)
    finally:
        if engine is not None:
            try:
                engine.close()
            except Exception:  # closing must not hide the run's own result
                log.exception("closing the engine of %s failed", job.label)
        record["wall_time_s"] = round(time.perf_counter() - t0, 3)
    return record


def _run_recording(engine, check_wall: Callable[[], None]) -> dict[str, Any]:
    """Step the engine, sampling poses every TRAJECTORY_SAMPLE_S; YIELD/PASS entries interpolated."""
    names = list(engine.world.robot_names)
    times, xs, ys = [], {n: [] for n in names}, {n: [] for n in names}

    def sample(snap) -> None:
        times.append(snap.sim_time_s)
        for r in snap.robots:
            xs[r.name].append(r.x_m)
            ys[r.name].append(r.y_m)

    sample(engine.snapshot())
    while not engine.finished and not engine.timed_out:
        sample(engine.step(TRAJECTORY_SAMPLE_S))
        check_wall()
    marks = []
    for e in engine.events_log:
        if e.get("event") == "state" and e.get("to") in ("YIELD", "PASS") and e.get("robot") in xs:
            n = e["robot"]
            marks.append({"t": e["t"], "robot": n, "state": e["to"], "other": e.get("other"),
                          "x_m": float(np.interp(e["t"], times, xs[n])),
                          "y_m": float(np.interp(e["t"], times, ys[n]))})
    return {"t": times, "x": xs, "y": ys, "marks": marks}


def _collect(engine, scenario, indices: list[int]) -> dict[str, Any]:
    tasks = engine.fleet.manager.tasks()
    scheduled = [(i, st) for i, st in zip(indices, scenario.tasks)]
    index_of = match_scenario_indices(tasks, scheduled)
    events = engine.events_log
    out_tasks = []
    for t in tasks:
        started, arrived, finished = t.started_at, t.arrived_at, t.finished_at
        yields_t = _state_entries(events, t.robot_name, "YIELD")
        passes_t = _state_entries(events, t.robot_name, "PASS")
        end = finished if finished is not None else math.inf

        def within(ts: list[float]) -> int:
            return sum(1 for x in ts if started is not None and started - 1e-9 <= x <= end + 1e-9)

        completed = t.status.value == "completed"
        out_tasks.append({
            "task_id": t.id, "task_index": index_of.get(t.id), "robot": t.robot_name, "goal": t.goal_id,
            "task_type": t.task_type, "priority": t.priority, "status": t.status.value, "reason": t.reason,
            "released_s": t.assigned_at, "started_s": started, "arrived_s": arrived, "finished_s": finished,
            "task_time_s": finished - started if completed and started is not None and finished is not None else None,
            "arrival_time_s": arrived - started if arrived is not None and started is not None else None,
            "path_length_m": float(engine.metrics.task_path_length_m.get(t.id, 0.0)),
            "task_yields": within(yields_t), "task_passes": within(passes_t),
        })
    names = list(engine.world.robot_names)
    return {"tasks": out_tasks, "sim_time_s": round(engine.sim_time_s, 4),
            "robot_collisions": int(engine.metrics.robot_robot_collisions),
            "wall_collisions": int(engine.metrics.robot_wall_collisions),
            "yields": {n: int(engine.metrics.yields[n]) for n in names},
            "passes": {n: int(engine.metrics.passes[n]) for n in names}}


# ---------------------------------------------------------------------------------------------- many runs
def plan_jobs(scenario, scenario_path: str, seeds: Sequence[int], *, max_sim_time_s: float | None = None,
              run_timeout_s: float = DEFAULT_RUN_TIMEOUT_S, trajectory_seed: int | None = None) -> list[Job]:
    """Every simulation of the experiment: per seed rules, no_rules, and one free_flow per robot with tasks."""
    robots_with_tasks = [r.name for r in scenario.robots if any(t.robot == r.name for t in scenario.tasks)]
    jobs = []
    for seed in seeds:
        for cond in ("rules", "no_rules"):
            jobs.append(Job(scenario_path, cond, seed, None, max_sim_time_s, run_timeout_s,
                            record_trajectory=seed == trajectory_seed))
        for name in robots_with_tasks:
            jobs.append(Job(scenario_path, "free_flow", seed, name, max_sim_time_s, run_timeout_s))
    return jobs


class ProgressBar:
    """`[#####.....] 12/30 runs, 2 failed` on a stream, rewritten in place."""

    def __init__(self, total: int, stream=None, width: int = 30) -> None:
        self.total, self.done, self.failed = total, 0, 0
        self.stream = sys.stderr if stream is None else stream
        self.width = width

    def update(self, failed: bool) -> None:
        self.done += 1
        self.failed += int(failed)
        self.draw()

    def text(self) -> str:
        filled = int(round(self.width * self.done / self.total)) if self.total else self.width
        return f"[{'#' * filled}{'.' * (self.width - filled)}] {self.done}/{self.total} runs, {self.failed} failed"

    def draw(self) -> None:
        end = "\n" if self.done >= self.total else ""
        print("\r" + self.text(), end=end, file=self.stream, flush=True)


def _worker_init() -> None:
    """Import pybullet with stdout/stderr muted: its C banner would break the progress bar."""
    sys.stdout.flush()
    sys.stderr.flush()
    saved = [os.dup(1), os.dup(2)]
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, 1)
        os.dup2(devnull, 2)
        import pybullet  # noqa: F401
    finally:
        os.dup2(saved[0], 1)
        os.dup2(saved[1], 2)
        for fd in saved + [devnull]:
            os.close(fd)


def run_jobs(jobs: Sequence[Job], jobs_parallel: int, *, progress: ProgressBar | None = None,
             runner: Callable[[Job], dict] = run_job) -> list[dict]:
    """Run every job; `jobs_parallel` <= 1 runs inline (tests), else a spawn-context process pool.

    A worker that dies (the pool breaks) is recorded as a crash of each job it left unfinished.
    """
    results: list[dict | None] = [None] * len(jobs)

    def crashed(job: Job, reason: str) -> dict:
        return {"condition": job.condition, "seed": job.seed, "robot": job.robot, "status": RUN_CRASHED,
                "reason": reason, "tasks": [], "sim_time_s": None, "wall_time_s": None, "robot_collisions": 0,
                "wall_collisions": 0, "yields": {}, "passes": {}, "trajectory": None}

    def done(i: int, rec: dict) -> None:
        results[i] = rec
        if progress is not None:
            progress.update(rec["status"] != RUN_FINISHED)

    if jobs_parallel <= 1:
        for i, job in enumerate(jobs):
            try:
                rec = runner(job)
            except Exception as exc:  # runner is run_job (never raises) unless replaced
                rec = crashed(job, f"{type(exc).__name__}: {exc}")
            done(i, rec)
        return results  # type: ignore[return-value]

    ctx = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(max_workers=jobs_parallel, mp_context=ctx, initializer=_worker_init) as pool:
        pending = {pool.submit(runner, job): i for i, job in enumerate(jobs)}
        while pending:
            finished, _ = wait(pending, return_when=FIRST_COMPLETED)
            for fut in finished:
                i = pending.pop(fut)
                try:
                    rec = fut.result()
                except Exception as exc:  # e.g. BrokenProcessPool: the worker died
                    rec = crashed(jobs[i], f"{type(exc).__name__}: {exc}")
                done(i, rec)
    return results  # type: ignore[return-value]


def merge_free_flow(records: list[dict]) -> list[dict]:
    """One run record per (condition, seed): free_flow's per-robot runs merged."""
    out: list[dict] = []
    merged: dict[int, dict] = {}
    for rec in records:
        if rec["condition"] != "free_flow":
            out.append(rec)
            continue
        m = merged.get(rec["seed"])
        if m is None:
            m = merged[rec["seed"]] = {"condition": "free_flow", "seed": rec["seed"], "robot": None,
                                       "status": RUN_FINISHED, "reason": None, "tasks": [], "sim_time_s": 0.0,
                                       "wall_time_s": 0.0, "robot_collisions": 0, "wall_collisions": 0,
                                       "yields": {}, "passes": {}, "trajectory": None, "parts": []}
            out.append(m)
        m["parts"].append({"robot": rec["robot"], "status": rec["status"], "reason": rec["reason"]})
        if rec["status"] != RUN_FINISHED:
            # crashed beats timeout; the reasons of all failed parts are kept
            if m["status"] != RUN_CRASHED:
                m["status"] = rec["status"]
            reason = f"{rec['robot']}: {rec['reason']}"
            m["reason"] = reason if m["reason"] is None else f"{m['reason']}; {reason}"
        m["tasks"].extend(rec["tasks"])
        m["sim_time_s"] = max(m["sim_time_s"], rec["sim_time_s"] or 0.0)
        m["wall_time_s"] = round(m["wall_time_s"] + (rec["wall_time_s"] or 0.0), 3)
        m["robot_collisions"] += rec["robot_collisions"]
        m["wall_collisions"] += rec["wall_collisions"]
        m["yields"].update(rec["yields"])
        m["passes"].update(rec["passes"])
    return out


# ---------------------------------------------------------------------------------------------- aggregation
def _stats(values: Sequence[float]) -> dict[str, Any]:
    v = np.asarray([x for x in values if x is not None and math.isfinite(x)], dtype=float)
    if v.size == 0:
        return {"n": 0, "mean": None, "median": None, "p95": None}
    return {"n": int(v.size), "mean": round(float(v.mean()), 4), "median": round(float(np.median(v)), 4),
            "p95": round(float(np.percentile(v, 95)), 4)}


def task_rows(runs: list[dict], scenario) -> list[dict]:
    """runs.csv rows: one per task per run (a crashed run: one `not_run` row per scenario task it owed)."""
    ff: dict[tuple[int, int], dict] = {}
    for run in runs:
        if run["condition"] == "free_flow":
            for t in run["tasks"]:
                if t["task_index"] is not None:
                    ff[(run["seed"], t["task_index"])] = t
    rows = []
    for run in runs:
        tasks = list(run["tasks"])
        have = {t["task_index"] for t in tasks}
        owed = [i for i in range(len(scenario.tasks)) if i not in have]
        for i in owed:  # tasks the run never produced (it crashed, or ended before releasing them)
            st = scenario.tasks[i]
            tasks.append({"task_id": None, "task_index": i, "robot": st.robot, "goal": st.goal,
                          "task_type": st.task_type, "priority": st.priority, "status": "not_run",
                          "reason": run["reason"], "released_s": None, "started_s": None, "arrived_s": None,
                          "finished_s": None, "task_time_s": None, "arrival_time_s": None, "path_length_m": None,
                          "task_yields": None, "task_passes": None})
        # A task started after an earlier task of its robot ended unfinished (failed, cancelled) starts
        # somewhere else than its free-flow counterpart: no ratio for it (it could be below 1).
        broken_after: dict[str, float] = {}
        for t in tasks:
            if t["status"] in ("failed", "cancelled") and t["finished_s"] is not None:
                broken_after[t["robot"]] = min(broken_after.get(t["robot"], math.inf), t["finished_s"])
        for t in sorted(tasks, key=lambda t: (t["task_index"] if t["task_index"] is not None else 1 << 30,
                                              t["task_id"] or 0)):
            ref = ff.get((run["seed"], t["task_index"]))
            after = t["started_s"] is not None and t["started_s"] >= broken_after.get(t["robot"], math.inf) - 1e-9
            time_ratio = path_ratio = None
            if after:
                ref = None
            if ref is not None and t["task_time_s"] is not None and ref["task_time_s"]:
                time_ratio = t["task_time_s"] / ref["task_time_s"]
            if ref is not None and t["status"] == "completed" and ref["status"] == "completed" \
                    and ref["path_length_m"]:
                path_ratio = t["path_length_m"] / ref["path_length_m"]
            rows.append({
                "condition": run["condition"], "seed": run["seed"], "robot": t["robot"], "task_id": t["task_id"],
                "priority": t["priority"], "status": t["status"], "task_time_s": t["task_time_s"],
                "arrival_time_s": t["arrival_time_s"], "path_length_m": t["path_length_m"],
                "yields": run["yields"].get(t["robot"]), "passes": run["passes"].get(t["robot"]),
                "robot_collisions": run["robot_collisions"] if run["status"] != RUN_CRASHED else None,
                "task_index": t["task_index"], "goal": t["goal"], "task_type": t["task_type"],
                "run_status": run["status"], "released_s": t["released_s"], "started_s": t["started_s"],
                "arrived_s": t["arrived_s"], "finished_s": t["finished_s"], "task_yields": t["task_yields"],
                "task_passes": t["task_passes"], "after_unfinished_task": int(after),
                "time_ratio_to_free_flow": time_ratio,
                "path_ratio_to_free_flow": path_ratio, "reason": t["reason"],
            })
    return rows


def aggregate(rows: list[dict], runs: list[dict]) -> dict[str, Any]:
    """summary.json's `conditions`: per condition and priority class (and "all")."""
    out: dict[str, Any] = {}
    for cond in CONDITIONS:
        crow = [r for r in rows if r["condition"] == cond]
        cruns = [r for r in runs if r["condition"] == cond]
        classes: dict[str, list[dict]] = {"all": crow}
        for p in sorted({r["priority"] for r in crow}, reverse=True):
            classes[str(p)] = [r for r in crow if r["priority"] == p]
        by_priority = {}
        for key, rs in classes.items():
            completed = [r for r in rs if r["status"] == "completed"]
            by_priority[key] = {
                "tasks": len(rs),
                "completed": len(completed),
                "task_time_s": _stats([r["task_time_s"] for r in completed]),
                "arrival_time_s": _stats([r["arrival_time_s"] for r in completed]),
                "path_length_m": _stats([r["path_length_m"] for r in completed]),
                "time_ratio_to_free_flow": _stats([r["time_ratio_to_free_flow"] for r in rs]),
                "path_ratio_to_free_flow": _stats([r["path_ratio_to_free_flow"] for r in rs]),
            }
        ran = [r for r in cruns if r["status"] != RUN_CRASHED]
        out[cond] = {
            "runs": len(cruns),
            "runs_finished": sum(r["status"] == RUN_FINISHED for r in cruns),
            "runs_timeout": sum(r["status"] == RUN_TIMEOUT for r in cruns),
            "runs_crashed": sum(r["status"] == RUN_CRASHED for r in cruns),
            "robot_collisions": {"total": sum(r["robot_collisions"] for r in ran),
                                 "mean_per_run": round(sum(r["robot_collisions"] for r in ran) / len(ran), 3)
                                 if ran else None,
                                 "runs_with_collisions": sum(r["robot_collisions"] > 0 for r in ran)},
            "robot_wall_collisions": {"total": sum(r["wall_collisions"] for r in ran)},
            "yields": sum(sum(r["yields"].values()) for r in ran),
            "passes": sum(sum(r["passes"].values()) for r in ran),
            "by_priority": by_priority,
        }
    return out


def machine_info() -> dict[str, Any]:
    return {"platform": platform.platform(), "machine": platform.machine(), "processor": platform.processor(),
            "python": platform.python_version(), "cpu_count": os.cpu_count()}


@dataclass
class ExperimentResult:
    summary: dict[str, Any]
    rows: list[dict]
    runs: list[dict]


def run_experiment(scenario_path: str | os.PathLike[str], seeds: Sequence[int], *, jobs: int | None = None,
                   max_sim_time_s: float | None = None, run_timeout_s: float = DEFAULT_RUN_TIMEOUT_S,
                   progress: ProgressBar | bool = True, runner: Callable[[Job], dict] = run_job) -> ExperimentResult:
    """Run the whole experiment and aggregate it (no files written; see `write_results`)."""
    _worker_init()  # the parent imports pybullet too (via sim.engine.engine): mute its banner
    from sim.engine.task_schedule import RELEASE_JITTER_S
    from sim.engine.world_setup import START_JITTER_M
    from sim.world.scenario import load_scenario

    path = os.fspath(Path(scenario_path).resolve())
    scenario = load_scenario(path)
    seeds = list(seeds)
    trajectory_seed = seeds[0] if seeds else None
    plan = plan_jobs(scenario, path, seeds, max_sim_time_s=max_sim_time_s, run_timeout_s=run_timeout_s,
                     trajectory_seed=trajectory_seed)
    jobs = (os.cpu_count() or 1) if jobs is None else jobs
    bar = ProgressBar(len(plan)) if progress is True else (progress or None)
    if bar is not None:
        bar.draw()
    t0 = time.perf_counter()
    records = run_jobs(plan, min(jobs, len(plan)) if plan else 1, progress=bar, runner=runner)
    wall = time.perf_counter() - t0
    runs = merge_free_flow(records)
    rows = task_rows(runs, scenario)
    not_finished = [{"condition": r["condition"], "seed": r["seed"], "status": r["status"], "reason": r["reason"]}
                    for r in runs if r["status"] != RUN_FINISHED]
    summary = {
        "scenario": scenario.name,
        "scenario_file": path,
        "seeds": seeds,
        "conditions_run": list(CONDITIONS),
        "jobs": jobs,
        "simulations": len(plan),
        "wall_time_s": round(wall, 2),
        "cpu_time_s": round(sum(r["wall_time_s"] or 0.0 for r in records), 2),
        "machine": machine_info(),
        "seed_jitter": {"start_pose_m": START_JITTER_M, "release_time_s": RELEASE_JITTER_S,
                        "note": "seed 0 is nominal; seeds 1..N jitter starts and task releases"},
        "max_sim_time_s": max_sim_time_s or scenario.options.max_sim_time_s,
        "run_timeout_s": run_timeout_s,
        "definitions": {
            "task_time_s": "finished - started (the task's start to its finish, incl. waiting at the goal)",
            "arrival_time_s": "arrived - started",
            "yields/passes": "YIELD/PASS entries of the task's robot during the whole run",
            "robot_collisions": "robot-robot contact episodes in the whole run",
            "ratio_to_free_flow": "per task, matched to free_flow by seed and scenario task index, then aggregated; "
                                  "only completed tasks, and none started after an earlier task of the same robot "
                                  "failed or was cancelled (after_unfinished_task = 1: it starts elsewhere)",
        },
        "runs": [{k: r[k] for k in ("condition", "seed", "status", "reason", "sim_time_s", "wall_time_s",
                                    "robot_collisions", "wall_collisions")}
                 | {"tasks": len(r["tasks"]), "tasks_completed": sum(t["status"] == "completed" for t in r["tasks"])}
                 for r in runs],
        "not_finished": not_finished,
        "conditions": aggregate(rows, runs),
    }
    return ExperimentResult(summary, rows, runs)


def write_results(result: ExperimentResult, out_dir: str | os.PathLike[str]) -> Path:
    """DIR/runs.csv, DIR/summary.json, DIR/trajectories.json (report: sim.experiment.report)."""
    import csv
    import json

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    columns = CSV_COLUMNS + CSV_EXTRA_COLUMNS
    with open(out / "runs.csv", "w", newline="", encoding="utf-8") as fh:
        w = csv.DictWriter(fh, fieldnames=columns)
        w.writeheader()
        for row in result.rows:
            w.writerow({k: _csv_value(row.get(k)) for k in columns})
    (out / "summary.json").write_text(json.dumps(result.summary, indent=2) + "\n", encoding="utf-8")
    traj = {r["condition"]: {"seed": r["seed"], **r["trajectory"]} for r in result.runs if r.get("trajectory")}
    (out / "trajectories.json").write_text(json.dumps(traj) + "\n", encoding="utf-8")
    return out


def _csv_value(v: Any) -> Any:
    if v is None:
        return ""
    if isinstance(v, float):
        return f"{v:.4f}"
    return v
