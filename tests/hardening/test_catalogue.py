"""Issue 11's catalogue, run as an adversary would: each case in its own process under a memory
limit. A refused case exits 2 with exactly one stderr line naming the field, no traceback, in
under 5 s and 500 MB, and leaves the task database byte-identical; an accepted case keeps every
row that was in the database before."""

from __future__ import annotations

import contextlib
import os
import resource
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import pytest

from tests.hardening.cases import CASES, REPO, Case

MEMORY_LIMIT_BYTES = 1024 * 2**20  # address space; a runaway case dies here, not in swap
MAX_RSS_MB = 500
MAX_WALL_S = 5.0
KILL_AFTER_S = 30.0


def _limit_child() -> None:  # runs in the child between fork and exec
    resource.setrlimit(resource.RLIMIT_AS, (MEMORY_LIMIT_BYTES, MEMORY_LIMIT_BYTES))
    resource.setrlimit(resource.RLIMIT_CPU, (int(KILL_AFTER_S), int(KILL_AFTER_S)))


def run_cli(argv: list[str], cwd: Path) -> tuple[int, str, float, float]:
    """(exit code, stderr, wall s, peak RSS MB) of `python -m hospital_fleet ARGV`."""
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(
        p for p in (str(REPO), os.environ.get("PYTHONPATH")) if p),
        QT_QPA_PLATFORM="offscreen", OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1")
    err_path = cwd / "stderr.txt"
    with open(err_path, "wb") as err:
        start = time.perf_counter()
        child = subprocess.Popen([sys.executable, "-m", "hospital_fleet", *argv], cwd=cwd, env=env,
                                 stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=err,
                                 preexec_fn=_limit_child)
        while True:  # os.wait4, not Popen.wait: we want this child's own peak memory
            done, status, usage = os.wait4(child.pid, os.WNOHANG)
            if done:
                break
            if time.perf_counter() - start > KILL_AFTER_S:
                os.kill(child.pid, signal.SIGKILL)
            time.sleep(0.01)
        wall = time.perf_counter() - start
        child.returncode = os.waitstatus_to_exitcode(status)  # reaped here; Popen must not wait
    return child.returncode, err_path.read_text(errors="replace"), wall, usage.ru_maxrss / 1024


def _rows(db: Path) -> dict[int, tuple]:
    conn = sqlite3.connect(f"file:{db}?mode=ro", uri=True)
    try:
        return {row[0]: row for row in conn.execute(
            "SELECT id, goal_id, task_type, robot_name, priority, wait_time, assigned_at FROM tasks")}
    finally:
        conn.close()


def _status(db: Path) -> dict[int, tuple[str, str | None]]:
    conn = sqlite3.connect(f"file:{db}?mode=ro", uri=True)
    try:
        return {row[0]: (row[1], row[2]) for row in conn.execute("SELECT id, status, reason FROM tasks")}
    finally:
        conn.close()


@pytest.mark.parametrize("case", CASES, ids=[c.id for c in CASES])
def test_catalogue(case: Case, tmp_path: Path) -> None:
    run = case.build(tmp_path)
    before = run.db.read_bytes() if run.db is not None and run.db.is_file() else None
    rows_before = _rows(run.db) if case.accepted and run.db is not None else None
    hold = run.hold() if run.hold is not None else contextlib.nullcontext()
    try:
        with hold:
            code, err, wall, rss_mb = run_cli(run.argv, tmp_path)
    finally:
        for path in (tmp_path / "ro",):  # let pytest clean up a read-only folder
            if path.exists():
                path.chmod(0o755)
        if run.db is not None and run.db.exists() and not run.db.is_dir():
            run.db.chmod(0o644)
    lines = err.splitlines()
    assert "Traceback" not in err, err
    assert wall < MAX_WALL_S, f"took {wall:.1f} s"
    assert rss_mb < MAX_RSS_MB, f"peak {rss_mb:.0f} MB"
    if case.accepted:
        assert code == 0, err
        after = _rows(run.db)
        assert rows_before and all(after.get(i) == row for i, row in rows_before.items()), after
        for task_id, reason in case.extra.get("failed", {}).items():
            assert _status(run.db)[task_id] == ("failed", reason)
        return
    assert code == 2, err
    assert len(lines) == 1, err
    assert case.expect in lines[0], lines[0]
    assert lines[0].startswith("hospital-fleet"), lines[0]
    if before is not None:
        assert run.db.read_bytes() == before, "the database file changed"
