"""Durable storage of every task and an audit trail, on SQLite.

One database file holds four tables:

* `meta` (key, value): `schema` = "hospital-fleet-tasks", `schema_version`, `next_task_id`, and
  fleet state (`emergency_stopped`, `paused_robots`) the manager restores on startup;
* `tasks`: every field of `fsm.task.Task` plus `queue_seq`, the pending task's sequence number in
  its robot's queue (NULL when not queued);
* `audit`: one row per command or status change: wall time (ISO-8601 UTC), fleet time, action,
  task id, robot, operator, detail, the operator's role;
* `schedules`: recurring runs (issue 13, `fsm.schedules.Schedule`): one row per schedule, its
  `next_at_s` written in the same transaction as the task its run creates, so a restart neither
  repeats nor skips a run.

The file runs with `journal_mode=WAL` and `synchronous=FULL`: each write method is one
transaction (`BEGIN IMMEDIATE` ... `COMMIT`), durable on disk before the method returns, so a
crash or SIGKILL loses nothing that a caller was told about. Task ids come from the `next_task_id`
counter in `meta`, raised in the same transaction that inserts the task, so ids stay unique across
restarts.

One manager per database file: opening a file takes an OS lock (`fcntl.flock`, non-blocking) on
the sidecar `<db>.lock`, which holds the holder's pid and host. A second opener is refused in one
line naming the holder; the OS releases the lock when the holder exits or is killed, so a crash
never leaves the file locked. Opening checks everything before anything is written, so a refused
file is left byte-identical: a read-only file or folder, a lock another program holds, a missing
table, column or `next_task_id`, unreadable fleet state, and every stored row, held to the same
rules as input (`fsm.task_fields`). Each problem is a `ConfigError` naming the file.
"""

from __future__ import annotations

import json
import logging
import numbers
import os
import sqlite3
import threading
import weakref
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from datetime import UTC, datetime
from typing import Any

from fsm.config.errors import ConfigError, clip
from fsm.config.limits import DB_OPEN_BUSY_TIMEOUT_MS, DB_WRITE_BUSY_TIMEOUT_MS
from fsm.schedules import SCHEDULE_ROW_CHECKS, Schedule, from_problem, until_problem
from fsm.task import Task, TaskStatus
from fsm.task_fields import (
    name_problem,
    priority_problem,
    time_problem,
    wait_time_problem,
)
from fsm.task_store_access import LOCK_SUFFIX, check_writable, explain_sqlite_error, take_file_lock

__all__ = [
    "LOCK_SUFFIX",
    "SCHEMA_NAME",
    "SCHEMA_VERSION",
    "AuditEntry",
    "AuditRow",
    "TaskStore",
    "open_task_store",
]

logger = logging.getLogger(__name__)

SCHEMA_NAME = "hospital-fleet-tasks"
SCHEMA_VERSION = 2
"""1: the first round. 2: tasks gain deadline_s, secure, pin_hash, origin, schedule_id and lose
the status CHECK (statuses are checked on load, so a new status needs no table rebuild); audit
gains role; a schedules table. A version-1 file is upgraded in place on open."""

_TASK_COLUMNS_V1 = ("id", "goal_id", "task_type", "robot_name", "priority", "wait_time",
                    "status", "reason", "assigned_at", "started_at", "arrived_at", "finished_at")
_TASK_COLUMNS = (*_TASK_COLUMNS_V1, "deadline_s", "secure", "pin_hash", "origin", "schedule_id")
_SCHEDULE_COLUMNS = ("id", "every_s", "from_s", "until_s", "robot", "goal_id", "priority",
                     "task_type", "wait_time", "paused", "next_at_s")
_AUDIT_COLUMNS_V1 = ("id", "wall_time", "fleet_time_s", "action", "task_id", "robot", "operator",
                     "detail")

_TASKS_TABLE = """
CREATE TABLE {name} (
    id          INTEGER PRIMARY KEY,
    goal_id     TEXT    NOT NULL,
    task_type   TEXT    NOT NULL,
    robot_name  TEXT    NOT NULL,
    priority    INTEGER NOT NULL,
    wait_time   REAL,
    status      TEXT    NOT NULL,
    reason      TEXT,
    assigned_at REAL,
    started_at  REAL,
    arrived_at  REAL,
    finished_at REAL,
    queue_seq   INTEGER,
    deadline_s  REAL,
    secure      INTEGER NOT NULL DEFAULT 0,
    pin_hash    TEXT,
    origin      TEXT,
    schedule_id INTEGER
)"""
_SCHEDULES_TABLE = """
CREATE TABLE schedules (
    id          INTEGER PRIMARY KEY,
    every_s     REAL    NOT NULL,
    from_s      REAL    NOT NULL,
    until_s     REAL,
    robot       TEXT,
    goal_id     TEXT    NOT NULL,
    priority    INTEGER NOT NULL,
    task_type   TEXT    NOT NULL,
    wait_time   REAL,
    paused      INTEGER NOT NULL DEFAULT 0,
    next_at_s   REAL
)"""
_SCHEMA = f"""
CREATE TABLE meta (
    key   TEXT PRIMARY KEY,
    value TEXT NOT NULL
);
{_TASKS_TABLE.format(name="tasks")};
CREATE TABLE audit (
    id           INTEGER PRIMARY KEY AUTOINCREMENT,
    wall_time    TEXT    NOT NULL,
    fleet_time_s REAL,
    action       TEXT    NOT NULL,
    task_id      INTEGER,
    robot        TEXT,
    operator     TEXT,
    detail       TEXT,
    role         TEXT
);
CREATE INDEX audit_task ON audit (task_id);
{_SCHEDULES_TABLE}
"""
_UPGRADE_FROM_V1 = [
    # SQLite cannot drop a CHECK constraint: copy the table into one without it.
    _TASKS_TABLE.format(name="tasks_v2"),
    f"INSERT INTO tasks_v2 ({', '.join(_TASK_COLUMNS_V1)}, queue_seq) "
    f"SELECT {', '.join(_TASK_COLUMNS_V1)}, queue_seq FROM tasks",
    "DROP TABLE tasks",
    "ALTER TABLE tasks_v2 RENAME TO tasks",
    "ALTER TABLE audit ADD COLUMN role TEXT",
    _SCHEDULES_TABLE,
    "UPDATE meta SET value = '2' WHERE key = 'schema_version'",
]


@dataclass(frozen=True)
class AuditEntry:
    """An audit row to write; the store adds the id and the wall time."""

    action: str  # e.g. "assigned", "cancelled", "robot_paused" (the FleetEvent kinds)
    fleet_time_s: float | None  # fleet clock [s]
    task_id: int | None = None
    robot: str | None = None
    operator: str | None = None  # who gave the command; None for robot notifications
    detail: str | None = None
    role: str | None = None  # the operator's role ("operator", "supervisor"); None: not known


@dataclass(frozen=True)
class AuditRow:
    """An audit row as stored."""

    id: int
    wall_time: str  # ISO-8601 UTC, e.g. "2024-05-01T12:00:00.123+00:00"
    fleet_time_s: float | None
    action: str
    task_id: int | None
    robot: str | None
    operator: str | None
    detail: str | None
    role: str | None


def _utc_now_iso() -> str:
    return datetime.now(UTC).isoformat(timespec="milliseconds")


class TaskStore:
    """SQLite-backed task table and audit trail. `path=":memory:"` keeps everything in memory.

    Thread-safe (one lock around the connection). A file that is not a task store raises
    `ConfigError` naming it.
    """

    def __init__(self, path: str | os.PathLike[str] = ":memory:") -> None:
        self.path = os.fspath(path)
        self._lock = threading.RLock()
        self._lock_file: int | None = None
        if self.path != ":memory:":
            check_writable(self.path)
            self._lock_file = take_file_lock(self.path)
            if self._lock_file is not None:  # a store dropped without close() still lets go
                self._lock_finalizer = weakref.finalize(self, os.close, self._lock_file)
        try:
            self._conn = sqlite3.connect(self.path, isolation_level=None, check_same_thread=False)
        except sqlite3.Error as exc:
            self._release_file_lock()
            raise ConfigError(f"cannot open task store: {explain_sqlite_error(exc)}", file=self.path) from None
        try:
            self._open()
        except sqlite3.DatabaseError as exc:
            self._conn.close()
            self._release_file_lock()
            raise ConfigError(explain_sqlite_error(exc, "not a hospital-fleet task store"),
                              file=self.path) from None
        except BaseException:
            self._conn.close()
            self._release_file_lock()
            raise

    # -- opening ---------------------------------------------------------------------------------
    def _open(self) -> None:
        conn = self._conn
        conn.execute(f"PRAGMA busy_timeout = {DB_OPEN_BUSY_TIMEOUT_MS}")
        tables = {row[0] for row in conn.execute(
            "SELECT name FROM sqlite_master WHERE type = 'table' AND name NOT LIKE 'sqlite_%'")}
        if not tables:
            conn.execute(f"PRAGMA busy_timeout = {DB_WRITE_BUSY_TIMEOUT_MS}")
            conn.execute("PRAGMA journal_mode = WAL")
            conn.execute("PRAGMA synchronous = FULL")
            with self._transaction() as cur:  # executescript would COMMIT early
                for statement in _SCHEMA.split(";"):
                    if statement.strip():
                        cur.execute(statement)
                cur.executemany("INSERT INTO meta (key, value) VALUES (?, ?)", [
                    ("schema", SCHEMA_NAME), ("schema_version", str(SCHEMA_VERSION)),
                    ("next_task_id", "1")])
            return
        if not {"meta", "tasks", "audit"} <= tables:
            raise ConfigError("not a hospital-fleet task store (tables: "
                              f"{clip(', '.join(sorted(tables)))})", file=self.path)
        meta = dict(conn.execute("SELECT key, value FROM meta"))
        if meta.get("schema") != SCHEMA_NAME:
            raise ConfigError("not a hospital-fleet task store (no schema marker)", file=self.path)
        try:
            version = int(meta.get("schema_version", ""))
        except (TypeError, ValueError):
            raise ConfigError("task store has an unreadable schema_version", file=self.path) from None
        if version > SCHEMA_VERSION:
            raise ConfigError(f"task store schema version {version} is newer than this program "
                              f"supports ({SCHEMA_VERSION})", file=self.path)
        self._check_columns(_COLUMNS_V1 if version == 1 else _COLUMNS)
        next_id = meta.get("next_task_id")
        if not (isinstance(next_id, str) and next_id.isdigit() and int(next_id) >= 1):
            problem = "is missing" if next_id is None else f"must be an integer >= 1, got {clip(repr(next_id))}"
            raise ConfigError(f"damaged task store: {problem}", file=self.path,
                              field="meta.next_task_id")
        for key, value in meta.items():
            if isinstance(key, str) and key.startswith("state."):
                try:
                    json.loads(value)
                except (TypeError, ValueError):
                    raise ConfigError(f"damaged task store: not valid JSON: {clip(repr(value))}",
                                      file=self.path, field=f"meta.{clip(key)}") from None
        self._check_rows(version)  # every row is checked now, before anything is written
        if version >= 2:
            self.load_schedules()
        conn.execute("BEGIN IMMEDIATE")  # can we write? (another program may hold SQLite's lock)
        conn.execute("ROLLBACK")
        conn.execute(f"PRAGMA busy_timeout = {DB_WRITE_BUSY_TIMEOUT_MS}")
        conn.execute("PRAGMA journal_mode = WAL")
        conn.execute("PRAGMA synchronous = FULL")
        if version == 1:
            with self._transaction() as cur:
                for statement in _UPGRADE_FROM_V1:
                    cur.execute(statement)
            logger.info("%s: task store upgraded from schema version 1 to %d", self.path,
                        SCHEMA_VERSION)

    def _check_rows(self, version: int) -> None:
        if version >= 2:
            self.load_tasks()
            return
        with self._lock:  # a version-1 row has only the first round's columns
            rows = self._conn.execute(
                f"SELECT {', '.join(_TASK_COLUMNS_V1)}, queue_seq FROM tasks").fetchall()
        for row in rows:
            values = dict(zip(_TASK_COLUMNS_V1, row[:-1], strict=True))
            values.update(deadline_s=None, secure=False, pin_hash=None, origin=None,
                          schedule_id=None)
            self._check_row(values, row[-1])

    def _check_columns(self, columns: dict[str, tuple[str, ...]]) -> None:
        for table, wanted in columns.items():
            have = {row[1] for row in self._conn.execute(f"PRAGMA table_info({table})")}
            missing = [c for c in wanted if c not in have]
            if missing:
                raise ConfigError(f"damaged task store: table {table} lacks column(s) "
                                  f"{clip(', '.join(missing))}", file=self.path, field=table)

    def _release_file_lock(self) -> None:
        if self._lock_file is not None:
            os.ftruncate(self._lock_file, 0)  # still ours: nobody reads a stale holder
            self._lock_finalizer()  # closes the file, which drops the flock
            self._lock_file = None

    @contextmanager
    def _transaction(self) -> Iterator[sqlite3.Cursor]:
        with self._lock:
            cur = self._conn.cursor()
            cur.execute("BEGIN IMMEDIATE")
            try:
                yield cur
            except BaseException:
                cur.execute("ROLLBACK")
                raise
            else:
                cur.execute("COMMIT")
            finally:
                cur.close()

    # -- writes ----------------------------------------------------------------------------------
    def next_task_id(self) -> int:
        """The id the next inserted task should take (not reserved; `insert_task` raises it)."""
        with self._lock:
            (value,) = self._conn.execute(
                "SELECT value FROM meta WHERE key = 'next_task_id'").fetchone()
            return int(value)

    def write(self, *, insert: Iterable[tuple[Task, int | None]] = (),
              update: Iterable[tuple[Task, int | None]] = (),
              audit: Iterable[AuditEntry] = (), state: dict[str, Any] | None = None,
              schedules: Iterable[tuple[int, Schedule | None]] = ()) -> None:
        """Apply several changes in one transaction: new tasks, changed tasks, audit rows,
        fleet-state values (JSON-encoded into `meta`) and schedules (id -> the schedule to store,
        or None to delete it). Either all of it is committed or nothing."""
        with self._transaction() as cur:
            for schedule_id, schedule in schedules:
                cur.execute("DELETE FROM schedules WHERE id = ?", (schedule_id,))
                if schedule is not None:
                    cur.execute(f"INSERT INTO schedules ({', '.join(_SCHEDULE_COLUMNS)}) "
                                f"VALUES ({', '.join('?' * len(_SCHEDULE_COLUMNS))})",
                                tuple(getattr(schedule, c) for c in _SCHEDULE_COLUMNS))
            for task, seq in insert:
                cur.execute(f"INSERT INTO tasks ({', '.join(_TASK_COLUMNS)}, queue_seq) "
                            f"VALUES ({', '.join('?' * (len(_TASK_COLUMNS) + 1))})",
                            (*self._task_values(task), seq))
                cur.execute("UPDATE meta SET value = CAST(MAX(CAST(value AS INTEGER), ?) AS TEXT) "
                            "WHERE key = 'next_task_id'", (task.id + 1,))
            for task, seq in update:
                cur.execute(f"UPDATE tasks SET {', '.join(c + ' = ?' for c in _TASK_COLUMNS[1:])}, "
                            "queue_seq = ? WHERE id = ?",
                            (*self._task_values(task)[1:], seq, task.id))
                if cur.rowcount != 1:
                    raise KeyError(f"task {task.id} is not in the store")
            for key, value in (state or {}).items():
                cur.execute("INSERT INTO meta (key, value) VALUES (?, ?) ON CONFLICT (key) "
                            "DO UPDATE SET value = excluded.value", (f"state.{key}", json.dumps(value)))
            rows = [(_utc_now_iso(), e.fleet_time_s, e.action, e.task_id, e.robot, e.operator,
                     e.detail, e.role) for e in audit]
            cur.executemany("INSERT INTO audit (wall_time, fleet_time_s, action, task_id, robot, "
                            "operator, detail, role) VALUES (?, ?, ?, ?, ?, ?, ?, ?)", rows)

    def insert_task(self, task: Task, queue_seq: int | None,
                    audit: AuditEntry | Iterable[AuditEntry] = ()) -> None:
        """Store a new task (its id must be unused) and its audit rows in one transaction."""
        self.write(insert=[(task, queue_seq)], audit=_entries(audit))

    def update_task(self, task: Task, queue_seq: int | None,
                    audit: AuditEntry | Iterable[AuditEntry] = ()) -> None:
        """Overwrite a stored task and add its audit rows in one transaction."""
        self.write(update=[(task, queue_seq)], audit=_entries(audit))

    def record(self, action: str, fleet_time_s: float | None = None, *, task_id: int | None = None,
               robot: str | None = None, operator: str | None = None, detail: str | None = None,
               state: dict[str, Any] | None = None, role: str | None = None) -> None:
        """Add one audit row (a command that changes no task), optionally with fleet state."""
        self.write(audit=[AuditEntry(action, fleet_time_s, task_id, robot, operator, detail, role)],
                   state=state)

    # -- reads -----------------------------------------------------------------------------------
    @staticmethod
    def _task_values(task: Task) -> tuple[Any, ...]:
        return tuple(getattr(task, c).value if c == "status" else getattr(task, c)
                     for c in _TASK_COLUMNS)

    def load_tasks(self) -> list[tuple[Task, int | None]]:
        """Every stored task with its queue sequence number, in id order. A row that breaks the
        rules input is held to (`fsm.task_fields`) is a `ConfigError` naming it and the field."""
        with self._lock:
            rows = self._conn.execute(
                f"SELECT {', '.join(_TASK_COLUMNS)}, queue_seq FROM tasks ORDER BY id").fetchall()
        out = []
        for row in rows:
            values = dict(zip(_TASK_COLUMNS, row[:-1], strict=True))
            self._check_row(values, row[-1])
            values["status"] = TaskStatus(values["status"])
            values["secure"] = bool(values["secure"])
            out.append((Task(**values), row[-1]))
        return out

    def load_schedules(self) -> list[Schedule]:
        """Every stored schedule, in id order. A row that breaks the rules input is held to
        (`fsm.schedules`) is a `ConfigError` naming it and the field."""
        with self._lock:
            rows = self._conn.execute(
                f"SELECT {', '.join(_SCHEDULE_COLUMNS)} FROM schedules ORDER BY id").fetchall()
        out = []
        for row in rows:
            values = dict(zip(_SCHEDULE_COLUMNS, row, strict=True))
            checks = [(c, check(values[c])) for c, check in SCHEDULE_ROW_CHECKS.items()]
            checks += [("id", None if _is_int(values["id"]) and values["id"] >= 1 else
                        f"must be an integer >= 1, got {clip(repr(values['id']))}"),
                       ("robot", None if values["robot"] is None else name_problem(values["robot"])),
                       ("paused", None if values["paused"] in (0, 1) else
                        f"must be 0 or 1, got {clip(repr(values['paused']))}")]
            if not from_problem(values["from_s"]):
                checks.append(("until_s", until_problem(values["until_s"], values["from_s"])))
            for column, problem in checks:
                if problem:
                    raise ConfigError(f"damaged task store: {problem}", file=self.path,
                                      field=f"schedules[id={clip(repr(values['id']))}].{column}")
            values["paused"] = bool(values["paused"])
            out.append(Schedule(**values))
        return out

    def _check_row(self, values: dict[str, Any], queue_seq: Any) -> None:
        task_id = values["id"]
        checks: list[tuple[str, Any, str | None]] = [
            ("id", task_id, None if _is_int(task_id) and task_id >= 1 else
             f"must be an integer >= 1, got {clip(repr(task_id))}"),
            ("goal_id", values["goal_id"], name_problem(values["goal_id"])),
            ("task_type", values["task_type"], name_problem(values["task_type"])),
            ("robot_name", values["robot_name"], name_problem(values["robot_name"])),
            ("priority", values["priority"], priority_problem(values["priority"])),
            ("wait_time", values["wait_time"], wait_time_problem(values["wait_time"])),
            ("status", values["status"], None if values["status"] in _STATUSES else
             f"must be one of {', '.join(_STATUSES)}, got {clip(repr(values['status']))}"),
            ("reason", values["reason"], None if values["reason"] is None
             or isinstance(values["reason"], str) else "must be empty or a text"),
            ("queue_seq", queue_seq, None if queue_seq is None or _is_int(queue_seq) else
             f"must be empty or an integer, got {clip(repr(queue_seq))}"),
            ("secure", values["secure"], None if values["secure"] in (0, 1) else
             f"must be 0 or 1, got {clip(repr(values['secure']))}"),
            ("pin_hash", values["pin_hash"], None if values["pin_hash"] is None
             or isinstance(values["pin_hash"], str) else "must be empty or a text"),
            ("origin", values["origin"], None if values["origin"] is None
             else name_problem(values["origin"])),
            ("schedule_id", values["schedule_id"], None if values["schedule_id"] is None
             or _is_int(values["schedule_id"]) else
             f"must be empty or an integer, got {clip(repr(values['schedule_id']))}"),
        ] + [(c, values[c], time_problem(values[c]))
             for c in ("assigned_at", "started_at", "arrived_at", "finished_at", "deadline_s")]
        for column, _value, problem in checks:
            if problem:
                raise ConfigError(f"damaged task store: {problem}", file=self.path,
                                  field=f"tasks[id={clip(repr(task_id))}].{column}")

    def state(self, key: str, default: Any = None) -> Any:
        """A fleet-state value stored by `write(state=...)` / `record(state=...)`."""
        with self._lock:
            row = self._conn.execute("SELECT value FROM meta WHERE key = ?",
                                     (f"state.{key}",)).fetchone()
        return default if row is None else json.loads(row[0])

    def task_ids_with_action(self, action: str) -> set[int]:
        """The ids of the tasks that have at least one audit row of `action` (one indexed query)."""
        with self._lock:
            rows = self._conn.execute("SELECT DISTINCT task_id FROM audit WHERE action = ? AND task_id IS NOT NULL",
                                      (action,)).fetchall()
        return {int(row[0]) for row in rows}

    def audit_rows(self, task_id: int | None = None) -> list[AuditRow]:
        """The audit trail in write order (only one task's rows if `task_id` is given)."""
        query = ("SELECT id, wall_time, fleet_time_s, action, task_id, robot, operator, detail, "
                 "role FROM audit")
        params: tuple[Any, ...] = ()
        if task_id is not None:
            query += " WHERE task_id = ?"
            params = (task_id,)
        with self._lock:
            rows = self._conn.execute(query + " ORDER BY id", params).fetchall()
        return [AuditRow(*row) for row in rows]

    def integrity_ok(self) -> bool:
        """`PRAGMA integrity_check` reports "ok"."""
        with self._lock:
            rows = self._conn.execute("PRAGMA integrity_check").fetchall()
        return rows == [("ok",)]

    def journal_mode(self) -> str:
        """The SQLite journal mode in effect ("wal" for files, "memory" for ":memory:")."""
        with self._lock:
            mode: str = self._conn.execute("PRAGMA journal_mode").fetchone()[0]
            return mode

    # -- lifetime --------------------------------------------------------------------------------
    def close(self) -> None:
        """Close the database and release its lock file (idempotent)."""
        with self._lock:
            self._conn.close()
            self._release_file_lock()

    def __enter__(self) -> TaskStore:
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.close()


def open_task_store(path: str | os.PathLike[str], option: str = "--db") -> TaskStore:
    """`TaskStore(path)` for a command-line option: a refusal that names no field of the file
    (locked, read-only, not a task store) names the option instead, e.g. ``tasks.db: --db: ...``."""
    try:
        return TaskStore(path)
    except ConfigError as exc:
        if exc.field:
            raise
        raise ConfigError(exc.problem, file=exc.file, line=exc.line, field=option) from None


_COLUMNS_V1 = {
    "meta": ("key", "value"),
    "tasks": (*_TASK_COLUMNS_V1, "queue_seq"),
    "audit": _AUDIT_COLUMNS_V1,
}
_COLUMNS = {
    "meta": ("key", "value"),
    "tasks": (*_TASK_COLUMNS, "queue_seq"),
    "audit": (*_AUDIT_COLUMNS_V1, "role"),
    "schedules": _SCHEDULE_COLUMNS,
}
_STATUSES = tuple(s.value for s in TaskStatus)


def _is_int(value: Any) -> bool:
    return isinstance(value, numbers.Integral) and not isinstance(value, bool)


def _entries(audit: AuditEntry | Iterable[AuditEntry]) -> list[AuditEntry]:
    return [audit] if isinstance(audit, AuditEntry) else list(audit)
