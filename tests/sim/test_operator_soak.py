"""A tiny operator soak (benchmarks/operator_soak.py): a run with an operator changing things
mid-run keeps every task and every robot apart, and the JSON adds up."""

from __future__ import annotations

import numpy as np
import pytest

from benchmarks import operator_soak
from benchmarks.soak import ScenarioMaker


def test_actions_are_reproducible_and_every_hold_ends() -> None:
    a = operator_soak.plan_actions(np.random.default_rng([5, 2, 1]))
    b = operator_soak.plan_actions(np.random.default_rng([5, 2, 1]))
    assert [x.__dict__ for x in a] == [x.__dict__ for x in b]
    for seed in range(20):
        actions = operator_soak.plan_actions(np.random.default_rng([seed, 0, 1]))
        lo, hi = operator_soak.ACTIONS
        assert lo <= len(actions) <= hi and [x.at_s for x in actions] == sorted(x.at_s for x in actions)
        for x in actions:
            assert x.kind in operator_soak.KINDS
            holds = x.kind in ("pause", "out_of_service", "emergency_stop")
            assert (x.undo_at_s is not None) == holds
            if holds:
                assert operator_soak.HOLD_S[0] <= x.undo_at_s - x.at_s <= operator_soak.HOLD_S[1] + 0.01


@pytest.fixture(scope="module")
def run() -> dict:
    maker = ScenarioMaker("hospital", (3, 3), (1, 2))
    return operator_soak.run_scenario(maker, 47, 0, None)  # seed 47: every kind of action


def test_an_operator_mid_run_loses_no_task_and_robots_stay_apart(run) -> None:
    assert run["crash"] is None and run["command_errors"] == []
    assert {"emergency_stop", "release", "pause", "resume", "out_of_service", "back_in_service", "assign"} \
        <= set(run["applied"])
    assert run["open"] == 0 and run["cancelled_unasked"] == [] and not run["out_of_time"]
    assert set(run["tasks"]) <= {"completed", "cancelled"} and run["failed_by_reason"] == {}
    assert run["robot_robot"] == 0 and run["robot_wall"] == 0


def test_the_soak_json_adds_up(run) -> None:
    result = operator_soak.aggregate([run, run], map_name="hospital", seed=47)
    assert result["scenarios"] == 2
    assert result["actions"]["applied"] == {k: 2 * v for k, v in sorted(run["applied"].items())}
    assert sum(v for k, v in result["tasks"].items() if k not in ("open", "failed_by_reason", "cancelled_unasked")) \
        == 2 * sum(run["tasks"].values())
    assert result["longest_stand_s"]["max"] == run["longest_stand_s"]
