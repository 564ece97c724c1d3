"""Engines set up for tests that call the traffic stage's decisions directly."""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from sim.engine.engine import Engine
from sim.world.scenario import load_scenario
from tests.sim.scenario_factory import write_scenario


@contextmanager
def after_one_step(tmp_path: Path, name: str, robots: list[dict[str, Any]], tasks: list[dict[str, Any]],
                   map_name: str = "aws_hospital") -> Iterator[Engine]:
    """The engine of these robots and tasks on the map's own stations (rules on), one step in,
    its tasks started and no robot giving way yet."""
    e = Engine(load_scenario(write_scenario(tmp_path, name, robots, tasks, map_name=map_name, stations=[])),
               seed=0, traffic_rules=True)
    try:
        e.step(0.05)
        e.traffic.giving.clear()
        yield e
    finally:
        e.physics.close()
