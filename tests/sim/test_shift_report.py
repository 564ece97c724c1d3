"""The shift report (issue 13) from a task database this test builds, with every expected number
worked out by hand below; the files it writes; --from/--to; a database a live store holds."""

from __future__ import annotations

import csv
import sqlite3

import pytest

from fsm.config.fleet_config import FleetConfig, RobotSpec, Station
from fsm.task_manager import TaskManager
from fsm.task_store import TaskStore
from hospital_fleet.cli import main
from sim.shift_report.shift_metrics import percentile, summarise
from sim.shift_report.task_db import read_task_db

#  task  robot type        prio  assigned started  ended               deadline
#  1     r1    delivery    5     0        10       completed 50        60   on time
#  2     r1    medication  7     5        50       completed 80        70   late
#  3     r2    delivery    5     20       20       failed 40           100  counted, not on time
#  4     r2    lab_sample  3     30       -        cancelled 35        50   not counted (cancelled)
#  5     r2    delivery    9     60       60       completed 100       -    not counted (no deadline)
#  6     r1    medication  5     85       85       returned 95         200  counted, not on time
# Window 0..100 s. Assignment -> completion: 50, 75, 40 -> p50 50, p95 50 + 0.9 * 25 = 72.5.
# Waiting: 10, 45, 0, 0, 0 -> sorted 0 0 0 10 45: p50 0, p95 10 + 0.8 * 35 = 38.
# On time: 1 of 4 = 25 %. Utilisation: r1 (10..50, 50..80, 85..95) 80 / 100; r2 (20..40, 60..100) 60 / 100.


class Clock:
    now = 0.0

    def __call__(self) -> float:
        return self.now


def build_db(path) -> None:
    stations = {s: Station(s, float(i), 0.0, None, s.title()) for i, s in enumerate(("pharmacy", "lab", "ward_a"))}
    config = FleetConfig(stations, {r: RobotSpec(r, "tiago_base", "pharmacy") for r in ("r1", "r2")},
                         ("delivery", "medication", "lab_sample"))
    clock = Clock()
    m = TaskManager(config, TaskStore(path), clock=clock, operator="bob")

    def at(t: float) -> TaskManager:
        clock.now = t
        return m
    at(0).assign("r1", "lab", 5, "delivery")
    at(5).assign("r1", "ward_a", 7, "medication")
    at(10).notify_started(1)
    at(20).assign("r2", "lab", 5, "delivery")
    at(20).notify_started(3)
    at(30).assign("r2", "ward_a", 3, "lab_sample")
    at(35).cancel(4)
    at(40).notify_failed(3, "no path to lab")
    at(50).notify_executed(1)
    at(50).notify_started(2)
    at(60).assign("r2", "pharmacy", 9, "delivery")
    at(60).notify_started(5)
    at(80).notify_executed(2)
    at(85).assign("r1", "pharmacy", 5, "medication")
    at(85).notify_started(6)
    at(95).notify_failed(6, "3 wrong PINs")
    at(100).notify_executed(5)
    m.close()
    with sqlite3.connect(path) as conn:  # deadlines and the custody outcome, as those features store them
        conn.executemany("UPDATE tasks SET deadline_s = ? WHERE id = ?", [(60, 1), (70, 2), (100, 3), (50, 4),
                                                                           (200, 6)])
        conn.execute("UPDATE tasks SET status = 'returned', secure = 1 WHERE id = 6")


def read_csv(path) -> list[dict[str, str]]:
    with open(path, newline="", encoding="utf-8") as handle:
        return list(csv.DictReader(handle))


@pytest.fixture
def db(tmp_path):
    path = tmp_path / "tasks.db"
    build_db(path)
    return path


def test_percentile_is_linear_between_ranks():
    assert percentile([10, 20, 30, 40, 50], 50) == 30 and percentile([10, 20, 30, 40, 50], 95) == 48
    assert percentile([], 50) is None


def test_the_numbers_of_a_whole_shift(db):
    s = summarise(read_task_db(db))
    assert (s.window.from_t, s.window.to_t) == (0.0, 100.0)
    assert [line.task.id for line in s.lines] == [1, 2, 3, 4, 5, 6]
    assert s.status_counts == {"completed": 3, "failed": 1, "cancelled": 1, "returned": 1}
    assert s.deliveries_by_type() == {"delivery": 2, "medication": 1}
    assert s.deliveries_by_priority() == {9: 1, 7: 1, 5: 1}
    assert (s.on_time, s.on_time_counted, s.on_time_percent) == (1, 4, 25.0)
    assert sorted(s.assign_to_done_s) == [40.0, 50.0, 75.0]
    assert percentile(s.assign_to_done_s, 50) == 50.0 and percentile(s.assign_to_done_s, 95) == pytest.approx(72.5)
    assert sorted(s.wait_s) == [0.0, 0.0, 0.0, 10.0, 45.0]
    assert percentile(s.wait_s, 50) == 0.0 and percentile(s.wait_s, 95) == pytest.approx(38.0)
    assert s.utilisation == {"r1": pytest.approx(0.8), "r2": pytest.approx(0.6)}
    assert [(p.task.id, p.task.status.value, p.task.reason) for p in s.problems()] == [
        (3, "failed", "no path to lab"), (4, "cancelled", "cancelled by operator"), (6, "returned", "3 wrong PINs")]


def test_from_and_to_filter_the_tasks_and_the_utilisation_window(db):
    s = summarise(read_task_db(db), 20.0, 70.0)
    assert [line.task.id for line in s.lines] == [3, 4, 5]  # assigned at 20, 30, 60
    assert s.deliveries_by_type() == {"delivery": 1}
    assert (s.on_time, s.on_time_counted) == (0, 1)  # task 3 failed; 4 cancelled is not counted
    # r1: 10..50 and 50..80 cut to 20..70 = 30 + 20 of 50 s; r2: 20..40 and 60..100 cut = 20 + 10
    assert s.utilisation == {"r1": pytest.approx(1.0), "r2": pytest.approx(0.6)}


def test_the_cli_writes_report_csv_and_plots(db, tmp_path, capsys):
    out = tmp_path / "report"
    assert main(["report", "--db", str(db), "--out", str(out)]) == 0
    captured = capsys.readouterr()
    assert "read " in captured.err and "plotting" in captured.err  # progress lines
    assert "6 tasks, 3 deliveries, on time 25.0%" in captured.out
    for name in ("report.md", "tasks.csv", "deliveries_by_type_and_priority.png", "delivery_times.png",
                 "robot_utilisation.png"):
        assert (out / name).stat().st_size > 0, name
    assert (out / "delivery_times.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    report = (out / "report.md").read_text()
    assert "**25.0% on time**: 1 of 4 tasks" in report
    assert "| assignment → completion (completed tasks) | 3 | 50.0 | 72.5 | 75.0 |" in report
    assert "| waiting: assignment → first start | 5 | 0.0 | 38.0 | 45.0 |" in report
    assert "| r1 | 80.0% |" in report and "| r2 | 60.0% |" in report
    assert "| 6 | returned | medication | 5 | r1 | pharmacy | 3 wrong PINs |" in report
    rows = read_csv(out / "tasks.csv")
    assert [r["id"] for r in rows] == ["1", "2", "3", "4", "5", "6"]
    assert (rows[1]["wait_s"], rows[1]["assign_to_done_s"], rows[1]["on_time"]) == ("45.000", "75.000", "false")
    assert rows[4]["on_time"] == "" and rows[0]["on_time"] == "true"
    assert main(["report", "--db", str(db), "--out", str(out), "--from", "20", "--to", "70", "--quiet",
                 "--no-plots"]) == 0
    assert len(read_csv(out / "tasks.csv")) == 3


def test_iso_times_select_by_the_audit_wall_time(db, tmp_path):
    data = read_task_db(db)
    everything = summarise(data, *_iso_bounds("2000-01-01T00:00:00", "2999-01-01T00:00:00"), base="wall")
    nothing = summarise(data, *_iso_bounds("2000-01-01T00:00:00", "2000-01-02T00:00:00"), base="wall")
    assert len(everything.lines) == 6 and nothing.lines == ()
    out = tmp_path / "r"
    assert main(["report", "--db", str(db), "--out", str(out), "--from", "2000-01-01", "--quiet", "--no-plots"]) == 0
    assert len(read_csv(out / "tasks.csv")) == 6


def _iso_bounds(a: str, b: str) -> tuple[float, float]:
    from sim.shift_report.shift_metrics import parse_time

    return parse_time(a)[0], parse_time(b)[0]


def test_a_database_a_running_store_holds_is_read_as_a_snapshot(db, tmp_path):
    store = TaskStore(db)  # what a running console holds (its lock, its WAL)
    try:
        before = db.read_bytes()
        out = tmp_path / "live"
        assert main(["report", "--db", str(db), "--out", str(out), "--quiet", "--no-plots"]) == 0
        assert db.read_bytes() == before  # never written
        store.record("acknowledged", 120.0, operator="bob")  # the holder still writes
    finally:
        store.close()
    assert len(read_csv(out / "tasks.csv")) == 6


@pytest.mark.parametrize(("argv", "expected"), [
    (["--db", "{tmp}/missing.db"], "missing.db: --db: no such task database"),
    (["--db", "{tmp}/text.db"], "text.db: --db: not a hospital-fleet task database"),
    (["--db", "{db}", "--from", "noon"], "--from: must be fleet seconds (e.g. 3600) or an ISO time"),
    (["--db", "{db}", "--from", "50", "--to", "10"], "--to: is before --from (50)"),
    (["--db", "{db}", "--from", "50", "--to", "2026-01-01"], "--to: --from and --to must both be"),
])
def test_bad_input_is_one_line_and_exit_2(db, tmp_path, capsys, argv, expected):
    (tmp_path / "text.db").write_text("not a database\n" * 50)
    argv = [a.format(tmp=tmp_path, db=db) for a in argv]
    assert main(["report", *argv, "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and expected in err, err


def test_a_database_of_several_runs_is_reported_on_the_wall_clock(db):
    clock = Clock()
    stations = {s: Station(s, float(i), 0.0, None, s.title()) for i, s in enumerate(("pharmacy", "lab", "ward_a"))}
    config = FleetConfig(stations, {r: RobotSpec(r, "tiago_base", "pharmacy") for r in ("r1", "r2")},
                         ("delivery", "medication", "lab_sample"))
    with TaskManager(config, TaskStore(db), clock=clock, operator="bob") as m:  # a second run: sim time 0 again
        clock.now = 3.0
        m.assign("r2", "lab", 5, "delivery")
    s = summarise(read_task_db(db))
    assert s.window.base == "wall" and len(s.lines) == 7
    assert s.deliveries_by_type() == {"delivery": 2, "medication": 1}  # durations stay on the fleet clock
    assert summarise(read_task_db(db), 0.0, 10.0, base="fleet").window.base == "fleet"
