"""What the console must do, whatever engine it runs: a base suite subclassed per engine
(test_console_window_fake.py with the FakeEngine, test_console_window_engine.py with sim.engine.engine).

A subclass provides the `open_console` fixture: ``open_console()`` -> a ready MainWindow; calling
it again after closing the first window reopens the same task database.
"""

from __future__ import annotations

import math
import time

from PySide6.QtCore import Qt

from fsm.task import TaskStatus
from sim.contract.commands import AssignTask, ResumeRobot

REQUIRED_NAMES = ("taskRobotCombo", "taskStationCombo", "taskPriorityCombo", "taskTypeCombo", "taskWaitTimeEdit",
                  "taskSendButton", "allTasksView", "robotTabs", "mapView", "playPauseButton", "speedCombo",
                  "emergencyStopButton")
TASK_STATES = ("NAVIGATE_TO_GOAL", "YIELD", "PASS", "EXECUTING_GOAL")


class ConsoleBehaviour:
    speed = 50.0
    timeout_ms = 60_000

    # --- helpers -----------------------------------------------------------------------------
    @staticmethod
    def robots(window) -> list[str]:
        return list(window.robot_tabs)

    @staticmethod
    def robot(window, name):
        return window.latest_snapshot.robot(name)

    def nearby_station(self, window, robot: str, min_m: float = 3.0, rank: int = 0) -> str:
        """A station a few metres from the robot (short trips keep the tests fast)."""
        r = self.robot(window, robot)
        stations = sorted(window.world.stations.values(), key=lambda s: math.hypot(s.x_m - r.x_m, s.y_m - r.y_m))
        far_enough = [s.id for s in stations if math.hypot(s.x_m - r.x_m, s.y_m - r.y_m) >= min_m]
        return far_enough[min(rank, len(far_enough) - 1)]

    def send(self, qtbot, window, robot: str, station: str, priority: int, wait: str = "") -> int:
        """Fill the form, press Send, wait for the row; returns the new task's id."""
        form = window.form
        assert form.set_robot(robot) and form.set_station(station)
        form.priority_combo.setCurrentIndex(form.priority_combo.findData(priority))
        form.wait_edit.setText(wait)
        before = {t.id for t in window.model.tasks()}
        qtbot.mouseClick(form.send_button, Qt.MouseButton.LeftButton)
        if form.confirmation_text():  # a robot parked there, or the same task a moment ago
            qtbot.mouseClick(form.confirm_button, Qt.MouseButton.LeftButton)
        qtbot.waitUntil(lambda: len(window.model.tasks()) > len(before), timeout=self.timeout_ms)
        (new,) = {t.id for t in window.model.tasks()} - before
        return new

    def fast(self, window) -> None:
        assert window.toolbar.set_speed(self.speed)

    def show_tab(self, window, robot):
        tab = window.robot_tab(robot)
        window.tabs.setCurrentWidget(tab)
        return tab

    def pause_robot(self, qtbot, window, robot):
        tab = self.show_tab(window, robot)
        tab.pause_button.click()
        qtbot.waitUntil(lambda: self.robot(window, robot).state == "PAUSED", timeout=self.timeout_ms)
        return tab

    def status(self, window, task_id) -> TaskStatus:
        return window.model.task(task_id).status

    # --- the window -------------------------------------------------------------------------------
    def test_names_tabs_and_form_choices(self, open_console):
        window = open_console()
        for name in REQUIRED_NAMES:
            assert window.findChild(object, name) is not None, name
        tabs = window.tabs
        assert tabs.objectName() == "robotTabs"
        assert [tabs.tabText(i) for i in range(tabs.count())] == ["Main", *self.robots(window)]
        assert window.form.robot_combo.count() == len(self.robots(window)) + 1  # "Any robot" first
        assert window.form.robot_combo.itemText(0).startswith("Any robot")
        assert window.form.station_combo.count() == len(window.world.stations)
        speeds = [window.toolbar.speed_combo.itemText(i) for i in range(window.toolbar.speed_combo.count())]
        assert {"0.5x", "1x", "20x", "50x"} <= set(speeds)

    def test_assigned_task_goes_pending_ongoing_completed(self, qtbot, open_console):
        window = open_console()
        self.fast(window)
        robot = self.robots(window)[0]
        station = self.nearby_station(window, robot)
        seen: dict[int, list[str]] = {}

        def record(*_args):
            for t in window.model.tasks():
                history = seen.setdefault(t.id, [])
                if not history or history[-1] != t.status.value:
                    history.append(t.status.value)

        window.model.dataChanged.connect(record)
        window.model.rowsInserted.connect(record)
        # an idle robot starts a task within the step that assigns it, so keep the robot busy with
        # a first task: the second then waits, pending, in its queue
        first = self.send(qtbot, window, robot, station, 7, wait="1")
        task_id = self.send(qtbot, window, robot, self.nearby_station(window, robot, rank=1), 7)
        qtbot.waitUntil(lambda: self.status(window, first) is TaskStatus.COMPLETED, timeout=self.timeout_ms)
        qtbot.waitUntil(lambda: self.status(window, task_id) is TaskStatus.COMPLETED, timeout=self.timeout_ms)
        assert seen[task_id] == ["pending", "ongoing", "completed"]
        task = window.model.task(task_id)
        assert task.started_at is not None and task.finished_at >= task.started_at
        assert any(f"Task {task_id} completed" in m for m in window.notifications.messages("completed"))
        tab = self.show_tab(window, robot)
        finished = tab.finished_proxy
        assert str(task_id) in [finished.data(finished.index(r, 0)) for r in range(finished.rowCount())]

    def test_three_priorities_show_in_execution_order(self, qtbot, open_console):
        window = open_console()
        robot = self.robots(window)[0]
        tab = self.pause_robot(qtbot, window, robot)
        ids = {p: self.send(qtbot, window, robot, self.nearby_station(window, robot, rank=i), p)
               for i, p in enumerate((2, 8, 5))}
        qtbot.waitUntil(lambda: len(tab.queue_task_ids()) == 3, timeout=self.timeout_ms)
        assert tab.queue_task_ids() == [ids[8], ids[5], ids[2]]
        priorities = [tab.queue_view.item(r, 4).text() for r in range(3)]
        assert priorities == ["8", "5", "2"]

    def test_reprioritise_and_cancel_from_the_robot_tab(self, qtbot, open_console):
        window = open_console()
        robot = self.robots(window)[0]
        tab = self.pause_robot(qtbot, window, robot)
        ids = {p: self.send(qtbot, window, robot, self.nearby_station(window, robot, rank=i), p)
               for i, p in enumerate((2, 8, 5))}
        qtbot.waitUntil(lambda: tab.queue_task_ids() == [ids[8], ids[5], ids[2]], timeout=self.timeout_ms)
        # the priority-2 task jumps to the front: the queue reorders visibly
        tab.queue_view.selectRow(2)
        tab.priority_combo.setCurrentIndex(tab.priority_combo.findData(9))
        tab.reprioritise_button.click()
        qtbot.waitUntil(lambda: tab.queue_task_ids() == [ids[2], ids[8], ids[5]], timeout=self.timeout_ms)
        assert tab.queue_view.item(0, 4).text() == "9"
        assert window.model.task(ids[2]).priority == 9
        # cancel the last queued one
        tab.queue_view.selectRow(2)
        tab.cancel_queued_button.click()
        qtbot.waitUntil(lambda: tab.queue_task_ids() == [ids[2], ids[8]], timeout=self.timeout_ms)
        assert self.status(window, ids[5]) is TaskStatus.CANCELLED
        # resume; the first starts; cancel it while ongoing
        tab.pause_button.click()
        qtbot.waitUntil(lambda: self.robot(window, robot).task_id == ids[2], timeout=self.timeout_ms)
        qtbot.waitUntil(lambda: tab.cancel_ongoing_button.isEnabled(), timeout=self.timeout_ms)
        tab.cancel_ongoing_button.click()
        qtbot.waitUntil(lambda: self.status(window, ids[2]) is TaskStatus.CANCELLED, timeout=self.timeout_ms)
        qtbot.waitUntil(lambda: self.robot(window, robot).task_id == ids[8], timeout=self.timeout_ms)

    def test_emergency_stop_halts_every_robot_and_release_holds_them_until_resumed(self, qtbot, open_console):
        window = open_console()
        self.fast(window)
        robots = self.robots(window)
        task_of = {name: self.send(qtbot, window, name, self.nearby_station(window, name, min_m=8.0), 5)
                   for name in robots}
        qtbot.waitUntil(lambda: all(self.robot(window, n).state in TASK_STATES for n in robots),
                        timeout=self.timeout_ms)
        window.toolbar.set_speed(1.0)
        button = window.toolbar.emergency_stop
        qtbot.mouseClick(button, Qt.MouseButton.LeftButton)
        assert button.text() == "Release"
        qtbot.waitUntil(lambda: window.latest_snapshot.emergency_stop
                        and all(self.robot(window, n).state == "EMERGENCY_STOP" for n in robots),
                        timeout=self.timeout_ms)
        qtbot.waitUntil(lambda: all(abs(self.robot(window, n).speed_mps) < 1e-3 for n in robots),
                        timeout=self.timeout_ms)
        t0 = window.latest_snapshot.sim_time_s
        before = {n: (self.robot(window, n).x_m, self.robot(window, n).y_m) for n in robots}
        qtbot.waitUntil(lambda: window.latest_snapshot.sim_time_s > t0 + 0.5, timeout=self.timeout_ms)
        for n in robots:
            r = self.robot(window, n)
            assert math.hypot(r.x_m - before[n][0], r.y_m - before[n][1]) < 0.02, n
        window.release_reason = lambda: "corridor checked"  # what the release dialog asks
        qtbot.mouseClick(button, Qt.MouseButton.LeftButton)
        assert button.text() != "Release"
        qtbot.waitUntil(lambda: not window.latest_snapshot.emergency_stop
                        and all(self.robot(window, n).state == "PAUSED" for n in robots),
                        timeout=self.timeout_ms)  # nothing restarts by itself (ISO 3691-4)
        for n in robots:
            window.submit(ResumeRobot(n))
        # Each robot takes its task up again. At 50x a robot near its station can finish its task
        # between the check above and the stop taking hold (it is then stopped, held and resumed
        # idle), and one can finish before the last one's resume shows: so "back" is remembered
        # per robot, and a robot whose task is done is back once it is no longer held.
        back: set[str] = set()

        def all_back() -> bool:
            for n in robots:
                state = self.robot(window, n).state
                done = self.status(window, task_of[n]) is TaskStatus.COMPLETED
                if state in TASK_STATES or (done and state not in ("PAUSED", "EMERGENCY_STOP")):
                    back.add(n)
            return back == set(robots)

        qtbot.waitUntil(all_back, timeout=self.timeout_ms)

    def test_any_robot_and_out_of_service_through_the_engine(self, qtbot, open_console):
        window = open_console()
        first, second = self.robots(window)[:2]
        tab = self.pause_robot(qtbot, window, first)  # keeps its queued task pending
        queued = self.send(qtbot, window, first, self.nearby_station(window, first), 5)
        qtbot.mouseClick(tab.service_button, Qt.MouseButton.LeftButton)
        qtbot.waitUntil(lambda: tab.is_out_of_service(), timeout=self.timeout_ms)
        qtbot.waitUntil(lambda: window.model.task(queued).robot_name != first, timeout=self.timeout_ms)
        assert any(f"{first} out of service" in m for m in window.notifications.messages())
        form = window.form
        form.robot_combo.setCurrentIndex(0)  # "Any robot"
        form.set_station(self.nearby_station(window, second))
        before = {t.id for t in window.model.tasks()}
        qtbot.mouseClick(form.send_button, Qt.MouseButton.LeftButton)
        if form.confirmation_text():
            qtbot.mouseClick(form.confirm_button, Qt.MouseButton.LeftButton)
        qtbot.waitUntil(lambda: len(window.model.tasks()) > len(before), timeout=self.timeout_ms)
        (made,) = [t for t in window.model.tasks() if t.id not in before]
        assert made.robot_name != first  # never to the robot out of service
        qtbot.waitUntil(lambda: any("any robot:" in m for m in window.notifications.messages()),
                        timeout=self.timeout_ms)

    def test_bad_wait_time_is_refused_and_no_task_is_made(self, qtbot, open_console):
        window = open_console()
        robot = self.robots(window)[0]
        rows = window.model.rowCount()
        form = window.form
        form.set_station(self.nearby_station(window, robot))
        form.wait_edit.setText("-2")
        qtbot.mouseClick(form.send_button, Qt.MouseButton.LeftButton)
        assert "0 s or more" in form.wait_error_text()
        start = window.latest_snapshot.step_index
        qtbot.waitUntil(lambda: window.latest_snapshot.step_index > start + 10, timeout=self.timeout_ms)
        assert window.model.rowCount() == rows

    def test_engine_rejection_is_shown_in_the_form(self, qtbot, open_console):
        window = open_console()
        robot = self.robots(window)[0]
        window.submit(AssignTask(robot, "no_such_station", 5, window.form.type_combo.currentData()), window.form)
        qtbot.waitUntil(lambda: "Not sent" in window.form.feedback.text(), timeout=self.timeout_ms)
        assert "no_such_station" in window.form.feedback.text()
        assert all(t.goal_id != "no_such_station" for t in window.model.tasks())

    def test_clicking_a_station_fills_the_form(self, qtbot, open_console):
        window = open_console()
        station = list(window.world.stations)[-1]
        window.map.click_station(station)
        assert window.form.station_combo.currentData() == station

    def test_pause_and_speed(self, qtbot, open_console):
        window = open_console()
        window.toolbar.set_speed(20.0)
        t0, wall0 = window.latest_snapshot.sim_time_s, time.perf_counter()
        qtbot.waitUntil(lambda: window.latest_snapshot.sim_time_s > t0 + 4.0, timeout=self.timeout_ms)
        assert time.perf_counter() - wall0 < 2.0  # 4 sim seconds at 20x: about 0.2 wall seconds
        qtbot.mouseClick(window.toolbar.play_pause, Qt.MouseButton.LeftButton)
        assert window.toolbar.is_paused() and window.toolbar.play_pause.text() == "Run simulation"
        qtbot.wait(200)
        frozen = window.latest_snapshot.sim_time_s
        qtbot.wait(300)
        assert window.latest_snapshot.sim_time_s == frozen
        qtbot.mouseClick(window.toolbar.play_pause, Qt.MouseButton.LeftButton)
        qtbot.waitUntil(lambda: window.latest_snapshot.sim_time_s > frozen, timeout=self.timeout_ms)
        assert window.sim_time_label.text().startswith("sim ")

    def test_map_repaints_from_a_timer(self, qtbot, open_console):
        window = open_console()
        start = window.map.frames_rendered
        qtbot.waitUntil(lambda: window.map.frames_rendered > start + 5, timeout=self.timeout_ms)
        assert window.map.fleet_item().robots()

    def test_restart_restores_every_task(self, qtbot, open_console):
        window = open_console()
        self.fast(window)
        robots = self.robots(window)
        done = self.send(qtbot, window, robots[0], self.nearby_station(window, robots[0]), 6)
        self.pause_robot(qtbot, window, robots[-1])
        queued = self.send(qtbot, window, robots[-1], self.nearby_station(window, robots[-1]), 3, wait="4")
        cancelled = self.send(qtbot, window, robots[-1], self.nearby_station(window, robots[-1], rank=1), 2)
        window.tabs.setCurrentWidget(window.robot_tab(robots[-1]))
        tab = window.robot_tab(robots[-1])
        qtbot.waitUntil(lambda: cancelled in tab.queue_task_ids(), timeout=self.timeout_ms)
        tab.queue_view.selectRow(tab.queue_task_ids().index(cancelled))
        tab.cancel_queued_button.click()
        qtbot.waitUntil(lambda: self.status(window, done) is TaskStatus.COMPLETED
                        and self.status(window, cancelled) is TaskStatus.CANCELLED, timeout=self.timeout_ms)
        before = {t.id: t for t in window.model.tasks()}
        window.close()
        assert not window.controller.is_running()

        again = open_console()
        after = {t.id: t for t in again.model.tasks()}
        assert set(after) == set(before)
        assert after[done].status is TaskStatus.COMPLETED
        assert after[cancelled].status is TaskStatus.CANCELLED
        assert after[queued].status in (TaskStatus.PENDING, TaskStatus.ONGOING)
        assert after[queued].wait_time == 4.0 and after[queued].priority == 3

    def test_secure_task_pin_through_the_robot_tab_and_the_dialog(self, qtbot, open_console):
        """A secure task waits for its recipient; the dialog from the robot tab takes a wrong PIN
        (2 of 3 tries left), then the right one, and the task completes."""
        window = open_console()
        robot = self.robots(window)[0]
        station = self.nearby_station(window, robot)
        form = window.form
        form.secure_check.setChecked(True)
        form.pin_edit.setText("2580")
        task_id = self.send(qtbot, window, robot, station, 5, wait="1")
        assert form.pin_edit.text() == ""  # the form keeps no PIN
        assert window.model.task(task_id).secure
        self.fast(window)
        tab = self.show_tab(window, robot)
        qtbot.waitUntil(lambda: tab.pin_button.isEnabled(), timeout=self.timeout_ms)
        assert "awaiting recipient" in tab.custody_label.text()
        assert self.robot(window, robot).state == "EXECUTING_GOAL"
        tab.pin_button.click()
        dialog = window.pin_dialog
        assert dialog.isVisible() and dialog.robot_combo.currentData() == robot
        dialog.pin_edit.setText("0000")
        qtbot.mouseClick(dialog.enter_button, Qt.MouseButton.LeftButton)
        qtbot.waitUntil(lambda: "tries left" in dialog.result_text(), timeout=self.timeout_ms)
        assert "2 of 3 tries left" in dialog.result_text()
        dialog.pin_edit.setText("2580")
        dialog.enter()
        qtbot.waitUntil(lambda: "accepted" in dialog.result_text(), timeout=self.timeout_ms)
        qtbot.waitUntil(lambda: self.status(window, task_id) is TaskStatus.COMPLETED, timeout=self.timeout_ms)
        dialog.close()

    def test_closing_stops_the_worker_quickly_and_cleanly(self, qtbot, open_console):
        window = open_console()
        self.fast(window)
        qtbot.waitUntil(lambda: window.latest_snapshot.sim_time_s > 1.0, timeout=self.timeout_ms)
        t0 = time.perf_counter()
        window.close()
        assert time.perf_counter() - t0 < 2.0
        assert not window.controller.is_running()
