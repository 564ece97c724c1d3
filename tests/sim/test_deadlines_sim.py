"""Issue 13 in the simulator: deadlines in scenarios, ETAs in snapshots, late warnings, summary
`late`, and a low-priority task that is not starved by a stream of urgent ones."""

from __future__ import annotations

import json
import math
import re

import pytest
import yaml

from hospital_fleet.cli import main
from sim.contract.events import LateWarningEvent
from sim.engine.engine import Engine
from sim.engine.eta_stage import ETA_EVERY_S
from sim.world.scenario import load_scenario
from tests.sim.scenario_factory import CORRIDOR_STATIONS, NORTH_CORRIDOR_Y, robot, task, write_scenario

STATIONS = [*CORRIDOR_STATIONS, {"id": "north_x34", "x": 34.0, "y": NORTH_CORRIDOR_Y, "name": "20 m east"}]


def _with(item: dict, **extra: object) -> dict:
    return {**item, **extra}


def test_a_task_due_in_5_s_20_m_away_is_warned_about_before_its_deadline_and_is_late(tmp_path) -> None:
    tasks = [_with(task("r", "north_x34", 5), deadline=5),            # 20 m in 5 s: impossible
             _with(task("r", "north_x20", 5), deadline=300),          # plenty of time
             task("r", "north_west_end", 5)]                          # no deadline
    path = write_scenario(tmp_path, "due", [robot("r", "tiago_base", 14.0, NORTH_CORRIDOR_Y)], tasks,
                          stations=STATIONS)
    out = tmp_path / "out"
    assert main(["simulate", str(path), "--out", str(out), "--quiet"]) == 0
    summary = {t["goal"]: t for t in json.loads((out / "summary.json").read_text())["tasks"]}
    due = summary["north_x34"]
    assert due["deadline_s"] == pytest.approx(5.0) and due["status"] == "completed" and due["late"] is True
    assert due["finished_s"] > 5.0
    assert summary["north_x20"]["late"] is False and summary["north_x20"]["deadline_s"] > 300.0 - 1.0
    assert summary["north_west_end"]["late"] is None and summary["north_west_end"]["deadline_s"] is None
    events = [json.loads(line) for line in (out / "events.jsonl").read_text().splitlines()]
    warnings = [e for e in events if e["event"] == "late_warning"]
    assert len(warnings) == 1  # once per task, and only for the one that will be late
    (warning,) = warnings
    assert warning["task"] == due["id"] and warning["robot"] == "r"
    assert warning["t"] < warning["deadline_s"] == pytest.approx(5.0)
    assert warning["eta_s"] > 5.0 + 10.0  # 20 m at tiago's top speed is more than 15 s from t=0


def test_etas_in_the_snapshot_grow_with_queue_position_and_are_recomputed_once_a_second(tmp_path) -> None:
    tasks = [task("r", "north_x20", 5), task("r", "north_x34", 5, wait_time=4.0), task("r", "north_x20", 5),
             task("r", "north_x40", 5)]
    path = write_scenario(tmp_path, "eta", [robot("r", "tiago_base", 14.0, NORTH_CORRIDOR_Y)], tasks,
                          stations=STATIONS)
    engine = Engine(load_scenario(path))
    try:
        snap = engine.step(0.5)
        r = snap.robot("r")
        assert r.task_id is not None and len(r.queue_ids) == 3
        assert r.task_eta_s is not None and 0.5 < r.task_eta_s < r.queue_etas_s[0]
        assert list(r.queue_etas_s) == sorted(r.queue_etas_s) and len(set(r.queue_etas_s)) == 3
        assert all(math.isfinite(e) for e in r.queue_etas_s)
        assert r.etas_s() == {r.task_id: r.task_eta_s, **dict(zip(r.queue_ids, r.queue_etas_s, strict=True))}
        first = engine.etas.etas_s
        engine.step(0.4 * ETA_EVERY_S)  # within the same sim second: not recomputed
        assert engine.etas.etas_s is first
        engine.step(ETA_EVERY_S)
        assert engine.etas.etas_s is not first
        later = engine.snapshot().robot("r")
        # the robot drove on: its ongoing task's ETA stays about where it was (no surprise jumps)
        assert later.task_eta_s == pytest.approx(r.task_eta_s, abs=3.0)
    finally:
        engine.close()


def test_a_bad_deadline_or_max_wait_is_a_one_line_error_naming_file_line_and_field(tmp_path, capsys) -> None:
    for mutate, expected in (
            (lambda d: d["tasks"][0].update(deadline=0), "tasks[0].deadline: must be greater than 0, got 0"),
            (lambda d: d["tasks"][0].update(deadline="soon"), "tasks[0].deadline: must be a number"),
            (lambda d: d["options"].update(max_wait_s=-1), "options.max_wait_s: must be at least 0, got -1")):
        path = write_scenario(tmp_path, "bad", [robot("r", "tiago_base", 14.0, NORTH_CORRIDOR_Y)],
                              [task("r", "north_x20", 5)])
        data = yaml.safe_load(path.read_text())
        mutate(data)
        path.write_text(yaml.safe_dump(data, sort_keys=False))
        assert main(["simulate", str(path), "--out", str(tmp_path / "out"), "--quiet"]) == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and "Traceback" not in err, err
        assert str(path) in err and expected in err, err
        assert re.search(rf"{re.escape(str(path))}:\d+: ", err), err  # the line


def test_scenario_fields_reach_the_task_and_the_fleet(tmp_path) -> None:
    path = write_scenario(tmp_path, "fields", [robot("r", "tiago_base", 14.0, NORTH_CORRIDOR_Y)],
                          [_with(task("r", "north_x20", 5, at=2.0), deadline=30)], max_wait_s=45)
    scenario = load_scenario(path)
    assert scenario.tasks[0].deadline_s == 30.0 and scenario.options.max_wait_s == 45.0
    assert load_scenario(write_scenario(tmp_path, "plain", [robot("r", "tiago_base", 14.0, NORTH_CORRIDOR_Y)],
                                        [task("r", "north_x20", 5)])).options.max_wait_s == 900.0
    engine = Engine(scenario)
    try:
        assert engine.fleet.manager.max_wait_s == 45.0
        engine.step(2.5)
        (t,) = engine.all_tasks()
        assert t.deadline_s == pytest.approx(t.assigned_at + 30.0)
    finally:
        engine.close()


@pytest.mark.slow
def test_under_a_stream_of_priority_5_tasks_a_priority_1_task_starts_within_max_wait(tmp_path) -> None:
    """A p5 task every 20 s, each about 25 s long (a 6 m drive and a 20 s wait), outruns the robot:
    in the paper's order the p1 task released at 1 s would wait for ever."""
    max_wait_s = 40.0
    stream = [task("r", "north_x20" if i % 2 else "north_west_end", 5, at=20.0 * i, wait_time=20.0) for i in range(7)]
    low = task("r", "north_x34", 1, at=1.0)
    path = write_scenario(tmp_path, "stream", [robot("r", "tiago_base", 14.0, NORTH_CORRIDOR_Y)], [*stream, low],
                          stations=STATIONS, max_wait_s=max_wait_s, max_sim_time=150)
    engine = Engine(load_scenario(path))
    try:
        engine.run()
        tasks = engine.all_tasks()
        lengths = [t.finished_at - t.started_at for t in tasks if t.priority == 5 and t.finished_at is not None]
        (p1,) = [t for t in tasks if t.priority == 1]
        assert p1.started_at is not None, "the priority-1 task never started"
        assert p1.started_at - p1.assigned_at <= max_wait_s + max(lengths) + 0.5
        assert max(lengths) > 20.0  # the stream really does outrun the robot
        waiting = [t for t in tasks if t.priority == 5 and (t.started_at is None or t.started_at > p1.started_at)]
        assert waiting, "p5 tasks were still waiting when the p1 task went ahead"
        promoted = [e for e in engine.events_log if e["event"] == "task" and e["kind"] == "promoted"]
        assert [e["task"] for e in promoted][:1] == [p1.id] and promoted[0]["detail"] == "waited 40 s"
        assert not [e for e in engine.events if isinstance(e, LateWarningEvent)]
    finally:
        engine.close()


def test_simulate_takes_max_wait_s_from_the_command_line(tmp_path, capsys) -> None:
    path = write_scenario(tmp_path, "mw", [robot("r", "tiago_base", 14.0, NORTH_CORRIDOR_Y)],
                          [task("r", "north_x20", 5)])
    assert main(["simulate", str(path), "--out", str(tmp_path / "out"), "--quiet", "--max-wait-s", "-5"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.endswith("--max-wait-s: must be >= 0 and at most 604800 s, got -5") and len(err.splitlines()) == 1, err
    assert main(["simulate", str(path), "--out", str(tmp_path / "out"), "--quiet", "--max-wait-s", "0"]) == 0
