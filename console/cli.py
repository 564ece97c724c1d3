"""Open the operator console (PySide6) on a scenario."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

DB_FILE_NAME = "console.sqlite3"


def default_db_path() -> Path:
    """The task database in the user's data directory (created on first use)."""
    import platformdirs

    return Path(platformdirs.user_data_dir("hospital-fleet")) / DB_FILE_NAME


def default_roles_path() -> Path:
    """The roles file in the user's config directory (`fsm.roles`; absent: everyone is a supervisor)."""
    import platformdirs

    from fsm.roles import ROLES_FILE_NAME

    return Path(platformdirs.user_config_dir("hospital-fleet")) / ROLES_FILE_NAME


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("scenario", nargs="?", type=Path, metavar="SCENARIO.yaml",
                        help="scenario file or bundled name "
                             "(default: the bundled hospital with the paper's three robots)")
    parser.add_argument("--db", type=Path, metavar="PATH",
                        help=f"task database; reopening it restores every task (default: {default_db_path()})")
    parser.add_argument("--roles", type=Path, metavar="PATH",
                        help="roles file: which OS users are supervisors and which operators; none there: "
                             f"everyone is a supervisor (default: {default_roles_path()})")
    parser.add_argument("--smoke-test", action="store_true",
                        help="open the window offscreen, run a few sim seconds with a task, close, exit 0")


def run(args: argparse.Namespace) -> int:

    from fsm.config.errors import ConfigError
    from fsm.roles import load_roles
    from fsm.task_store import open_task_store
    from sim.world.scenario import find_scenario, load_scenario

    # Bad input is reported here, in one line and before any window opens.
    if args.scenario is not None:
        args.scenario = find_scenario(args.scenario)  # a file, or a bundled name (paper, hospital)
        load_scenario(args.scenario)
    db_path = args.db if args.db is not None else default_db_path()
    if db_path.is_dir():
        raise ConfigError("is a directory, not a task database", file=str(db_path), field="--db")
    try:
        db_path.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ConfigError(f"cannot create its folder: {exc.strerror or exc}", file=str(db_path), field="--db") from None
    # A database that is damaged, read-only, or held by another console or simulate is refused
    # here, in one line naming the holder, not in the worker.
    open_task_store(db_path).close()
    roles = load_roles(args.roles if args.roles is not None else default_roles_path())  # a bad file: one line

    from console.app import ensure_application, run_smoke_test
    from console.main_window import create_main_window

    app = ensure_application(offscreen=args.smoke_test)
    window = create_main_window(args.scenario, db_path, roles=roles)
    if args.smoke_test:
        return run_smoke_test(window)
    if window.failure:  # the scenario could not be loaded: say why, where the user looks
        from PySide6.QtWidgets import QMessageBox

        print(f"hospital-fleet console: error: {window.failure}", file=sys.stderr)
        QMessageBox.critical(window, "hospital-fleet console", window.failure)
        window.close()
        return 2
    code = app.exec()
    window.shutdown()
    return int(code)
