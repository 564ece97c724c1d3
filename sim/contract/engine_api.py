"""The engine as its drivers see it: what the console's worker, the CLI and the tests may call.

`sim.engine.engine.Engine` implements it; so does the console tests' fake engine (the type checker
holds both to it). Thread rules: `submit` and `set_lidar_robots` from any thread; everything else
only from the thread that owns the engine.
"""

from __future__ import annotations

from concurrent.futures import Future
from typing import Any, Protocol

from fsm.task import Task
from sim.contract.commands import Command
from sim.contract.snapshot import Changes, Snapshot
from sim.world.world_info import WorldInfo


class EngineAPI(Protocol):
    """A deterministic simulation stepped by its owner thread."""

    @property
    def world(self) -> WorldInfo:
        """Static facts about the run (map, stations, robots, task types, the state graph)."""
        ...

    def submit(self, command: Command) -> Future[Any]:
        """Queue an operator command (any thread); the Future resolves when it is applied."""
        ...

    def set_lidar_robots(self, names: set[str] | frozenset[str]) -> None:
        """Robots whose lidar rays go into snapshots (any thread)."""
        ...

    def step(self, dt_s: float) -> Snapshot:
        """Advance by `dt_s` sim seconds (`step(0)` applies commands only) and describe the world."""
        ...

    def snapshot(self) -> Snapshot:
        """The world as it is now; changes nothing."""
        ...

    def drain_changes(self) -> Changes:
        """Task updates and events since the previous drain, each handed out once."""
        ...

    def all_tasks(self) -> list[Task]:
        """Every task the engine knows (restored ones included)."""
        ...

    def close(self) -> None:
        """Release the physics client and the task store."""
        ...
