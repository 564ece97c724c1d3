"""The console's behaviour suite on the FakeEngine (fast, no pybullet), plus what only a fake can
stage on demand: a YIELD/PASS, and a failing task."""

from __future__ import annotations

import pytest
from console_behaviour import ConsoleBehaviour
from fakes import FakeEngine, ForceGiveWay

from fsm.robot_states import RobotState
from sim.contract.commands import AssignTask


@pytest.fixture
def open_console(make_console, fake_factory):
    return lambda: make_console(fake_factory)


class TestConsoleWithFakeEngine(ConsoleBehaviour):
    speed = 20.0
    timeout_ms = 10_000

    def test_gui_never_touches_the_engine(self, open_console, fake_factory):
        open_console()
        engine = fake_factory.engines[0]
        assert isinstance(engine, FakeEngine)
        import threading

        assert engine.owner != threading.get_ident()  # built (and asserted used) in the worker thread

    @pytest.mark.parametrize(("state", "verb"), [("YIELD", "Yielding to"), ("PASS", "Letting pass")])
    def test_giving_way_shows_in_the_tab_and_on_the_map(self, qtbot, open_console, state, verb):
        window = open_console()
        a, b = self.robots(window)[:2]
        tab = self.show_tab(window, a)
        far = self.nearby_station(window, a, min_m=20.0)  # the machine gives way only while it drives
        window.submit(AssignTask(a, far, 5, window.form.type_combo.currentData()))
        window.submit(ForceGiveWay(a, b, RobotState(state), duration_s=30.0))
        qtbot.waitUntil(lambda: self.robot(window, a).state == state, timeout=self.timeout_ms)
        qtbot.waitUntil(lambda: b in tab.giving_way_label.text(), timeout=self.timeout_ms)
        assert verb in tab.giving_way_label.text()
        assert tab.diagram.active_state() == state
        qtbot.waitUntil(lambda: window.map.give_way_segments() == 1, timeout=self.timeout_ms)
        qtbot.waitUntil(lambda: any(s[2] == state for s in tab.timeline.segments()), timeout=self.timeout_ms)

    def test_failed_task_is_notified_with_its_reason(self, qtbot, open_console):
        from fakes import task

        from console.task_table_model import format_time_s
        from fsm.task import TaskStatus
        from sim.contract.events import TaskEvent

        window = open_console()
        window.model.upsert([task(99, status=TaskStatus.ONGOING)])
        # what the window does with a snapshot carrying a failed task
        from fakes import snapshot

        now = window.latest_snapshot.sim_time_s
        failed = task(99, status=TaskStatus.FAILED, reason="no path to station 'S1'")
        event = TaskEvent(now - 1.5, "tiago_1", 99, "failed", "failed", "no path to station 'S1'")
        window._on_snapshot(snapshot(window.latest_snapshot.robots, t=now, tasks=(failed,), events=(event,)))
        messages = window.notifications.messages("failed")
        assert messages and "no path to station 'S1'" in messages[0] and "Task 99 FAILED" in messages[0]
        assert messages[0].startswith(f"[{format_time_s(now - 1.5)} · ")  # the event's own time
        assert "no path" in window.statusBar().currentMessage()
        assert window.model.reason(99) == "no path to station 'S1'"
        alert = window.alerts.alerts()[0]
        assert (alert.robot, alert.task_id) == ("tiago_1", 99) and "no path" in alert.reason


def test_a_scenario_that_cannot_load_shows_the_error(make_console):
    from fsm.config.errors import ConfigError

    def broken():
        raise ConfigError("unknown map 'nowhere'", file="bad.yaml", line=2, field="map")

    window = make_console(broken, allow_failure=True)
    assert window.failure == "bad.yaml:2: map: unknown map 'nowhere'"
    assert window.banner.isVisibleTo(window) and "unknown map" in window.banner.text()
