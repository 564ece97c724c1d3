"""Fixtures shared by the simulator's tests."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

from benchmarks import random_floor as floor_generator


@pytest.fixture(scope="session")
def random_floor_made(tmp_path_factory: pytest.TempPathFactory) -> Callable[[int], tuple[Path, dict[str, Any]]]:
    """A floor nobody drew, `benchmarks/random_floor.py --seed S`, made once per seed and session:
    its directory and the generator's summary."""
    made: dict[int, tuple[Path, dict[str, Any]]] = {}

    def floor(seed: int) -> tuple[Path, dict[str, Any]]:
        if seed not in made:
            directory = tmp_path_factory.mktemp(f"random_floor_{seed}")
            made[seed] = directory, floor_generator.make_floor(seed, directory, out_label="DIR")
        return made[seed]
    return floor


@pytest.fixture(scope="session")
def random_floor(random_floor_made: Callable[[int], tuple[Path, dict[str, Any]]]) -> Callable[[int], Path]:
    """The directory of `random_floor_made`'s floor of a seed."""
    return lambda seed: random_floor_made(seed)[0]
