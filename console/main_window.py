"""The console's main window: toolbar, tabs (main tab + one per robot), live map, notifications.

The window wires widgets to the `SimController` and back; it holds no simulation logic. Every
operator action becomes a command submitted through the controller; every snapshot is spread to
the task model, the visible robot tab, the timelines and the map.
"""

from __future__ import annotations

import contextlib
import logging
from collections.abc import Callable
from datetime import datetime
from pathlib import Path
from typing import Any

from PySide6.QtCore import QEventLoop, QObject, QRect, QSettings, Qt, QTimer, Signal
from PySide6.QtGui import QAction, QCloseEvent, QGuiApplication, QKeySequence, QShortcut
from PySide6.QtWidgets import (
    QHBoxLayout,
    QLabel,
    QMainWindow,
    QSplitter,
    QTabWidget,
    QVBoxLayout,
    QWidget,
)

from console import gui_thread_gc, robot_tabs
from console.alerts import AlertsPanel, waiting_alerts
from console.banners import EMERGENCY_BANNER_STYLE, EMERGENCY_STOP_TEXT, ERROR_BANNER_STYLE, make_banner
from console.destinations import DestinationCheck
from console.engine_factory import engine_factory_for
from console.event_feed import Alert, EventFeed, out_of_service_robots
from console.fleet_toolbar import FleetToolbar
from console.map_panel import MapPanel
from console.notifications import NoticeKind, NotificationLog
from console.pending_commands import PendingCommands
from console.pin_dialog import PIN_ACTION_TEXT, PinDialog
from console.robot_tab import RobotTab
from console.roles_dialog import RolesDialog
from console.schedule_dialog import ScheduleDialog
from console.sim_worker import SimController
from console.status_labels import StatusLabels
from console.task_actions import attach_task_menu
from console.task_form import TaskForm
from console.task_table_model import TaskTableModel
from console.tasks_view import TasksView
from console.wall_clock import WallClock
from console.window_layout import (
    console_settings,
    fit_geometry,
    fit_map_height,
    has_saved_position,
    make_splitter,
    restore_splitters,
    save_layout,
)
from fsm.custody import PinResult
from fsm.roles import Role, Roles
from fsm.task import Task
from sim.contract.commands import (
    AcknowledgeAlert,
    AssignTask,
    ChangeRoles,
    Command,
    EmergencyStop,
    EnterPin,
    ReleaseEmergencyStop,
)
from sim.contract.engine_api import EngineAPI
from sim.contract.snapshot import Snapshot
from sim.world.world_info import WorldInfo

log = logging.getLogger(__name__)

STARTUP_TIMEOUT_MS = 60_000
SHUTDOWN_TIMEOUT_MS = 2000
EMERGENCY_STOP_SHORTCUT = "Ctrl+Shift+E"
"""Engages the emergency stop (three keys at once: not hit by accident; release is the button)."""


class MainWindow(QMainWindow):
    """The operator console."""

    ready = Signal()
    """The world and the first snapshot arrived: every widget is built and shows the fleet."""
    failed = Signal(str)
    """The simulation could not start or stopped with an error."""

    def __init__(self, engine_factory: Callable[[], EngineAPI], *, title: str = "hospital-fleet console",
                 worker_options: dict[str, Any] | None = None, roles: Roles | None = None,
                 user: str | None = None) -> None:
        super().__init__()
        self.roles = roles if roles is not None else Roles()
        """The roles as last loaded or saved (the engine's task manager decides; this is for the dialog)."""
        self.user = user or _os_user()
        self.roles_dialog: RolesDialog | None = None
        self.release_reason: Callable[[], str | None] = self._ask_release_reason
        """Asks why the emergency stop may be released; None: the operator changed their mind."""
        self.setObjectName("mainWindow")
        self.setWindowTitle(title)
        self.world: WorldInfo | None = None
        self.failure: str | None = None
        self.latest_snapshot: Snapshot | None = None
        self.robot_tabs: dict[str, RobotTab] = {}
        self._pending = PendingCommands()
        self._out_of_service: frozenset[str] = frozenset()
        self._closed = False
        self._gc_held = False  # holds gui_thread_gc while its worker runs

        self.model = TaskTableModel(parent=self)
        self.toolbar = FleetToolbar(self)
        self.addToolBar(self.toolbar)

        self.feed = EventFeed()
        self.destinations = DestinationCheck()
        self._clock = WallClock()
        self.form = TaskForm(self)
        self.form.setMaximumWidth(330)
        self.form.set_destination_check(self._destination_warning)
        self.tasks_view = TasksView(self.model, self)
        self.schedule_dialog = ScheduleDialog(self)
        self.schedules_action = QAction("Recurring runs…", self)
        self.schedules_action.setObjectName("schedulesAction")
        actions = self.toolbar.actions()  # beside the alerts button, not out by the emergency stop
        alerts_at = next(i for i, a in enumerate(actions)
                         if self.toolbar.widgetForAction(a) is self.toolbar.alerts_button)
        self.toolbar.insertAction(actions[alerts_at + 1], self.schedules_action)
        self.schedules_action.setToolTip("List, add, pause and delete recurring runs (schedules)")
        main_tab = QWidget(self)
        main_tab.setObjectName("mainTab")
        main_layout = QHBoxLayout(main_tab)
        main_layout.setContentsMargins(4, 4, 4, 4)
        main_layout.addWidget(self.form)
        main_layout.addWidget(self.tasks_view, 1)

        self.tabs = QTabWidget(self)
        self.tabs.setObjectName("robotTabs")
        self.tabs.setDocumentMode(True)
        # an unselected tab sits 2 px lower in most styles, which cut off an underscore ("tiago 1")
        self.tabs.tabBar().setStyleSheet("QTabBar::tab { padding: 3px 12px 6px 12px; }")
        self.tabs.addTab(main_tab, "Main")
        self.map_panel = MapPanel(self)
        self.map = self.map_panel.view
        self.banner = make_banner("errorBanner", ERROR_BANNER_STYLE, self)
        self.emergency_banner = make_banner("emergencyBanner", EMERGENCY_BANNER_STYLE, self)
        self.loading = QLabel("Starting the simulation…", self)
        self.loading.setObjectName("loadingLabel")

        self.notifications = NotificationLog(self)
        self.alerts = AlertsPanel(self.wall_time_of, self)
        self.side_tabs = QTabWidget(self)
        self.side_tabs.setObjectName("sideTabs")
        self.side_tabs.setDocumentMode(True)
        self.side_tabs.addTab(self.alerts, "Alerts")
        self.side_tabs.addTab(self.notifications, "Notifications")
        self.side_tabs.setCurrentWidget(self.notifications)
        self.map_splitter = make_splitter("mapSplitter", Qt.Orientation.Vertical, self.map_panel, self.side_tabs,
                                          (3, 1), self)
        self.splitter = make_splitter("mainSplitter", Qt.Orientation.Horizontal, self.tabs, self.map_splitter,
                                      (3, 2), self)
        central = QWidget(self)
        layout = QVBoxLayout(central)
        layout.setContentsMargins(4, 4, 4, 4)
        layout.addWidget(self.emergency_banner)
        layout.addWidget(self.banner)
        layout.addWidget(self.loading)
        layout.addWidget(self.splitter, 1)
        self.setCentralWidget(central)

        status = self.statusBar()
        status.setObjectName("statusBar")
        self.status_labels = StatusLabels(status, self)
        self.sim_time_label = self.status_labels.sim_time
        self._status_timer = QTimer(self)
        self._status_timer.setInterval(500)
        self._status_timer.timeout.connect(self._refresh_status)

        self.controller = SimController(engine_factory, self, **(worker_options or {}))
        worker = self.controller  # its signals are the worker's, re-emitted in this thread
        worker.world_ready.connect(self._on_world_ready)
        worker.tasks_loaded.connect(self._on_tasks_loaded)
        worker.snapshot_ready.connect(self._on_snapshot)
        worker.command_applied.connect(self._on_command_applied)
        worker.command_failed.connect(self._on_command_failed)
        worker.failed.connect(self._on_failed)

        self.form.task_requested.connect(lambda cmd: self.submit(cmd, self.form))
        self.schedule_dialog.command_requested.connect(self._sender_for(self.schedule_dialog))
        self.schedules_action.triggered.connect(self.show_schedules)
        self.pin_dialog = PinDialog(self)
        self.pin_dialog.pin_entered.connect(lambda cmd: self.submit(cmd, self.pin_dialog))
        self.pin_action = QAction(PIN_ACTION_TEXT.replace("&", ""), self)
        self.pin_action.setObjectName("pinAction")
        self.toolbar.insertAction(self.toolbar.spacer_action, self.pin_action)  # well away from the stop
        self.pin_action.setToolTip("A robot's touch screen: the recipient of a secure task enters its PIN")
        self.pin_action.triggered.connect(lambda: self.open_pin_dialog())
        self.toolbar.paused_changed.connect(self.controller.set_paused)
        self.toolbar.speed_changed.connect(self.controller.set_speed)
        self.toolbar.emergency_stop_changed.connect(self._on_estop_toggled)
        self.toolbar.alerts_button.clicked.connect(lambda: self.side_tabs.setCurrentWidget(self.alerts))
        self.toolbar.roles_button.clicked.connect(self.open_roles_dialog)
        self._show_role()
        self.alerts.count_changed.connect(self._on_alert_count)
        self.alerts.acknowledge_requested.connect(self._acknowledge)
        self.map.station_clicked.connect(self._on_station_clicked)
        self.map_panel.lidar_robots_changed.connect(self.controller.set_lidar_robots)
        self.tabs.currentChanged.connect(self._on_tab_changed)
        self.task_menu = attach_task_menu(self.tasks_view.table, self._robot_names,
                                          self._sender_for(self.tasks_view), self.model.task)
        self.estop_shortcut = QShortcut(QKeySequence(EMERGENCY_STOP_SHORTCUT), self)
        self.estop_shortcut.setContext(Qt.ShortcutContext.ApplicationShortcut)
        self.estop_shortcut.activated.connect(self.engage_emergency_stop)
        self.toolbar.emergency_stop.setToolTip(f"Halt every robot at the next step ({EMERGENCY_STOP_SHORTCUT})")
        self._on_alert_count(0)

    # --- life cycle ----------------------------------------------------------------------------------
    def start(self) -> None:
        """Start the worker thread (the engine is built there) and the status timer."""
        self.controller.set_speed(self.toolbar.speed())
        if not self._gc_held:  # before the worker exists: it must never run a collection
            gui_thread_gc.hold()
            self._gc_held = True
        self.controller.start()
        self._status_timer.start()

    def wait_until_ready(self, timeout_ms: int = STARTUP_TIMEOUT_MS) -> bool:
        """Process events until the world is shown or the start failed; True when ready."""
        if self.latest_snapshot is not None or self.failure is not None:
            return self.latest_snapshot is not None
        loop = QEventLoop()
        self.ready.connect(loop.quit)
        self.failed.connect(loop.quit)
        QTimer.singleShot(timeout_ms, loop.quit)
        loop.exec()
        self.ready.disconnect(loop.quit)
        self.failed.disconnect(loop.quit)
        return self.latest_snapshot is not None

    def shutdown(self) -> bool:
        """Stop the map timer and the worker (closing the engine); True when the thread ended in time."""
        if self._closed:
            return not self.controller.is_running()
        self._closed = True
        self.map.stop()
        self._status_timer.stop()
        stopped = self.controller.stop(SHUTDOWN_TIMEOUT_MS)
        if stopped and self._gc_held:  # (a worker still running keeps collection on this thread)
            gui_thread_gc.release()
            self._gc_held = False
        return stopped

    def closeEvent(self, event: QCloseEvent) -> None:
        self.save_layout()
        self.shutdown()
        super().closeEvent(event)

    # --- size and layout -----------------------------------------------------------------------------
    def _splitters(self) -> list[QSplitter]:
        return [self.splitter, self.map_splitter] + [s for tab in self.robot_tabs.values() for s in tab.splitters()]

    def fit_to_screen(self, settings: QSettings | None = None, available: QRect | None = None) -> None:
        """Restore the last geometry if it fits the screen (or `available`), else fill the
        available area up to PREFERRED_SIZE_PX; splitter positions come back too."""
        settings = settings or console_settings()
        if available is None:
            screen = self.screen() or QGuiApplication.primaryScreen()
            available = screen.availableGeometry() if screen is not None else None
        fit_geometry(self, settings, available)
        self.splitter.setSizes([int(self.width() * 0.62), int(self.width() * 0.38)])
        self.map_splitter.setSizes([int(self.height() * 0.7), int(self.height() * 0.3)])
        restore_splitters(settings, self._splitters())

    def fit_map_height(self) -> None:
        """Give the map as much height as its shape needs at the panel's width (no empty axis
        area above and below), and the rest to the alerts and notifications."""
        fit_map_height(self.map_splitter, self.map_panel)

    def save_layout(self, settings: QSettings | None = None) -> None:
        """Remember the geometry and every splitter's position for the next start."""
        save_layout(self, settings or console_settings(), self._splitters())

    # --- commands ------------------------------------------------------------------------------------
    def submit(self, command: Command, origin: QObject | None = None) -> None:
        """Send an operator command to the engine; its outcome goes back to `origin`."""
        self._pending.add(command, origin)
        self.controller.submit(command)

    def show_schedules(self) -> None:
        """Open (or raise) the recurring-runs dialog."""
        self.schedule_dialog.show()
        self.schedule_dialog.raise_()
        self.schedule_dialog.activateWindow()

    def open_pin_dialog(self, robot: str | None = None) -> PinDialog:
        """Show the recipient's PIN dialog (with `robot` chosen, when it awaits a recipient)."""
        if self.latest_snapshot is not None:
            self.pin_dialog.set_robots(self.latest_snapshot.robots)
        if robot is not None:
            self.pin_dialog.choose_robot(robot)
        self.pin_dialog.show()
        self.pin_dialog.activateWindow()  # a dialog already open behind the window comes to the front
        self.pin_dialog.pin_edit.setFocus()
        return self.pin_dialog

    def robot_tab(self, name: str) -> RobotTab:
        return self.robot_tabs[name]

    def engage_emergency_stop(self) -> None:
        """Engage the stop (the shortcut's action; a no-op when already engaged)."""
        if not self.toolbar.emergency_stop.isChecked():
            self.toolbar.emergency_stop.setChecked(True)

    def wall_time_of(self, sim_time_s: float) -> datetime:
        """The time of day when the simulation was at `sim_time_s` of this run: interpolated
        between the arrivals of the two snapshots around it (an event happens between the
        snapshot before and the one that brings it)."""
        return self._clock.wall_time_of(sim_time_s, self.toolbar.speed())

    def _sender_for(self, origin: QObject) -> Callable[[Command], None]:
        """Submit commands whose outcome goes back to `origin`."""
        def send(command: Command) -> None:
            self.submit(command, origin)
        return send

    def _robot_names(self) -> list[str]:
        return list(self.robot_tabs)

    # --- worker signals ------------------------------------------------------------------------------
    def _on_world_ready(self, world: WorldInfo) -> None:
        self.world = world
        robots = list(world.robot_names)
        self.model.set_station_names({s.id: s.name for s in world.stations.values()})
        self.form.set_choices(robots, world.stations.values(), world.task_types)
        self.schedule_dialog.set_choices(robots, world.stations.values(), world.task_types)
        self.form.set_secure_types(world.secure_task_types)
        self.tasks_view.set_robots(robots)
        graph = world.state_graph
        for name in robots:
            tab = RobotTab(name, self.model, graph, self)
            send = self._sender_for(tab)
            tab.command_requested.connect(send)
            tab.pin_requested.connect(self.open_pin_dialog)
            for view in tab.task_views():
                attach_task_menu(view, self._robot_names, send, self.model.task)
            self.robot_tabs[name] = tab
            self.tabs.addTab(tab, name.replace("&", "&&"))  # a name is not a mnemonic
        self.map.set_world(world)
        self.destinations.set_world(world)
        settings = console_settings()
        if not has_saved_position(settings, self.map_splitter):
            self.fit_map_height()
        restore_splitters(settings, self._splitters())
        self.map_panel.set_robots(robots)
        name = getattr(world, "name", "") or ""
        if name:
            self.setWindowTitle(f"hospital-fleet console — {name}")
        self.loading.hide()

    def _on_tasks_loaded(self, tasks: list[Task]) -> None:
        self.model.set_tasks(tasks, earlier_run=True)
        robot_tabs.track_tasks(self.robot_tabs, tasks)
        if tasks:
            n = len(tasks)
            self.notifications.add(NoticeKind.INFO, f"Restored {n} task{'s' if n != 1 else ''} from the database; "
                                           "times marked ↶ are from an earlier run (the sim clock restarts at 0:00)",
                                   0.0, datetime.now())

    def _on_snapshot(self, snap: Snapshot) -> None:
        first = self.latest_snapshot is None
        self.latest_snapshot = snap
        self._clock.record(snap.sim_time_s, self.toolbar.is_paused())
        schedules = snap.extra.get("schedules", ())
        self.model.set_schedules(schedules)  # before the tasks, so a new run's Reason names its schedule
        for tab in self.robot_tabs.values():
            tab.finished_model.set_schedules(schedules)
        self.schedule_dialog.set_schedules(schedules)
        self.model.upsert(snap.task_updates)
        self.model.set_etas(snap.etas_s())
        if snap.task_updates:
            robot_tabs.track_tasks(self.robot_tabs, snap.task_updates)
        batch = self.feed.read(snap.events, self.model.task, snap.sim_time_s)
        for notice in batch.notices:
            self.notifications.add(notice.kind, notice.text, notice.time_s, self.wall_time_of(notice.time_s))
            if notice.kind in (NoticeKind.FAILED, NoticeKind.ESTOP):
                self.statusBar().showMessage(notice.text, 8000)
        if batch.reasons:
            self.model.set_reasons(batch.reasons)
        robot_tabs.add_state_changes(self.robot_tabs, batch.states)
        self.alerts.add(batch.alerts + waiting_alerts(snap.robots, snap.sim_time_s))
        out = out_of_service_robots(snap)
        if out != self._out_of_service:
            self._out_of_service = out
            robot_tabs.set_out_of_service(self.robot_tabs, out)
            self.form.set_unavailable_robots(out)
        robot_tabs.show_robots(self.robot_tabs, snap.robots, snap.sim_time_s, self.tabs.currentWidget())
        self.pin_dialog.set_robots(snap.robots)
        self.map.set_snapshot(snap)
        # the engine's state, unless the operator's request is on its way
        if not self._pending.emergency_stop_in_flight():
            self._show_emergency_stop(bool(snap.emergency_stop))
            if snap.emergency_stop != self.toolbar.emergency_stop.isChecked():
                self.toolbar.set_emergency_stop_shown(snap.emergency_stop)
        self.status_labels.show_sim_time(snap.sim_time_s)
        if first:
            self._on_tab_changed(self.tabs.currentIndex())
            self.ready.emit()

    def _on_command_applied(self, command: Command, result: object) -> None:
        origin, key = self._pending.settle(command)
        if isinstance(command, AssignTask) and isinstance(result, Task):
            self.model.upsert([result])
            if origin is self.form:
                self.form.show_accepted(result)
        if isinstance(command, AcknowledgeAlert) and key is not None:
            self.alerts.mark_acknowledged(key, str(result))
        if origin is self.schedule_dialog:
            self.schedule_dialog.show_applied(command, result)
        if isinstance(command, ChangeRoles) and isinstance(result, Roles):
            self.set_roles(result)
            self.notifications.add(NoticeKind.INFO, f"Roles saved: {result.summary()}", self._now_s(), datetime.now())
            if isinstance(origin, RolesDialog):
                origin.show_saved()
        if isinstance(command, EnterPin) and isinstance(result, PinResult) and origin is self.pin_dialog:
            self.pin_dialog.show_result(result)

    def _on_command_failed(self, command: Command, message: str) -> None:
        origin, key = self._pending.settle(command)
        if isinstance(command, AcknowledgeAlert):
            self.alerts.mark_failed(key)
        if origin is self.form:
            self.form.show_rejection(message)
        elif origin is self.pin_dialog:
            self.pin_dialog.show_error(message)
        elif isinstance(origin, RobotTab):
            origin.show_command_error(message)
        elif origin is self.schedule_dialog:
            self.schedule_dialog.show_rejection(command, message)
        elif isinstance(origin, RolesDialog):
            origin.show_error(message)
        self.statusBar().showMessage(f"Refused: {message}", 8000)
        self.notifications.add(NoticeKind.ERROR, f"Refused: {message}", self._now_s(), datetime.now())

    def _on_failed(self, message: str) -> None:
        self.failure = message
        self.loading.hide()
        self.banner.setText(message)
        self.banner.show()
        self.notifications.add(NoticeKind.ERROR, message, self._now_s(), datetime.now())
        self.statusBar().showMessage(message)
        self.failed.emit(message)

    # --- widget signals ------------------------------------------------------------------------------
    def _on_estop_toggled(self, engaged: bool) -> None:
        command: Command = EmergencyStop()
        if not engaged:
            # An operator is not asked why: the task manager refuses (and audits) the request at once.
            reason = "" if self.roles.role_of(self.user) is Role.OPERATOR else self.release_reason()
            if reason is None or (not reason.strip() and self.roles.role_of(self.user) is Role.SUPERVISOR):
                self.toolbar.set_emergency_stop_shown(True)  # changed their mind: still stopped
                return
            command = ReleaseEmergencyStop(reason.strip())
        self._pending.add_emergency_stop_request()
        self.submit(command, self.toolbar)
        self._show_emergency_stop(engaged)

    def _ask_release_reason(self) -> str | None:
        from PySide6.QtWidgets import QInputDialog

        text, ok = QInputDialog.getText(self, "Release the emergency stop",
                                        "Why is it safe to go on? (logged and audited; supervisors only)\n"
                                        "Every robot stays paused until you resume it.")
        return text if ok else None

    def set_roles(self, roles: Roles) -> None:
        """The roles as the engine now holds them (shown as "<user> · <role>" on the toolbar)."""
        self.roles = roles
        self._show_role()

    def _show_role(self) -> None:
        role = self.roles.role_of(self.user)
        self.toolbar.roles_button.setText(f"{self.user} · {role.value}")

    def open_roles_dialog(self) -> RolesDialog:
        """Show the roles dialog (non-modal); Save sends ChangeRoles, whose answer comes back to it."""
        if self.roles_dialog is not None:
            self.roles_dialog.close()
        dialog = RolesDialog(self.roles, self.user, self)
        dialog.change_requested.connect(lambda cmd: self.submit(cmd, dialog))
        self.roles_dialog = dialog
        dialog.show()
        return dialog

    def _show_emergency_stop(self, engaged: bool) -> None:
        """The red banner stays while the fleet is stopped; the table and the form say so too."""
        if engaged == self.emergency_banner.isVisibleTo(self):
            return
        self.emergency_banner.setText(EMERGENCY_STOP_TEXT)
        self.emergency_banner.setVisible(engaged)
        self.model.set_fleet_stopped(engaged)
        self.form.set_fleet_stopped(engaged)

    def _on_alert_count(self, count: int) -> None:
        self.toolbar.set_alert_count(count)
        self.side_tabs.setTabText(self.side_tabs.indexOf(self.alerts), f"Alerts ({count})" if count else "Alerts")

    def _acknowledge(self, alert: Alert) -> None:
        command = AcknowledgeAlert(alert.reason, alert.robot, alert.task_id)
        self._pending.add_acknowledgement(command, alert.key)
        self.submit(command, self.alerts)

    def _destination_warning(self, command: AssignTask) -> str | None:
        snap = self.latest_snapshot
        return None if snap is None else self.destinations.warning(command.robot, command.station, snap.robots)

    def _now_s(self) -> float:
        return self.latest_snapshot.sim_time_s if self.latest_snapshot is not None else 0.0

    def _on_station_clicked(self, station_id: str) -> None:
        if self.form.set_station(station_id):
            self.statusBar().showMessage(f"Station {station_id} chosen for the next task", 3000)

    def _on_tab_changed(self, _index: int) -> None:
        tab = self.tabs.currentWidget()
        if isinstance(tab, RobotTab) and self.latest_snapshot is not None:
            with contextlib.suppress(KeyError):
                tab.update_robot(self.latest_snapshot.robot(tab.name), self.latest_snapshot.sim_time_s)

    def _refresh_status(self) -> None:
        snap = self.latest_snapshot
        rtf = snap.real_time_factor if snap is not None and not self.toolbar.is_paused() else 0.0
        self.status_labels.show_rates(rtf, self.map.frame_rate())


def _os_user() -> str:
    import getpass

    try:
        return getpass.getuser()
    except Exception:  # no USER/LOGNAME and no passwd entry (as fsm.task_manager)
        return "unknown"


def create_main_window(scenario_path: str | Path | None = None, db_path: str | Path | None = None, *,
                       engine_factory: Callable[[], EngineAPI] | None = None,
                       worker_options: dict[str, Any] | None = None, roles: Roles | None = None) -> MainWindow:
    """Build, show and start the console on a scenario (None: the bundled hospital) and a task
    database (None: whatever the engine does without one), with `roles` (None: everyone is a
    supervisor). Returns once the world is shown (or the start failed: see `window.failure`);
    the caller owns closing it."""
    factory = engine_factory or engine_factory_for(scenario_path, db_path, roles)
    window = MainWindow(factory, worker_options=worker_options, roles=roles)
    window.fit_to_screen()
    window.show()
    window.start()
    window.wait_until_ready()
    return window
