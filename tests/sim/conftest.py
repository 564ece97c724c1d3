"""Fixtures shared by the simulator's tests."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import pytest

from benchmarks import random_floor as floor_generator


@pytest.fixture(scope="session")
def random_floor(tmp_path_factory: pytest.TempPathFactory) -> Callable[[int], Path]:
    """A floor nobody drew: `benchmarks/random_floor.py --seed S`, made once per seed and session."""
    made: dict[int, Path] = {}

    def floor(seed: int) -> Path:
        if seed not in made:
            directory = tmp_path_factory.mktemp(f"random_floor_{seed}")
            floor_generator.make_floor(seed, directory, out_label="DIR")
            made[seed] = directory
        return made[seed]
    return floor
