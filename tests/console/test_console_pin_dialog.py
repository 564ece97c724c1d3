"""The recipient's PIN dialog (a robot's touch screen) and the task form's secure fields."""

from __future__ import annotations

import pytest
from fakes import make_world, robot_snapshot
from PySide6.QtCore import Qt
from PySide6.QtWidgets import QLineEdit

from console.pin_dialog import PinDialog
from console.task_form import TaskForm
from fsm.custody import PinResult
from fsm.task import TaskStatus
from sim.contract.commands import AssignTask, EnterPin


@pytest.fixture
def dialog(qtbot):
    dialog = PinDialog()
    qtbot.addWidget(dialog)
    dialog.show()
    return dialog


def _awaiting(name: str, station: str):
    return robot_snapshot(name, state="EXECUTING_GOAL", task_id=3, goal_id=station, awaiting_recipient=True)


def test_lists_only_robots_awaiting_a_recipient(dialog):
    assert dialog.awaiting_robots() == [] and dialog.none_label.isVisible()
    assert not dialog.enter_button.isEnabled()
    dialog.set_robots([_awaiting("tiago_1", "S2"), robot_snapshot("tiago_2"), _awaiting("ridgeback", "S3")])
    assert dialog.awaiting_robots() == ["tiago_1", "ridgeback"]
    assert dialog.robot_combo.itemText(0) == "tiago_1 at S2"
    assert not dialog.none_label.isVisible()
    assert dialog.choose_robot("ridgeback") and not dialog.choose_robot("tiago_2")
    dialog.set_robots([_awaiting("ridgeback", "S3")])  # tiago_1 got its PIN: the choice stays
    assert dialog.robot_combo.currentData() == "ridgeback"


def test_the_pin_is_masked_digits_only_and_cleared_once_sent(qtbot, dialog):
    dialog.set_robots([_awaiting("tiago_1", "S2")])
    assert dialog.pin_edit.echoMode() is QLineEdit.EchoMode.Password
    qtbot.keyClicks(dialog.pin_edit, "12ab34")
    assert dialog.pin_edit.text() == "1234"  # letters never get in
    dialog.who_edit.setText("nurse_ada")
    with qtbot.waitSignal(dialog.pin_entered) as sent:
        qtbot.mouseClick(dialog.enter_button, Qt.MouseButton.LeftButton)
    assert sent.args == [EnterPin("tiago_1", "1234", "nurse_ada")]
    assert "1234" not in repr(sent.args[0])
    assert dialog.pin_edit.text() == "" and "Checking" in dialog.result_text()


def test_too_short_a_pin_or_no_name_is_refused_in_the_dialog(qtbot, dialog):
    dialog.set_robots([_awaiting("tiago_1", "S2")])
    emitted = []
    dialog.pin_entered.connect(emitted.append)
    dialog.pin_edit.setText("12")
    dialog.enter()
    assert "4 to 8 digits" in dialog.result_text()
    dialog.pin_edit.setText("1234")
    dialog.who_edit.setText("  ")
    dialog.enter()
    assert "your name" in dialog.result_text() and emitted == []


@pytest.mark.parametrize(("result", "shown"), [
    (PinResult("tiago_1", 3, True, 3, False), "PIN accepted"),
    (PinResult("tiago_1", 3, False, 1, False), "1 of 3 tries left"),
    (PinResult("tiago_1", 3, False, 0, True), "takes task 3 back"),
])
def test_the_engines_answer_is_shown(dialog, result, shown):
    dialog.show_result(result)
    assert shown in dialog.result_text()
    dialog.show_error("tiago_1 is not awaiting a recipient")
    assert dialog.result_text() == "Not entered: tiago_1 is not awaiting a recipient"


@pytest.fixture
def secure_form(qtbot):
    """The task form on the fake world, whose task type "sample" is made secure."""
    form = TaskForm()
    qtbot.addWidget(form)
    world = make_world()
    form.set_choices(list(world.robot_names), world.stations.values(), list(world.task_types))
    form.set_secure_types({"sample"})
    return form


def test_a_secure_type_ticks_secure_and_needs_a_pin(secure_form):
    form = secure_form
    assert not form.secure_check.isChecked() and not form.pin_edit.isEnabled()
    form.type_combo.setCurrentIndex(form.type_combo.findData("sample"))
    assert form.secure_check.isChecked() and form.pin_edit.isEnabled()
    assert form.pin_edit.echoMode() is QLineEdit.EchoMode.Password
    sent = []
    form.task_requested.connect(sent.append)
    form.send()
    assert sent == [] and "recipient PIN" in form.feedback.text()
    form.pin_edit.setText("0420")
    form.send()
    (command,) = sent
    assert isinstance(command, AssignTask) and command.pin == "0420" and command.secure is None
    assert form.pin_edit.text() == ""


def test_the_schedule_form_has_no_secure_fields(secure_form):
    form = secure_form
    form.show()
    form.set_secure_shown(False)
    form.type_combo.setCurrentIndex(form.type_combo.findData("sample"))
    assert not form.secure_check.isVisible() and not form.pin_edit.isVisible()
    assert not form.secure_check.isChecked()


def test_a_plain_type_marked_secure_sends_secure_true(secure_form):
    form = secure_form
    sent = []
    form.task_requested.connect(sent.append)
    form.secure_check.setChecked(True)
    form.pin_edit.setText("98765")
    form.send()
    assert sent[0].secure is True and sent[0].pin == "98765"
    form.secure_check.setChecked(False)
    form.pin_edit.setText("1111")
    form.clock = lambda: 1e9  # not a double click
    form.send()
    assert sent[-1].secure is None and sent[-1].pin is None


def test_the_task_table_marks_secure_and_returning_tasks(qtbot):
    from fakes import task

    from console.task_table_model import COL_STATUS, COL_TYPE, TaskTableModel

    model = TaskTableModel()
    model.set_tasks([task(1, secure=True, task_type="medication", status=TaskStatus.ONGOING, origin="S1",
                          reason="returning to S1: 3 wrong PINs"),
                     task(2)])
    cell = lambda row, col: model.data(model.index(row, col))  # noqa: E731 - a short accessor
    assert cell(0, COL_TYPE) == "medication (secure)" and cell(0, COL_STATUS) == "returning"
    assert cell(1, COL_TYPE) == "delivery" and cell(1, COL_STATUS) == "pending"
