"""Fast checks of the installer build in packaging/ (no PyInstaller run: that is packaging/build.sh).

The spec bundles every resource directory and every subcommand, the version has one source, the
.desktop launcher, icon and Debian control template are well formed, and the scripts parse.
"""

from __future__ import annotations

import ast
import configparser
import contextlib
import importlib.metadata
import importlib.util
import re
import shutil
import struct
import subprocess
import sys
import tomllib
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

import hospital_fleet
from hospital_fleet import cli
from hospital_fleet._version import __version__

ROOT = Path(__file__).resolve().parent.parent
PACKAGING = ROOT / "packaging"
SPEC = PACKAGING / "hospital-fleet.spec"
DESKTOP = PACKAGING / "hospital-fleet.desktop"
ICONS = ROOT / "resources" / "icons"
CONTROL = PACKAGING / "debian" / "control.in"


def _spec_constants() -> dict[str, object]:
    """The literal top-level assignments of the spec file (it only runs inside PyInstaller)."""
    tree = ast.parse(SPEC.read_text(encoding="utf-8"), filename=str(SPEC))
    constants = {}
    for node in tree.body:
        if isinstance(node, ast.Assign) and len(node.targets) == 1 and isinstance(node.targets[0], ast.Name):
            with contextlib.suppress(ValueError):  # not a literal (Analysis(...), paths)
                constants[node.targets[0].id] = ast.literal_eval(node.value)
    return constants


def _pyproject() -> dict:
    return tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))


# --- the spec file ---------------------------------------------------------------------------

def test_spec_lists_every_resource_directory_holding_data() -> None:
    constants = _spec_constants()
    patterns = constants["DATA_PATTERNS"]
    data_dirs = {p.parent.relative_to(ROOT).as_posix()
                 for pattern in patterns for p in (ROOT / "resources").rglob(pattern)}
    assert data_dirs == set(constants["RESOURCE_DIRS"]), \
        "a resources/ directory the spec does not check (or a stale one)"
    for required in ("resources/maps/hospital/map.pgm", "resources/maps/hospital/map.yaml",
                     "resources/fleet/task_types.yaml", "resources/scenarios/paper.yaml"):
        assert required in constants["REQUIRED_FILES"]
    for name in constants["REQUIRED_FILES"]:
        assert (ROOT / name).is_file(), f"the spec requires {name}, which does not exist"


def test_spec_data_patterns_are_the_package_data_patterns() -> None:
    """The bundle gets what a pip install gets: the same globs as pyproject's package-data."""
    assert sorted(_spec_constants()["DATA_PATTERNS"]) == sorted(_pyproject()["tool"]["setuptools"]["package-data"]["*"])


def test_spec_bundles_every_subcommand_module() -> None:
    """hospital_fleet/cli.py imports subcommands by name, invisible to PyInstaller's analysis."""
    constants = _spec_constants()
    assert set(constants["SUBCOMMAND_MODULES"]) == set(cli.SUBCOMMANDS.values())
    top_level = {m.split(".")[0] for m in cli.SUBCOMMANDS.values()} | {"hospital_fleet", "resources"}
    assert top_level <= set(constants["OUR_PACKAGES"])


def test_spec_keeps_what_the_program_imports() -> None:
    excludes = set(_spec_constants()["excludes"])
    # pyqtgraph's plot curves need QtOpenGL/QtOpenGLWidgets; the report needs matplotlib's Agg.
    needed = {"PySide6.QtCore", "PySide6.QtGui", "PySide6.QtWidgets", "PySide6.QtOpenGL", "PySide6.QtOpenGLWidgets",
              "matplotlib", "matplotlib.backends.backend_agg", "multiprocessing", "sqlite3", "scipy", "pybullet"}
    assert not (needed & excludes)
    assert '"entry.py"' in SPEC.read_text(encoding="utf-8")


# --- one version -----------------------------------------------------------------------------

def test_version_file_is_one_plain_assignment() -> None:
    """build.sh and smoke_test.sh read _version.py with a regex / sed: keep it `__version__ = "X"`."""
    text = (ROOT / "hospital_fleet" / "_version.py").read_text(encoding="utf-8")
    assert re.findall(r'^__version__ = "([^"]+)"$', text, re.M) == [__version__]
    assert re.fullmatch(r"\d+\.\d+\.\d+([.+-][0-9A-Za-z.+-]+)?", __version__), "not a Debian-friendly version"
    assert hospital_fleet.__version__ == __version__


def test_installed_metadata_has_the_same_version() -> None:
    assert importlib.metadata.version("hospital-fleet") == __version__


@pytest.mark.parametrize("argv", [["--version"]] + [[name, "--version"] for name in cli.SUBCOMMANDS])
def test_every_version_flag_prints_the_one_version(argv: list[str], capsys: pytest.CaptureFixture[str]) -> None:
    if argv[0] != "--version" and argv[0] not in cli._available_subcommands():
        pytest.skip(f"subcommand {argv[0]} not built")
    with pytest.raises(SystemExit) as exit_info:
        cli.main(argv)
    assert exit_info.value.code == 0
    assert capsys.readouterr().out.strip() == f"hospital-fleet {__version__}"


def test_frozen_entry_script_runs_the_cli(monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]) -> None:
    spec = importlib.util.spec_from_file_location("hospital_fleet_frozen_entry", PACKAGING / "entry.py")
    entry = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(entry)
    monkeypatch.setattr(sys, "argv", ["hospital-fleet", "--version"])
    with pytest.raises(SystemExit) as exit_info:
        entry.main()
    assert exit_info.value.code == 0
    assert capsys.readouterr().out.strip() == f"hospital-fleet {__version__}"


def test_console_script_prints_the_one_version() -> None:
    out = subprocess.run([sys.executable, "-m", "hospital_fleet", "--version"],
                         capture_output=True, text=True, check=True, timeout=60)
    assert out.stdout.strip() == f"hospital-fleet {__version__}"


# --- launcher, icon, Debian control ----------------------------------------------------------

DESKTOP_KEYS = {"Type", "Version", "Name", "GenericName", "Comment", "Exec", "Icon", "Terminal", "Categories",
                "Keywords", "StartupNotify", "TryExec", "NoDisplay", "MimeType", "StartupWMClass"}
MAIN_CATEGORIES = {"AudioVideo", "Audio", "Video", "Development", "Education", "Game", "Graphics", "Network",
                   "Office", "Science", "Settings", "System", "Utility"}


def test_desktop_file_is_a_valid_launcher() -> None:
    text = DESKTOP.read_text(encoding="utf-8")
    assert text.splitlines()[0] == "[Desktop Entry]"
    parser = configparser.ConfigParser(interpolation=None, strict=True)
    parser.optionxform = str  # keys are case-sensitive
    parser.read_string(text)
    assert parser.sections() == ["Desktop Entry"]
    entry = parser["Desktop Entry"]
    assert set(entry) <= DESKTOP_KEYS, f"unknown keys {set(entry) - DESKTOP_KEYS}"
    assert entry["Type"] == "Application"
    assert entry["Version"] in {"1.0", "1.1"}
    assert entry["Name"] and entry["Terminal"] in {"true", "false"}
    command = entry["Exec"].split()
    assert command[0] in _pyproject()["project"]["scripts"], "Exec must run the installed command"
    assert command[1:2] == ["console"]
    assert (ICONS / f"{entry['Icon']}.png").is_file() and (ICONS / f"{entry['Icon']}.svg").is_file()
    categories = entry["Categories"]
    assert categories.endswith(";") and set(categories.rstrip(";").split(";")) & MAIN_CATEGORIES


@pytest.mark.skipif(shutil.which("desktop-file-validate") is None, reason="desktop-file-utils not installed")
def test_desktop_file_passes_desktop_file_validate() -> None:
    result = subprocess.run(["desktop-file-validate", str(DESKTOP)], capture_output=True, text=True, timeout=30)
    assert result.returncode == 0 and "error" not in result.stdout, result.stdout + result.stderr


def test_icons_are_a_256_px_png_and_an_svg() -> None:
    png = (ICONS / "hospital-fleet.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and png[12:16] == b"IHDR"
    assert struct.unpack(">II", png[16:24]) == (256, 256)  # hicolor/256x256/apps
    root = ET.fromstring((ICONS / "hospital-fleet.svg").read_text(encoding="utf-8"))
    assert root.tag == "{http://www.w3.org/2000/svg}svg" and root.get("viewBox") == "0 0 256 256"


def test_debian_control_template() -> None:
    fields = {}
    for line in CONTROL.read_text(encoding="utf-8").splitlines():
        if line and not line.startswith(" "):
            key, _, value = line.partition(": ")
            fields[key] = value
    assert fields["Package"] == _pyproject()["project"]["name"]
    assert fields["Version"] == "@VERSION@" and fields["Architecture"] == "@ARCH@"
    assert {"Maintainer", "Installed-Size", "Section", "Priority", "Description"} <= set(fields)
    depends = {d.split()[0] for d in fields["Depends"].split(", ")}
    # The shared libraries Qt needs and PyInstaller leaves to the system (the same list .ci/run installs).
    assert {"libc6", "libgl1", "libegl1", "libxkbcommon0", "libfontconfig1", "libdbus-1-3", "libglib2.0-0"} <= depends


@pytest.mark.parametrize("script", ["build.sh", "smoke_test.sh", "debian/postinst", "debian/postrm"])
def test_scripts_are_executable_and_parse(script: str) -> None:
    path = PACKAGING / script
    assert path.stat().st_mode & 0o111, f"{script} is not executable"
    shell = "bash" if path.read_text(encoding="utf-8").startswith("#!/usr/bin/env bash") else "sh"
    subprocess.run([shell, "-n", str(path)], check=True, timeout=30)
