"""Randomised stress run (issue 10): N random scenarios on one map, printed as one JSON object.

    python benchmarks/soak.py --scenarios 200 --seed 0 --map hospital [--no-rules] [--jobs 2]
                              [--out DIR] [--robots 2-8] [--tasks-per-robot 1-4]

Each scenario (drawn from ``numpy.random.default_rng([seed, k])``, so scenario k is the same
whatever N is) has 2-8 robots, each TIAGo Base or Ridgeback at random (at least one of each when
there are two or more robots), at random free start points (clear of walls and of each other, in
the part of the map their model can drive in), and 1-4 tasks per robot to random stations with
random priorities 0-9, release times ``at`` 0-60 s and waits 0-5 s. Rules on unless
``--no-rules``; preemption on; ``max_sim_time`` 600 s.

Two simulations per scenario, run by `sim.experiment.runner` (its `Job`, `run_job`, `run_jobs`,
process pool and progress bar; nothing of it is copied here):

* the scenario itself (condition ``rules`` or ``no_rules``);
* then free flow of the run's highest-priority task (the earliest released on a tie): the same
  robot alone on the map doing only that task, from where it stood when that task started in the
  full run, released at once (the runner's ``free_flow`` condition on a scenario reduced to that
  robot and that task). Both runs time the same trip: a task that starts while its robot is on
  the far side of the map, busy with an earlier one, is not compared with a trip from the robot's
  scenario start. Where the task never started, free flow starts at the robot's scenario start.

The JSON (stdout; progress on stderr):

* ``tasks``: total, rejected (refused at assignment: the robot does not fit to the station),
  accepted (= total - rejected), completed, failed, other (= accepted - completed - failed:
  cancelled, still queued or active when the run ended), ``completed_share`` (of the accepted),
  ``failed_by_reason`` and ``rejected_by_reason`` (numbers and station names in reasons replaced
  by N and X, so equal causes count together);
* ``contacts``: robot-robot and robot-wall contact episodes, and runs with any;
* ``runs_out_of_sim_time``, ``runs_crashed``;
* ``longest_stand_s``: each run's longest stand, the longest a robot was under way for a task
  (driving, in PASS or in YIELD) without getting nearer its station, waits for other robots
  included: p50, p90, max over the runs, and how many runs passed 60 s and 120 s. A jam that
  dissolves late shows here, though its tasks arrive (each run's line in runs.jsonl names the
  robot, the station and the priority);
* ``top_priority``: the highest-priority task of each run: how many completed, failed, and the
  ratio of its task time (start to finish) to its free-flow time: p50, p90, max, over the runs
  where both completed; ``first_task`` the same over the runs where that task was the robot's
  first;
* ``real_time_factor``: sim seconds / wall seconds of the scenario runs (each in one process).

``--out DIR`` keeps DIR/scenarios/*.yaml (re-run one with ``hospital-fleet simulate FILE --out D``
to get its events.jsonl) and DIR/runs.jsonl, one summary per scenario.
"""

from __future__ import annotations

import argparse
import json
import math
import re
import sys
import tempfile
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import numpy as np
import yaml

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from fsm.config.fleet_config import bundled_secure_task_types, bundled_task_types  # noqa: E402
from sim.engine.world_setup import PLANNING_MARGIN_M, planning_radius_m  # noqa: E402
from sim.experiment.progress_bar import ProgressBar  # noqa: E402
from sim.experiment.records import RunRecord, RunStatus  # noqa: E402
from sim.experiment.runner import Job, run_jobs  # noqa: E402
from sim.maps.map_loader import LoadedMap, bundled_map_names, load_map  # noqa: E402
from sim.motion.path_planner import GridPlanner  # noqa: E402
from sim.robots.robot_model import RobotModel, load_robot_model  # noqa: E402

MODELS = ("tiago_base", "ridgeback")
PRIORITIES = (0, 9)
RELEASE_S = (0.0, 60.0)
WAIT_S = (0.0, 5.0)
MAX_SIM_TIME_S = 600.0
START_WALL_GAP_M = 0.15  # a start keeps this much beyond the footprint's circle from walls ...
START_ROBOT_GAP_M = 0.30  # ... and from the other robots' circles
START_TRIES = 400
STAND_MARKS_S = (60, 120)  # runs whose longest stand (a task under way, no nearer its station) passed these [s]


def _range(text: str) -> tuple[int, int]:
    lo, _, hi = text.partition("-")
    a, b = int(lo), int(hi or lo)
    if not 1 <= a <= b:
        raise argparse.ArgumentTypeError(f"expected LO-HI with 1 <= LO <= HI, got {text!r}")
    return a, b


class ScenarioMaker:
    """Random scenarios on one map (see the module docstring)."""

    def __init__(self, map_name: str, robots: tuple[int, int], tasks_per_robot: tuple[int, int]) -> None:
        # a map given by path (a generated floor: benchmarks/random_floor.py) is written into the
        # scenarios absolute, since a scenario resolves its map against its own directory; the
        # scenarios are named after the map's own name, not its path
        self.map_name = map_name if map_name in bundled_map_names() else str(Path(map_name).expanduser().resolve())
        self.loaded: LoadedMap = load_map(self.map_name)
        self.robots = robots
        self.tasks_per_robot = tasks_per_robot
        self.models: dict[str, RobotModel] = {m: load_robot_model(m) for m in MODELS}
        grid = self.loaded.grid
        self.stations = sorted(self.loaded.stations)
        anchor = self.loaded.stations[self.stations[0]]
        self.anchor = (anchor.x_m, anchor.y_m)
        self.planners = {m: GridPlanner(grid, round(planning_radius_m(model, grid.resolution_m), 3), PLANNING_MARGIN_M)
                         for m, model in self.models.items()}
        clearance = grid.distance_to_obstacle_m()
        self.free_cells = {m: np.argwhere(clearance >= model.bounding_radius_m + START_WALL_GAP_M)
                           for m, model in self.models.items()}
        self.task_types = bundled_task_types()
        self.secure_types = bundled_secure_task_types()  # sent plain: the soak drives, nobody enters a PIN

    def _cell_xy(self, iy: int, ix: int) -> tuple[float, float]:
        g = self.loaded.grid
        return g.origin_x_m + (ix + 0.5) * g.resolution_m, g.origin_y_m + (iy + 0.5) * g.resolution_m

    def _start(self, rng: np.random.Generator, model: str, taken: list[tuple[float, float, float]]
               ) -> tuple[float, float, float]:
        cells = self.free_cells[model]
        radius = self.models[model].bounding_radius_m
        for _ in range(START_TRIES):
            x, y = self._cell_xy(*cells[int(rng.integers(len(cells)))])
            if any(math.hypot(x - tx, y - ty) < radius + tr + START_ROBOT_GAP_M for tx, ty, tr in taken):
                continue
            if self.planners[model].plan((x, y), self.anchor) is None:
                continue  # a pocket its model cannot drive out of
            return round(float(x), 2), round(float(y), 2), round(float(rng.uniform(-math.pi, math.pi)), 3)
        raise RuntimeError(f"no free start for a {model} after {START_TRIES} tries")

    def make(self, seed: int, index: int, traffic_rules: bool) -> dict[str, Any]:
        """Scenario `index` of soak `seed`, as the plain data of a scenario file."""
        rng = np.random.default_rng([seed, index])
        n = int(rng.integers(self.robots[0], self.robots[1] + 1))
        kinds = [MODELS[int(rng.integers(2))] for _ in range(n)]
        if n >= 2 and len(set(kinds)) == 1:
            kinds[int(rng.integers(n))] = MODELS[1] if kinds[0] == MODELS[0] else MODELS[0]
        robots, taken, tasks = [], [], []
        for i, model in enumerate(kinds):
            name = f"{'tiago' if model == 'tiago_base' else 'ridgeback'}_{i + 1}"
            x, y, yaw = self._start(rng, model, taken)
            taken.append((x, y, self.models[model].bounding_radius_m))
            robots.append({"name": name, "model": model, "start": {"x": x, "y": y, "yaw": yaw}})
            for _ in range(int(rng.integers(self.tasks_per_robot[0], self.tasks_per_robot[1] + 1))):
                task_type = self.task_types[int(rng.integers(len(self.task_types)))]
                tasks.append({"robot": name, "goal": self.stations[int(rng.integers(len(self.stations)))],
                              "priority": int(rng.integers(PRIORITIES[0], PRIORITIES[1] + 1)),
                              "task_type": task_type,
                              "wait_time": round(float(rng.uniform(*WAIT_S)), 2),
                              "at": round(float(rng.uniform(*RELEASE_S)), 2),
                              **({"secure": False} if task_type in self.secure_types else {})})
        return {"name": f"soak_{self.loaded.name}_{seed}_{index}", "map": self.map_name, "robots": robots,
                "tasks": tasks, "options": {"traffic_rules": traffic_rules, "preempt": True, "seed": 0,
                                            "max_sim_time": MAX_SIM_TIME_S}}


def top_task_index(scenario: dict[str, Any]) -> int:
    """The scenario's highest-priority task: the earliest released among the highest (then first listed)."""
    tasks = scenario["tasks"]
    return min(range(len(tasks)), key=lambda i: (-tasks[i]["priority"], tasks[i]["at"], i))


def free_flow_scenario(scenario: dict[str, Any], index: int,
                       start_pose: tuple[float, float, float] | None = None) -> dict[str, Any]:
    """`scenario` reduced to the robot of task `index` and that task alone.

    With `start_pose` (where the robot stood when the task started in the full run: x [m], y [m],
    yaw [rad]) the robot starts there and the task is released at once, so both runs drive the same
    trip; without it the robot starts at its own start and the task keeps its release time.
    """
    task = scenario["tasks"][index]
    robot = next(r for r in scenario["robots"] if r["name"] == task["robot"])
    if start_pose is not None:
        x, y, yaw = (round(float(v), 3) for v in start_pose)
        robot = {**robot, "start": {"x": x, "y": y, "yaw": yaw}}
        task = {**task, "at": 0.0}
    return {**scenario, "name": scenario["name"] + "_free_flow", "robots": [robot], "tasks": [task]}


def reason_class(reason: str | None) -> str:
    """A failure reason with station names and numbers generalised: equal causes count together."""
    text = re.sub(r"'[^']*'", "X", reason or "none")
    return re.sub(r"-?\d+(?:\.\d+)?", "N", text)


def _percentile(values: list[float], q: float) -> float | None:
    return round(float(np.percentile(values, q)), 4) if values else None


def _ratio_stats(values: list[float]) -> dict[str, Any]:
    return {"n": len(values), "p50": _percentile(values, 50), "p90": _percentile(values, 90),
            "max": round(max(values), 4) if values else None}


def summarise_run(scenario: dict[str, Any], record: RunRecord, free: RunRecord) -> dict[str, Any]:
    """One scenario's line of runs.jsonl: its counts, the top task's times and ratio."""
    top = top_task_index(scenario)
    top_spec = scenario["tasks"][top]
    tasks = record.tasks
    completed = sum(t.status == "completed" for t in tasks)
    failed = [t for t in tasks if t.status == "failed"]
    mine = next((t for t in tasks if t.task_index == top), None)
    alone = next((t for t in free.tasks if t.task_index == 0), None)
    ratio = None
    if mine and alone and mine.task_time_s is not None and alone.task_time_s:
        ratio = mine.task_time_s / alone.task_time_s
    first = min((i for i, t in enumerate(scenario["tasks"]) if t["robot"] == top_spec["robot"]),
                key=lambda i: (scenario["tasks"][i]["at"], i)) == top
    stands = [t for t in tasks if t.longest_stand_s is not None]
    stand = max(stands, key=lambda t: t.longest_stand_s or 0.0, default=None)
    return {
        "name": scenario["name"], "robots": len(scenario["robots"]), "tasks": len(scenario["tasks"]),
        "status": str(record.status), "reason": record.reason, "sim_time_s": record.sim_time_s,
        "wall_time_s": record.wall_time_s, "completed": completed, "failed": len(failed),
        "failed_reasons": [t.reason for t in failed],
        "rejected": len(record.rejected), "rejected_reasons": record.rejected,
        "robot_contacts": record.robot_collisions, "wall_contacts": record.wall_collisions,
        "longest_stand": None if stand is None else {"s": round(stand.longest_stand_s or 0.0, 1),
                                                     "robot": stand.robot, "goal": stand.goal,
                                                     "priority": stand.priority},
        "top_task": {"robot": top_spec["robot"], "goal": top_spec["goal"], "priority": top_spec["priority"],
                     "first_of_its_robot": first, "status": mine.status if mine else "not_run",
                     "reason": mine.reason if mine else None,
                     "start_pose": [round(v, 3) for v in mine.start_pose] if mine and mine.start_pose else None,
                     "task_time_s": mine.task_time_s if mine else None,
                     "free_flow_status": alone.status if alone else str(free.status),
                     "free_flow_time_s": alone.task_time_s if alone else None,
                     "ratio": None if ratio is None else round(ratio, 4)},
    }


def _count_classes(reasons: Iterable[str | None]) -> dict[str, int]:
    """How often each reason class (`reason_class`) occurs, the most frequent first."""
    counts: dict[str, int] = {}
    for reason in reasons:
        key = reason_class(reason)
        counts[key] = counts.get(key, 0) + 1
    return dict(sorted(counts.items(), key=lambda kv: -kv[1]))


def aggregate(runs: list[dict[str, Any]], *, map_name: str, seed: int, traffic_rules: bool,
              jobs: int, wall_time_s: float) -> dict[str, Any]:
    """The printed JSON (see the module docstring) from the runs.jsonl lines."""
    total = sum(r["tasks"] for r in runs)
    completed = sum(r["completed"] for r in runs)
    failed = sum(r["failed"] for r in runs)
    rejected = sum(r.get("rejected", 0) for r in runs)
    accepted = total - rejected
    by_reason = _count_classes(reason for r in runs for reason in r["failed_reasons"])
    rejected_by_reason = _count_classes(reason for r in runs for reason in r.get("rejected_reasons", []))
    ratios = [r["top_task"]["ratio"] for r in runs if r["top_task"]["ratio"] is not None]
    first = [r["top_task"]["ratio"] for r in runs
             if r["top_task"]["ratio"] is not None and r["top_task"]["first_of_its_robot"]]
    stands = [r["longest_stand"]["s"] for r in runs if r.get("longest_stand")]
    sim_s = sum(r["sim_time_s"] or 0.0 for r in runs if r["status"] != RunStatus.CRASHED)
    wall_s = sum(r["wall_time_s"] or 0.0 for r in runs if r["status"] != RunStatus.CRASHED)
    return {
        "map": map_name, "seed": seed, "scenarios": len(runs), "traffic_rules": traffic_rules, "jobs": jobs,
        "robots": sum(r["robots"] for r in runs),
        "tasks": {"total": total, "rejected": rejected, "accepted": accepted, "completed": completed,
                  "failed": failed, "other": accepted - completed - failed,
                  "completed_share": round(completed / accepted, 4) if accepted else None,
                  "failed_by_reason": by_reason, "rejected_by_reason": rejected_by_reason},
        "contacts": {"robot_robot_episodes": sum(r["robot_contacts"] for r in runs),
                     "robot_wall_episodes": sum(r["wall_contacts"] for r in runs),
                     "runs_with_robot_robot": sum(r["robot_contacts"] > 0 for r in runs),
                     "runs_with_robot_wall": sum(r["wall_contacts"] > 0 for r in runs)},
        "runs_out_of_sim_time": sum(r["status"] == RunStatus.TIMEOUT for r in runs),
        "longest_stand_s": {**_ratio_stats(stands),
                            **{f"runs_over_{s}_s": sum(v > s for v in stands) for s in STAND_MARKS_S}},
        "runs_crashed": sum(r["status"] == RunStatus.CRASHED for r in runs),
        "top_priority": {"tasks": len(runs),
                         "completed": sum(r["top_task"]["status"] == "completed" for r in runs),
                         "failed": sum(r["top_task"]["status"] == "failed" for r in runs),
                         "time_over_free_flow": _ratio_stats(ratios),
                         "first_task": _ratio_stats(first)},
        "sim_time_s": round(sim_s, 1), "run_wall_time_s": round(wall_s, 1),
        "real_time_factor": round(sim_s / wall_s, 2) if wall_s > 0 else None,
        "wall_time_s": round(wall_time_s, 1),
    }


def _write(directory: Path, scenario: dict[str, Any]) -> Path:
    path = directory / f"{scenario['name']}.yaml"
    path.write_text(yaml.safe_dump(scenario, sort_keys=False), encoding="utf-8")
    return path


def _start_pose(scenario: dict[str, Any], record: RunRecord) -> tuple[float, float, float] | None:
    """Where the robot of `scenario`'s top task stood when that task started in `record`'s run."""
    top = top_task_index(scenario)
    return next((t.start_pose for t in record.tasks if t.task_index == top), None)


def run_soak(*, scenarios: int, seed: int, map_name: str, traffic_rules: bool = True, jobs: int = 1,
             out: Path | None = None, robots: tuple[int, int] = (2, 8),
             tasks_per_robot: tuple[int, int] = (1, 4), progress: bool = True) -> dict[str, Any]:
    """Make, run and summarise the scenarios; with `out`, keep the scenario files and runs.jsonl."""
    import time

    maker = ScenarioMaker(map_name, robots, tasks_per_robot)
    condition = "rules" if traffic_rules else "no_rules"
    keep = out is not None
    directory = Path(out) / "scenarios" if keep else Path(tempfile.mkdtemp(prefix="soak_"))
    directory.mkdir(parents=True, exist_ok=True)
    made = [maker.make(seed, k, traffic_rules) for k in range(scenarios)]
    plan = [Job(str(_write(directory, s)), condition, 0) for s in made]
    bar = ProgressBar(2 * len(plan)) if progress else None
    t0 = time.perf_counter()
    records = run_jobs(plan, min(jobs, len(plan)), progress=bar)
    # Free flow second: it starts where the full run's top task started.
    reduced = [free_flow_scenario(s, top_task_index(s), _start_pose(s, r)) for s, r in zip(made, records, strict=True)]
    alone = [Job(str(_write(directory, s)), "free_flow", 0, s["robots"][0]["name"]) for s in reduced]
    free = run_jobs(alone, min(jobs, len(alone)), progress=bar)
    wall = time.perf_counter() - t0
    runs = [summarise_run(s, r, f) for s, r, f in zip(made, records, free, strict=True)]
    if keep:
        with open(Path(out) / "runs.jsonl", "w", encoding="utf-8") as fh:
            fh.writelines(json.dumps(line) + "\n" for line in runs)
    else:
        for path in directory.iterdir():
            path.unlink()
        directory.rmdir()
    return aggregate(runs, map_name=map_name, seed=seed, traffic_rules=traffic_rules, jobs=jobs,
                     wall_time_s=wall)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--scenarios", "-n", type=int, default=200, help="how many random scenarios (default 200)")
    parser.add_argument("--seed", type=int, default=0, help="soak seed (scenario k is drawn from [seed, k])")
    parser.add_argument("--map", default="hospital", help="bundled map name or a map.yaml (default hospital)")
    parser.add_argument("--no-rules", action="store_true", help="traffic rules off (the comparison)")
    parser.add_argument("--jobs", "-j", type=int, default=1, help="worker processes (default 1)")
    parser.add_argument("--out", type=Path, help="keep DIR/scenarios/*.yaml and DIR/runs.jsonl")
    parser.add_argument("--robots", type=_range, default=(2, 8), help="robots per scenario, LO-HI (2-8)")
    parser.add_argument("--tasks-per-robot", type=_range, default=(1, 4), help="tasks per robot, LO-HI (1-4)")
    args = parser.parse_args(argv)
    if args.scenarios < 1 or args.jobs < 1:
        parser.error("--scenarios and --jobs must be >= 1")
    from fsm.config.errors import FleetInputError

    try:
        result = run_soak(scenarios=args.scenarios, seed=args.seed, map_name=args.map,
                          traffic_rules=not args.no_rules, jobs=args.jobs, out=args.out, robots=args.robots,
                          tasks_per_robot=args.tasks_per_robot)
    except FleetInputError as exc:
        print(f"soak: {exc}", file=sys.stderr)
        return 2
    print(json.dumps(result, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
