"""Engines set up for tests that call the traffic stage's decisions directly."""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from fsm.robot_states import RobotState
from sim.engine.engine import Engine
from sim.world.scenario import load_scenario
from tests.sim.scenario_factory import robot, write_scenario

# AWS soak 20261223 #59's pair at a double door: a Ridgeback (the first) and a TIAGo beside it
DOOR_PAIR = [robot("ridgeback", "ridgeback", 5.25, -8.81, -0.03), robot("tiago", "tiago_base", 5.74, -10.10, 0.1)]


@contextmanager
def after_one_step(tmp_path: Path, name: str, robots: list[dict[str, Any]], tasks: list[dict[str, Any]],
                   map_name: str = "aws_hospital", stations: Sequence[dict[str, Any]] = ()) -> Iterator[Engine]:
    """The engine of these robots and tasks on the map's own stations and `stations` (rules on),
    one step in, its tasks started and no robot giving way yet."""
    e = Engine(load_scenario(write_scenario(tmp_path, name, robots, tasks, map_name=map_name,
                                            stations=list(stations))),
               seed=0, traffic_rules=True)
    try:
        e.step(0.05)
        e.traffic.giving.clear()
        yield e
    finally:
        e.physics.close()


def no_one_giving_way(e: Engine) -> None:
    """Whatever the first step decided: every robot out of YIELD and PASS, and nobody giving way
    (the test sets up who gives way to whom itself)."""
    for r in e.traffic.robots.values():
        if r.machine.state in (RobotState.YIELD, RobotState.PASS):
            r.machine.clear()
    e.traffic.giving.clear()
