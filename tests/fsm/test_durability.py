"""Durability for real: SIGKILL a process in the middle of assigning, then reopen the file."""

from __future__ import annotations

import os
import signal
import sqlite3
import subprocess
import sys
from pathlib import Path

import pytest

from fsm.config.fleet_config import FleetConfig, RobotSpec, Station
from fsm.task import TaskStatus
from fsm.task_manager import TaskManager
from fsm.task_store import TaskStore

REPO = Path(__file__).resolve().parents[2]
CHILD = Path(__file__).with_name("_assign_child.py")
KILL_AFTER = 30


def config(robots=("r1", "r2")) -> FleetConfig:
    return FleetConfig({"lab": Station("lab", 0.0, 0.0, None, "Lab"),
                        "ward": Station("ward", 5.0, 0.0, None, "Ward")},
                       {r: RobotSpec(r, "tiago_base", "lab") for r in robots}, ("delivery",))


@pytest.mark.skipif(not hasattr(signal, "SIGKILL"), reason="needs SIGKILL")
def test_sigkill_while_assigning_loses_nothing_that_was_reported(tmp_path) -> None:
    db = tmp_path / "tasks.db"
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(
        p for p in (str(REPO), os.environ.get("PYTHONPATH")) if p))
    child = subprocess.Popen([sys.executable, str(CHILD), str(db)], stdout=subprocess.PIPE,
                             stderr=subprocess.PIPE, text=True, env=env, cwd=tmp_path)
    printed: list[int] = []
    try:
        assert child.stdout.readline().strip() == "ready", child.stderr.read()
        while len(printed) < KILL_AFTER:
            line = child.stdout.readline()
            assert line, f"child ended early: {child.stderr.read()}"
            printed.append(int(line))
        child.send_signal(signal.SIGKILL)  # while it is still assigning
        # the reader's buffer first, then the pipe to its end: `communicate` reads the pipe's fd
        # and skips lines `readline` has already buffered (under load, the child writes ahead)
        rest = child.stdout.read()
        child.wait(timeout=10)
    finally:
        if child.poll() is None:
            child.kill()
            child.communicate()
        child.stdout.close()
        child.stderr.close()
    assert child.returncode == -signal.SIGKILL
    lines = rest.split("\n")
    printed += [int(x) for x in lines[:-1]]  # the last piece may be a half-written line
    assert len(set(printed)) == len(printed)

    with TaskManager(config(), TaskStore(db), clock=lambda: 1.0) as manager:
        ids = [t.id for t in manager.tasks()]
        assert set(printed) <= set(ids), "a task the child reported as assigned is missing"
        assert len(ids) == len(set(ids))
        assert len(ids) - len(printed) <= 1, "more tasks than could have been committed"
        assert ids == list(range(1, len(ids) + 1))
        assert manager._store.integrity_ok()
        queued = manager.queue("r1") + manager.queue("r2")
        assert sorted(t.id for t in queued) == ids
        assert manager.assign("r1", "lab", 5, "delivery").id == len(ids) + 1
    conn = sqlite3.connect(db)
    try:
        assert conn.execute("PRAGMA integrity_check").fetchall() == [("ok",)]
        assert conn.execute("SELECT COUNT(*), COUNT(DISTINCT id) FROM tasks").fetchone() == \
            (len(ids) + 1, len(ids) + 1)
    finally:
        conn.close()


def test_restart_restores_statuses_and_exact_queue_order(tmp_path) -> None:
    db = tmp_path / "tasks.db"
    with TaskManager(config(), TaskStore(db), clock=lambda: 1.0) as first:
        done = first.assign("r1", "lab", 5, "delivery")
        first.notify_started(done.id)
        first.notify_executed(done.id)
        cancelled = first.assign("r1", "lab", 5, "delivery")
        first.cancel(cancelled.id, "not needed")
        failed = first.assign("r2", "lab", 5, "delivery")
        first.notify_started(failed.id)
        first.notify_failed(failed.id, "door closed")
        running = first.assign("r1", "ward", 4, "delivery")
        same = [first.assign("r1", "lab", 4, "delivery") for _ in range(2)]
        high = first.assign("r1", "lab", 9, "delivery")
        low = first.assign("r1", "lab", 0, "delivery")
        first.notify_started(high.id)
        first.notify_executed(high.id)
        first.notify_started(running.id)
        first.notify_arrived(running.id)
        first.reprioritise(same[0].id, 2)
        first.reprioritise(same[0].id, 4)  # same[0] to the back of priority 4
        before = [t.id for t in first.queue("r1")]
        assert before == [same[1].id, same[0].id, low.id]
    with TaskManager(config(), TaskStore(db), clock=lambda: 2.0) as second:
        status = {t.id: t.status for t in second.tasks()}
        assert status[done.id] is TaskStatus.COMPLETED
        assert status[high.id] is TaskStatus.COMPLETED
        assert status[cancelled.id] is TaskStatus.CANCELLED
        assert second.task(cancelled.id).reason == "not needed"
        assert status[failed.id] is TaskStatus.FAILED
        restored = second.task(running.id)
        assert restored.status is TaskStatus.PENDING
        assert restored.started_at is None and restored.arrived_at is None
        assert second.ongoing("r1") is None
        # the ongoing task is back at the front of its priority (4), ahead of the others of 4
        assert [t.id for t in second.queue("r1")] == [running.id, *before]
        assert second.next_task("r1").id == running.id
        assert [(e.kind, e.task.id) for e in second.restored_events] == [("restored", running.id)]
        restored_rows = [r for r in second.audit_rows(running.id) if r.action == "restored"]
        assert len(restored_rows) == 1 and restored_rows[0].fleet_time_s == 2.0
    with TaskManager(config(), TaskStore(db), clock=lambda: 3.0) as third:  # a second restart
        assert [t.id for t in third.queue("r1")] == [running.id, *before]
        assert third.restored_events == ()


def test_tasks_of_removed_robots_are_kept_but_not_queued(tmp_path, caplog) -> None:
    db = tmp_path / "tasks.db"
    with TaskManager(config(("r1", "r2")), TaskStore(db), clock=lambda: 1.0) as first:
        gone = first.assign("r2", "lab", 5, "delivery")
        first.notify_started(gone.id)
        kept = first.assign("r1", "lab", 5, "delivery")
    with TaskManager(config(("r1",)), TaskStore(db), clock=lambda: 2.0) as second:
        assert "'r2'" in caplog.text and "not in the fleet configuration" in caplog.text
        assert [t.id for t in second.tasks()] == [gone.id, kept.id]
        assert second.task(gone.id).status is TaskStatus.PENDING
        assert [t.id for t in second.queue("r1")] == [kept.id]
        with pytest.raises(ValueError):
            second.notify_started(gone.id)
        assert second.cancel(gone.id).status is TaskStatus.CANCELLED
