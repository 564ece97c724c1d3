"""`hospital-fleet simulate`: outputs, exit codes, and a clear one-line error for each bad input."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest
import yaml

from hospital_fleet.cli import main
from tests.sim.scenario_factory import NORTH_CORRIDOR_Y, robot, task, write_scenario


def write_sealed_room_map(directory):
    """A 10 x 6 m ROS map: an open hall on the left, a sealed room (no door) on the right."""
    res = 0.05
    img = np.full((120, 200), 254, dtype=np.uint8)  # rows top-down
    img[:3, :] = img[-3:, :] = 0
    img[:, :3] = img[:, -3:] = 0
    img[:, 130:134] = 0  # the sealed room's wall, x 6.5-6.7 m
    img[10:20, 40:50] = 205  # an unknown patch (counts as blocked)
    (directory / "sealed.pgm").write_bytes(b"P5\n200 120\n255\n" + img.tobytes())
    (directory / "sealed.yaml").write_text(yaml.safe_dump({
        "image": "sealed.pgm", "resolution": res, "origin": [0.0, 0.0, 0.0], "negate": 0,
        "occupied_thresh": 0.65, "free_thresh": 0.196}), encoding="utf-8")
    return "sealed.yaml"


def test_unreachable_goal_is_rejected_at_assignment_and_the_next_task_runs(tmp_path):
    map_file = write_sealed_room_map(tmp_path)
    stations = [{"id": "hall", "x": 4.0, "y": 3.0}, {"id": "sealed", "x": 8.5, "y": 3.0}]
    path = write_scenario(tmp_path, "sealed_run", [robot("r", "tiago_base", 1.0, 1.0)],
                          [task("r", "sealed", 7), task("r", "hall", 3)], map_name=map_file, stations=stations)
    out = tmp_path / "out"
    assert main(["simulate", str(path), "--out", str(out), "--quiet"]) == 0
    data = json.loads((out / "summary.json").read_text())
    assert [(t["goal"], t["status"]) for t in data["tasks"]] == [("hall", "completed")]
    (rejected,) = data["rejected"]
    assert rejected["goal"] == "sealed" and rejected["robot"] == "r" and rejected["priority"] == 7
    assert rejected["reason"] == "r cannot reach station 'sealed': no free way there at all"
    assert data["finished"] is True
    events = [json.loads(line) for line in (out / "events.jsonl").read_text().splitlines()]
    assert [e["goal"] for e in events if e["event"] == "task_rejected"] == ["sealed"]
    assert [e["t"] for e in events] == sorted(e["t"] for e in events)
    assert {"state", "task"} <= {e["event"] for e in events}


def test_summary_has_the_documented_shape(tmp_path):
    path = write_scenario(tmp_path, "shape", [robot("r", "tiago_base", 14.0, NORTH_CORRIDOR_Y)],
                          [task("r", "north_x20", 5, wait_time=2.0)])
    out = tmp_path / "out"
    assert main(["simulate", str(path), "--out", str(out), "--quiet", "--seed", "3"]) == 0
    data = json.loads((out / "summary.json").read_text())
    assert set(data) >= {"scenario", "seed", "traffic_rules", "sim_time_s", "wall_time_s", "real_time_factor",
                         "finished", "collisions", "robots", "tasks"}
    assert data["seed"] == 3 and data["traffic_rules"] is True
    r = data["robots"]["r"]
    assert set(r) >= {"model", "path_length_m", "final_state", "state_time_s", "transitions"}
    assert r["final_state"] == "WAIT_FOR_GOAL" and r["transitions"]["EXECUTING_GOAL"] == 1
    assert r["state_time_s"]["EXECUTING_GOAL"] == pytest.approx(2.0, abs=0.051)  # one physics step
    (t,) = data["tasks"]
    assert set(t) >= {"id", "robot", "goal", "task_type", "priority", "wait_time", "status", "reason", "assigned_s",
                      "started_s", "arrived_s", "finished_s", "path_length_m"}
    assert t["path_length_m"] == pytest.approx(6.0, abs=0.3)
    assert t["finished_s"] - t["arrived_s"] == pytest.approx(2.0, abs=0.05)


def test_time_running_out_exits_3_and_still_writes(tmp_path):
    path = write_scenario(tmp_path, "slow", [robot("r", "tiago_base", 14.0, NORTH_CORRIDOR_Y)],
                          [task("r", "north_east_end", 5)])
    out = tmp_path / "out"
    assert main(["simulate", str(path), "--out", str(out), "--quiet", "--max-sim-time", "5"]) == 3
    data = json.loads((out / "summary.json").read_text())
    assert data["finished"] is False and data["sim_time_s"] == pytest.approx(5.0, abs=0.05)


BASE_ROBOTS = [robot("a", "tiago_base", 14.0, NORTH_CORRIDOR_Y), robot("b", "tiago_base", 40.0, NORTH_CORRIDOR_Y)]


@pytest.mark.parametrize(("mutate", "expected"), [
    (lambda d: d["tasks"][0].update(goal="nowhere"), "tasks[0].goal: unknown station 'nowhere'"),
    (lambda d: d["robots"][0].update(model="hoverbot"), "robots[0].model: unknown or invalid robot model 'hoverbot'"),
    (lambda d: d["stations"].append({"id": "in_wall", "x": 12.0, "y": 14.0}), "is inside a wall"),
    (lambda d: d["robots"][0].update(start={"x": 12.0, "y": 14.0}), "robots[0].start: robot 'a' starts at (12, 14)"),
    (lambda d: d["robots"][0].update(start={"x": 80.0, "y": 14.0}), "off the map"),
    (lambda d: d["robots"][1].update(start={"x": 14.2, "y": NORTH_CORRIDOR_Y}), "starts overlapping robot 'a'"),
    (lambda d: d["tasks"][0].update(priority=12), "tasks[0].priority: must be at most 9, got 12"),
    (lambda d: d["tasks"][0].update(priority="high"), "tasks[0].priority: must be an integer"),
    (lambda d: d["tasks"][0].update(wait_time=-3), "tasks[0].wait_time: must be at least 0"),
    (lambda d: d["tasks"][0].update(wait_time="soon"), "tasks[0].wait_time: must be a number"),
    (lambda d: d.update(map="missing/map.yaml"), "map: cannot load map 'missing/map.yaml'"),
    (lambda d: d.update(colour="blue"), "colour: unknown field"),
    (lambda d: d["options"].update(speed=3), "options.speed: unknown field"),
])
def test_invalid_input_exits_2_with_a_one_line_message(tmp_path, capsys, mutate, expected):
    path = write_scenario(tmp_path, "bad", [dict(r) for r in BASE_ROBOTS], [task("a", "north_east_end", 5)])
    data = yaml.safe_load(path.read_text())
    mutate(data)
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    assert main(["simulate", str(path), "--out", str(tmp_path / "out"), "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1, err
    assert str(path) in err and expected in err, err
    assert "Traceback" not in err


def test_unreadable_map_image_is_a_clear_error(tmp_path, capsys):
    map_file = write_sealed_room_map(tmp_path)
    (tmp_path / "sealed.pgm").write_bytes(b"not an image")
    path = write_scenario(tmp_path, "badimg", [robot("r", "tiago_base", 1.0, 1.0)], map_name=map_file,
                          stations=[{"id": "hall", "x": 4.0, "y": 3.0}])
    assert main(["simulate", str(path), "--out", str(tmp_path / "out"), "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "map:" in err and "sealed.pgm" in err, err


def test_console_script_runs_as_a_process(tmp_path):
    path = write_scenario(tmp_path, "proc", [robot("r", "tiago_base", 14.0, NORTH_CORRIDOR_Y)],
                          [task("r", "north_x20", 5)])
    proc = subprocess.run([sys.executable, "-m", "hospital_fleet", "simulate", str(path), "--out",
                           str(tmp_path / "o")], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert "sim" in proc.stderr and "tasks" in proc.stderr  # the progress line
    assert "1/1 tasks completed" in proc.stdout


def test_bundled_scenario_by_name_and_a_clean_stdout(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "hospital_fleet", "simulate", "paper", "--out", str(tmp_path / "o"),
                           "--quiet", "--max-sim-time", "2"], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 3, proc.stderr  # 2 sim seconds are not enough to finish
    assert proc.stdout.startswith("paper: max sim time reached"), proc.stdout
    assert proc.stderr == ""  # --quiet: no progress line, and no pybullet banner either
    assert json.loads((tmp_path / "o" / "summary.json").read_text())["scenario"] == "paper"


def test_unknown_scenario_name_lists_the_bundled_ones(capsys, tmp_path):
    assert main(["simulate", "no_such_scenario", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert ("no_such_scenario: no such scenario file (bundled scenarios: custody, hospital, hospital_rounds, "
            "paper, paper_aws)") in err


@pytest.mark.parametrize("command", ["simulate", "experiment"])
def test_an_output_path_that_is_a_file_is_a_one_line_error_before_the_run(tmp_path, capsys, command):
    not_a_dir = tmp_path / "results.txt"
    not_a_dir.write_text("x")
    assert main([command, "paper", "--out", str(not_a_dir)]) == 2
    assert main([command, "paper", "--out", str(not_a_dir / "sub")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err[0].endswith("results.txt: --out: exists and is not a directory")
    assert "--out: cannot create the directory" in err[1]


@pytest.mark.parametrize("kind", ["directory", "text file"])
def test_console_refuses_a_db_that_is_not_a_task_database(tmp_path, capsys, kind):
    db = tmp_path / "tasks.db"
    if kind == "directory":
        db.mkdir()
    else:
        db.write_text("not a database at all, just some text\n" * 20)
    assert main(["console", "--smoke-test", "--db", str(db)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and str(db) in err, err


def test_a_speckled_slam_map_just_works(tmp_path):
    """Isolated occupied pixels (SLAM noise) neither block planning nor stop robots."""
    rng = np.random.default_rng(4)
    img = np.full((120, 200), 254, dtype=np.uint8)
    img[:3, :] = img[-3:, :] = 0
    img[:, :3] = img[:, -3:] = 0
    img[60, 20:180] = 0  # a thin (one pixel) wall across the middle, with a gap
    img[60, 90:110] = 254
    specks = rng.random(img.shape) < 0.004
    img[specks] = 0
    img[5:15, 5:15] = 254  # keep the start clear
    (tmp_path / "slam.pgm").write_bytes(b"P5\n200 120\n255\n" + img.tobytes())
    (tmp_path / "slam.yaml").write_text(yaml.safe_dump({
        "image": "slam.pgm", "resolution": 0.05, "origin": [0.0, 0.0, 0.0], "negate": 0,
        "occupied_thresh": 0.65, "free_thresh": 0.196}), encoding="utf-8")
    stations = [{"id": "far_corner", "x": 8.5, "y": 5.0}, {"id": "home", "x": 1.0, "y": 1.0}]
    path = write_scenario(tmp_path, "slam_run", [robot("r", "tiago_base", 0.5, 5.3)],
                          [task("r", "far_corner", 5), task("r", "home", 4)], map_name="slam.yaml", stations=stations)
    out = tmp_path / "out"
    assert main(["simulate", str(path), "--out", str(out), "--quiet"]) == 0
    data = json.loads((out / "summary.json").read_text())
    assert [t["status"] for t in data["tasks"]] == ["completed", "completed"]
