"""Where the console's engine comes from: the bundled scenario, and the factory the worker thread calls."""

from __future__ import annotations

from collections.abc import Callable
from importlib import resources
from pathlib import Path

from fsm.roles import Roles
from sim.contract.engine_api import EngineAPI


def default_scenario_path() -> Path:
    """The bundled hospital with the paper's three robots."""
    return Path(str(resources.files("resources") / "scenarios" / "hospital.yaml"))


def engine_factory_for(scenario_path: str | Path | None, db_path: str | Path | None,
                       roles: Roles | None = None) -> Callable[[], EngineAPI]:
    """A callable that builds the real engine (called inside the worker thread), its task manager
    held to `roles` (None: everyone is a supervisor)."""
    path = Path(scenario_path) if scenario_path else default_scenario_path()

    def build() -> EngineAPI:
        from sim.engine.engine import (
            Engine,  # pybullet is loaded, and its client made, in the worker thread
        )

        return Engine.from_file(path, db_path=None if db_path is None else Path(db_path), roles=roles)

    return build
