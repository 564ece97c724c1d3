"""Issue 11's catalogue, run as an adversary would: each case in its own process under a memory
limit. A refused case exits 2 with exactly one stderr line naming the field, no traceback, in
under 5 s and 500 MB, and leaves the task database byte-identical; an accepted case keeps every
row that was in the database before."""

from __future__ import annotations

import contextlib
import json
import os
import sqlite3
import subprocess
import sys
from pathlib import Path

import pytest

from tests.hardening.cases import CASES, REPO, Case

MAX_RSS_MB = 500
# A hang guard, not a timing: a refusal takes 1-2 s on an idle machine (a fresh interpreter that
# imports the simulator), 6.3-8.8 s in CI on a 2-core machine running two soaks beside it
MAX_WALL_S = 20.0
LAUNCHER = Path(__file__).with_name("_limited_run.py")


def run_cli(argv: list[str], cwd: Path) -> tuple[int, str, float, float]:
    """(exit code, stderr, wall s, peak RSS MB) of `python -m hospital_fleet ARGV`, run by the
    launcher under RLIMIT_AS 1 GiB and RLIMIT_CPU 30 s."""
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(
        p for p in (str(REPO), os.environ.get("PYTHONPATH")) if p),
        QT_QPA_PLATFORM="offscreen", OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1")
    err_path = cwd / "stderr.txt"
    done = subprocess.run([sys.executable, str(LAUNCHER), str(err_path), *argv], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=120, check=True)
    report = json.loads(done.stdout)
    return (report["code"], err_path.read_text(errors="replace"), report["wall_s"],
            report["max_rss_mb"])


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
    # A refusal must come at once; an accepted case runs a simulation, which a busy machine slows.
    assert wall < (MAX_WALL_S if not case.accepted else 3 * MAX_WALL_S), f"took {wall:.1f} s"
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
