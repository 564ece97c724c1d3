"""Issue 12, the console's second round, driven through the widgets on the FakeEngine: fit and
layout, the emergency stop, alerts, notifications with true times, the Reason column, restored
times, guards against mistakes, task actions, any robot, out of service, map and cosmetics."""

from __future__ import annotations

import math

import pytest
from fakes import robot_snapshot, snapshot, task
from PySide6.QtCore import QPointF, QRect, QRectF, Qt
from PySide6.QtTest import QTest

from console.alerts import waiting_alerts
from console.fleet_item import MIN_ROBOT_PX, footprint_scale
from console.label_layout import place_labels
from console.task_actions import action_texts
from console.task_table_model import (
    COL_STATUS,
    EARLIER_RUN_MARK,
    HALTED_STATUS,
    format_time_s,
)
from fsm.config.fleet_config import Station
from fsm.robot_states import RobotState
from fsm.task import TaskStatus
from fsm.task_store import TaskStore
from sim.contract.commands import PauseRobot
from sim.contract.events import FleetChangeEvent, TaskEvent

TIMEOUT_MS = 10_000


@pytest.fixture
def window(make_console, fake_factory):
    w = make_console(fake_factory)
    w.toolbar.set_speed(20.0)
    return w


def send(qtbot, window, robot, station, priority=5, confirm=True):
    form = window.form
    assert form.set_robot(robot) and form.set_station(station)
    form.priority_combo.setCurrentIndex(form.priority_combo.findData(priority))
    before = len(window.model.tasks())
    qtbot.mouseClick(form.send_button, Qt.MouseButton.LeftButton)
    if confirm and form.confirmation_text():
        qtbot.mouseClick(form.confirm_button, Qt.MouseButton.LeftButton)
    qtbot.waitUntil(lambda: len(window.model.tasks()) > before, timeout=TIMEOUT_MS)
    return max(t.id for t in window.model.tasks())


def wait_for(qtbot, predicate):
    qtbot.waitUntil(predicate, timeout=TIMEOUT_MS)


# --- start and fit --------------------------------------------------------------------------------
def test_at_1280x720_the_stop_the_status_column_and_the_robot_tables_stay_usable(qtbot, window):
    window.fit_to_screen(available=QRect(0, 0, 1280, 720))  # no saved geometry: fills that screen
    assert window.frameGeometry().size().toTuple() == (1280, 720)
    for _ in range(3):
        send(qtbot, window, "tiago_1", "S2", confirm=True)
    QTest.qWait(50)
    stop = window.toolbar.emergency_stop
    top_left = stop.mapTo(window, stop.rect().topLeft())
    assert stop.isVisible() and QRectF(window.rect()).contains(QRectF(top_left, stop.size().toSizeF()))
    table = window.tasks_view.table
    status_right = table.columnViewportPosition(COL_STATUS) + table.columnWidth(COL_STATUS)
    assert 0 <= status_right <= table.viewport().width()
    tab = window.robot_tab("tiago_1")
    window.tabs.setCurrentWidget(tab)
    QTest.qWait(50)
    rows_fit = tab.queue_view.viewport().height() / tab.queue_view.verticalHeader().defaultSectionSize()
    assert rows_fit >= 4
    assert tab.diagram.height() >= 140


def test_geometry_and_splitters_come_back_on_the_next_start(make_console, fake_factory, monkeypatch):
    from console.main_window import MainWindow

    first = make_console(fake_factory)
    first.splitter.setSizes([700, 500])
    sizes = first.splitter.sizes()
    saved = first.saveGeometry()
    first.close()
    restored = []
    original = MainWindow.restoreGeometry
    monkeypatch.setattr(MainWindow, "restoreGeometry", lambda self, g: restored.append(bytes(g)) or original(self, g))
    again = make_console(fake_factory)
    assert restored and restored[0] == bytes(saved)  # Qt itself moves it onto the screen when needed
    assert again.splitter.sizes() == sizes


@pytest.mark.parametrize(("screen", "size"), [((1366, 768), (1366, 768)), ((1280, 720), (1280, 720)),
                                              ((1920, 1080), (1728, 1000)), ((2560, 1440), (2304, 1296))])
def test_the_window_fills_a_small_screen_and_most_of_a_big_one(window, screen, size):
    window.fit_to_screen(available=QRect(0, 0, *screen))
    frame = window.frameGeometry().size().toTuple()
    assert frame == size or (window.width(), window.height()) == size


# --- the emergency stop ---------------------------------------------------------------------------
def test_emergency_stop_banner_notifications_table_and_form(qtbot, window):
    task_id = send(qtbot, window, "tiago_1", "S2")
    wait_for(qtbot, lambda: window.model.task(task_id).status is TaskStatus.ONGOING)
    banner = window.findChild(object, "emergencyBanner")
    assert not banner.isVisibleTo(window)
    qtbot.mouseClick(window.toolbar.emergency_stop, Qt.MouseButton.LeftButton)
    wait_for(qtbot, lambda: any("EMERGENCY STOP engaged" in m for m in window.notifications.messages("estop")))
    QTest.qWait(200)  # several snapshots later the banner is still there
    assert banner.isVisibleTo(window) and "EMERGENCY STOP" in banner.text()
    row = window.model.row_of(task_id)
    assert window.model.display_row(row)[COL_STATUS] == HALTED_STATUS
    assert window.form.stopped_note.isVisibleTo(window.form)
    message = next(m for m in window.notifications.messages("estop") if "engaged" in m)
    assert message.startswith("[0:") and " · " in message.split("]")[0]  # sim time · time of day
    window.release_reason = lambda: "test over"  # what the release dialog asks
    qtbot.mouseClick(window.toolbar.emergency_stop, Qt.MouseButton.LeftButton)
    wait_for(qtbot, lambda: any("released" in m for m in window.notifications.messages("estop")))
    wait_for(qtbot, lambda: not banner.isVisibleTo(window))
    assert window.model.display_row(window.model.row_of(task_id))[COL_STATUS] != HALTED_STATUS


def test_the_stop_shortcut_needs_three_keys(qtbot, window):
    window.activateWindow()
    QTest.keyClick(window, Qt.Key.Key_E)  # E alone does nothing
    QTest.keyClick(window, Qt.Key.Key_E, Qt.KeyboardModifier.ControlModifier)
    QTest.qWait(50)
    assert not window.toolbar.emergency_stop.isChecked()
    window.estop_shortcut.activated.emit()  # what Ctrl+Shift+E does (offscreen has no focus to send keys to)
    assert window.estop_shortcut.key().toString() == "Ctrl+Shift+E"
    wait_for(qtbot, lambda: window.findChild(object, "emergencyBanner").isVisibleTo(window))
    assert window.latest_snapshot.emergency_stop or window.toolbar.emergency_stop.isChecked()


# --- alerts ---------------------------------------------------------------------------------------
def failed_snapshot(window, task_id=99, t_back_s=2.0):
    now = window.latest_snapshot.sim_time_s
    failed = task(task_id, status=TaskStatus.FAILED, reason="stuck: no progress for 30 s")
    event = TaskEvent(now - t_back_s, "tiago_1", task_id, "failed", "failed", "stuck: no progress for 30 s")
    return snapshot(window.latest_snapshot.robots, t=now, tasks=(failed,), events=(event,)), now - t_back_s


def test_a_failed_task_is_an_alert_with_time_robot_task_reason_and_an_audited_acknowledge(
        qtbot, window, fake_factory):
    snap, t = failed_snapshot(window)
    window._on_snapshot(snap)
    view = window.findChild(object, "alertsView")
    assert view.rowCount() == 1
    time_text, robot, task_text, reason, acked = window.alerts.row_texts(0)
    assert time_text.startswith(format_time_s(t)) and ":" in time_text.split("·")[1]
    assert (robot, task_text, acked) == ("tiago_1", "99", "") and "stuck" in reason
    assert window.toolbar.alert_count_text() == "⚠ 1 alert"
    assert window.side_tabs.tabText(window.side_tabs.indexOf(window.alerts)) == "Alerts (1)"
    qtbot.mouseClick(window.toolbar.alerts_button, Qt.MouseButton.LeftButton)
    assert window.side_tabs.currentWidget() is window.alerts
    view.selectRow(0)
    qtbot.mouseClick(window.alerts.ack_button, Qt.MouseButton.LeftButton)
    manager = fake_factory.engines[0].fleet.manager  # the real task manager, audited in its store
    wait_for(qtbot, lambda: window.alerts.row_texts(0)[4] == f"by {manager.operator}")
    assert [(r.action, r.robot, r.task_id, r.operator, r.detail) for r in manager.audit_rows()
            if r.action == "acknowledged"] == [
        ("acknowledged", "tiago_1", 99, manager.operator, "task failed: stuck: no progress for 30 s")]
    assert window.toolbar.alert_count_text() == "No alerts"
    window._on_snapshot(snap)  # the same failure again is not a second alert
    assert view.rowCount() == 1


def test_a_robot_waiting_too_long_and_a_resolved_deadlock_are_alerts(qtbot, window):
    from sim.contract.events import DeadlockEvent

    yielding = robot_snapshot("tiago_2", state="YIELD", state_since_s=10.0, giving_way_to="tiago_1")
    assert waiting_alerts([yielding], now_s=69.0) == []
    (alert,) = waiting_alerts([yielding], now_s=71.0)
    assert alert.robot == "tiago_2" and "waiting (YIELD for tiago_1) for more than 60 s" in alert.reason
    now = window.latest_snapshot.sim_time_s
    window._on_snapshot(snapshot(window.latest_snapshot.robots, t=now,
                                 events=(DeadlockEvent(now - 0.5, ("tiago_1", "tiago_2"), "tiago_2", "backs out"),)))
    (alert,) = window.alerts.alerts()
    assert alert.robot == "tiago_2" and "tiago_2 backs out" in alert.reason
    assert window.alerts.row_texts(0)[0].startswith(format_time_s(now - 0.5))


# --- every event, with its own time ---------------------------------------------------------------
def test_every_event_is_logged_at_its_own_time(qtbot, window):
    now = window.latest_snapshot.sim_time_s + 5.0
    events = (
        TaskEvent(now - 2.2, "tiago_1", 1, "completed", "completed"),
        TaskEvent(now - 1.0, "tiago_1", 2, "pending", "preempted", "preempted by task 7"),
        TaskEvent(now - 0.5, "tiago_1", 3, "pending", "reprioritised", "5 -> 8"),
        FleetChangeEvent(now - 0.4, "tiago_2", "robot_paused"),
        FleetChangeEvent(now - 0.3, "tiago_2", "robot_resumed"),
    )
    tasks = (task(1, status=TaskStatus.COMPLETED), task(2), task(3, priority=8))
    window._on_snapshot(snapshot(window.latest_snapshot.robots, t=now, tasks=tasks, events=events))
    texts = window.notifications.messages()
    for t, words in ((now - 2.2, "Task 1 completed"), (now - 1.0, "Task 2 back to pending"),
                     (now - 0.5, "Task 3 priority 5 -> 8"), (now - 0.4, "tiago_2 paused"),
                     (now - 0.3, "tiago_2 resumed")):
        line = next(m for m in texts if words in m)
        assert line.startswith(f"[{format_time_s(t)} · "), line
    assert window.model.reason(2) == f"preempted by task 7 at {format_time_s(now - 1.0)}"
    row = window.model.display_row(window.model.row_of(2))
    assert row[-1] == window.model.reason(2)  # the Reason column


def test_restored_tasks_mark_the_times_of_the_earlier_run(make_console, fake_factory, fake_store):
    store = TaskStore(fake_store)  # what an earlier run left in the database
    store.insert_task(task(1, status=TaskStatus.COMPLETED, assigned_at=24.0, started_at=25.0, finished_at=40.0), None)
    store.insert_task(task(2, status=TaskStatus.ONGOING, assigned_at=30.0, started_at=31.0), None)
    store.close()
    window = make_console(fake_factory)
    done = window.model.display_row(window.model.row_of(1))
    assert done[7:10] == (f"{EARLIER_RUN_MARK}0:24.0", f"{EARLIER_RUN_MARK}0:25.0", f"{EARLIER_RUN_MARK}0:40.0")
    window.toolbar.set_speed(20.0)
    QTest.qWait(300)
    assert window.model.task(2).started_at is not None  # started again in this run
    again = window.model.display_row(window.model.row_of(2))
    assert again[7] == f"{EARLIER_RUN_MARK}0:30.0" and not again[8].startswith(EARLIER_RUN_MARK)
    assert any("Restored 2 tasks" in m for m in window.notifications.messages())


# --- guard against mistakes -----------------------------------------------------------------------
def test_the_same_task_twice_within_a_second_asks_first(qtbot, window):
    form = window.form
    first = send(qtbot, window, "tiago_1", "S4")
    assert not form.confirmation_text()
    qtbot.mouseClick(form.send_button, Qt.MouseButton.LeftButton)  # the double click's second half
    assert "the same task was sent" in form.confirmation_text()
    QTest.qWait(100)
    assert max(t.id for t in window.model.tasks()) == first  # nothing sent yet
    qtbot.mouseClick(form.confirm_cancel, Qt.MouseButton.LeftButton)
    assert not form.confirmation_text()
    form.clock = lambda: 1e9  # much later: no question
    qtbot.mouseClick(form.send_button, Qt.MouseButton.LeftButton)
    assert not form.confirmation_text()


def test_a_station_where_another_robot_is_parked_is_questioned(qtbot, window):
    parked = window.latest_snapshot.robot("tiago_2")
    window.destinations._stations["HERE"] = Station("HERE", parked.x_m, parked.y_m, None, "HERE")
    window.form.station_combo.addItem("HERE", "HERE")
    window.form.set_robot("tiago_1")
    window.form.set_station("HERE")
    window.form.send()
    assert window.form.confirmation_text() == "Check: tiago_2 is parked at HERE. Send it anyway?"


def test_an_unreachable_station_is_questioned():
    import numpy as np
    from fakes import make_world

    from console.destinations import DestinationCheck

    world = make_world()
    occupied = world.grid.occupied.copy()
    occupied[:, 200] = True  # close the door in the middle wall
    closed = type(world)(**{**world.__dict__, "grid": type(world.grid)(occupied, world.grid.resolution_m)})
    check = DestinationCheck()
    check.set_world(closed)
    west = robot_snapshot("tiago_1", x_m=5.0, y_m=10.0)
    assert check.warning("tiago_1", "S3", [west]) is None  # same side
    assert check.warning("tiago_1", "S2", [west]) == (
        "tiago_1 cannot reach S2: no way through the map wide enough for it")
    assert np.any(occupied)


def test_the_priority_control_is_labelled_and_cleared_with_the_queue(qtbot, window):
    tab = window.robot_tab("tiago_1")
    window.tabs.setCurrentWidget(tab)
    assert tab.findChild(object, "robotPriorityCombo_tiago_1") is tab.priority_combo
    buddy = next(w for w in tab.findChildren(type(tab.state_label)) if w.buddy() is tab.priority_combo)
    assert buddy.text() == "New priority:"
    assert tab.priority_combo.currentIndex() == -1 and not tab.priority_combo.isEnabled()


# --- task actions ---------------------------------------------------------------------------------
def test_context_menu_cancel_reprioritise_reassign_and_retry(qtbot, window):
    window.submit(PauseRobot("tiago_2"))  # keep tiago_2's queue waiting
    wait_for(qtbot, lambda: window.latest_snapshot.robot("tiago_2").state == RobotState.PAUSED)
    busy = send(qtbot, window, "tiago_2", "S2")
    queued = send(qtbot, window, "tiago_2", "S3")
    view = window.tasks_view.table
    menu = window.task_menu

    def act(task_id, path):
        row = next(r for r in range(view.model().rowCount())
                   if view.model().index(r, 0).data() == str(task_id))
        actions = action_texts(menu.menu_for_row(view.model().index(row, 0)))
        assert actions[path].isEnabled(), path
        actions[path].trigger()

    act(queued, "Set priority/8")
    wait_for(qtbot, lambda: window.model.task(queued).priority == 8)
    act(queued, "Reassign to/ridgeback")
    wait_for(qtbot, lambda: window.model.task(queued).robot_name == "ridgeback")
    act(busy, f"Cancel task {busy}")
    wait_for(qtbot, lambda: window.model.task(busy).status is TaskStatus.CANCELLED)
    before = len(window.model.tasks())
    act(busy, "Retry as a new task")
    wait_for(qtbot, lambda: len(window.model.tasks()) == before + 1)
    retried = window.model.tasks()[-1] if window.model.tasks()[-1].id > busy else max(
        window.model.tasks(), key=lambda t: t.id)
    assert (retried.goal_id, retried.robot_name) == ("S2", "tiago_2") and retried.id != busy
    cancelled = action_texts(menu.menu_for_row(view.model().index(
        next(r for r in range(view.model().rowCount()) if view.model().index(r, 0).data() == str(busy)), 0)))
    assert not cancelled[f"Cancel task {busy}"].isEnabled() and not cancelled["Reassign to"].isEnabled()


@pytest.mark.qt_log_ignore("This plugin does not support")  # a popup on the offscreen platform
def test_the_context_menu_key_opens_the_menu_on_the_current_row(qtbot, window):
    send(qtbot, window, "tiago_1", "S2")
    view = window.tasks_view.table
    view.setCurrentIndex(view.model().index(0, 0))
    view.customContextMenuRequested.emit(view.visualRect(view.currentIndex()).center())  # the Menu key's signal
    assert window.task_menu.last_menu is not None and window.task_menu.last_menu.isVisible()
    window.task_menu.last_menu.close()


# --- any robot, out of service --------------------------------------------------------------------
def test_any_robot_is_first_and_the_choice_is_shown_and_logged(qtbot, window):
    form = window.form
    assert form.robot_combo.currentIndex() == 0 and form.robot_combo.currentText().startswith("Any robot")
    form.set_station("S4")
    qtbot.mouseClick(form.send_button, Qt.MouseButton.LeftButton)
    if form.confirmation_text():
        qtbot.mouseClick(form.confirm_button, Qt.MouseButton.LeftButton)
    wait_for(qtbot, lambda: len(window.model.tasks()) == 1)
    made = window.model.tasks()[0]
    assert made.robot_name in window.robot_tabs
    wait_for(qtbot, lambda: any("any robot:" in m for m in window.notifications.messages()))
    assert f"sent to {made.robot_name}" in form.feedback.text()


def test_out_of_service_takes_no_task_and_hands_its_queue_over(qtbot, window):
    window.submit(PauseRobot("tiago_1"))  # keep its queued task pending
    wait_for(qtbot, lambda: window.latest_snapshot.robot("tiago_1").state == RobotState.PAUSED)
    waiting = send(qtbot, window, "tiago_1", "S3")
    tab = window.robot_tab("tiago_1")
    window.tabs.setCurrentWidget(tab)
    qtbot.mouseClick(tab.service_button, Qt.MouseButton.LeftButton)
    wait_for(qtbot, lambda: tab.is_out_of_service())
    assert tab.service_button.text() == "Put back in service" and "out of service" in tab.state_label.text()
    wait_for(qtbot, lambda: window.model.task(waiting).robot_name != "tiago_1")
    index = window.form.robot_combo.findData("tiago_1")
    assert window.form.robot_combo.itemText(index) == "tiago_1 (out of service)"
    assert not window.form.robot_combo.model().item(index).isEnabled()
    assert any("tiago_1 out of service" in m for m in window.notifications.messages())
    qtbot.mouseClick(tab.service_button, Qt.MouseButton.LeftButton)
    wait_for(qtbot, lambda: not tab.is_out_of_service())
    assert window.form.robot_combo.itemText(index) == "tiago_1"


# --- the map --------------------------------------------------------------------------------------
def test_robots_are_never_smaller_than_the_minimum_on_screen():
    tiny = footprint_scale(("circle", 0.27, 0.27), px_per_m=5.0)  # 2.7 px at this zoom
    assert 2 * 0.27 * 5.0 * tiny == pytest.approx(MIN_ROBOT_PX)
    assert footprint_scale(("rect", 0.96, 0.79), px_per_m=100.0) == 1.0  # big enough: to scale


def test_station_labels_do_not_collide_nor_leave_the_map(qtbot, window):
    window.resize(1280, 720)
    QTest.qWait(100)
    window.map.layout_labels()
    rects = window.map.station_label_rects()
    assert rects and len(rects) == len(window.map.shown_station_labels())
    view = QRectF(window.map.viewport().rect())
    for i, a in enumerate(rects):
        assert view.contains(a)
        assert not any(a.intersects(b) for b in rects[i + 1:])


def test_label_placement_moves_a_label_that_would_cover_another_and_hides_what_cannot_fit():
    view = QRectF(0, 0, 200, 100)
    spots = place_labels([(QPointF(50, 50), 40, 12), (QPointF(52, 50), 40, 12), (QPointF(195, 5), 40, 12)], view)
    assert spots[0] is not None and spots[1] is not None and not spots[0].intersects(spots[1])
    assert spots[2] is not None and view.contains(spots[2])  # moved left/down, not clipped at the edge
    crowded = place_labels([(QPointF(10, 10), 190, 90), (QPointF(12, 12), 50, 12)], view, gap=0)
    assert crowded[1] is None


def test_the_map_takes_the_height_its_shape_needs(window):
    window.resize(1366, 768)
    window.fit_map_height()
    plot_h = window.map.height()
    wanted = (window.map.width() - 60) * window.map.map_aspect()
    assert plot_h <= wanted + 120  # little empty axis area above and below the map


# --- cosmetics ------------------------------------------------------------------------------------
def test_cosmetics(qtbot, window):
    assert [window.tabs.tabText(i) for i in range(1, window.tabs.count())] == list(window.robot_tabs)
    send(qtbot, window, "tiago_1", "S2")
    assert window.tasks_view.count_label.text() == "1 task"
    tab = window.robot_tab("tiago_1")
    segments = tab.timeline.segments()
    assert segments[0][0] == 0.0 and segments[0][2] == "WAIT_FOR_GOAL"  # grey from 0:00
    assert tab.diagram.edge_label_height_px() >= 10
    assert window.toolbar.play_pause.text() == "Pause simulation" and tab.pause_button.text() == "Pause this robot"
    form = window.form
    width = form.width()
    form.wait_edit.setText("a very long wrong wait time that goes on and on")
    form.send()
    QTest.qWait(20)
    assert form.wait_error_text() and form.width() == width
    combo = form.station_combo
    widest = max(combo.fontMetrics().horizontalAdvance(combo.itemText(i)) for i in range(combo.count()))
    assert combo.view().minimumWidth() >= widest  # the list shows every name whole
    assert combo.width() >= widest + 20  # and so does the closed box (labels sit above the fields)
    assert math.isfinite(float(window.map.pixels_per_metre()))
