"""Recurring schedules in a scenario: validation in one line, and runs made from the sim clock."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from fsm.config.errors import ConfigError
from sim.contract import commands as cmds
from sim.engine.engine import Engine
from sim.world.scenario import bundled_scenario_names, load_scenario
from tests.sim.scenario_factory import NORTH_CORRIDOR_Y, robot, write_scenario


def schedule(goal: str, every_s: float, from_s: float, until_s: float | None, robot_name: str = "r",
             **extra) -> dict:
    out = {"every_s": every_s, "from_s": from_s, "robot": robot_name, "goal": goal, "priority": 5,
           "task_type": "delivery", **extra}
    if until_s is not None:
        out["until_s"] = until_s
    return out


def with_schedules(path, schedules: list[dict]):
    data = yaml.safe_load(path.read_text())
    data["schedules"] = schedules
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def test_a_short_run_makes_and_completes_every_scheduled_task(tmp_path):
    path = with_schedules(write_scenario(tmp_path, "sched", [robot("r", "tiago_base", 14.0, NORTH_CORRIDOR_Y)]), [
        schedule("north_x20", 40, 0, 40, wait_time=1.0),  # runs at 0 and 40
        schedule("north_west_end", 40, 20, 60, robot_name="any"),  # runs at 20 and 60
    ])
    scenario = load_scenario(path)
    assert [(s.every_s, s.from_s, s.until_s, s.robot) for s in scenario.schedules] == [
        (40.0, 0.0, 40.0, "r"), (40.0, 20.0, 60.0, None)]
    e = Engine(scenario)
    e.run()
    assert e.finished and not e.timed_out
    tasks = e.fleet.manager.tasks()
    assert [(t.schedule_id, t.goal_id) for t in tasks] == [
        (1, "north_x20"), (2, "north_west_end"), (1, "north_x20"), (2, "north_west_end")]
    assert [round(t.assigned_at) for t in tasks] == [0, 20, 40, 60]
    assert all(t.status.value == "completed" and t.robot_name == "r" for t in tasks)
    records = [r for r in e.events_log if r["event"] == "schedule"]
    assert [(r["schedule"], r["kind"]) for r in records] == [(1, "schedule_added"), (2, "schedule_added")]
    assigned = [r for r in e.events_log if r["event"] == "task" and r["kind"] == "assigned"]
    assert assigned[1]["detail"].startswith("schedule 2, every 40 s; any robot: r finishes soonest")
    assert e.snapshot().extra["schedules"] == tuple(e.fleet.manager.schedules())


def test_schedule_commands_go_through_the_inbox_and_a_reopened_database_does_not_add_them_again(tmp_path):
    path = with_schedules(write_scenario(tmp_path, "sched", [robot("r", "tiago_base", 14.0, NORTH_CORRIDOR_Y)]),
                          [schedule("north_x20", 30, 0, None)])
    db = tmp_path / "tasks.db"
    e = Engine.from_file(path, db_path=db)
    e.step(0.5)  # the run at 0
    added = e.submit(cmds.AddSchedule("r", "north_west_end", 4, "delivery", every_s=60, from_s=100))
    paused = e.submit(cmds.SetSchedulePaused(1, True))
    e.step(0.5)
    assert added.result(timeout=0).id == 2 and added.result(timeout=0).next_at_s == 100.0
    assert paused.result(timeout=0).paused
    deleted = e.submit(cmds.DeleteSchedule(2))
    bad = e.submit(cmds.SetSchedulePaused(7, False))
    e.step(0.5)
    assert deleted.result(timeout=0).id == 2
    assert str(bad.exception(timeout=0)) == "schedule_id: no schedule with id 7"
    assert [t.schedule_id for t in e.all_tasks()] == [1]  # the run at 0, before the pause
    e.close()
    again = Engine.from_file(path, db_path=db)
    assert [(s.id, s.paused) for s in again.fleet.manager.schedules()] == [(1, True)]
    again.close()


@pytest.mark.parametrize(("entry", "message"), [
    ({"every_s": 0}, "schedules[0].every_s: must be at least 1, got 0.0"),
    ({"until_s": 500}, "schedules[0].until_s: must not exceed options.max_sim_time (240 s), got 500"),
    ({"from_s": 50, "until_s": 20}, "schedules[0].until_s: must not be before from_s (50 s), got 20"),
    ({"from_s": 240}, "schedules[0].from_s: must be before options.max_sim_time (240 s), got 240"),
    ({"robot": "ghost"}, "schedules[0].robot: unknown robot 'ghost' (robots: r, or any)"),
    ({"priority": 10}, "schedules[0].priority: must be at most 9, got 10"),
    ({"every": 30}, "schedules[0].every: unknown field (allowed: every_s, from_s, goal, priority, robot, "
                    "task_type, until_s, wait_time)"),
    ({"goal": "roof"}, "schedules[0].goal: unknown station 'roof'"),
])
def test_a_bad_schedule_is_one_line_naming_file_line_and_field(tmp_path, entry, message):
    item = {**schedule("north_x20", 30, 0, 100), **entry}
    path = with_schedules(write_scenario(tmp_path, "bad", [robot("r", "tiago_base", 14.0, NORTH_CORRIDOR_Y)]), [item])
    with pytest.raises(ConfigError) as info:
        Engine(load_scenario(path)).close()
    text = str(info.value)
    assert "\n" not in text and text.startswith(f"{path}:") and text.endswith(message)
    line = int(text.split(":")[1])
    assert path.read_text().splitlines()[line - 1].lstrip(" -").split(":")[0] in {*entry, "goal"}


@pytest.mark.parametrize("name", bundled_scenario_names())
def test_every_bundled_and_documented_scenario_loads(name) -> None:
    """A bundled scenario that a later rule refuses (a secure task type in a schedule) is a broken
    product: each one must load."""
    assert load_scenario(name).name


@pytest.mark.parametrize("path", sorted(Path(__file__).resolve().parents[2].glob("docs/**/*.yaml")))
def test_every_scenario_in_the_docs_loads(path) -> None:
    assert load_scenario(path).name
