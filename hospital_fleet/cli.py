"""`hospital-fleet` command line: one program, one subcommand per job.

Each subcommand lives in the package that owns it and exposes `configure(parser)` and
`run(args) -> int`; heavy imports (Qt, pybullet) happen inside `run`, so `--help` stays fast
and `simulate` never loads Qt.
"""

from __future__ import annotations

import argparse
import importlib
import logging
import sys
import typing

from fsm.config.errors import FleetInputError, one_line
from hospital_fleet._version import __version__

log = logging.getLogger(__name__)

# name -> module; a module that does not exist yet is simply not offered.
SUBCOMMANDS: dict[str, str] = {
    "console": "console.cli",
    "simulate": "sim.engine.simulate_cli",
    "experiment": "sim.experiment.cli",
    "report": "sim.shift_report.cli",
}


def _available_subcommands() -> dict[str, object]:
    found = {}
    for name, module_name in SUBCOMMANDS.items():
        try:
            found[name] = importlib.import_module(module_name)
        except ModuleNotFoundError as exc:
            if exc.name is not None and module_name.startswith(exc.name):
                continue  # not built yet
            raise
    return found


class OneLineArgumentParser(argparse.ArgumentParser):
    """An ArgumentParser whose usage errors are one line (`prog: error: ...`, exit 2), not four
    lines of usage: the same shape as every other bad input. `--help` still shows the usage."""

    def error(self, message: str) -> typing.NoReturn:
        self.exit(2, f"{self.prog}: error: {one_line(message)} (see --help)\n")


def build_parser() -> argparse.ArgumentParser:
    parser = OneLineArgumentParser(
        prog="hospital-fleet",
        description="Task manager, traffic rules and simulator for hospital transport robots.",
    )
    parser.add_argument("--version", action="version", version=f"hospital-fleet {__version__}")
    parser.add_argument("-v", "--verbose", action="count", default=0, help="more log output (-vv: debug)")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name, module in _available_subcommands().items():
        doc = (module.__doc__ or "").strip().splitlines()
        p = sub.add_parser(name, help=doc[0] if doc else None, description=doc[0] if doc else None)
        p.add_argument("--version", action="version", version=f"hospital-fleet {__version__}")
        module.configure(p)
        p.set_defaults(_run=module.run)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    logging.basicConfig(
        level=logging.WARNING - 10 * min(args.verbose, 2),
        format="%(asctime)s %(levelname)s %(name)s: %(message)s",
    )
    if not getattr(args, "_run", None):
        parser.print_help()
        return 2
    try:
        return int(args._run(args) or 0)
    except FleetInputError as exc:
        print(f"hospital-fleet {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
