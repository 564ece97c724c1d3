"""The recurring-runs dialog: its form and table alone, and add / pause / resume / delete through
the worker thread on the fake engine, with the tasks a schedule makes named in the all-tasks table."""

from __future__ import annotations

import pytest
from fakes import make_world

from console.schedule_dialog import ScheduleDialog
from console.schedule_table_model import COLUMNS, schedule_cells
from console.task_form import ANY_ROBOT
from fsm.schedules import Schedule
from sim.contract.commands import AddSchedule, DeleteSchedule, SetSchedulePaused


@pytest.fixture
def dialog(qtbot):
    world = make_world()
    dialog = ScheduleDialog()
    qtbot.addWidget(dialog)
    dialog.set_choices(list(world.robot_names), world.stations.values(), list(world.task_types))
    dialog.show()
    return dialog


def sched(**kw) -> Schedule:
    base = dict(id=2, every_s=120.0, from_s=0.0, until_s=None, robot=None, goal_id="S2", priority=5,
                task_type="delivery", next_at_s=240.0)
    return Schedule(**{**base, **kw})


def test_the_form_sends_an_add_schedule_command_with_every_field(qtbot, dialog):
    dialog.every_edit.setText("120")
    dialog.from_edit.setText("30")
    dialog.until_edit.setText("3600")
    dialog.form.set_robot("tiago_2")
    dialog.form.set_station("S3")
    dialog.form.wait_edit.setText("5")
    with qtbot.waitSignal(dialog.command_requested) as sent:
        dialog.form.send_button.click()
    assert sent.args[0] == AddSchedule("tiago_2", "S3", 5, dialog.form.type_combo.currentData(), every_s=120.0,
                                       wait_time_s=5.0, from_s=30.0, until_s=3600.0)


def test_enter_in_a_time_field_adds_the_schedule_and_keeps_the_dialog_open(qtbot, dialog):
    from PySide6.QtCore import Qt

    dialog.every_edit.setText("60")
    with qtbot.waitSignal(dialog.command_requested) as sent:
        qtbot.keyClick(dialog.every_edit, Qt.Key.Key_Return)
    assert sent.args[0].every_s == 60.0 and sent.args[0].robot is None and dialog.isVisible()


@pytest.mark.parametrize(("every", "start", "until", "error"), [
    ("", "", "", "Every is needed."),
    ("0.5", "", "", "Every must be at least 1 s."),
    ("soon", "", "", "Every “soon” is not a number of seconds."),
    ("60", "-3", "", "From must be 0 s or more."),
    ("60", "100", "50", "Until must not be before From (100 s)."),
])
def test_bad_times_are_refused_inline_and_nothing_is_sent(qtbot, dialog, every, start, until, error):
    sent = []
    dialog.command_requested.connect(sent.append)
    dialog.every_edit.setText(every)
    dialog.from_edit.setText(start)
    dialog.until_edit.setText(until)
    dialog.form.send_button.click()
    assert dialog.times_error_text() == error and sent == []


def test_the_table_shows_each_schedule_and_its_next_run_and_the_buttons_follow_the_selection(qtbot, dialog):
    dialog.set_schedules([sched(), sched(id=3, robot="tiago_1", paused=True, until_s=600.0, wait_time=4.0)])
    assert dialog.model.rowCount() == 2 and not dialog.empty_label.isVisible()
    assert dict(zip(COLUMNS, schedule_cells(dialog.model.schedule_at(0)), strict=True)) == {
        "ID": "2", "Robot": "Any robot", "Station": "S2", "Every (s)": "120", "From": "0:00.0", "Until": "no end",
        "Priority": "5", "Type": "delivery", "Wait (s)": "", "Next run": "4:00.0", "State": "active"}
    assert schedule_cells(dialog.model.schedule_at(1))[-2:] == ("", "paused")
    assert not dialog.pause_button.isEnabled() and not dialog.delete_button.isEnabled()
    sent = []
    dialog.command_requested.connect(sent.append)
    dialog.select(3)
    assert dialog.pause_button.text() == "&Resume"
    dialog.pause_button.click()
    dialog.select(2)
    assert dialog.pause_button.text() == "&Pause"
    dialog.pause_button.click()
    dialog.delete_button.click()
    assert sent == [SetSchedulePaused(3, False), SetSchedulePaused(2, True), DeleteSchedule(2)]
    dialog.set_schedules([sched(next_at_s=None)])  # ran its last: nothing to pause
    dialog.select(2)
    assert not dialog.pause_button.isEnabled() and dialog.delete_button.isEnabled()


@pytest.mark.qt_log_ignore(r"This plugin does not support (propagateSizeHints|raise)\(\)")  # offscreen noise
def test_add_pause_resume_and_delete_through_the_worker(qtbot, make_console, fake_factory):
    window = make_console(fake_factory, speed=20.0)
    window.schedules_action.trigger()
    dialog = window.schedule_dialog
    assert dialog.isVisible()
    dialog.every_edit.setText("30")
    dialog.form.set_robot(ANY_ROBOT)
    dialog.form.set_station("S4")
    dialog.form.send_button.click()
    qtbot.waitUntil(lambda: dialog.model.rowCount() == 1, timeout=10_000)
    qtbot.waitUntil(lambda: "Schedule 1 added: every 30 s (schedule 1)." in dialog.form.feedback.text(), timeout=5000)
    made = lambda: [t for t in window.model.tasks() if t.schedule_id == 1]  # noqa: E731
    qtbot.waitUntil(lambda: len(made()) >= 1, timeout=10_000)  # the first run is now
    task = made()[0]
    assert task.goal_id == "S4" and window.model.reason(task.id).startswith("every 30 s (schedule 1)")
    finished_model = window.robot_tab(task.robot_name).finished_model  # the robot tab names it too
    assert finished_model.schedule_text(task) == "every 30 s (schedule 1)"
    engine = fake_factory.engines[0]
    assert engine.owner != __import__("threading").get_ident()  # the engine lives in the worker thread

    dialog.select(1)
    dialog.pause_button.click()
    qtbot.waitUntil(lambda: dialog.model.schedule_at(0).paused, timeout=5000)
    assert dialog.status.text() == "Schedule 1 paused." and dialog.pause_button.text() == "&Resume"
    dialog.pause_button.click()
    qtbot.waitUntil(lambda: not dialog.model.schedule_at(0).paused, timeout=5000)
    assert dialog.status.text() == "Schedule 1 resumed."
    dialog.delete_button.click()
    qtbot.waitUntil(lambda: dialog.model.rowCount() == 0, timeout=5000)
    assert dialog.status.text() == "Schedule 1 deleted." and dialog.empty_label.isVisible()
    assert window.model.reason(task.id).startswith("every 30 s (schedule 1)")  # its tasks stay, still named
    notices = window.notifications.messages("info")
    assert any("Schedule 1 added" in m for m in notices) and any("Schedule 1 deleted" in m for m in notices)


def test_a_refused_schedule_command_is_shown_in_the_dialog(qtbot, make_console, fake_factory):
    window = make_console(fake_factory)
    dialog = window.schedule_dialog
    window.submit(SetSchedulePaused(9, True), dialog)
    qtbot.waitUntil(lambda: "no schedule with id 9" in dialog.status.text(), timeout=5000)
    assert dialog.status.text() == "Refused: schedule_id: no schedule with id 9"


def test_a_time_a_hair_under_a_minute_shows_as_the_next_minute():
    from console.task_table_model import format_time_s

    assert format_time_s(119.99) == "2:00.0" and format_time_s(59.94) == "0:59.9"
