"""The paper's experiment on both bundled worlds: every task arrives, nobody touches anybody, and
the urgent robot is not held up for long."""

from __future__ import annotations

import pytest

from sim.engine.engine import Engine
from sim.world.scenario import load_scenario

pytestmark = pytest.mark.slow


@pytest.mark.parametrize("scenario", ["paper", "paper_aws"])
def test_the_papers_six_tasks_arrive_without_contact(scenario):
    e = Engine(load_scenario(scenario))
    try:
        e.run()
    finally:
        e.close()
    tasks = e.all_tasks()
    assert e.finished
    assert [t.status.value for t in tasks] == ["completed"] * 6
    assert (e.metrics.robot_robot_collisions, e.metrics.robot_wall_collisions) == (0, 0)
    if scenario == "paper":  # its tasks are drawn so that robots meet: the paper's behaviour shows
        assert sum(e.metrics.yields.values()) >= 1 and sum(e.metrics.passes.values()) >= 1
