"""A tiny soak (benchmarks/soak.py): the JSON's shape and that its numbers add up, not targets."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import yaml

from benchmarks import soak


@pytest.fixture(scope="module")
def tiny(tmp_path_factory) -> tuple[dict, list[dict], Path]:
    out = tmp_path_factory.mktemp("soak")
    result = soak.run_soak(scenarios=2, seed=3, map_name="hospital", jobs=1, out=out, robots=(2, 2),
                           tasks_per_robot=(1, 1), progress=False)
    runs = [json.loads(line) for line in (out / "runs.jsonl").read_text().splitlines()]
    return result, runs, out


def test_tiny_soak_json_adds_up(tiny) -> None:
    result, runs, _ = tiny
    assert set(result) >= {"tasks", "contacts", "runs_out_of_sim_time", "top_priority", "real_time_factor"}
    tasks = result["tasks"]
    assert tasks["total"] == 4 == sum(r["tasks"] for r in runs)
    assert tasks["completed"] + tasks["failed"] + tasks["other"] == tasks["total"]
    assert sum(tasks["failed_by_reason"].values()) == tasks["failed"]
    assert result["scenarios"] == len(runs) == 2 and result["robots"] == 4
    top = result["top_priority"]
    assert top["tasks"] == 2 and top["completed"] + top["failed"] <= 2
    assert top["time_over_free_flow"]["n"] == sum(r["top_task"]["ratio"] is not None for r in runs)
    assert result["contacts"]["robot_robot_episodes"] == sum(r["robot_contacts"] for r in runs)
    assert result["real_time_factor"] > 0
    stands = [r["longest_stand"]["s"] for r in runs if r["longest_stand"]]
    assert result["longest_stand_s"]["n"] == len(stands) == 2  # every run had a task under way
    assert result["longest_stand_s"]["max"] == max(stands)
    assert result["longest_stand_s"]["runs_over_60_s"] == sum(s > 60 for s in stands)


def test_scenarios_are_reproducible_and_as_specified() -> None:
    maker = soak.ScenarioMaker("hospital", (2, 8), (1, 4))
    a, b = maker.make(7, 4, True), maker.make(7, 4, True)
    assert a == b and a != maker.make(7, 5, True)
    for k in range(6):
        s = maker.make(1, k, False)
        assert 2 <= len(s["robots"]) <= 8
        assert {r["model"] for r in s["robots"]} == {"tiago_base", "ridgeback"}
        assert s["options"]["traffic_rules"] is False
        for t in s["tasks"]:
            assert 0 <= t["priority"] <= 9 and 0 <= t["at"] <= 60 and 0 <= t["wait_time"] <= 5
        per_robot = [sum(t["robot"] == r["name"] for t in s["tasks"]) for r in s["robots"]]
        assert all(1 <= n <= 4 for n in per_robot)


def test_free_flow_scenario_is_the_top_robot_alone_with_the_top_task() -> None:
    scenario = {"name": "s", "robots": [{"name": "a"}, {"name": "b"}],
                "tasks": [{"robot": "a", "priority": 5, "at": 1.0}, {"robot": "b", "priority": 9, "at": 30.0},
                          {"robot": "a", "priority": 9, "at": 10.0}]}
    assert soak.top_task_index(scenario) == 2
    alone = soak.free_flow_scenario(scenario, 2)
    assert alone["robots"] == [{"name": "a"}] and alone["tasks"] == [scenario["tasks"][2]]


def test_free_flow_from_where_the_task_started() -> None:
    scenario = {"name": "s", "robots": [{"name": "a", "start": {"x": 1.0, "y": 2.0, "yaw": 0.0}}],
                "tasks": [{"robot": "a", "priority": 9, "at": 40.0}]}
    alone = soak.free_flow_scenario(scenario, 0, (5.12345, -3.0, 1.5))
    assert alone["robots"][0]["start"] == {"x": 5.123, "y": -3.0, "yaw": 1.5}
    assert alone["tasks"][0]["at"] == 0.0 and scenario["tasks"][0]["at"] == 40.0


def test_tiny_soak_free_flow_starts_where_the_top_task_started(tiny) -> None:
    _, runs, out = tiny
    for r in runs:
        alone = yaml.safe_load((out / "scenarios" / f"{r['name']}_free_flow.yaml").read_text())
        start = alone["robots"][0]["start"]
        assert [start["x"], start["y"], start["yaw"]] == r["top_task"]["start_pose"]
        assert alone["tasks"][0]["at"] == 0.0


def test_task_start_pose_is_where_the_robot_stood(tmp_path: Path) -> None:
    """A robot's second task starts where its first one ended, not at the robot's start."""
    from sim.engine.engine import Engine
    from sim.world.scenario import load_scenario
    from tests.sim.scenario_factory import NORTH_CORRIDOR_Y, robot, task, write_scenario

    path = write_scenario(tmp_path, "two_trips", [robot("r", "tiago_base", 14.0, NORTH_CORRIDOR_Y)],
                          [task("r", "north_x20", 9), task("r", "north_x40", 1)])
    engine = Engine(load_scenario(path))
    engine.run()
    first, second = sorted(engine.all_tasks(), key=lambda t: -t.priority)
    assert first.status.value == second.status.value == "completed"
    x0, y0, _ = engine.metrics.task_start_pose[first.id]
    x1, y1, _ = engine.metrics.task_start_pose[second.id]
    assert abs(x0 - 14.0) < 0.05 and abs(y0 - NORTH_CORRIDOR_Y) < 0.05
    assert abs(x1 - 20.0) < 0.5 and abs(y1 - NORTH_CORRIDOR_Y) < 0.5


def test_reasons_are_grouped() -> None:
    assert soak.reason_class("no path to station 'lab' from (1.00, -2.5)") == \
        soak.reason_class("no path to station 'ward_a' from (3.25, 4.0)")


def test_cli_prints_json(tmp_path: Path, capsys) -> None:
    assert soak.main(["-n", "1", "--robots", "2-2", "--tasks-per-robot", "1-1", "--map", "hospital"]) == 0
    assert json.loads(capsys.readouterr().out)["scenarios"] == 1


def test_cli_bad_map_is_one_line(capsys) -> None:
    assert soak.main(["-n", "1", "--map", "nowhere"]) == 2
    err = capsys.readouterr().err.strip()
    assert "nowhere" in err and "\n" not in err


def test_a_map_given_by_path_is_written_absolute_and_names_the_scenarios(tmp_path: Path, monkeypatch) -> None:
    # a generated floor is a directory given by path; a scenario resolves its map against its own
    # directory, so the path it holds must not depend on where the soak was started
    monkeypatch.chdir(Path(__file__).resolve().parents[2])
    maker = soak.ScenarioMaker("resources/maps/aws_hospital", (2, 2), (1, 1))
    data = maker.make(seed=5, index=0, traffic_rules=True)
    assert data["name"] == "soak_aws_hospital_5_0"
    assert Path(data["map"]).is_absolute() and Path(data["map"]).is_dir()
    scenario_file = tmp_path / "elsewhere" / "s.yaml"
    scenario_file.parent.mkdir()
    scenario_file.write_text(yaml.safe_dump(data))
    from sim.maps.map_loader import load_map
    from sim.world.scenario import load_scenario
    assert load_map(load_scenario(scenario_file).map, base_dir=scenario_file.parent).name == "aws_hospital"
