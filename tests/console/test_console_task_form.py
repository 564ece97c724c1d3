"""The task form: choices from the world, wait-time validation inline, Enter sends."""

from __future__ import annotations

import pytest
from fakes import make_world
from PySide6.QtCore import Qt

from console.task_form import ANY_ROBOT, TaskForm, parse_wait_time
from sim.contract.commands import AssignTask


@pytest.mark.parametrize(("text", "value"), [("", None), ("   ", None), ("0", 0.0), ("12", 12.0), ("2.5", 2.5),
                                             (" 3 ", 3.0), ("1e1", 10.0), ("86400", 86400.0), (".5", 0.5), ("+2", 2.0)])
def test_valid_wait_times(text, value):
    assert parse_wait_time(text) == (value, None)


@pytest.mark.parametrize(("text", "reason"), [("-1", "0 s or more"), ("soon", "not a number"), ("1,5", "not a number"),
                                              ("nan", "finite"), ("inf", "finite"), ("5s", "not a number"),
                                              ("1_000", "not a number"), ("99999999999999999999", "at most 86400 s"),
                                              ("86400.5", "at most 86400 s"), ("1e400", "finite")])
def test_invalid_wait_times(text, reason):
    value, problem = parse_wait_time(text)
    assert value is None and reason in problem


@pytest.fixture
def form(qtbot):
    world = make_world()
    form = TaskForm()
    qtbot.addWidget(form)
    form.set_choices(list(world.robot_names), world.stations.values(), list(world.task_types))
    form.show()
    return form


def test_combos_are_filled_and_named(form):
    assert form.robot_combo.objectName() == "taskRobotCombo"
    assert [form.robot_combo.itemData(i) for i in range(form.robot_combo.count())] == [
        ANY_ROBOT, "tiago_1", "tiago_2", "ridgeback"]
    assert form.robot_combo.itemText(0).startswith("Any robot")
    assert form.station_combo.itemText(0) == "S1 — Reception"
    assert form.station_combo.itemData(0) == "S1"
    assert [form.priority_combo.itemData(i) for i in range(form.priority_combo.count())] == list(range(10))
    assert "most urgent" in form.priority_combo.itemText(9)
    assert form.type_combo.count() == 3


def test_send_emits_the_assign_command(qtbot, form):
    form.set_robot("tiago_2")
    form.set_station("S3")
    form.priority_combo.setCurrentIndex(form.priority_combo.findData(8))
    form.type_combo.setCurrentIndex(1)
    form.wait_edit.setText("4.5")
    with qtbot.waitSignal(form.task_requested) as blocker:
        qtbot.mouseClick(form.send_button, Qt.MouseButton.LeftButton)
    assert blocker.args == [AssignTask("tiago_2", "S3", 8, "pickup", 4.5)]


def test_blank_wait_time_means_none(qtbot, form):
    with qtbot.waitSignal(form.task_requested) as blocker:
        form.send_button.click()
    assert blocker.args[0].wait_time_s is None


@pytest.mark.parametrize("bad", ["-3", "abc", "nan"])
def test_bad_wait_time_is_refused_inline_and_nothing_is_sent(qtbot, form, bad):
    form.wait_edit.setText(bad)
    with qtbot.assertNotEmitted(form.task_requested):
        form.send_button.click()
    assert form.wait_error.isVisible()
    assert form.wait_error_text().startswith("Wait time")
    # typing clears the complaint; a good value then sends
    qtbot.keyClicks(form.wait_edit, "")
    form.wait_edit.clear()
    qtbot.keyClicks(form.wait_edit, "2")
    assert not form.wait_error.isVisible()
    with qtbot.waitSignal(form.task_requested):
        form.send_button.click()


def test_enter_in_the_wait_field_sends_once(qtbot, form):
    sent = []
    form.task_requested.connect(sent.append)
    form.wait_edit.setFocus()
    qtbot.keyClicks(form.wait_edit, "1")
    qtbot.keyClick(form.wait_edit, Qt.Key.Key_Return)
    qtbot.waitUntil(lambda: len(sent) == 1)
    assert sent[0].wait_time_s == 1.0
    qtbot.wait(50)
    assert len(sent) == 1


def test_rejection_and_acceptance_are_shown(form):
    from fakes import task

    form.show_rejection("station: unknown station 'S9'")
    assert "unknown station" in form.feedback.text()
    form.show_accepted(task(12, robot="tiago_2", goal_id="S2"))
    assert form.feedback.text() == "Task 12 sent to tiago_2 → S2."


def test_set_station_selects_by_id(form):
    assert form.set_station("S4")
    assert form.station_combo.currentData() == "S4"
    assert not form.set_station("nowhere")
