"""Stations, robots and task types from YAML: values, formats, and one-line errors."""

from __future__ import annotations

import pytest

from fsm.config.errors import ConfigError
from fsm.config.fleet_config import (
    FleetConfig,
    RobotSpec,
    StartPose,
    Station,
    bundled_task_types,
    load_fleet_config,
    load_robots,
    load_stations,
    load_task_types,
    parse_robots,
    parse_stations,
    parse_task_types,
)
from fsm.config.yaml_source import parse_yaml

STATIONS = """\
stations:
  - {id: pharmacy, x: 3.5, y: 12, yaw: 1.57, name: Pharmacy}
  - id: '101'
    x: -2
    y: 0.5
"""

ROBOTS = """\
robots:
  - {name: tiago_1, model: tiago_base, start: pharmacy}
  - name: ridgeback
    model: ridgeback
    start: {x: 1.0, y: 2.0}
  - {name: tiago_2, model: tiago_base, start: '101'}
"""


def write(tmp_path, name: str, text: str):
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def test_stations_parse_with_defaults() -> None:
    stations = parse_stations(parse_yaml(STATIONS, "s.yaml"), "s.yaml")
    assert list(stations) == ["pharmacy", "101"]
    assert stations["pharmacy"] == Station("pharmacy", 3.5, 12.0, 1.57, "Pharmacy")
    assert stations["101"] == Station("101", -2.0, 0.5, None, "101")
    assert isinstance(stations["pharmacy"].y_m, float)


def test_top_level_list_is_accepted() -> None:
    stations = parse_stations(parse_yaml("- {id: a, x: 0, y: 0}\n", "s.yaml"), "s.yaml")
    assert list(stations) == ["a"]
    assert parse_task_types(parse_yaml("[a, b]", "t.yaml"), "t.yaml") == ("a", "b")


def test_robots_parse_pose_and_station_starts() -> None:
    stations = parse_stations(parse_yaml(STATIONS, "s.yaml"), "s.yaml")
    robots = parse_robots(parse_yaml(ROBOTS, "r.yaml"), "r.yaml", stations)
    assert robots["tiago_1"] == RobotSpec("tiago_1", "tiago_base", "pharmacy")
    assert robots["ridgeback"].start == StartPose(1.0, 2.0, 0.0)
    assert robots["tiago_2"].start == "101"
    config = FleetConfig(stations, robots, ("delivery",))
    assert config.start_pose("tiago_1") == StartPose(3.5, 12.0, 1.57)
    assert config.start_pose("tiago_2") == StartPose(-2.0, 0.5, 0.0)
    assert config.start_pose("ridgeback") == StartPose(1.0, 2.0, 0.0)


STATION_ERRORS = [
    ("stations:\n  - {id: a, x: 1, y: 2}\n  - {id: b, x: abc, y: 2}\n", 3, "stations[1].x",
     "must be a number, got 'abc'"),
    ("- {id: a, x: 1, y: true}\n", 1, "stations[0].y", "must be a number, got true"),
    ("- {id: a, x: 1, y: .nan}\n", 1, "stations[0].y", "must be a finite number"),
    ("- {id: a, x: 1, y: 1, yaw: north}\n", 1, "stations[0].yaw", "must be a number"),
    ("- {id: a, x: 1}\n", 1, "stations[0].y", "missing required field"),
    ("- {x: 1, y: 1}\n", 1, "stations[0].id", "missing required field"),
    ("- {id: '', x: 1, y: 1}\n", 1, "stations[0].id", "must not be empty"),
    ("- {id: ' a', x: 1, y: 1}\n", 1, "stations[0].id", "must not start or end with spaces"),
    ("- {id: true, x: 1, y: 1}\n", 1, "stations[0].id", "must be a string, got true"),
    ("- {id: 5, x: 1, y: 1}\n", 1, "stations[0].id", "must be a string, got the number 5 (quote it: '5')"),
    ("- {id: a, x: 1, y: 1, z: 3}\n", 1, "stations[0].z", "unknown field"),
    ("- {id: a, x: 1, y: 1, name: 7}\n", 1, "stations[0].name", "must be a string, got 7"),
    ("- {id: a, x: 1, y: 1}\n- {id: a, x: 2, y: 2}\n", 2, "stations[1].id",
     "duplicate station id 'a' (first on line 1)"),
    ("- 5\n", 1, "stations[0]", "must be a mapping, got 5"),
    ("stations: 3\n", 1, "stations", "must be a list, got 3"),
    ("stations: []\n", 1, "stations", "must list at least one station"),
    ("{}\n", 1, "stations", "missing required field"),
    ("stations: []\nrobots: []\n", 2, "robots", "unknown field"),
    ("hello\n", None, None, "expected a list of stations"),
    ("", None, None, "file is empty"),
]


@pytest.mark.parametrize(("text", "line", "field", "problem"), STATION_ERRORS)
def test_station_errors(tmp_path, text, line, field, problem) -> None:
    path = write(tmp_path, "stations.yaml", text)
    with pytest.raises(ConfigError) as info:
        load_stations(path)
    err = info.value
    assert (err.file, err.line, err.field) == (str(path), line, field)
    assert problem in err.problem
    assert "\n" not in str(err)


ROBOT_ERRORS = [
    ("- {model: m, start: a}\n", 1, "robots[0].name", "missing required field"),
    ("- {name: r, start: a}\n", 1, "robots[0].model", "missing required field"),
    ("- {name: r, model: m}\n", 1, "robots[0].start", "missing required field"),
    ("- {name: r, model: '', start: a}\n", 1, "robots[0].model", "must not be empty"),
    ("- {name: r, model: m, start: nowhere}\n", 1, "robots[0].start", "unknown station 'nowhere'"),
    ("- {name: r, model: m, start: [1, 2]}\n", 1, "robots[0].start", "must be a string"),
    ("- {name: r, model: m, start: {x: 1}}\n", 1, "robots[0].start.y", "missing required field"),
    ("- {name: r, model: m, start: {x: 1, y: no}}\n", 1, "robots[0].start.y",
     "must be a number, got false"),
    ("- {name: r, model: m, start: {x: 1, y: 1, z: 0}}\n", 1, "robots[0].start.z",
     "unknown field"),
    ("- {name: r, model: m, start: a, colour: red}\n", 1, "robots[0].colour", "unknown field"),
    ("- {name: r, model: m, start: a}\n- name: r\n  model: m\n  start: a\n", 2, "robots[1].name",
     "duplicate robot name 'r' (first on line 1)"),
    ("robots: []\n", 1, "robots", "must list at least one robot"),
]


@pytest.mark.parametrize(("text", "line", "field", "problem"), ROBOT_ERRORS)
def test_robot_errors(tmp_path, text, line, field, problem) -> None:
    stations = {"a": Station("a", 0.0, 0.0, None, "a")}
    path = write(tmp_path, "robots.yaml", text)
    with pytest.raises(ConfigError) as info:
        load_robots(path, stations)
    err = info.value
    assert (err.file, err.line, err.field) == (str(path), line, field)
    assert problem in err.problem


def test_robot_station_start_unchecked_without_stations() -> None:
    robots = parse_robots(parse_yaml("- {name: r, model: m, start: anywhere}\n", "r.yaml"), "r.yaml")
    assert robots["r"].start == "anywhere"


TASK_TYPE_ERRORS = [
    ("task_types: [a, 3]\n", 1, "task_types[1]", "must be a string, got 3"),
    ("task_types:\n  - a\n  - ''\n", 3, "task_types[1]", "must be a non-empty name"),
    ("task_types:\n  - a\n  - b\n  - a\n", 4, "task_types[2]",
     "duplicate task type 'a' (first on line 2)"),
    ("task_types: []\n", 1, "task_types", "must list at least one task type"),
    ("task_types: a\n", 1, "task_types", "must be a list, got 'a'"),
    ("types: [a]\n", 1, "types", "unknown field"),
]


@pytest.mark.parametrize(("text", "line", "field", "problem"), TASK_TYPE_ERRORS)
def test_task_type_errors(tmp_path, text, line, field, problem) -> None:
    path = write(tmp_path, "types.yaml", text)
    with pytest.raises(ConfigError) as info:
        load_task_types(path)
    err = info.value
    assert (err.file, err.line, err.field) == (str(path), line, field)
    assert problem in err.problem


def test_bundled_task_types_are_hospital_tasks() -> None:
    types = bundled_task_types()
    assert {"delivery", "medication", "lab_sample", "linen", "meals", "waste"} <= set(types)
    assert len(set(types)) == len(types)


def test_load_fleet_config(tmp_path) -> None:
    stations = write(tmp_path, "stations.yaml", STATIONS)
    robots = write(tmp_path, "robots.yaml", ROBOTS)
    config = load_fleet_config(stations, robots)
    assert config.task_types == bundled_task_types()
    assert list(config.robots) == ["tiago_1", "ridgeback", "tiago_2"]
    types = write(tmp_path, "types.yaml", "[delivery, pickup]\n")
    assert load_fleet_config(stations, robots, types).task_types == ("delivery", "pickup")


def test_load_fleet_config_checks_station_starts(tmp_path) -> None:
    stations = write(tmp_path, "stations.yaml", "- {id: a, x: 0, y: 0}\n")
    robots = write(tmp_path, "robots.yaml", "- {name: r, model: m, start: a}\n"
                                            "- {name: s, model: m, start: b}\n")
    with pytest.raises(ConfigError, match=r"robots\.yaml:2: robots\[1\]\.start: unknown station 'b'"):
        load_fleet_config(stations, robots)


def test_missing_file(tmp_path) -> None:
    with pytest.raises(ConfigError, match="file not found"):
        load_stations(tmp_path / "nope.yaml")
