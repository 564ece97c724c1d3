"""One manager per task database: the sidecar lock, its holder, and its release on SIGKILL."""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
from pathlib import Path

import pytest

from fsm.config.errors import ConfigError
from fsm.task_store import LOCK_SUFFIX, TaskStore, open_task_store

REPO = Path(__file__).resolve().parents[2]
HOLDER = ("import sys, time\n"
          "from fsm.task_store import TaskStore\n"
          "store = TaskStore(sys.argv[1])\n"
          "print('ready', flush=True)\n"
          "time.sleep(60)\n")


def test_a_second_store_on_one_file_is_refused_naming_the_holder(tmp_path) -> None:
    db = tmp_path / "tasks.db"
    with TaskStore(db):
        assert (tmp_path / ("tasks.db" + LOCK_SUFFIX)).read_text() == (
            f"pid {os.getpid()} on {socket.gethostname()}\n")
        with pytest.raises(ConfigError) as info:
            TaskStore(db)
        assert str(info.value).startswith(f"{db}: in use by another hospital-fleet (pid {os.getpid()} on ")
    with TaskStore(db):  # released by close()
        pass


@pytest.mark.skipif(not hasattr(signal, "SIGKILL"), reason="needs SIGKILL")
def test_a_sigkilled_holder_releases_the_file(tmp_path) -> None:
    db = tmp_path / "tasks.db"
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(
        p for p in (str(REPO), os.environ.get("PYTHONPATH")) if p))
    child = subprocess.Popen([sys.executable, "-c", HOLDER, str(db)], stdout=subprocess.PIPE,
                             stderr=subprocess.PIPE, text=True, env=env)
    try:
        assert child.stdout.readline().strip() == "ready", child.stderr.read()
        with pytest.raises(ConfigError, match=rf"in use by another hospital-fleet \(pid {child.pid} on "):
            TaskStore(db)
        child.send_signal(signal.SIGKILL)
        child.communicate(timeout=10)
    finally:
        if child.poll() is None:
            child.kill()
            child.communicate()
    assert child.returncode == -signal.SIGKILL
    with TaskStore(db) as store:  # the OS dropped the dead holder's lock
        assert store.next_task_id() == 1 and store.integrity_ok()


def test_a_refused_open_leaves_no_connection_behind(tmp_path) -> None:
    db = tmp_path / "tasks.db"
    db.write_text("not a database\n" * 20)
    for _ in range(2):  # the first refusal released its lock, so the second is refused the same way
        with pytest.raises(ConfigError, match="not a hospital-fleet task store"):
            TaskStore(db)


def test_open_task_store_names_the_option_when_the_file_names_no_field(tmp_path) -> None:
    db = tmp_path / "tasks.db"
    with TaskStore(db), pytest.raises(ConfigError) as info:
        open_task_store(db, "--db")
    assert str(info.value).startswith(f"{db}: --db: in use by another hospital-fleet (pid {os.getpid()} on ")
    assert info.value.field == "--db"


def test_a_store_dropped_without_close_releases_its_lock(tmp_path) -> None:
    db = tmp_path / "tasks.db"
    store = TaskStore(db)
    store._conn.close()  # what garbage collection does to the connection
    del store  # e.g. an engine that failed to build after its store was opened
    with TaskStore(db):
        pass
