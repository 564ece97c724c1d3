"""Run a scenario over many seeds with and without traffic rules and against free flow; write a report.

    hospital-fleet experiment SCENARIO.yaml --out DIR [--seeds N] [--jobs J] [--quick]

Writes DIR/runs.csv (one row per task per run), DIR/summary.json, DIR/report.md and PNG plots.
"""

from __future__ import annotations

import argparse
import logging
import os
from pathlib import Path

log = logging.getLogger(__name__)

EXIT_OK = 0
EXIT_RUNS_FAILED = 3  # everything written, but some run crashed or timed out


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("scenario", type=Path, help="scenario YAML file, or a bundled scenario's name (paper)")
    parser.add_argument("--out", type=Path, required=True, help="output directory")
    parser.add_argument("--seeds", type=int, default=None, metavar="N",
                        help="seeds 1..N per condition (default 10; --quick: 2)")
    parser.add_argument("--jobs", type=int, default=None, metavar="J",
                        help=f"worker processes (default: all cores, {os.cpu_count()}); 1 runs inline")
    parser.add_argument("--quick", action="store_true", help="2 seeds: a look in under a minute")
    parser.add_argument("--max-sim-time", type=float, default=None, metavar="S",
                        help="override the scenario's max_sim_time [sim s]")
    parser.add_argument("--run-timeout", type=float, default=None, metavar="S",
                        help="wall-clock limit per simulation [s] (default 900)")
    parser.add_argument("--no-plots", action="store_true", help="report.md without PNG plots")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")


def run(args: argparse.Namespace) -> int:
    import math

    from fsm.config.errors import ConfigError
    from fsm.config.limits import MAX_EXPERIMENT_JOBS, MAX_EXPERIMENT_SEEDS, MAX_SIM_TIME_S
    from sim.experiment import runner as ex
    from sim.experiment.report import write_report
    from sim.experiment.results import write_results

    for name, value, top in (("--seeds", args.seeds, MAX_EXPERIMENT_SEEDS), ("--jobs", args.jobs, MAX_EXPERIMENT_JOBS)):
        if value is not None and not 1 <= value <= top:
            raise ConfigError(f"must be from 1 to {top}, got {value}", field=name)
    for name in ("max_sim_time", "run_timeout"):
        value = getattr(args, name)
        if value is not None and not (math.isfinite(value) and 0 < value <= MAX_SIM_TIME_S):
            raise ConfigError(f"must be > 0 and at most {MAX_SIM_TIME_S:g} s, got {value:g}",
                              field="--" + name.replace("_", "-"))
    n = args.seeds if args.seeds is not None else (ex.QUICK_SEEDS if args.quick else ex.DEFAULT_SEEDS)
    from sim.engine.metrics import ensure_output_dir
    from sim.world.scenario import find_scenario

    ensure_output_dir(args.out)
    result = ex.run_experiment(find_scenario(args.scenario), range(1, n + 1), jobs=args.jobs,
                               max_sim_time_s=args.max_sim_time,
                               run_timeout_s=args.run_timeout or ex.DEFAULT_RUN_TIMEOUT_S, progress=not args.quiet)
    out = write_results(result, args.out)
    report = write_report(result, out, plots=not args.no_plots)
    s = result.summary
    failed = s["not_finished"]
    print(f"{s['scenario']}: {s['simulations']} simulations ({len(s['seeds'])} seeds x 3 conditions) in "
          f"{s['wall_time_s']:.1f} s wall on {s['jobs']} workers; {len(failed)} run(s) not finished; "
          f"wrote {report}")
    return EXIT_RUNS_FAILED if failed else EXIT_OK
