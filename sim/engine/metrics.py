"""What a run produced, as files a tool can read: summary.json and events.jsonl."""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any

from fsm.config.errors import ConfigError
from fsm.deadlines import is_late
from sim.contract.events import RejectedEvent, write_jsonl
from sim.contract.real_time import real_time_factor
from sim.engine.engine import Engine


def summary(engine: Engine, wall_time_s: float) -> dict[str, Any]:
    """The run's summary (the `simulate` contract); wall-clock fields aside, deterministic."""
    sim_time = engine.sim_time_s
    m = engine.metrics
    robots = {}
    for name, r in engine.robots.items():
        robots[name] = {
            "model": r.nav.model.name,
            "path_length_m": round(m.path_length_m[name], 4),
            "final_state": r.machine.state,
            "state_time_s": {k: round(v, 4) for k, v in sorted(m.state_time_s[name].items())},
            "transitions": dict(sorted(m.state_entries[name].items())),
            "yields": m.yields[name],
            "passes": m.passes[name],
            "replans": r.nav.replans,
        }
    tasks = []
    for t in engine.fleet.manager.tasks():
        tasks.append({
            "id": t.id, "robot": t.robot_name, "goal": t.goal_id, "task_type": t.task_type,
            "priority": t.priority, "wait_time": t.wait_time, "status": t.status.value, "reason": t.reason,
            "assigned_s": t.assigned_at, "started_s": t.started_at, "arrived_s": t.arrived_at,
            "finished_s": t.finished_at, "path_length_m": round(m.task_path_length_m.get(t.id, 0.0), 4),
            "deadline_s": t.deadline_s, "late": is_late(t, sim_time),
        })
    return {
        "scenario": engine.scenario.name,
        "seed": engine.scenario.options.seed,
        "traffic_rules": engine.scenario.options.traffic_rules,
        "sim_time_s": round(sim_time, 6),
        "wall_time_s": round(wall_time_s, 3),
        "real_time_factor": round(real_time_factor(sim_time, wall_time_s), 2) if wall_time_s > 0 else None,
        "finished": engine.finished,
        "collisions": {"robot_robot": m.robot_robot_collisions, "robot_wall": m.robot_wall_collisions},
        "robots": robots,
        "tasks": tasks,
        "rejected": [e.to_record() for e in engine.events if isinstance(e, RejectedEvent)],
    }


def ensure_output_dir(out_dir: Path) -> Path:
    """Create the output directory up front, so a bad --out fails in one line before a run."""
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
    except FileExistsError:
        raise ConfigError("exists and is not a directory", file=str(out_dir), field="--out") from None
    except OSError as exc:
        raise ConfigError(f"cannot create the directory: {exc.strerror or exc}", file=str(out_dir),
                          field="--out") from None
    return out_dir


def write_outputs(engine: Engine, out_dir: Path, wall_time_s: float) -> dict[str, Any]:
    """Write DIR/summary.json and DIR/events.jsonl; returns the summary."""
    out_dir.mkdir(parents=True, exist_ok=True)
    data = summary(engine, wall_time_s)
    (out_dir / "summary.json").write_text(json.dumps(data, indent=2) + "\n", encoding="utf-8")
    with open(out_dir / "events.jsonl", "w", encoding="utf-8") as fh:
        write_jsonl(engine.events, fh)
    return data


class WallClock:
    """Wall time of a run, kept apart from the deterministic fields."""

    def __init__(self) -> None:
        self.t0 = time.perf_counter()

    def elapsed_s(self) -> float:
        return time.perf_counter() - self.t0
