"""Randomised operator soak: the random scenarios of `soak.py`, with an operator at the console.

    python benchmarks/operator_soak.py --scenarios 50 --seed 0 --map hospital [--out DIR]

`soak.py` runs scripted tasks only. On a ward the operator changes things while robots meet:
raises or lowers a priority, cancels a task, pauses a robot and resumes it, takes a robot out
of service and back, presses the emergency stop and releases it (then resumes every robot, which
a release leaves held), sends a new task to a robot or to any robot, and moves a pending task to
another robot. Each scenario (``soak.ScenarioMaker``, the same scenario k as `soak.py`'s) gets
`ACTIONS` such actions at random sim times in `ACTION_WINDOW_S`, drawn from
``numpy.random.default_rng([seed, k, 1])`` and aimed at whatever the run holds at that moment
(the engine is deterministic, so a scenario and seed give the same run). Every pause, stop and
out-of-service ends within `HOLD_S`.

The JSON (stdout; progress lines on stderr):

* ``actions``: per kind, how many were applied and how many the task manager refused, and why (a
  refusal is the operator's mistake told in one line, e.g. cancelling a task that has just
  completed);
* ``command_errors``: commands that raised anything but `TaskRejected` (a bug), with the error;
* ``crashes``: runs whose engine raised (a bug), with the error;
* ``tasks``: accepted tasks by final status, ``open`` (not final when the run ended: lost, unless
  the run ran out of time), ``failed_by_reason``, and ``cancelled_unasked`` (cancelled, but not
  by one of the operator's cancels: a lost task);
* ``contacts``: robot-robot and robot-wall contact episodes, and runs with any;
* ``runs_out_of_sim_time``, and each run's longest stand (p50, p90, max);
* a line per run in ``DIR/runs.jsonl`` with ``--out``, and each run's scenario and actions in
  ``DIR/scenarios/``.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
import traceback
from collections import Counter
from concurrent.futures import Future
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from benchmarks.soak import ScenarioMaker, reason_class
from fsm.config.errors import TaskRejected
from fsm.task import TaskStatus
from sim.contract import commands as cmds
from sim.engine.engine import Engine
from sim.world.scenario import load_scenario

ACTIONS = (4, 10)  # operator actions per scenario, LO-HI
ACTION_WINDOW_S = (3.0, 120.0)  # when they come [s]
HOLD_S = (3.0, 120.0)  # how long a pause, an emergency stop or an out-of-service lasts [s]
STEP_S = 0.5  # the run is stepped this much between looks at the clock [s]
KINDS = ("reprioritise", "cancel", "pause", "out_of_service", "emergency_stop", "assign", "reassign")
RELEASE_REASON = "operator soak: released"


@dataclass
class Action:
    """One operator action due at `at_s`; `undo_at_s`: when its pause/stop/out-of-service ends."""

    at_s: float
    kind: str
    pick: float  # in [0, 1): which of the candidates it aims at, drawn up front
    value: int  # a priority, or a station index
    undo_at_s: float | None = None
    done: list[str] = field(default_factory=list)  # what was submitted, for the record


def plan_actions(rng: np.random.Generator) -> list[Action]:
    """The scenario's operator actions, in time order."""
    actions = []
    for _ in range(int(rng.integers(ACTIONS[0], ACTIONS[1] + 1))):
        at = float(rng.uniform(*ACTION_WINDOW_S))
        kind = KINDS[int(rng.integers(len(KINDS)))]
        hold = float(rng.uniform(*HOLD_S)) if kind in ("pause", "out_of_service", "emergency_stop") else None
        actions.append(Action(round(at, 2), kind, float(rng.random()), int(rng.integers(0, 1 << 30)),
                              None if hold is None else round(at + hold, 2)))
    return sorted(actions, key=lambda a: a.at_s)


class Operator:
    """Turns due actions into commands on the live run, and keeps what it asked for."""

    def __init__(self, engine: Engine, stations: list[str], task_types: list[str]) -> None:
        self.engine = engine
        self.stations = stations
        self.task_types = task_types
        self.robots = sorted(engine.robots)
        self.cancelled: set[int] = set()  # task ids the operator cancelled
        self.futures: list[tuple[str, Future[Any], cmds.Command]] = []

    def _robot_of(self, action: Action) -> str:
        """The robot `action` (and its undo) aims at."""
        return self.robots[int(action.pick * len(self.robots))]

    def _submit(self, kind: str, command: cmds.Command, action: Action) -> Future[Any]:
        future = self.engine.submit(command)
        self.futures.append((kind, future, command))
        action.done.append(repr(command))
        return future

    def act(self, action: Action) -> None:
        """Submit `action`'s commands, aimed at what the run holds now."""
        live = [t for t in self.engine.all_tasks() if not t.status.is_final]
        pending = [t for t in live if t.status is TaskStatus.PENDING]
        robot = self._robot_of(action)
        if action.kind == "reprioritise" and live:
            task = live[int(action.pick * len(live))]
            new = action.value % 10
            if new == task.priority:
                new = (new + 1) % 10
            self._submit(action.kind, cmds.Reprioritise(task.id, new), action)
        elif action.kind == "cancel" and live:
            task = live[int(action.pick * len(live))]
            self._submit(action.kind, cmds.CancelTask(task.id), action).add_done_callback(
                lambda f, tid=task.id: self.cancelled.add(tid) if f.exception() is None else None)
        elif action.kind == "pause":
            self._submit(action.kind, cmds.PauseRobot(robot), action)
        elif action.kind == "out_of_service":
            self._submit(action.kind, cmds.SetOutOfService(robot, True), action)
        elif action.kind == "emergency_stop":
            self._submit(action.kind, cmds.EmergencyStop(), action)
        elif action.kind == "assign":
            station = self.stations[action.value % len(self.stations)]
            task_type = self.task_types[(action.value // 7) % len(self.task_types)]
            target = None if action.pick < 0.3 else robot  # a third "any robot"
            self._submit(action.kind, cmds.AssignTask(target, station, action.value % 10, task_type,
                                                      wait_time_s=2.0, secure=False), action)
        elif action.kind == "reassign" and pending:
            task = pending[int(action.pick * len(pending))]
            other = [r for r in self.robots if r != task.robot_name]
            if other:
                self._submit(action.kind, cmds.ReassignTask(task.id, other[action.value % len(other)]), action)

    def undo(self, action: Action) -> None:
        """End a pause, an out-of-service or an emergency stop (a release holds every robot: resume them)."""
        robot = self._robot_of(action)
        if action.kind == "pause":
            self._submit("resume", cmds.ResumeRobot(robot), action)
        elif action.kind == "out_of_service":
            self._submit("back_in_service", cmds.SetOutOfService(robot, False), action)
        elif action.kind == "emergency_stop":
            self._submit("release", cmds.ReleaseEmergencyStop(RELEASE_REASON), action)
            for name in self.robots:
                self._submit("resume", cmds.ResumeRobot(name), action)


def run_scenario(maker: ScenarioMaker, seed: int, index: int, out: Path | None) -> dict[str, Any]:
    """One scenario with its operator actions; its line of runs.jsonl."""
    scenario = maker.make(seed, index, traffic_rules=True)
    actions = plan_actions(np.random.default_rng([seed, index, 1]))
    with tempfile.TemporaryDirectory() as tmp:
        directory = out / "scenarios" if out is not None else Path(tmp)
        directory.mkdir(parents=True, exist_ok=True)
        path = directory / f"{scenario['name']}.yaml"
        path.write_text(yaml.safe_dump(scenario, sort_keys=False), encoding="utf-8")
        engine = Engine(load_scenario(path))
    operator = Operator(engine, maker.stations, list(maker.task_types))
    record: dict[str, Any] = {"scenario": scenario["name"], "index": index, "crash": None}
    due = sorted([(a.at_s, 0, i) for i, a in enumerate(actions)] +
                 [(a.undo_at_s, 1, i) for i, a in enumerate(actions) if a.undo_at_s is not None])
    t0 = time.perf_counter()
    try:
        while not engine.timed_out and (due or not engine.finished):
            while due and due[0][0] <= engine.sim_time_s + 1e-9:
                _, undo, i = due.pop(0)
                (operator.undo if undo else operator.act)(actions[i])
            engine.step(STEP_S)
    except Exception as exc:  # a crash is what this soak looks for: record it, go on to the next run
        record["crash"] = f"{type(exc).__name__}: {exc} | {traceback.format_exc(limit=-3)!r}"
    wall_s = time.perf_counter() - t0
    record.update(_tally(engine, operator, wall_s))
    if out is not None:
        (out / "scenarios" / f"{scenario['name']}.actions.json").write_text(
            json.dumps([a.__dict__ for a in actions], indent=1), encoding="utf-8")
    engine.close()
    return record


def _tally(engine: Engine, operator: Operator, wall_s: float) -> dict[str, Any]:
    applied: Counter[str] = Counter()
    refused: Counter[str] = Counter()
    refusals: Counter[str] = Counter()
    errors = []
    for kind, future, command in operator.futures:
        if not future.done():
            continue  # submitted at the last step
        exc = future.exception()
        if exc is None:
            applied[kind] += 1
        elif isinstance(exc, TaskRejected):
            refused[kind] += 1
            refusals[f"{kind}: {reason_class(exc.problem)}"] += 1
        else:
            errors.append(f"{command!r}: {type(exc).__name__}: {exc}")
    tasks = engine.all_tasks()
    status = Counter(t.status.value for t in tasks)
    failed = Counter(reason_class(t.reason) for t in tasks if t.status is TaskStatus.FAILED)
    unasked = [t.id for t in tasks if t.status is TaskStatus.CANCELLED and t.id not in operator.cancelled]
    m = engine.metrics
    longest = max(m.task_longest_stand_s.values(), default=0.0)
    return {"sim_time_s": round(engine.sim_time_s, 2), "wall_s": round(wall_s, 2),
            "out_of_time": bool(engine.timed_out and not engine.finished),
            "applied": dict(applied), "refused": dict(refused), "refused_by_reason": dict(refusals),
            "command_errors": errors,
            "tasks": dict(status), "open": sum(1 for t in tasks if not t.status.is_final),
            "failed_by_reason": dict(failed), "cancelled_unasked": unasked,
            "robot_robot": m.robot_robot_collisions, "robot_wall": m.robot_wall_collisions,
            "longest_stand_s": round(longest, 1)}


def aggregate(runs: list[dict[str, Any]], *, map_name: str, seed: int) -> dict[str, Any]:
    """The soak's JSON (see the module docstring)."""
    def total(key: str) -> dict[str, int]:
        c: Counter[str] = Counter()
        for r in runs:
            c.update(r[key])
        return dict(sorted(c.items()))
    stands = sorted(r["longest_stand_s"] for r in runs)
    return {
        "map": map_name, "seed": seed, "scenarios": len(runs),
        "actions": {"applied": total("applied"), "refused": total("refused"),
                    "refused_by_reason": total("refused_by_reason")},
        "command_errors": [e for r in runs for e in r["command_errors"]],
        "crashes": [f"{r['scenario']}: {r['crash']}" for r in runs if r["crash"]],
        "tasks": {**total("tasks"), "open": sum(r["open"] for r in runs),
                  "failed_by_reason": total("failed_by_reason"),
                  "cancelled_unasked": sum(len(r["cancelled_unasked"]) for r in runs)},
        "contacts": {"robot_robot": sum(r["robot_robot"] for r in runs),
                     "robot_wall": sum(r["robot_wall"] for r in runs),
                     "runs_with_any": sum(1 for r in runs if r["robot_robot"] or r["robot_wall"])},
        "runs_out_of_sim_time": sum(1 for r in runs if r["out_of_time"]),
        "longest_stand_s": {"p50": _pct(stands, 50), "p90": _pct(stands, 90),
                            "max": stands[-1] if stands else None},
        "sim_s": round(sum(r["sim_time_s"] for r in runs), 1),
        "wall_s": round(sum(r["wall_s"] for r in runs), 1),
    }


def _pct(values: list[float], q: float) -> float | None:
    return round(float(np.percentile(values, q)), 1) if values else None


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--scenarios", "-n", type=int, default=50, help="how many random scenarios (default 50)")
    p.add_argument("--seed", type=int, default=0, help="soak seed (scenario k is soak.py's scenario k)")
    p.add_argument("--map", default="hospital", help="bundled map name or a map.yaml (default hospital)")
    p.add_argument("--out", type=Path, help="keep DIR/scenarios/ and DIR/runs.jsonl")
    p.add_argument("--first", type=int, default=0, help="start at scenario K (re-run one: --first K -n 1)")
    args = p.parse_args(argv)
    if args.scenarios < 1:
        p.error("--scenarios must be at least 1")
    maker = ScenarioMaker(args.map, (2, 8), (1, 4))
    runs = []
    if args.out is not None:
        args.out.mkdir(parents=True, exist_ok=True)
    for k in range(args.first, args.first + args.scenarios):
        run = run_scenario(maker, args.seed, k, args.out)
        runs.append(run)
        flags = ("crash", "command_errors", "open", "cancelled_unasked", "robot_robot", "robot_wall",
                 "failed_by_reason")
        bad = {key: run[key] for key in flags if run[key]}
        print(f"[{len(runs)}/{args.scenarios}] #{k}: {sum(run['tasks'].values())} tasks, "
              f"{sum(run['applied'].values())} actions, {run['sim_time_s']:.0f} s"
              + (f"  <- {json.dumps(bad)}" if bad else ""), file=sys.stderr, flush=True)
        if args.out is not None:
            with (args.out / "runs.jsonl").open("a", encoding="utf-8") as f:
                f.write(json.dumps(run) + "\n")
    print(json.dumps(aggregate(runs, map_name=args.map, seed=args.seed), indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
