"""Engine.close() releases what the engine owns: the pybullet client and the task store."""

from __future__ import annotations

import sqlite3
from pathlib import Path

import pytest

from fsm.task_store import TaskStore
from sim.engine.engine import Engine
from sim.world.scenario import load_scenario
from tests.sim.scenario_factory import NORTH_CORRIDOR_Y, robot, write_scenario


def test_close_closes_the_task_store(tmp_path: Path) -> None:
    path = write_scenario(tmp_path, "close", [robot("r", "tiago_base", 14.0, NORTH_CORRIDOR_Y)])
    store = TaskStore(tmp_path / "tasks.sqlite")
    engine = Engine(load_scenario(path), store=store)
    engine.close()
    with pytest.raises(sqlite3.ProgrammingError, match="closed database"):
        store.journal_mode()
