"""Chain of custody in the simulator (issue 13): scenario `secure`/`pin`/`recipients`, the robot
awaiting its recipient at the station, returns driven back to the origin, custody events in
events.jsonl, and no PIN in any output."""

from __future__ import annotations

import json
import logging
import math
from pathlib import Path
from typing import Any

import pytest

from fsm.config.errors import ConfigError
from fsm.task import TaskStatus
from sim.contract import commands as cmds
from sim.engine.engine import Engine
from sim.engine.metrics import write_outputs
from sim.motion.path_follower import ARRIVAL_TOLERANCE_M
from sim.world.scenario import load_scenario
from tests.sim.scenario_factory import CORRIDOR_STATIONS, NORTH_CORRIDOR_Y, robot, task, write_scenario

PIN = "80417"
ORIGIN = "north_west_end"  # x 13.0: the station nearest the robot's start, where it is loaded
GOAL = "north_x20"


def _scenario(tmp_path: Path, recipients: list[dict[str, Any]] | None = None, **options: Any) -> Path:
    secure = {**task("r", GOAL, 5, wait_time=1.0, task_type="medication"), "pin": PIN}
    path = write_scenario(tmp_path, "custody", [robot("r", "tiago_base", 13.5, NORTH_CORRIDOR_Y)], [secure],
                          max_sim_time=120, **options)
    if recipients is not None:
        text = path.read_text(encoding="utf-8")
        path.write_text(text + "recipients:\n" + "".join(
            f"  - {{station: {r['station']}, at: {r['at']}, pin: '{r['pin']}', who: {r.get('who', 'nurse')}}}\n"
            for r in recipients), encoding="utf-8")
    return path


def _custody(engine: Engine) -> list[dict[str, Any]]:
    return [e for e in engine.events_log if e["event"] == "custody"]


def _distance_to(engine: Engine, station: str) -> float:
    snap = engine.snapshot().robot("r")
    st = engine.world.stations[station]
    return math.hypot(snap.x_m - st.x_m, snap.y_m - st.y_m)


def test_the_right_pin_delivers_with_four_custody_events(tmp_path: Path) -> None:
    e = Engine(load_scenario(_scenario(tmp_path, [{"station": GOAL, "at": 2.0, "pin": PIN, "who": "nurse_ada"}])))
    e.run()
    (done,) = e.all_tasks()
    assert done.status is TaskStatus.COMPLETED and done.origin == ORIGIN
    assert [(c["action"], c["station"], c["who"]) for c in _custody(e)] == [
        ("loaded", ORIGIN, "r"), ("awaiting_recipient", GOAL, "r"), ("authenticated", GOAL, "nurse_ada"),
        ("delivered", GOAL, "nurse_ada")]
    assert all(c["task"] == done.id and c["robot"] == "r" for c in _custody(e))
    assert _distance_to(e, GOAL) <= ARRIVAL_TOLERANCE_M + 0.05


def test_the_robot_shows_awaiting_recipient_until_the_pin(tmp_path: Path) -> None:
    e = Engine(load_scenario(_scenario(tmp_path)))
    while not e.fleet.robots["r"].awaiting_recipient and e.sim_time_s < 60:
        e.step(0.5)
    snap = e.snapshot().robot("r")
    assert snap.state == "EXECUTING_GOAL" and snap.awaiting_recipient
    assert snap.waiting_reason is not None and snap.waiting_reason.startswith("awaiting recipient")
    future = e.submit(cmds.EnterPin("r", "0000", who="visitor"))
    e.step(0.05)
    assert future.result(timeout=0).tries_left == 2
    future = e.submit(cmds.EnterPin("r", PIN, who="nurse"))
    e.step(0.05)
    assert future.result(timeout=0).accepted
    e.run()
    assert [c["action"] for c in _custody(e)] == ["loaded", "awaiting_recipient", "pin_rejected", "authenticated",
                                                  "delivered"]


def test_three_wrong_pins_return_the_item_to_its_origin(tmp_path: Path) -> None:
    wrong = [{"station": GOAL, "at": 1.0 + i, "pin": f"{i}{i}{i}{i}", "who": f"visitor_{i}"} for i in range(3)]
    e = Engine(load_scenario(_scenario(tmp_path, wrong)))
    e.run()
    (back,) = e.all_tasks()
    assert back.status is TaskStatus.RETURNED and back.reason == f"returning to {ORIGIN}: 3 wrong PINs"
    assert [c["action"] for c in _custody(e)] == ["loaded", "awaiting_recipient", "pin_rejected", "pin_rejected",
                                                  "pin_rejected", "returned"]
    assert _custody(e)[-1]["station"] == ORIGIN
    assert _distance_to(e, ORIGIN) <= ARRIVAL_TOLERANCE_M + 0.05
    assert "drawer locked" in (e.fleet.robots["r"].history[-1].cause or "")


def test_no_recipient_within_the_timeout_returns_it(tmp_path: Path) -> None:
    late = [{"station": GOAL, "at": 100.0, "pin": PIN}]
    e = Engine(load_scenario(_scenario(tmp_path, late, custody_timeout_s=5.0)))
    e.run()
    (back,) = e.all_tasks()
    assert back.status is TaskStatus.RETURNED and "no recipient within 5 s" in (back.reason or "")
    assert _distance_to(e, ORIGIN) <= ARRIVAL_TOLERANCE_M + 0.05
    waited = next(c["t"] for c in _custody(e) if c["action"] == "awaiting_recipient")
    returning = next(r["t"] for r in e.events_log if r.get("kind") == "returning")
    assert returning - waited == pytest.approx(5.0, abs=0.1)


def test_cancelling_a_loaded_secure_task_drives_it_back(tmp_path: Path) -> None:
    e = Engine(load_scenario(_scenario(tmp_path)))
    e.step(3.0)  # loaded, on its way east
    (t,) = e.all_tasks()
    assert t.origin == ORIGIN and e.snapshot().robot("r").x_m > 14.0
    e.submit(cmds.CancelTask(t.id))
    e.run()
    (back,) = e.all_tasks()
    assert back.status is TaskStatus.RETURNED and "cancelled by operator" in (back.reason or "")
    assert _distance_to(e, ORIGIN) <= ARRIVAL_TOLERANCE_M + 0.05
    assert [c["action"] for c in _custody(e)] == ["loaded", "returned"]


def test_no_pin_in_the_database_events_or_logs(tmp_path: Path, caplog: pytest.LogCaptureFixture) -> None:
    caplog.set_level(logging.DEBUG)
    wrong = {"station": GOAL, "at": 4.0, "pin": "13579"}
    path = _scenario(tmp_path, [wrong, {"station": GOAL, "at": 4.0, "pin": PIN}], custody_timeout_s=5.0)
    db = tmp_path / "run" / "tasks.db"
    db.parent.mkdir()
    e = Engine.from_file(path, db_path=db)
    e.step(0.05)  # the scenario's task first
    e.submit(cmds.AssignTask("r", ORIGIN, 3, "delivery", secure=True, pin="24680"))
    e.run()
    write_outputs(e, tmp_path / "run", 0.0)
    e.close()
    assert {t.goal_id: t.status for t in e.all_tasks()} == {GOAL: TaskStatus.COMPLETED, ORIGIN: TaskStatus.RETURNED}
    files = list((tmp_path / "run").iterdir())
    assert {"tasks.db", "events.jsonl", "summary.json"} <= {f.name for f in files}
    for f in files:
        data = f.read_bytes()
        for pin in (PIN, "13579", "24680"):
            assert pin.encode() not in data, (f.name, pin)
    for pin in (PIN, "13579", "24680"):
        assert pin not in caplog.text
    records = [json.loads(line) for line in (tmp_path / "run" / "events.jsonl").read_text().splitlines()]
    assert [r["action"] for r in records if r["event"] == "custody"][:4] == [
        "loaded", "awaiting_recipient", "pin_rejected", "authenticated"]


def test_a_scenario_schedule_of_a_secure_type_is_refused(tmp_path: Path) -> None:
    path = write_scenario(tmp_path, "sched", [robot("r", "tiago_base", 13.5, NORTH_CORRIDOR_Y)])
    path.write_text(path.read_text(encoding="utf-8") + "schedules:\n  - {every_s: 60, robot: r, goal: north_x20, "
                    "priority: 5, task_type: medication}\n", encoding="utf-8")
    with pytest.raises(ConfigError) as info:
        load_scenario(path)
    assert "schedules[0].task_type: task type 'medication' is secure and cannot be scheduled" in str(info.value)


@pytest.mark.parametrize(("entry", "message"), [
    ({"pin": 1234}, "tasks[0].pin: a recipient PIN must be 4 to 8 digits, got a number"),
    ({}, "tasks[0].pin: task type 'medication' is secure: give the recipient PIN"),
    ({"pin": "12"}, "tasks[0].pin: a recipient PIN must be 4 to 8 digits, got 2 digits"),
    ({"secure": "yes", "pin": "1234"}, "tasks[0].secure: must be true or false, got 'yes'"),
    ({"secure": False, "pin": "1234"}, "tasks[0].pin: only a secure task takes a recipient PIN"),
])
def test_scenario_secure_task_errors_are_one_line(tmp_path: Path, entry: dict[str, Any], message: str) -> None:
    secure = {**task("r", GOAL, 5, task_type="medication"), **entry}
    path = write_scenario(tmp_path, "bad", [robot("r", "tiago_base", 13.5, NORTH_CORRIDOR_Y)], [secure],
                          stations=CORRIDOR_STATIONS)
    with pytest.raises(ConfigError) as info:
        load_scenario(path)
    assert message in str(info.value) and "\n" not in str(info.value)


def test_the_bundled_custody_scenario_delivers_one_and_returns_two() -> None:
    e = Engine(load_scenario("custody"))
    e.run()
    assert e.finished
    by_robot = {t.robot_name: t for t in e.all_tasks()}
    assert by_robot["tiago_1"].status is TaskStatus.COMPLETED
    assert by_robot["tiago_2"].status is TaskStatus.RETURNED and "3 wrong PINs" in (by_robot["tiago_2"].reason or "")
    assert by_robot["ridgeback_1"].status is TaskStatus.RETURNED
    assert "no recipient within 60 s" in (by_robot["ridgeback_1"].reason or "")
    for name, t in by_robot.items():
        if t.status is TaskStatus.RETURNED:
            snap, origin = e.snapshot().robot(name), e.world.stations[t.origin or ""]
            assert math.hypot(snap.x_m - origin.x_m, snap.y_m - origin.y_m) <= ARRIVAL_TOLERANCE_M + 0.05
