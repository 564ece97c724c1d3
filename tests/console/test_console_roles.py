"""Roles in the console (issue 13): an operator's release of the emergency stop is refused in one
line the console shows (and the fleet stays stopped); a supervisor's release asks for a reason and
leaves every robot paused until resumed; the roles dialog saves through the engine, which refuses
an operator."""

from __future__ import annotations

import getpass

import pytest
from PySide6.QtCore import Qt

from fsm.roles import Roles, load_roles

USER = getpass.getuser()  # the task manager's acting user (the OS user)
TIMEOUT_MS = 10_000


@pytest.fixture
def console_as(make_console, fake_factory, tmp_path):
    """``console_as(role)`` -> a ready window whose OS user has that role (supervisor: bob)."""
    def open_as(role: str):
        path = tmp_path / "roles.yaml"
        roles = Roles.of(["bob", USER] if role == "supervisor" else ["bob"],
                         [USER] if role == "operator" else [], path)
        roles.save()
        fake_factory.kwargs = {"roles": load_roles(path)}
        window = make_console(fake_factory)
        window.set_roles(load_roles(path))  # what `console --roles` passes to create_main_window
        window.toolbar.set_speed(20.0)
        return window
    return open_as


def engage_stop(qtbot, window) -> None:
    qtbot.mouseClick(window.toolbar.emergency_stop, Qt.MouseButton.LeftButton)
    qtbot.waitUntil(lambda: window.latest_snapshot.emergency_stop
                    and all(r.state == "EMERGENCY_STOP" for r in window.latest_snapshot.robots), timeout=TIMEOUT_MS)


def test_operator_release_is_refused_with_one_line_and_the_fleet_stays_stopped(qtbot, console_as, fake_factory):
    window = console_as("operator")
    assert window.toolbar.roles_button.text() == f"{USER} · operator"
    engage_stop(qtbot, window)
    window.release_reason = lambda: pytest.fail("an operator is not asked for a reason")
    qtbot.mouseClick(window.toolbar.emergency_stop, Qt.MouseButton.LeftButton)
    line = f"only a supervisor may release the emergency stop (you are {USER}, an operator; supervisors: bob)"
    qtbot.waitUntil(lambda: any(m.endswith(line) for m in window.notifications.messages()), timeout=TIMEOUT_MS)
    assert window.statusBar().currentMessage() == f"Refused: {line}"
    t0 = window.latest_snapshot.sim_time_s
    qtbot.waitUntil(lambda: window.latest_snapshot.sim_time_s > t0 + 1.0, timeout=TIMEOUT_MS)
    assert window.latest_snapshot.emergency_stop
    assert window.toolbar.emergency_stop.isChecked() and window.toolbar.emergency_stop.text() == "Release"
    assert window.emergency_banner.isVisible()
    refused = [(r.operator, r.role, r.detail) for r in fake_factory.engines[0].fleet.manager.audit_rows()
               if r.action == "refused"]
    assert refused == [(USER, "operator", line)]


def test_supervisor_release_asks_a_reason_and_robots_wait_for_resume(qtbot, console_as, fake_factory):
    window = console_as("supervisor")
    engage_stop(qtbot, window)
    window.release_reason = lambda: None  # changed their mind: nothing is sent
    qtbot.mouseClick(window.toolbar.emergency_stop, Qt.MouseButton.LeftButton)
    assert window.toolbar.emergency_stop.isChecked() and window.toolbar.emergency_stop.text() == "Release"
    window.release_reason = lambda: "spill cleaned up"
    qtbot.mouseClick(window.toolbar.emergency_stop, Qt.MouseButton.LeftButton)
    qtbot.waitUntil(lambda: not window.latest_snapshot.emergency_stop, timeout=TIMEOUT_MS)
    qtbot.waitUntil(lambda: all(r.state == "PAUSED" for r in window.latest_snapshot.robots), timeout=TIMEOUT_MS)
    first = window.latest_snapshot.robots[0].name
    tab = window.robot_tab(first)
    window.tabs.setCurrentWidget(tab)
    tab.pause_button.click()  # the tab's pause button resumes a paused robot
    qtbot.waitUntil(lambda: window.latest_snapshot.robot(first).state == "WAIT_FOR_GOAL", timeout=TIMEOUT_MS)
    assert all(r.state == "PAUSED" for r in window.latest_snapshot.robots if r.name != first)
    rows = [(r.action, r.detail) for r in fake_factory.engines[0].fleet.manager.audit_rows()
            if r.action == "emergency_released"]
    assert rows == [("emergency_released", "spill cleaned up")]


def test_roles_dialog_refuses_an_operator_and_saves_for_a_supervisor(qtbot, console_as, tmp_path):
    window = console_as("operator")
    dialog = window.open_roles_dialog()
    qtbot.addWidget(dialog)
    assert dialog.who.text().startswith(f"You are {USER}, an operator.")
    dialog.operators_edit.setText("")
    dialog.supervisors_edit.setText(f"bob {USER}")
    dialog.buttons.button(dialog.buttons.StandardButton.Save).click()
    qtbot.waitUntil(lambda: dialog.message.text().startswith("only a supervisor may change the roles"),
                    timeout=TIMEOUT_MS)
    assert dialog.isVisible() and load_roles(tmp_path / "roles.yaml").role_of(USER).value == "operator"
    window.close()


def test_roles_dialog_saves_the_file_for_a_supervisor(qtbot, console_as, tmp_path):
    window = console_as("supervisor")
    dialog = window.open_roles_dialog()
    qtbot.addWidget(dialog)
    dialog.operators_edit.setText("alice, dave")
    dialog.buttons.button(dialog.buttons.StandardButton.Save).click()
    qtbot.waitUntil(lambda: not dialog.isVisible(), timeout=TIMEOUT_MS)
    saved = load_roles(tmp_path / "roles.yaml")
    assert saved.operators == {"alice", "dave"} and saved.supervisors == {"bob", USER}
    assert window.roles == saved and window.toolbar.roles_button.text() == f"{USER} · supervisor"
    assert any("Roles saved: supervisors:" in m for m in window.notifications.messages())


def test_console_refuses_a_bad_roles_file_in_one_line(tmp_path, capsys):
    from hospital_fleet.cli import main

    roles = tmp_path / "roles.yaml"
    roles.write_text("supervisors: [bob]\noperators: alice\n")
    assert main(["console", "--smoke-test", "--db", str(tmp_path / "t.db"), "--roles", str(roles)]) == 2
    err = capsys.readouterr().err.strip()
    assert err == f"hospital-fleet console: error: {roles}:2: operators: must be a list, got 'alice'"
