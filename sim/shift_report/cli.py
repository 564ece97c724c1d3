"""Write a shift report from a task database: report.md, tasks.csv and PNG plots.

    hospital-fleet report --db PATH --out DIR [--from T] [--to T] [--no-plots] [--quiet]

T is fleet seconds (what the task table stores: sim seconds for a simulated run) or an ISO time
(compared with the audit rows' wall time). A console database holds several runs, each starting
the sim clock at 0: give it ISO times (without --from / --to its window is on the wall clock).
The database is only read, as one consistent snapshot, so it may be the one a running console or
`simulate --db` holds.
"""

from __future__ import annotations

import argparse
import logging
import sys
from pathlib import Path

log = logging.getLogger(__name__)


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--db", type=Path, required=True, metavar="PATH",
                        help="task database (of a console, or of `simulate --db`); only read")
    parser.add_argument("--out", type=Path, required=True, metavar="DIR", help="output directory")
    parser.add_argument("--from", dest="from_t", metavar="T", default=None,
                        help="start of the window: fleet seconds, or an ISO time (default: the first task)")
    parser.add_argument("--to", dest="to_t", metavar="T", default=None,
                        help="end of the window: fleet seconds, or an ISO time (default: the last change)")
    parser.add_argument("--no-plots", action="store_true", help="report.md and tasks.csv without PNG plots")
    parser.add_argument("--quiet", action="store_true", help="no progress lines")


def _bounds(args: argparse.Namespace) -> tuple[float | None, float | None, str | None]:
    from fsm.config.errors import ConfigError
    from sim.shift_report.shift_metrics import parse_time

    values: dict[str, tuple[float, str]] = {}
    for option, text in (("--from", args.from_t), ("--to", args.to_t)):
        if text is not None:
            try:
                values[option] = parse_time(text)
            except ValueError as exc:
                raise ConfigError(str(exc), field=option) from None
    bases = {base for _, base in values.values()}
    if len(bases) > 1:
        raise ConfigError("--from and --to must both be fleet seconds or both ISO times", field="--to")
    start, end = values.get("--from"), values.get("--to")
    if start and end and end[0] < start[0]:
        raise ConfigError(f"is before --from ({args.from_t})", field="--to")
    return (start[0] if start else None, end[0] if end else None, bases.pop() if bases else None)


def run(args: argparse.Namespace) -> int:
    from sim.engine.metrics import ensure_output_dir
    from sim.shift_report.report_files import CSV_FILE, REPORT_FILE, write_csv, write_markdown
    from sim.shift_report.shift_metrics import summarise
    from sim.shift_report.task_db import read_task_db

    def progress(text: str) -> None:
        if not args.quiet:
            print(text, file=sys.stderr, flush=True)

    from_t, to_t, base = _bounds(args)
    ensure_output_dir(args.out)
    data = read_task_db(args.db)  # before any progress line: a refusal is the only line
    progress(f"read {args.db} (one read-only snapshot): {len(data.tasks)} tasks, {len(data.events)} task audit "
             "rows; computing")
    summary = summarise(data, from_t, to_t, base)
    write_csv(summary, args.out / CSV_FILE)
    plots: dict[str, str] = {}
    if not args.no_plots:
        progress("plotting (3 PNG files)")
        from sim.shift_report.shift_plots import write_plots

        try:
            plots = write_plots(summary, args.out)
        except Exception:  # a plot must not lose the numbers
            log.exception("plotting failed; the report is written without plots")
    write_markdown(summary, data, args.out / REPORT_FILE, plots)
    on_time = summary.on_time_percent
    print(f"{len(summary.lines)} tasks, {sum(summary.deliveries.values())} deliveries, on time "
          f"{'n/a' if on_time is None else f'{on_time:.1f}%'}; wrote {args.out / REPORT_FILE}, "
          f"{args.out / CSV_FILE} and {len(plots)} plots")
    return 0
