"""TaskStore: SQLite schema, one transaction per write, restart, and refusing foreign files."""

from __future__ import annotations

import sqlite3
from datetime import UTC, datetime

import pytest

from fsm.config.errors import ConfigError
from fsm.task import Task, TaskStatus
from fsm.task_store import SCHEMA_VERSION, AuditEntry, TaskStore


def task(task_id: int, **changes) -> Task:
    values = dict(id=task_id, goal_id="pharmacy", task_type="medication", robot_name="r1",
                  priority=5, wait_time=2.5, assigned_at=10.0)
    values.update(changes)
    return Task(**values)


@pytest.fixture
def store(tmp_path):
    s = TaskStore(tmp_path / "tasks.db")
    yield s
    s.close()


def test_file_store_uses_wal_and_full_sync(store) -> None:
    assert store.journal_mode() == "wal"
    assert store._conn.execute("PRAGMA synchronous").fetchone()[0] == 2  # FULL
    assert store.integrity_ok()


def test_round_trip_every_field(tmp_path) -> None:
    path = tmp_path / "tasks.db"
    original = task(1, status=TaskStatus.FAILED, reason="blocked", started_at=11.0,
                    arrived_at=None, finished_at=12.5)
    with TaskStore(path) as store:
        store.insert_task(original, None, AuditEntry("assigned", 10.0, 1, "r1", "alice"))
    with TaskStore(path) as store:
        assert store.load_tasks() == [(original, None)]


def test_ids_stay_unique_across_restarts(tmp_path) -> None:
    path = tmp_path / "tasks.db"
    with TaskStore(path) as store:
        assert store.next_task_id() == 1
        store.insert_task(task(1), 1)
        store.insert_task(task(2), 2)
        assert store.next_task_id() == 3
    with TaskStore(path) as store:
        assert store.next_task_id() == 3
        with pytest.raises(sqlite3.IntegrityError):
            store.insert_task(task(2), 3)
        assert store.next_task_id() == 3  # the failed insert changed nothing


def test_update_and_queue_seq(store) -> None:
    store.insert_task(task(1), 7)
    store.update_task(task(1, status=TaskStatus.ONGOING, started_at=11.0), None,
                      AuditEntry("started", 11.0, 1, "r1"))
    [(loaded, seq)] = store.load_tasks()
    assert loaded.status is TaskStatus.ONGOING and loaded.started_at == 11.0 and seq is None
    with pytest.raises(KeyError):
        store.update_task(task(42), None)


def test_write_is_all_or_nothing(store) -> None:
    store.insert_task(task(1), 1)
    with pytest.raises(KeyError):
        store.write(insert=[(task(2), 2)], update=[(task(99), None)],
                    audit=[AuditEntry("assigned", 1.0, 2)])
    assert [t.id for t, _ in store.load_tasks()] == [1]
    assert store.audit_rows() == []
    assert store.next_task_id() == 2


def test_audit_rows(store) -> None:
    store.insert_task(task(1), 1, AuditEntry("assigned", 10.0, 1, "r1", "alice"))
    store.record("emergency_stop", 12.0, operator="bob", state={"emergency_stopped": True})
    rows = store.audit_rows()
    assert [(r.action, r.fleet_time_s, r.task_id, r.robot, r.operator) for r in rows] == [
        ("assigned", 10.0, 1, "r1", "alice"), ("emergency_stop", 12.0, None, None, "bob")]
    wall = datetime.fromisoformat(rows[0].wall_time)
    assert wall.tzinfo is not None and wall.utcoffset() == UTC.utcoffset(None)
    assert [r.id for r in store.audit_rows(task_id=1)] == [rows[0].id]
    assert store.state("emergency_stopped") is True
    assert store.state("absent", "dflt") == "dflt"


def test_memory_store() -> None:
    with TaskStore() as store:
        store.insert_task(task(1), 1)
        assert store.next_task_id() == 2 and store.integrity_ok()


def test_not_a_database(tmp_path) -> None:
    path = tmp_path / "notes.db"
    path.write_text("these are not the tables you are looking for\n" * 50)
    with pytest.raises(ConfigError) as info:
        TaskStore(path)
    assert info.value.file == str(path)
    assert "not a hospital-fleet task store" in str(info.value)


def test_other_sqlite_database(tmp_path) -> None:
    path = tmp_path / "other.db"
    conn = sqlite3.connect(path)
    conn.execute("CREATE TABLE customers (id INTEGER)")
    conn.commit()
    conn.close()
    with pytest.raises(ConfigError, match=r"other\.db: not a hospital-fleet task store"):
        TaskStore(path)


def test_newer_schema_is_refused(tmp_path) -> None:
    path = tmp_path / "tasks.db"
    TaskStore(path).close()
    conn = sqlite3.connect(path)
    conn.execute("UPDATE meta SET value = ? WHERE key = 'schema_version'", (str(SCHEMA_VERSION + 1),))
    conn.commit()
    conn.close()
    with pytest.raises(ConfigError, match="newer than this program supports"):
        TaskStore(path)


def test_unopenable_path(tmp_path) -> None:
    with pytest.raises(ConfigError, match="is a directory, not a task database"):
        TaskStore(tmp_path)  # a directory


_V1_SCHEMA = """
CREATE TABLE meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE tasks (id INTEGER PRIMARY KEY, goal_id TEXT NOT NULL, task_type TEXT NOT NULL,
    robot_name TEXT NOT NULL, priority INTEGER NOT NULL, wait_time REAL,
    status TEXT NOT NULL CHECK (status IN ('pending', 'ongoing', 'completed', 'cancelled', 'failed')),
    reason TEXT, assigned_at REAL, started_at REAL, arrived_at REAL, finished_at REAL,
    queue_seq INTEGER);
CREATE TABLE audit (id INTEGER PRIMARY KEY AUTOINCREMENT, wall_time TEXT NOT NULL,
    fleet_time_s REAL, action TEXT NOT NULL, task_id INTEGER, robot TEXT, operator TEXT, detail TEXT);
INSERT INTO meta VALUES ('schema', 'hospital-fleet-tasks'), ('schema_version', '1'),
    ('next_task_id', '3');
INSERT INTO tasks VALUES (1, 'lab', 'delivery', 'r1', 7, NULL, 'pending', NULL, 5.0, NULL, NULL,
    NULL, 1);
INSERT INTO tasks VALUES (2, 'ward_a', 'linen', 'r2', 0, 2.0, 'completed', NULL, 1.0, 2.0, 9.0,
    11.0, NULL);
INSERT INTO audit VALUES (1, '2026-01-01T00:00:00.000+00:00', 5.0, 'assigned', 1, 'r1', 'ann', NULL);
"""


def test_a_version_1_file_is_upgraded_and_keeps_every_task(tmp_path) -> None:
    path = tmp_path / "old.db"
    conn = sqlite3.connect(path)
    conn.executescript(_V1_SCHEMA)
    conn.close()
    with TaskStore(path) as store:
        loaded = store.load_tasks()
        assert [(t.id, t.status, t.priority, t.deadline_s, t.secure, q) for t, q in loaded] == [
            (1, TaskStatus.PENDING, 7, None, False, 1), (2, TaskStatus.COMPLETED, 0, None, False, None)]
        assert store.next_task_id() == 3
        assert [(r.action, r.operator, r.role) for r in store.audit_rows()] == [("assigned", "ann", None)]
        # the old CHECK is gone: a returned task can be stored
        returned = loaded[0][0].copy()
        returned.status, returned.secure, returned.origin = TaskStatus.RETURNED, True, "lab"
        store.update_task(returned, None, AuditEntry("returned", 20.0, 1, "r1", "ann", role="supervisor"))
    with TaskStore(path) as store:
        assert store._conn.execute(
            "SELECT value FROM meta WHERE key = 'schema_version'").fetchone() == (str(SCHEMA_VERSION),)
        assert store.load_tasks()[0][0] == returned
        assert store.audit_rows()[-1].role == "supervisor"
