"""The console's behaviour suite end to end on the real engine (sim.engine.engine, pybullet) and the
bundled hospital; plus a real YIELD from the paper's scenario, and the `--smoke-test` CLI."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
from console_behaviour import ConsoleBehaviour

from console.engine_factory import default_scenario_path, engine_factory_for

pytest.importorskip("pybullet")
ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture
def open_console(make_console, tmp_path):
    db = tmp_path / "tasks.sqlite3"
    return lambda: make_console(engine_factory_for(default_scenario_path(), db))


@pytest.mark.slow
class TestConsoleWithRealEngine(ConsoleBehaviour):
    speed = 50.0
    timeout_ms = 90_000


@pytest.mark.slow
def test_a_real_yield_shows_in_the_robot_tab_and_on_the_map(qtbot, make_console, tmp_path):
    window = make_console(engine_factory_for(ROOT / "resources" / "scenarios" / "paper.yaml", tmp_path / "db.sqlite3"))
    window.toolbar.set_speed(10.0)
    found = {}

    def someone_gives_way():
        for r in window.latest_snapshot.robots:
            if r.state in ("YIELD", "PASS") and r.giving_way_to:
                found["robot"] = r
                return True
        return False

    qtbot.waitUntil(someone_gives_way, timeout=120_000)
    window.toolbar.play_pause.setChecked(True)  # hold the moment
    r = found["robot"]
    tab = window.robot_tab(r.name)
    window.tabs.setCurrentWidget(tab)
    qtbot.waitUntil(lambda: r.giving_way_to in tab.giving_way_label.text(), timeout=5000)
    assert f"priority {r.giving_way_priority}" in tab.giving_way_label.text()
    assert tab.diagram.active_state() == r.state
    qtbot.waitUntil(lambda: window.map.give_way_segments() >= 1, timeout=5000)
    assert any(s[2] == r.state for s in tab.timeline.segments())


@pytest.mark.slow
def test_smoke_test_cli_exits_0(tmp_path):
    out = subprocess.run([sys.executable, "-m", "hospital_fleet", "console", "--smoke-test", "--db",
                          str(tmp_path / "smoke.sqlite3")], capture_output=True, text=True, timeout=180, cwd=ROOT)
    assert out.returncode == 0, out.stderr
    assert "smoke test passed" in out.stdout
    assert (tmp_path / "smoke.sqlite3").exists()


def test_missing_scenario_is_a_one_line_error(tmp_path):
    out = subprocess.run([sys.executable, "-m", "hospital_fleet", "console", str(tmp_path / "nope.yaml"),
                          "--smoke-test"], capture_output=True, text=True, timeout=60, cwd=ROOT)
    assert out.returncode == 2
    last_line = out.stderr.strip().splitlines()[-1]
    assert ("nope.yaml: no such scenario file (bundled scenarios: custody, hospital, hospital_rounds, paper, paper_aws)"
            in last_line)
