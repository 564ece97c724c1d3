"""Reading a task database (`fsm.task_store`) for a report, without ever writing it.

The file is opened read-only (`mode=ro`) and everything is read in one SQLite read transaction,
so the report sees one consistent snapshot: every change committed before it began and nothing
after. That is safe while a console or `simulate` holds the database (their `.lock` file is not
touched; SQLite's WAL lets a reader run beside the writer); the snapshot is then as of the moment
the report started. A file that is not a task database, or from a newer program, is refused in one
line naming it (`ConfigError`, exit 2). Schema 1 and 2 files are read (a schema-1 file has no
deadlines: they read as none).
"""

from __future__ import annotations

import os
import sqlite3
from dataclasses import dataclass
from pathlib import Path

from fsm.config.errors import ConfigError, clip
from fsm.task import Task, TaskStatus
from fsm.task_store import SCHEMA_NAME, SCHEMA_VERSION

__all__ = ["AuditEvent", "ShiftData", "read_task_db"]

_COLUMNS = ("id", "goal_id", "task_type", "robot_name", "priority", "wait_time", "status", "reason",
            "assigned_at", "started_at", "arrived_at", "finished_at", "deadline_s", "secure", "origin",
            "schedule_id")
_NEW_IN_V2 = {"deadline_s", "secure", "origin", "schedule_id"}


@dataclass(frozen=True)
class AuditEvent:
    """One audit row about a task: what happened, when (fleet seconds and wall time, ISO UTC)."""

    action: str
    task_id: int
    robot: str | None
    fleet_time_s: float | None
    wall_time: str


@dataclass(frozen=True)
class ShiftData:
    """Every task and the audit rows about tasks, in id / write order."""

    path: str
    tasks: tuple[Task, ...]
    events: tuple[AuditEvent, ...]


def read_task_db(path: str | os.PathLike[str], option: str = "--db") -> ShiftData:
    """The tasks and task audit rows of the database at `path`, as one consistent snapshot."""
    name = os.fspath(path)
    if not os.path.exists(name):
        raise ConfigError("no such task database", file=name, field=option)
    if os.path.isdir(name):
        raise ConfigError("is a directory, not a task database", file=name, field=option)
    try:
        conn = sqlite3.connect(Path(name).absolute().as_uri() + "?mode=ro", uri=True, isolation_level=None)
    except sqlite3.Error as exc:
        raise ConfigError(f"cannot open the task database: {clip(str(exc))}", file=name, field=option) from None
    try:
        conn.execute("BEGIN")  # one read transaction: a snapshot of what was committed when it began
        return _read(conn, name, option)
    except sqlite3.DatabaseError as exc:
        raise ConfigError(f"not a hospital-fleet task database ({clip(str(exc))})", file=name,
                          field=option) from None
    finally:
        conn.close()


def _read(conn: sqlite3.Connection, name: str, option: str) -> ShiftData:
    tables = {r[0] for r in conn.execute("SELECT name FROM sqlite_master WHERE type = 'table'")}
    if not {"meta", "tasks", "audit"} <= tables:
        raise ConfigError("not a hospital-fleet task database (no meta, tasks and audit tables)", file=name,
                          field=option)
    meta = dict(conn.execute("SELECT key, value FROM meta"))
    if meta.get("schema") != SCHEMA_NAME:
        raise ConfigError("not a hospital-fleet task database (no schema marker)", file=name, field=option)
    version = str(meta.get("schema_version", ""))
    if not version.isdigit() or int(version) > SCHEMA_VERSION:
        raise ConfigError(f"task database schema version {clip(version)!r} is not one this program reads "
                          f"(1 to {SCHEMA_VERSION})", file=name, field=option)
    have = {r[1] for r in conn.execute("PRAGMA table_info(tasks)")}
    select = ", ".join(c if c in have or c not in _NEW_IN_V2 else "NULL" for c in _COLUMNS)
    tasks = []
    for row in conn.execute(f"SELECT {select} FROM tasks ORDER BY id"):
        values = dict(zip(_COLUMNS, row, strict=True))
        try:
            values["status"] = TaskStatus(values["status"])
        except ValueError:
            raise ConfigError(f"unknown task status {clip(repr(values['status']))}", file=name,
                              field=f"tasks[id={values['id']}].status") from None
        values["secure"] = bool(values["secure"])
        tasks.append(Task(**values))
    events = tuple(AuditEvent(*r) for r in conn.execute(
        "SELECT action, task_id, robot, fleet_time_s, wall_time FROM audit WHERE task_id IS NOT NULL ORDER BY id"))
    return ShiftData(name, tuple(tasks), events)
