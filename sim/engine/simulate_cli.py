"""Run a scenario headless and write summary.json and events.jsonl."""

from __future__ import annotations

import argparse
import logging
import sys
from pathlib import Path

log = logging.getLogger(__name__)

EXIT_FINISHED = 0
EXIT_INVALID = 2
EXIT_TIME_RAN_OUT = 3


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("scenario", type=Path,
                        help="scenario YAML file, or a bundled scenario's name (paper, hospital)")
    parser.add_argument("--out", type=Path, required=True, help="output directory")
    parser.add_argument("--no-rules", action="store_true", help="turn the traffic rules off (baseline)")
    parser.add_argument("--seed", type=int, default=None, help="seed (0: nominal; others jitter starts and releases)")
    parser.add_argument("--max-sim-time", type=float, default=None, metavar="S", help="stop after S sim seconds")
    parser.add_argument("--max-wait-s", type=float, default=None, metavar="S",
                        help="a task below priority 9 waiting S s to start goes ahead (0: the paper's strict "
                             "order); default: the scenario's options.max_wait_s")
    parser.add_argument("--db", type=Path, metavar="PATH",
                        help="task database to run on (restores its tasks; refused while a console or "
                             "another run holds it); default: in memory")
    parser.add_argument("--quiet", action="store_true", help="no progress line")


def run(args: argparse.Namespace) -> int:
    import math

    from fsm.config.errors import ConfigError
    from fsm.config.limits import MAX_SIM_TIME_S
    from fsm.task_store import open_task_store
    from sim.world.scenario import load_scenario

    if args.seed is not None and args.seed < 0:
        raise ConfigError(f"must be >= 0, got {args.seed}", field="--seed")
    if args.max_sim_time is not None and not (math.isfinite(args.max_sim_time)
                                              and 0 < args.max_sim_time <= MAX_SIM_TIME_S):
        raise ConfigError(f"must be > 0 and at most {MAX_SIM_TIME_S:g} s, got {args.max_sim_time:g}",
                          field="--max-sim-time")
    if args.max_wait_s is not None and not (math.isfinite(args.max_wait_s)
                                            and 0 <= args.max_wait_s <= MAX_SIM_TIME_S):
        raise ConfigError(f"must be >= 0 and at most {MAX_SIM_TIME_S:g} s, got {args.max_wait_s:g}",
                          field="--max-wait-s")
    if args.db is not None and args.db.is_dir():
        raise ConfigError("is a directory, not a task database", file=str(args.db), field="--db")
    # Bad input fails here, in one line, before the engine's heavy imports (numpy, scipy, pybullet).
    scenario = load_scenario(args.scenario)
    if args.max_wait_s is not None:
        scenario = scenario.with_options(max_wait_s=args.max_wait_s)
    store = open_task_store(args.db) if args.db is not None else None  # locked, damaged: refused here
    try:
        from sim.contract.real_time import real_time_factor
        from sim.engine.engine import Engine
        from sim.engine.metrics import WallClock, ensure_output_dir, write_outputs

        ensure_output_dir(args.out)
        engine = Engine(scenario, store=store, seed=args.seed, max_sim_time_s=args.max_sim_time,
                        traffic_rules=False if args.no_rules else None)
    except BaseException:
        if store is not None:
            store.close()
        raise
    clock = WallClock()
    limit = engine.scenario.options.max_sim_time_s

    def progress(e: Engine) -> None:
        if args.quiet:
            return
        tasks = e.fleet.manager.tasks()
        done = sum(t.status.is_final for t in tasks)
        wall = clock.elapsed_s()
        rtf = real_time_factor(e.sim_time_s, wall)
        print(f"\rsim {e.sim_time_s:7.1f}/{limit:.0f} s  tasks {done}/{len(tasks)} final  "
              f"collisions {e.robot_robot_collisions}  {rtf:6.1f}x real time", end="", file=sys.stderr, flush=True)

    try:
        engine.run(progress=progress, progress_every_s=5.0)
        if not args.quiet:
            print(file=sys.stderr)
        data = write_outputs(engine, args.out, clock.elapsed_s())
    finally:
        engine.close()
    print(f"{data['scenario']}: {'finished' if data['finished'] else 'max sim time reached'} at "
          f"{data['sim_time_s']:.1f} s sim, {data['real_time_factor']}x real time, "
          f"{sum(t['status'] == 'completed' for t in data['tasks'])}/{len(data['tasks'])} tasks completed, "
          f"{data['collisions']['robot_robot']} robot-robot collisions; wrote {args.out}/summary.json")
    return EXIT_FINISHED if data["finished"] else EXIT_TIME_RAN_OUT
