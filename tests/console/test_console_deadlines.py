"""Issue 13 in the console: the Deadline and ETA columns, the ETA in the robot tab's queue, the
deadline field of the task form, the will-be-late alert and the promoted task's Reason."""

from __future__ import annotations

import math

import pytest
from fakes import make_world, robot_snapshot, snapshot, task
from PySide6.QtCore import Qt

from console.task_form import TaskForm, parse_deadline
from console.task_table_model import (
    COL_DEADLINE,
    COL_ETA,
    COL_REASON,
    TaskFilterProxy,
    TaskTableModel,
    format_time_s,
)
from fsm.task import TaskStatus
from sim.contract.commands import AssignTask
from sim.contract.events import LateWarningEvent, TaskEvent

TIMEOUT_MS = 10_000


def _column(view_model, col: int) -> list[str]:
    return [view_model.data(view_model.index(r, col)) for r in range(view_model.rowCount())]


def test_deadline_and_eta_columns_show_times_and_sort_by_them(qtbot) -> None:
    model = TaskTableModel()
    model.upsert([task(1, deadline_s=90.0), task(2), task(3, deadline_s=75.5), task(4, status=TaskStatus.COMPLETED)])
    model.set_etas({1: 130.0, 2: 61.0, 3: math.inf})
    assert _column(model, COL_DEADLINE) == ["1:30.0", "", "1:15.5", ""]
    assert _column(model, COL_ETA) == ["2:10.0", "1:01.0", "no path", ""]
    proxy = TaskFilterProxy(source_sorts=True)
    proxy.setSourceModel(model)
    proxy.sort(COL_ETA, Qt.SortOrder.AscendingOrder)
    assert [proxy.data(proxy.index(r, 0)) for r in range(4)] == ["2", "1", "3", "4"]  # none and no path last
    proxy.sort(COL_DEADLINE, Qt.SortOrder.AscendingOrder)
    assert [proxy.data(proxy.index(r, 0)) for r in range(4)] == ["3", "1", "2", "4"]
    proxy.sort(COL_ETA, Qt.SortOrder.AscendingOrder)
    changed: list[tuple[int, int, int]] = []
    model.dataChanged.connect(lambda a, b, *_: changed.append((a.row(), a.column(), b.column())))
    model.set_etas({1: 50.0, 2: 61.0, 3: math.inf})  # task 1 is now due first
    assert [c[1:] for c in changed] == [(COL_ETA, COL_ETA)]  # only the cell that changed
    assert [proxy.data(proxy.index(r, 0)) for r in range(4)] == ["1", "2", "3", "4"]  # and re-sorted
    model.set_etas({})  # the tasks finished: no ETA
    assert _column(model, COL_ETA) == ["", "", "", ""]


@pytest.mark.parametrize(("text", "value", "problem"), [("", None, None), ("45", 45.0, None),
                                                          ("0", None, "more than 0 s"), ("-3", None, "more than 0 s"),
                                                          ("soon", None, "not a number")])
def test_deadline_field_is_seconds_from_now(text, value, problem) -> None:
    got, why = parse_deadline(text)
    assert got == value and (why is None if problem is None else problem in why)


def test_the_form_sends_a_deadline_and_refuses_a_bad_one_inline(qtbot) -> None:
    world = make_world()
    form = TaskForm()
    qtbot.addWidget(form)
    form.set_choices(list(world.robot_names), world.stations.values(), list(world.task_types))
    form.show()
    sent: list[AssignTask] = []
    form.task_requested.connect(sent.append)
    form.deadline_edit.setText("0")
    qtbot.mouseClick(form.send_button, Qt.MouseButton.LeftButton)
    assert sent == [] and form.wait_error_text() == "Deadline must be more than 0 s."
    form.deadline_edit.setText("120")
    qtbot.mouseClick(form.send_button, Qt.MouseButton.LeftButton)
    (command,) = sent
    assert command.deadline_in_s == 120.0 and form.wait_error_text() == ""


@pytest.fixture
def window(make_console, fake_factory):
    w = make_console(fake_factory)
    w.toolbar.set_speed(20.0)
    return w


def test_a_task_sent_with_a_deadline_shows_it_its_eta_and_a_late_warning_alert(qtbot, window) -> None:
    form = window.form
    assert form.set_robot("tiago_1") and form.set_station("S2")
    form.deadline_edit.setText("30")
    qtbot.mouseClick(form.send_button, Qt.MouseButton.LeftButton)
    qtbot.waitUntil(lambda: len(window.model.tasks()) == 1, timeout=TIMEOUT_MS)
    (sent,) = window.model.tasks()
    assert sent.deadline_s == pytest.approx(sent.assigned_at + 30.0)
    row = window.model.row_of(sent.id)
    assert window.model.display_row(row)[COL_DEADLINE] == format_time_s(sent.deadline_s) != ""

    now = window.latest_snapshot.sim_time_s
    queued = task(50, deadline_s=now + 10.0)
    robots = tuple(robot_snapshot(r.name, queue_ids=(50,), queue_etas_s=(now + 42.0,)) if r.name == "tiago_2" else r
                   for r in window.latest_snapshot.robots)
    late = LateWarningEvent(now, "tiago_2", 50, now + 42.0, now + 10.0)
    tab = window.robot_tab("tiago_2")
    window.tabs.setCurrentWidget(tab)  # a robot tab is refreshed while it is shown
    window._on_snapshot(snapshot(robots, t=now, tasks=(queued,), events=(late,)))
    assert window.model.eta_s(50) == pytest.approx(now + 42.0)
    assert tab.queue_task_ids() == [50]
    eta_col = [tab.queue_view.horizontalHeaderItem(c).text() for c in range(tab.queue_view.columnCount())].index("ETA")
    assert tab.queue_view.item(0, eta_col).text() == window.model.display_row(window.model.row_of(50))[COL_ETA] != ""
    (alert,) = [a for a in window.alerts.alerts() if a.task_id == 50]
    assert alert.robot == "tiago_2" and alert.reason.startswith("task 50 will be late: ETA ")
    assert window.alerts.row_texts(0)[2:4] == ["50", alert.reason]
    assert any("Task 50" in m and "will be late" in m for m in window.notifications.messages("warning"))
    window._on_snapshot(snapshot(robots, t=now, events=(late,)))  # the same warning again: not a second alert
    assert len([a for a in window.alerts.alerts() if a.task_id == 50]) == 1


def test_a_promoted_task_says_so_in_the_reason_column(window) -> None:
    now = window.latest_snapshot.sim_time_s
    waiting = task(60, priority=1)
    window._on_snapshot(snapshot(window.latest_snapshot.robots, t=now, tasks=(waiting,),
                                 events=(TaskEvent(now, "tiago_1", 60, "pending", "promoted", "waited 900 s"),)))
    row = window.model.row_of(60)
    assert window.model.display_row(row)[COL_REASON] == "promoted: waited 900 s"
    assert any("Task 60 promoted: waited 900 s" in m for m in window.notifications.messages())


def test_the_recurring_runs_dialog_has_no_deadline_field(qtbot) -> None:
    from console.schedule_dialog import ScheduleDialog

    dialog = ScheduleDialog()
    qtbot.addWidget(dialog)
    dialog.show()
    assert not dialog.form.deadline_edit.isVisible() and dialog.form.wait_edit.isVisible()
