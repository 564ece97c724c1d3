"""A task's longest stand: the longest its robot was under way without getting nearer its station
(`RunMetrics.record_goal_distance`), waits for other robots included, an operator's pause not."""

from __future__ import annotations

import pytest

from sim.engine.engine import Engine
from sim.engine.run_metrics import STAND_GAP_S, RunMetrics
from sim.motion.navigation import PROGRESS_STEP_M
from sim.world.scenario import load_scenario
from tests.sim.scenario_factory import NORTH_CORRIDOR_Y, robot, task, write_scenario


def feed(m: RunMetrics, task_id: int, t_s: float, samples: list[tuple[float, float]], dt_s: float = 0.1) -> float:
    """From `t_s`, (duration [s], goal distance [m]) pieces sampled every `dt_s`; returns the end time [s]."""
    for duration_s, goal_m in samples:
        for _ in range(round(duration_s / dt_s)):
            m.record_goal_distance(task_id, goal_m, t_s)
            t_s += dt_s
    return t_s


def test_a_stand_is_the_time_without_getting_nearer():
    m = RunMetrics(("r",))
    t = feed(m, 1, 0.0, [(5.0, 10.0)])  # stands 5 s at 10 m
    assert m.task_longest_stand_s[1] == pytest.approx(4.9, abs=0.11)
    t = feed(m, 1, t, [(1.0, 10.0 - 2 * PROGRESS_STEP_M), (2.0, 10.0 - 1.5 * PROGRESS_STEP_M)])  # nearer, back a bit
    assert m.task_longest_stand_s[1] == pytest.approx(4.9, abs=0.11)  # 3 s since it last got nearer: not longer
    feed(m, 1, t, [(8.0, 12.0)])  # a detour away from the station is no progress
    assert m.task_longest_stand_s[1] == pytest.approx(11.0, abs=0.11)
    assert 2 not in m.task_longest_stand_s


def test_time_not_under_way_is_not_a_stand():
    m = RunMetrics(("r",))
    t = feed(m, 1, 0.0, [(3.0, 10.0)])
    feed(m, 1, t + STAND_GAP_S + 20.0, [(3.0, 10.0)])  # not seen between: paused, or working at a station
    assert m.task_longest_stand_s[1] == pytest.approx(2.9, abs=0.11)


def test_a_task_resumed_farther_away_is_measured_from_where_it_resumes():
    """A task preempted 10 m from its station, and resumed 140 m round from it after the other
    task, gets nearer all the way back: no stand (random floor 4, soak 20261241 #7: 108 s)."""
    m = RunMetrics(("r",))
    t = feed(m, 1, 0.0, [(3.0, 10.0)])
    feed(m, 1, t + 100.0, [(1.0, 140.0 - 5.0 * k) for k in range(20)])
    assert m.task_longest_stand_s[1] == pytest.approx(2.9, abs=0.11)  # the first stretch's


def run(tmp_path, pause_s: float | None) -> Engine:
    path = write_scenario(tmp_path, "trip", [robot("r", "tiago_base", 14.0, NORTH_CORRIDOR_Y)],
                          [task("r", "north_x40", 5)])
    e = Engine(load_scenario(path))
    e.step(4.0)
    if pause_s is not None:
        e.fleet.manager.pause_robot("r")
        e.step(pause_s)
        e.fleet.manager.resume_robot("r")
    e.run()
    return e


def test_a_robot_driving_alone_never_stands_long(tmp_path):
    e = run(tmp_path, None)
    try:
        (t,) = e.all_tasks()
        assert t.status.value == "completed"
        assert e.metrics.task_longest_stand_s[t.id] < 3.0
    finally:
        e.physics.close()


def test_an_operators_pause_is_not_a_stand(tmp_path):
    e = run(tmp_path, 30.0)
    try:
        (t,) = e.all_tasks()
        assert t.status.value == "completed" and t.finished_at - t.started_at > 30.0  # it was paused
        assert e.metrics.task_longest_stand_s[t.id] < 3.0
    finally:
        e.physics.close()
