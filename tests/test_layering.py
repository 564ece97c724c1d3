"""The core must load without the GUI or the physics engine (napari-style layering checks)."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

PROBE = """
import importlib, json, pkgutil, sys
root = sys.argv[1]
pkg = importlib.import_module(root)
for info in pkgutil.walk_packages(pkg.__path__, root + "."):
    importlib.import_module(info.name)
print(json.dumps(sorted(m.split(".")[0] for m in sys.modules)))
"""


def _loaded_top_level_modules(package: str) -> set[str]:
    out = subprocess.run([sys.executable, "-c", PROBE, package], capture_output=True, text=True, check=True)
    return set(json.loads(out.stdout.strip().splitlines()[-1]))


@pytest.mark.parametrize(
    ("package", "forbidden"),
    [
        ("fsm", {"PySide6", "pyqtgraph", "pybullet", "sim", "console"}),
        ("sim", {"PySide6", "pyqtgraph", "console"}),
    ],
)
def test_package_does_not_load_forbidden_modules(package: str, forbidden: set[str]) -> None:
    loaded = _loaded_top_level_modules(package)
    assert package in loaded
    assert not (loaded & forbidden), f"importing every {package} module loads {loaded & forbidden}"


def test_import_linter_contracts_hold() -> None:
    from importlinter.cli import lint_imports

    assert lint_imports() == 0
