"""`hospital-fleet experiment`: files and columns, the free-flow bound, failures reported not dropped."""

from __future__ import annotations

import csv
import io
import json
from types import SimpleNamespace

import matplotlib.image
import numpy as np
import pytest

from hospital_fleet.cli import main
from sim.experiment import runner as ex
from sim.experiment.aggregation import CONDITIONS, task_rows
from sim.experiment.progress_bar import ProgressBar
from sim.experiment.records import (
    CSV_COLUMNS,
    CSV_EXTRA_COLUMNS,
    GiveWayMark,
    RunRecord,
    RunStatus,
    TaskRecord,
    TaskRow,
    Trajectory,
)
from sim.experiment.report import write_plots, write_report
from sim.experiment.results import ExperimentResult, write_results
from sim.maps.occupancy_grid import OccupancyGrid
from tests.sim.scenario_factory import CORRIDOR_STATIONS, NORTH_CORRIDOR_Y, robot, task, write_scenario

STATIONS = [*CORRIDOR_STATIONS,
            {"id": "north_x34", "x": 34.0, "y": NORTH_CORRIDOR_Y, "name": "North corridor at x = 34"}]
DOCUMENTED_COLUMNS = ["condition", "seed", "robot", "task_id", "priority", "status", "task_time_s", "arrival_time_s",
                      "path_length_m", "yields", "passes", "robot_collisions"]
TOLERANCE_S = 0.05


def head_on(tmp_path, **options):
    """Two TIAGo Base head-on in the north corridor: a (priority 7) east, b (priority 3) west."""
    robots = [robot("a", "tiago_base", 14.0, NORTH_CORRIDOR_Y, 0.0),
              robot("b", "tiago_base", 40.0, NORTH_CORRIDOR_Y, 3.14159)]
    tasks = [task("a", "north_x34", 7, wait_time=1.0), task("b", "north_x20", 3, wait_time=1.0)]
    return write_scenario(tmp_path, "head_on", robots, tasks, stations=STATIONS, **options)


def read_rows(out):
    with open(out / "runs.csv", newline="", encoding="utf-8") as fh:
        return list(csv.DictReader(fh))


@pytest.mark.slow
def test_quick_experiment_writes_everything_and_free_flow_is_the_bound(tmp_path):
    out = tmp_path / "out"
    assert main(["experiment", str(head_on(tmp_path)), "--out", str(out), "--quick", "--jobs", "2", "--quiet"]) == 0
    for name in ("runs.csv", "summary.json", "report.md", "task_time_by_priority.png", "ratio_to_free_flow.png",
                 "trajectories.png"):
        assert (out / name).stat().st_size > 0, name

    with open(out / "runs.csv", newline="", encoding="utf-8") as fh:
        header = next(csv.reader(fh))
    assert header[:len(DOCUMENTED_COLUMNS)] == DOCUMENTED_COLUMNS
    assert "task_index" in header
    rows = read_rows(out)
    assert {r["condition"] for r in rows} == set(CONDITIONS)
    assert len(rows) == 3 * 2 * 2  # conditions x seeds x tasks
    assert all(r["status"] == "completed" for r in rows if r["condition"] != "no_rules")
    assert all(r["status"] in ("completed", "failed") for r in rows)  # head-on without rules may deadlock

    ff = {(r["seed"], r["task_index"]): float(r["task_time_s"]) for r in rows if r["condition"] == "free_flow"}
    for r in rows:
        if r["condition"] != "free_flow" and r["status"] == "completed":
            assert ff[(r["seed"], r["task_index"])] <= float(r["task_time_s"]) + TOLERANCE_S, r
            assert float(r["time_ratio_to_free_flow"]) >= 1.0 - 1e-3
    # with the rules on, the low-priority robot gives way
    assert any(int(r["yields"]) + int(r["passes"]) > 0 for r in rows if r["condition"] == "rules" and r["robot"] == "b")

    s = json.loads((out / "summary.json").read_text())
    assert s["seeds"] == [1, 2] and s["not_finished"] == []
    assert set(s) >= {"scenario", "seeds", "jobs", "wall_time_s", "machine", "seed_jitter", "runs", "not_finished",
                      "conditions"}
    assert set(s["conditions"]) == set(CONDITIONS)
    for cond in CONDITIONS:
        c = s["conditions"][cond]
        assert c["runs"] == 2 and c["runs_finished"] == 2
        assert set(c["by_priority"]) == {"7", "3", "all"}
        for b in c["by_priority"].values():
            for key in ("task_time_s", "path_length_m", "time_ratio_to_free_flow", "path_ratio_to_free_flow"):
                assert set(b[key]) >= {"mean", "median", "p95"}
        assert "total" in c["robot_collisions"]
    assert s["conditions"]["free_flow"]["by_priority"]["all"]["time_ratio_to_free_flow"]["median"] == pytest.approx(1.0)

    report = (out / "report.md").read_text()
    assert "their free-flow time (median" in report and "2 seeds" in report and "wall time" in report
    assert "![trajectories](trajectories.png)" in report


def finish_unless_no_rules_seed_2(job):
    """A job runner without simulations: no_rules seed 2 raises, every other job finishes at once, empty.

    Module level, so that a process pool can pickle it.
    """
    if (job.condition, job.seed) == ("no_rules", 2):
        raise RuntimeError("deliberate failure")
    return RunRecord(job.condition, job.seed, job.robot, status=RunStatus.FINISHED, sim_time_s=0.0, wall_time_s=0.0)


def test_a_crashing_run_is_reported_not_dropped(tmp_path):
    out = tmp_path / "out"
    result = ex.run_experiment(head_on(tmp_path), [1, 2], jobs=1, progress=False, runner=finish_unless_no_rules_seed_2)
    write_report(result, write_results(result, out), plots=False)
    s = json.loads((out / "summary.json").read_text())
    assert [(r["condition"], r["seed"], r["status"]) for r in s["not_finished"]] == [("no_rules", 2, "crashed")]
    assert s["not_finished"][0]["reason"] == "RuntimeError: deliberate failure"
    assert s["conditions"]["no_rules"]["runs"] == 2 and s["conditions"]["no_rules"]["runs_crashed"] == 1
    rows = [r for r in read_rows(out) if r["condition"] == "no_rules" and r["seed"] == "2"]
    assert len(rows) == 2
    assert {r["status"] for r in rows} == {"not_run"} and {r["run_status"] for r in rows} == {"crashed"}
    assert {r["reason"] for r in rows} == {"RuntimeError: deliberate failure"}
    assert {r["yields"] for r in rows} == {r["robot_collisions"] for r in rows} == {""}  # a crashed run counted nothing
    report = (out / "report.md").read_text()
    assert "did not finish" in report and "deliberate failure" in report


def test_a_job_that_raises_in_a_worker_process_is_a_crash():
    jobs = [ex.Job("unused.yaml", cond, seed) for cond in ("rules", "no_rules") for seed in (1, 2)]
    records = ex.run_jobs(jobs, 2, runner=finish_unless_no_rules_seed_2)
    assert [(r.condition, r.seed, r.status) for r in records] == [
        ("rules", 1, "finished"), ("rules", 2, "finished"), ("no_rules", 1, "finished"), ("no_rules", 2, "crashed")]
    assert records[3].reason == "RuntimeError: deliberate failure"


def test_a_run_out_of_sim_time_is_a_timeout(tmp_path):
    out = tmp_path / "out"
    assert main(["experiment", str(head_on(tmp_path)), "--out", str(out), "--seeds", "1", "--jobs", "1", "--quiet",
                 "--no-plots", "--max-sim-time", "3"]) == 3
    s = json.loads((out / "summary.json").read_text())
    assert {(r["condition"], r["status"]) for r in s["not_finished"]} == {(c, "timeout") for c in CONDITIONS}
    assert all("max sim time" in r["reason"] for r in s["not_finished"])
    assert {r["status"] for r in read_rows(out)} == {"ongoing"}


def test_tasks_match_scenario_indices_by_content_in_release_order():
    sched = [(0, SimpleNamespace(robot="r", goal="a", priority=5, task_type="x", at_s=0.0)),
             (1, SimpleNamespace(robot="r", goal="b", priority=5, task_type="x", at_s=0.0)),
             (2, SimpleNamespace(robot="r", goal="a", priority=5, task_type="x", at_s=3.0))]
    tasks = [SimpleNamespace(id=7, robot_name="r", goal_id="a", priority=5, task_type="x", assigned_at=3.2),
             SimpleNamespace(id=5, robot_name="r", goal_id="b", priority=5, task_type="x", assigned_at=0.4),
             SimpleNamespace(id=6, robot_name="r", goal_id="a", priority=5, task_type="x", assigned_at=0.1)]
    assert ex.match_scenario_indices(tasks, sched) == {6: 0, 5: 1, 7: 2}


def test_progress_bar_text():
    stream = io.StringIO()
    bar = ProgressBar(30, stream=stream, width=10)
    for i in range(12):
        bar.update(failed=i < 2)
    assert bar.text() == "[####......] 12/30 runs, 2 failed"
    assert stream.getvalue().endswith("12/30 runs, 2 failed")


def test_no_ratio_for_a_task_started_after_its_robots_failed_task():
    st = [SimpleNamespace(robot="r", goal=g, priority=p, task_type="x", at_s=0.0) for g, p in (("a", 9), ("b", 7))]
    scenario = SimpleNamespace(tasks=st)

    def t(index, status, started, finished, time_s):
        return TaskRecord(task_id=index + 1, task_index=index, robot="r", goal=st[index].goal, task_type="x",
                          priority=st[index].priority, status=status, reason=None, released_s=0.0,
                          started_s=started, finished_s=finished, task_time_s=time_s, path_length_m=5.0,
                          task_yields=0, task_passes=0)

    def run(cond, tasks):
        return RunRecord(cond, 1, status=RunStatus.FINISHED, tasks=tasks, yields={"r": 0}, passes={"r": 0})

    runs = [run("no_rules", [t(0, "failed", 0.0, 60.0, None), t(1, "completed", 60.0, 70.0, 10.0)]),
            run("free_flow", [t(0, "completed", 0.0, 30.0, 30.0), t(1, "completed", 30.0, 50.0, 20.0)])]
    rows = {(r.condition, r.task.task_index): r for r in task_rows(runs, scenario)}
    assert rows[("no_rules", 1)].after_unfinished_task == 1
    assert rows[("no_rules", 1)].time_ratio_to_free_flow is None
    assert rows[("free_flow", 1)].time_ratio_to_free_flow == 1.0


def test_a_task_row_is_every_csv_column_in_order():
    task = TaskRecord(task_id=3, task_index=1, robot="r", goal="g", task_type="x", priority=7, status="completed",
                      reason=None, started_s=1.0, finished_s=11.0, task_time_s=10.0, path_length_m=4.0)
    row = TaskRow(condition="rules", seed=2, task=task, yields=1, passes=0, robot_collisions=0, run_status="finished",
                  after_unfinished_task=0, time_ratio_to_free_flow=1.25, path_ratio_to_free_flow=None).to_row()
    assert tuple(row) == CSV_COLUMNS + CSV_EXTRA_COLUMNS
    assert row["task_time_s"] == 10.0 and row["priority"] == 7 and row["run_status"] == "finished"
    assert row["time_ratio_to_free_flow"] == 1.25 and row["arrived_s"] is None


def test_free_flow_parts_merge_into_one_run_per_seed():
    def part(robot, status, reason, sim_time_s, wall_time_s):
        return RunRecord("free_flow", 1, robot, status=status, reason=reason, sim_time_s=sim_time_s,
                         wall_time_s=wall_time_s, robot_collisions=1, yields={robot: 2}, passes={robot: 0},
                         tasks=[TaskRecord(None, 0, robot, "g", "x", 5, "completed", None)])

    parts = [part("a", RunStatus.TIMEOUT, "slow", 30.0, 1.5), part("b", RunStatus.CRASHED, "boom", None, 0.25),
             part("c", RunStatus.FINISHED, None, 40.0, 2.0), RunRecord("rules", 1, status=RunStatus.FINISHED)]
    merged = ex.merge_free_flow(parts)
    assert [r.condition for r in merged] == ["free_flow", "rules"]
    ff = merged[0]
    assert ff.status == RunStatus.CRASHED  # crashed beats timeout
    assert ff.reason == "a: slow; b: boom"
    assert ff.sim_time_s == 40.0 and ff.wall_time_s == 3.75
    assert ff.robot_collisions == 3 and ff.yields == {"a": 2, "b": 2, "c": 2} and len(ff.tasks) == 3
    assert ff.to_row() | {"wall_time_s": None} == {
        "condition": "free_flow", "seed": 1, "status": "crashed", "reason": "a: slow; b: boom", "sim_time_s": 40.0,
        "wall_time_s": None, "robot_collisions": 3, "wall_collisions": 0, "tasks": 3, "tasks_completed": 3}


def test_give_way_entries_are_read_from_the_event_log_and_counted_per_task():
    log = [{"t": 1.0, "event": "state", "robot": "b", "from": "NAVIGATE_TO_GOAL", "to": "YIELD", "other": "a"},
           {"t": 2.0, "event": "state", "robot": "b", "from": "YIELD", "to": "NAVIGATE_TO_GOAL", "other": None},
           {"t": 3.0, "event": "task", "robot": "b", "to": "PASS"},
           {"t": 5.0, "event": "state", "robot": "b", "from": "NAVIGATE_TO_GOAL", "to": "PASS", "other": "a"},
           {"t": 6.0, "event": "state", "robot": "a", "from": "NAVIGATE_TO_GOAL", "to": "YIELD"}]
    entries = ex.give_way_entries(SimpleNamespace(events_log=log))
    assert entries == [(1.0, "b", "YIELD", "a"), (5.0, "b", "PASS", "a"), (6.0, "a", "YIELD", None)]
    assert ex._entries_during(entries, "b", "YIELD", 1.0, 5.0) == 1  # the bounds count
    assert ex._entries_during(entries, "b", "PASS", 1.0, 4.9) == 0
    assert ex._entries_during(entries, "b", "PASS", 1.0, None) == 1  # still on: to the end of the run
    assert ex._entries_during(entries, "a", "YIELD", None, None) == 0  # never started


def test_the_trajectory_plot_needs_the_grid_not_the_scenario(tmp_path):
    trajectory = Trajectory([0.0, 1.0], {"a": [1.0, 2.0]}, {"a": [1.0, 1.0]},
                            (GiveWayMark(0.5, "a", "YIELD", "b", 1.5, 1.0),))
    run = RunRecord("rules", 1, status=RunStatus.FINISHED, trajectory=trajectory, yields={"a": 1}, passes={"a": 0},
                    tasks=[TaskRecord(1, 0, "a", "g", "x", 5, "completed", None, started_s=0.0, finished_s=1.0,
                                      task_time_s=1.0, path_length_m=1.0)])
    scenario = SimpleNamespace(tasks=[SimpleNamespace(robot="a", goal="g", priority=5, task_type="x", at_s=0.0)])
    grid = OccupancyGrid(np.zeros((60, 30), dtype=bool), resolution_m=0.1)  # 3 m wide, 6 m high
    result = ExperimentResult({"scenario": "s", "seeds": [1], "scenario_file": str(tmp_path / "gone.yaml")},
                              task_rows([run], scenario), [run], grid)
    files = write_plots(result, tmp_path)
    assert files["trajectories"] == "trajectories.png"
    height_px, width_px, _ = matplotlib.image.imread(tmp_path / "trajectories.png").shape
    assert (width_px, height_px) == (round(7.5 * 110), round((7.5 * 2 + 1.2) * 110))  # the panel has the grid's shape
    assert trajectory.to_row()["marks"] == [{"t": 0.5, "robot": "a", "state": "YIELD", "other": "b", "x_m": 1.5,
                                             "y_m": 1.0}]
