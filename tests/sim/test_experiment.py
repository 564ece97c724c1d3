"""`hospital-fleet experiment`: files and columns, the free-flow bound, failures reported not dropped."""

from __future__ import annotations

import csv
import io
import json
from types import SimpleNamespace

import pytest

from hospital_fleet.cli import main
from sim.experiment import runner as ex
from sim.experiment.aggregation import CONDITIONS, task_rows
from sim.experiment.progress_bar import ProgressBar
from sim.experiment.records import RunRecord, RunStatus, TaskRecord
from sim.experiment.report import write_report
from sim.experiment.results import write_results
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


def fail_no_rules_seed_2(job):
    """A job runner that makes run no_rules seed 2 raise (module level, so a pool could pickle it)."""
    if (job.condition, job.seed) == ("no_rules", 2):
        raise RuntimeError("deliberate failure")
    return ex.run_job(job)


def test_a_crashing_run_is_reported_not_dropped(tmp_path):
    out = tmp_path / "out"
    result = ex.run_experiment(head_on(tmp_path), [1, 2], jobs=1, max_sim_time_s=60, progress=False,
                               runner=fail_no_rules_seed_2)
    write_report(result, write_results(result, out), plots=False)
    s = json.loads((out / "summary.json").read_text())
    crashed = [r for r in s["not_finished"] if r["status"] == "crashed"]
    assert [(r["condition"], r["seed"]) for r in crashed] == [("no_rules", 2)]
    assert crashed[0]["reason"] == "RuntimeError: deliberate failure"
    assert s["conditions"]["no_rules"]["runs"] == 2 and s["conditions"]["no_rules"]["runs_crashed"] == 1
    rows = [r for r in read_rows(out) if r["condition"] == "no_rules" and r["seed"] == "2"]
    assert len(rows) == 2
    assert {r["status"] for r in rows} == {"not_run"} and {r["run_status"] for r in rows} == {"crashed"}
    assert {r["yields"] for r in rows} == {r["robot_collisions"] for r in rows} == {""}  # a crashed run counted nothing
    report = (out / "report.md").read_text()
    assert "did not finish" in report and "deliberate failure" in report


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
