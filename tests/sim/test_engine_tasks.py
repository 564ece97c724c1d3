"""Task flow through the engine: priority order, preemption, failures, determinism."""

from __future__ import annotations

import json

import pytest

from fsm.config.errors import TaskRejected
from sim.contract import commands as cmds
from sim.contract.events import RejectedEvent
from sim.engine.engine import Engine
from sim.engine.metrics import summary
from sim.world.scenario import load_scenario
from tests.sim.scenario_factory import (
    NARROW_DOOR_STATIONS,
    NORTH_CORRIDOR_Y,
    robot,
    task,
    write_narrow_door_map,
    write_scenario,
)


def test_queue_of_three_priorities_runs_highest_first(tmp_path):
    path = write_scenario(tmp_path, "queue", [robot("r", "tiago_base", 14.0, NORTH_CORRIDOR_Y)],
                          [task("r", "north_x20", 2), task("r", "north_x40", 8), task("r", "north_west_end", 5)])
    e = Engine(load_scenario(path))
    e.run()
    assert e.finished
    done = sorted(e.fleet.manager.tasks(), key=lambda t: t.finished_at)
    assert [t.priority for t in done] == [8, 5, 2]
    assert all(t.status.value == "completed" for t in done)


def test_later_higher_priority_task_preempts_and_the_first_resumes(tmp_path):
    path = write_scenario(tmp_path, "preempt", [robot("r", "tiago_base", 14.0, NORTH_CORRIDOR_Y)],
                          [task("r", "north_east_end", 3), task("r", "north_west_end", 9, at=8.0)])
    e = Engine(load_scenario(path))
    e.run()
    assert e.finished
    low, high = sorted(e.fleet.manager.tasks(), key=lambda t: t.priority)
    assert low.status.value == high.status.value == "completed"
    assert high.finished_at < low.finished_at  # the urgent one went first, the other resumed after
    preempted = [ev for ev in e.events_log if ev.get("event") == "task" and ev.get("kind") == "preempted"]
    assert [ev["task"] for ev in preempted] == [low.id]


def test_operator_commands_through_the_queue(tmp_path):
    path = write_scenario(tmp_path, "ops", [robot("r", "tiago_base", 14.0, NORTH_CORRIDOR_Y)])
    e = Engine(load_scenario(path))
    f1 = e.submit(cmds.AssignTask("r", "north_east_end", 4, "delivery"))
    f2 = e.submit(cmds.AssignTask("r", "nowhere", 4, "delivery"))
    e.step(0.5)
    t1 = f1.result(timeout=0)
    assert (t1.robot_name, t1.goal_id, t1.priority) == ("r", "north_east_end", 4)
    assert "nowhere" in str(f2.exception(timeout=0))
    e.step(2.0)
    assert e.fleet.robots["r"].state == "NAVIGATE_TO_GOAL"
    e.submit(cmds.EmergencyStop())
    snap = e.step(2.0)
    assert snap.emergency_stop and snap.robot("r").state == "EMERGENCY_STOP"
    x0 = snap.robot("r").x_m
    assert abs(e.step(2.0).robot("r").x_m - x0) < 1e-6  # halted
    e.submit(cmds.ReleaseEmergencyStop("corridor checked"))
    snap = e.step(1.0)
    assert snap.robot("r").state == "PAUSED" and abs(snap.robot("r").x_m - x0) < 1e-6  # held
    e.submit(cmds.ResumeRobot("r"))
    assert e.step(1.0).robot("r").state == "NAVIGATE_TO_GOAL"
    e.submit(cmds.CancelTask(t1.id))
    snap = e.step(0.5)
    assert snap.robot("r").state == "WAIT_FOR_GOAL"
    assert e.fleet.manager.task(t1.id).status.value == "cancelled"
    e.close()


def _deterministic_fields(data: dict) -> dict:
    return {k: v for k, v in data.items() if k not in ("wall_time_s", "real_time_factor")}


def test_same_scenario_and_seed_give_the_same_summary(tmp_path):
    path = write_scenario(tmp_path, "det", [robot("a", "tiago_base", 14.0, NORTH_CORRIDOR_Y),
                                            robot("b", "ridgeback", 40.0, NORTH_CORRIDOR_Y, 3.14159)],
                          [task("a", "north_east_end", 6), task("b", "north_west_end", 4)], seed=7)
    results = []
    for _ in range(2):
        e = Engine(load_scenario(path))
        e.run()
        results.append(json.dumps(_deterministic_fields(summary(e, 1.0)), sort_keys=True))
        events = json.dumps(e.events_log)
        e.close()
        results.append(events)
    assert results[0] == results[2] and results[1] == results[3]


def test_bundled_paper_scenario_meets_yield_and_pass_without_collisions():
    from importlib.resources import files

    e = Engine(load_scenario(files("resources.scenarios") / "paper.yaml"))
    e.run()
    assert e.finished
    assert all(t.status.value == "completed" for t in e.fleet.manager.tasks())
    entered = {ev["to"] for ev in e.events_log if ev.get("event") == "state"}
    assert {"YIELD", "PASS"} <= entered
    assert e.robot_robot_collisions == 0
    e.close()


def test_step_zero_applies_commands_without_advancing_time(tmp_path):
    path = write_scenario(tmp_path, "paused", [robot("r", "tiago_base", 14.0, NORTH_CORRIDOR_Y)])
    e = Engine(load_scenario(path))
    e.step(1.0)
    t0 = e.sim_time_s
    future = e.submit(cmds.AssignTask("r", "north_x20", 6, "delivery"))
    snap = e.step(0.0)
    assert snap.sim_time_s == t0
    assert future.result(timeout=0).goal_id == "north_x20"
    assert [t.goal_id for t in e.all_tasks()] == ["north_x20"]
    e.close()


def test_a_goal_the_robot_does_not_fit_to_is_rejected_at_assignment_naming_its_width_and_the_passage(tmp_path):
    """A Ridgeback sent into a room behind a 0.80 m door: the task is refused at assignment (not
    after a 60 s stall) with one line, and the robot's next task still runs."""
    path = write_scenario(tmp_path, "unfit", [robot("rb", "ridgeback", 1.5, 3.0)],
                          [task("rb", "room", 5), task("rb", "lobby", 5)],
                          map_name=write_narrow_door_map(tmp_path), stations=NARROW_DOOR_STATIONS,
                          max_sim_time=200)
    e = Engine(load_scenario(path))
    try:
        e.run()
    finally:
        e.close()
    (reachable,) = e.all_tasks()
    assert reachable.goal_id == "lobby" and reachable.status.value == "completed"
    (rejected,) = [ev for ev in e.events if isinstance(ev, RejectedEvent)]
    assert rejected.goal == "room" and rejected.t_s == 0.0 and "\n" not in rejected.reason
    assert rejected.reason.startswith("rb cannot reach station 'room': the robot is 0.79 m wide")
    assert "the narrowest passage on the way is" in rejected.reason


def test_an_operator_task_the_robot_does_not_fit_to_is_refused_and_any_robot_picks_one_that_fits(tmp_path):
    """From the console: assigning the Ridgeback to a room behind a 0.80 m door is refused in one
    line and creates no task; the same task for any robot goes to the TIAGo, which fits."""
    path = write_scenario(tmp_path, "unfit_cmd", [robot("rb", "ridgeback", 1.5, 3.0),
                                                  robot("tb", "tiago_base", 3.0, 1.2)],
                          map_name=write_narrow_door_map(tmp_path), stations=NARROW_DOOR_STATIONS,
                          max_sim_time=60)
    e = Engine(load_scenario(path))
    try:
        refused = e.submit(cmds.AssignTask("rb", "room", 5, "delivery"))
        anyone = e.submit(cmds.AssignTask(None, "room", 5, "delivery"))
        e.step(0.0)
        with pytest.raises(TaskRejected) as info:
            refused.result(timeout=0)
        assert info.value.field == "station" and "rb cannot reach station 'room'" in str(info.value)
        assert "\n" not in str(info.value)
        assert anyone.result(timeout=0).robot_name == "tb"
        assert [t.robot_name for t in e.all_tasks()] == ["tb"]
    finally:
        e.close()
