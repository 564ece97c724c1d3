"""Repeated experiments: one scenario, N seeds, three conditions, run on a process pool.

Conditions (`CONDITIONS`):

* ``rules``     -- traffic rules on (paper Sect. 4.2);
* ``no_rules``  -- rules off: robots rely on local obstacle handling alone (slow down, stop, replan);
* ``free_flow`` -- each robot alone on the map with its own tasks: the physical bound on each task's
  time and path. One engine per robot (``dataclasses.replace(scenario, robots=(robot,),
  tasks=its tasks)``); the per-robot runs of a seed are merged into one run record.

Seeds are 1..N. For any seed != 0 the engine jitters each start pose by up to
`sim.engine.world_setup.START_JITTER_M` and delays each task's release by up to
`sim.engine.task_schedule.RELEASE_JITTER_S`.
The free-flow runs get exactly the jittered starts and release times of the full scenario for that
seed (read from an engine built for the full scenario, stepped until the robot's tasks are
released), then run with seed 0 (no further jitter), so each free-flow task is the same problem as
its counterpart minus the other robots.

A job is plain data (scenario path, condition, seed, robot): each worker process loads the scenario
itself and returns a `RunRecord` (`sim.experiment.records`). A run that raises is ``crashed``; one
whose engine reaches max_sim_time unfinished, or whose wall clock passes ``run_timeout_s``, is
``timeout``. Neither is dropped: they are counted and listed in the summary and report. The
function that runs a job is a parameter (`run_jobs`, `run_experiment`), so a test can make chosen
runs fail.

Tasks are matched across conditions by their scenario task index (task ids differ between the
full and the per-robot runs): a run's tasks are matched to scenario tasks by (robot, goal,
priority, task type), in release order. The engine is read through `engine.metrics` (the
measurements) and `give_way_entries` (the one reader of its event log).
"""

from __future__ import annotations

import dataclasses
import importlib
import logging
import math
import multiprocessing
import os
import sys
import time
import traceback
from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np

from fsm.robot_states import RobotState
from sim.contract.events import RejectedEvent
from sim.experiment.aggregation import CONDITIONS, task_rows
from sim.experiment.progress_bar import ProgressBar
from sim.experiment.records import GiveWayMark, RunRecord, RunStatus, TaskRecord, Trajectory
from sim.experiment.results import ExperimentResult, summarise

if TYPE_CHECKING:
    from sim.contract.snapshot import Snapshot
    from sim.engine.engine import Engine
    from sim.maps.occupancy_grid import OccupancyGrid
    from sim.world.scenario import Scenario

log = logging.getLogger(__name__)

__all__ = ["CONDITIONS", "ExperimentResult", "Job", "JobRunner", "match_scenario_indices", "merge_free_flow",
           "plan_jobs", "run_experiment", "run_job", "run_jobs"]

DEFAULT_SEEDS = 10
QUICK_SEEDS = 2
DEFAULT_RUN_TIMEOUT_S = 900.0
TRAJECTORY_SAMPLE_S = 0.25
_EPS_S = 1e-9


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


JobRunner = Callable[[Job], RunRecord]
"""What runs one job: `run_job`, or a test's stand-in (it must be picklable to run on the pool)."""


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


# ---------------------------------------------------------------------------------------------- events
class GiveWayEntry(NamedTuple):
    """A robot entering YIELD or PASS at sim time `t_s` [s] (`other`: the robot it gives way to)."""

    t_s: float
    robot: str
    state: str
    other: str | None


def give_way_entries(engine: Engine) -> list[GiveWayEntry]:
    """Every YIELD / PASS entry of the run, in order: the experiment's only read of the event log."""
    return [GiveWayEntry(e["t"], e["robot"], e["to"], e.get("other")) for e in engine.events_log
            if e.get("event") == "state" and e.get("to") in (RobotState.YIELD, RobotState.PASS)]


def _entries_during(entries: Sequence[GiveWayEntry], robot: str, state: str, started_s: float | None,
                    finished_s: float | None) -> int:
    """How often `robot` entered `state` between `started_s` and `finished_s` (None: not started / still on)."""
    if started_s is None:
        return 0
    end_s = finished_s if finished_s is not None else math.inf
    return sum(1 for e in entries if e.robot == robot and e.state == state
               and started_s - _EPS_S <= e.t_s <= end_s + _EPS_S)


# ---------------------------------------------------------------------------------------------- one run
def _free_flow_scenario(scenario: Scenario, robot: str, seed: int) -> tuple[Scenario, list[int]]:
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
            mine = [t for t in probe.all_tasks() if t.robot_name == robot]
            if len(mine) >= len(indices) or probe.sim_time_s > last_at + 5.0:
                break
            probe.step(0.5)
        for task_id, index in match_scenario_indices(mine, scheduled).items():
            task = next(t for t in mine if t.id == task_id)
            if task.assigned_at is not None:
                released[index] = float(task.assigned_at)
    finally:
        probe.close()
    tasks = tuple(dataclasses.replace(scenario.tasks[i], at_s=released.get(i, scenario.tasks[i].at_s))
                  for i in indices)
    robot_spec = dataclasses.replace(spec, start=StartPose(float(x), float(y), float(yaw)))
    reduced = dataclasses.replace(scenario, robots=(robot_spec,), tasks=tasks)
    return reduced, indices


def _build_engine(job: Job) -> tuple[Engine, Scenario, list[int]]:
    """(engine, the scenario it runs, the scenario task index of each of its tasks) for `job`."""
    from sim.engine.engine import Engine
    from sim.world.scenario import load_scenario

    scenario = load_scenario(job.scenario_path)
    if job.condition == "free_flow":
        if job.robot is None:
            raise ValueError("a free_flow job needs its robot")
        scenario, indices = _free_flow_scenario(scenario, job.robot, job.seed)
        return Engine(scenario, seed=0, traffic_rules=False, max_sim_time_s=job.max_sim_time_s), scenario, indices
    if job.condition in ("rules", "no_rules"):
        engine = Engine(scenario, seed=job.seed, traffic_rules=job.condition == "rules",
                        max_sim_time_s=job.max_sim_time_s)
        return engine, scenario, list(range(len(scenario.tasks)))
    raise ValueError(f"unknown condition {job.condition!r}")


def run_job(job: Job) -> RunRecord:
    """Run one simulation in this process and return its record (never raises)."""
    t0 = time.perf_counter()
    record = RunRecord(job.condition, job.seed, job.robot)
    engine = None
    try:
        engine, scenario, indices = _build_engine(job)

        def check_wall(*_engine: Any) -> None:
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
            record.status, record.reason = RunStatus.TIMEOUT, str(exc)
        else:
            if engine.finished:
                record.status = RunStatus.FINISHED
            else:
                record.status = RunStatus.TIMEOUT
                record.reason = f"max sim time {engine.scenario.options.max_sim_time_s:g} s reached unfinished"
        _collect(engine, scenario, indices, record)
        record.trajectory = trajectory
    except Exception as exc:  # reported, never dropped
        record.status = RunStatus.CRASHED
        record.reason = f"{type(exc).__name__}: {exc}"
        record.traceback = traceback.format_exc(limit=8)
    finally:
        if engine is not None:
            try:
                engine.close()
            except Exception:  # closing must not hide the run's own result
                log.exception("closing the engine of %s failed", job.label)
        record.wall_time_s = round(time.perf_counter() - t0, 3)
    return record


def _run_recording(engine: Engine, check_wall: Callable[[], None]) -> Trajectory:
    """Step the engine, sampling poses every TRAJECTORY_SAMPLE_S; YIELD/PASS entries interpolated."""
    names = list(engine.world.robot_names)
    times: list[float] = []
    xs: dict[str, list[float]] = {n: [] for n in names}
    ys: dict[str, list[float]] = {n: [] for n in names}

    def sample(snap: Snapshot) -> None:
        times.append(snap.sim_time_s)
        for r in snap.robots:
            xs[r.name].append(r.x_m)
            ys[r.name].append(r.y_m)

    sample(engine.snapshot())
    while not engine.finished and not engine.timed_out:
        sample(engine.step(TRAJECTORY_SAMPLE_S))
        check_wall()
    marks = tuple(GiveWayMark(e.t_s, e.robot, e.state, e.other, float(np.interp(e.t_s, times, xs[e.robot])),
                              float(np.interp(e.t_s, times, ys[e.robot])))
                  for e in give_way_entries(engine) if e.robot in xs)
    return Trajectory(times, xs, ys, marks)


def _collect(engine: Engine, scenario: Scenario, indices: list[int], record: RunRecord) -> None:
    """Fill `record` with the engine's tasks and measurements."""
    tasks = engine.all_tasks()
    index_of = match_scenario_indices(tasks, list(zip(indices, scenario.tasks, strict=True)))
    entries = give_way_entries(engine)
    m = engine.metrics
    for t in tasks:
        started, arrived, finished = t.started_at, t.arrived_at, t.finished_at
        completed = t.status.value == "completed"
        record.tasks.append(TaskRecord(
            task_id=t.id, task_index=index_of.get(t.id), robot=t.robot_name, goal=t.goal_id,
            task_type=t.task_type, priority=t.priority, status=t.status.value, reason=t.reason,
            released_s=t.assigned_at, started_s=started, arrived_s=arrived, finished_s=finished,
            task_time_s=finished - started if completed and started is not None and finished is not None else None,
            arrival_time_s=arrived - started if arrived is not None and started is not None else None,
            path_length_m=float(m.task_path_length_m.get(t.id, 0.0)),
            task_yields=_entries_during(entries, t.robot_name, RobotState.YIELD, started, finished),
            task_passes=_entries_during(entries, t.robot_name, RobotState.PASS, started, finished),
            start_pose=m.task_start_pose.get(t.id), longest_stand_s=m.task_longest_stand_s.get(t.id)))
    record.sim_time_s = round(engine.sim_time_s, 4)
    record.robot_collisions = int(m.robot_robot_collisions)
    record.wall_collisions = int(m.robot_wall_collisions)
    record.rejected = [e.reason for e in engine.events if isinstance(e, RejectedEvent)]
    record.yields = {n: int(m.yields[n]) for n in m.robot_names}
    record.passes = {n: int(m.passes[n]) for n in m.robot_names}


# ---------------------------------------------------------------------------------------------- many runs
def plan_jobs(scenario: Scenario, scenario_path: str, seeds: Sequence[int], *, max_sim_time_s: float | None = None,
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


def _worker_init() -> None:
    """Import pybullet with stdout/stderr muted: its C banner would break the progress bar."""
    sys.stdout.flush()
    sys.stderr.flush()
    saved = [os.dup(1), os.dup(2)]
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, 1)
        os.dup2(devnull, 2)
        importlib.import_module("pybullet")  # for its banner only
    finally:
        os.dup2(saved[0], 1)
        os.dup2(saved[1], 2)
        for fd in [*saved, devnull]:
            os.close(fd)


def run_jobs(jobs: Sequence[Job], jobs_parallel: int, *, progress: ProgressBar | None = None,
             runner: JobRunner = run_job) -> list[RunRecord]:
    """Run every job; `jobs_parallel` <= 1 runs inline (tests), else a spawn-context process pool.

    A runner that raises, or a worker that dies (the pool breaks), is recorded as a crash of each
    job it left unfinished.
    """
    results: list[RunRecord | None] = [None] * len(jobs)

    def crashed(job: Job, exc: Exception) -> RunRecord:
        return RunRecord(job.condition, job.seed, job.robot, reason=f"{type(exc).__name__}: {exc}")

    def done(i: int, rec: RunRecord) -> None:
        results[i] = rec
        if progress is not None:
            progress.update(rec.failed)

    if jobs_parallel <= 1:
        for i, job in enumerate(jobs):
            try:
                rec = runner(job)
            except Exception as exc:  # run_job never raises; a replacement may
                rec = crashed(job, exc)
            done(i, rec)
    else:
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
                        rec = crashed(jobs[i], exc)
                    done(i, rec)
    return [r for r in results if r is not None]


def merge_free_flow(records: list[RunRecord]) -> list[RunRecord]:
    """One run record per (condition, seed): free_flow's per-robot runs merged."""
    out: list[RunRecord] = []
    merged: dict[int, RunRecord] = {}
    for rec in records:
        if rec.condition != "free_flow":
            out.append(rec)
            continue
        m = merged.get(rec.seed)
        if m is None:
            m = merged[rec.seed] = RunRecord("free_flow", rec.seed, status=RunStatus.FINISHED, sim_time_s=0.0,
                                             wall_time_s=0.0)
            out.append(m)
        if rec.failed:
            # crashed beats timeout; the reasons of all failed parts are kept
            if m.status != RunStatus.CRASHED:
                m.status = rec.status
            reason = f"{rec.robot}: {rec.reason}"
            m.reason = reason if m.reason is None else f"{m.reason}; {reason}"
        m.tasks.extend(rec.tasks)
        m.sim_time_s = max(m.sim_time_s or 0.0, rec.sim_time_s or 0.0)
        m.wall_time_s = round((m.wall_time_s or 0.0) + (rec.wall_time_s or 0.0), 3)
        m.robot_collisions += rec.robot_collisions
        m.wall_collisions += rec.wall_collisions
        m.rejected.extend(rec.rejected)
        m.yields.update(rec.yields)
        m.passes.update(rec.passes)
    return out


# ---------------------------------------------------------------------------------------------- the experiment
def _map_grid(scenario: Scenario) -> OccupancyGrid | None:
    """The scenario's occupancy grid, from its map alone (no world, models or physics)."""
    from fsm.config.errors import ConfigError
    from sim.maps.map_loader import load_map

    try:
        return load_map(scenario.map, scenario.base_dir).grid
    except ConfigError as exc:
        log.warning("no map under the trajectory plot: %s", exc)
        return None


def run_experiment(scenario_path: str | os.PathLike[str], seeds: Sequence[int], *, jobs: int | None = None,
                   max_sim_time_s: float | None = None, run_timeout_s: float = DEFAULT_RUN_TIMEOUT_S,
                   progress: ProgressBar | bool = True, runner: JobRunner = run_job) -> ExperimentResult:
    """Run the whole experiment and aggregate it (no files written; see `write_results`)."""
    _worker_init()  # the parent imports pybullet too (via sim.engine.engine): mute its banner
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
    summary = summarise(scenario, path, seeds, jobs=jobs, simulations=len(plan), wall_s=wall, records=records,
                        runs=runs, rows=rows, max_sim_time_s=max_sim_time_s, run_timeout_s=run_timeout_s)
    grid = _map_grid(scenario) if any(r.trajectory for r in runs) else None
    return ExperimentResult(summary, rows, runs, grid)
