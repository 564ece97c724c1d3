"""The console's main window: toolbar, tabs (main tab + one per robot), live map, notifications.

The window wires widgets to the `SimController` and back; it holds no simulation logic. Every
operator action becomes a command submitted through the controller; every snapshot is spread to
the task model, the visible robot tab, the timelines and the map.
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from importlib import resources
from pathlib import Path
from typing import Any

from PySide6.QtCore import QEventLoop, Qt, QTimer, Signal
from PySide6.QtWidgets import QDockWidget, QHBoxLayout, QLabel, QMainWindow, QSplitter, QTabWidget, QVBoxLayout, QWidget

from console import world_info
from console.fleet_toolbar import FleetToolbar
from console.map_view import MapPanel
from console.notifications import NotificationLog, task_change_message
from console.robot_tab import RobotTab
from console.sim_worker import SimController
from console.task_form import TaskForm
from console.task_table_model import TaskTableModel, format_time_s
from console.tasks_view import TasksView
from sim.contract.events import StateEvent
from sim.contract.commands import AssignTask, EmergencyStop, ReleaseEmergencyStop

log = logging.getLogger(__name__)

STARTUP_TIMEOUT_MS = 60_000
SHUTDOWN_TIMEOUT_MS = 2000


def default_scenario_path() -> Path:
    """The bundled hospital with the paper's three robots."""
    return Path(str(resources.files("resources") / "scenarios" / "hospital.yaml"))


def engine_factory_for(scenario_path: str | Path | None, db_path: str | Path | None) -> Callable[[], Any]:
    """A callable that builds the real engine (called inside the worker thread)."""
    path = Path(scenario_path) if scenario_path else default_scenario_path()

    def build() -> Any:
        from sim.engine.engine import Engine  # pybullet is loaded, and its client made, in the worker thread

        return Engine.from_file(path, db_path=None if db_path is None else Path(db_path))

    return build


class MainWindow(QMainWindow):
    """The operator console."""

    ready = Signal()
    """The world and the first snapshot arrived: every widget is built and shows the fleet."""
    failed = Signal(str)
    """The simulation could not start or stopped with an error."""

    def __init__(self, engine_factory: Callable[[], Any], *, title: str = "hospital-fleet console",
                 worker_options: dict | None = None) -> None:
        super().__init__()
        self.setObjectName("mainWindow")
        self.setWindowTitle(title)
        self.world: Any = None
        self.failure: str | None = None
        self.latest_snapshot: Any = None
        self.robot_tabs: dict[str, RobotTab] = {}
        self._origins: dict[int, tuple[Any, Any]] = {}  # id(command) -> (command, widget that sent it)
        self._estop_requests = 0
        self._closed = False

        self.model = TaskTableModel(parent=self)
        self.toolbar = FleetToolbar(self)
        self.addToolBar(self.toolbar)

        self.form = TaskForm(self)
        self.form.setMaximumWidth(330)
        self.tasks_view = TasksView(self.model, self)
        main_tab = QWidget(self)
        main_tab.setObjectName("mainTab")
        main_layout = QHBoxLayout(main_tab)
        main_layout.addWidget(self.form)
        main_layout.addWidget(self.tasks_view, 1)

        self.tabs = QTabWidget(self)
        self.tabs.setObjectName("robotTabs")
        self.tabs.addTab(main_tab, "Main")
        self.map_panel = MapPanel(self)
        self.map = self.map_panel.view
        self.banner = QLabel(self)
        self.banner.setObjectName("errorBanner")
        self.banner.setStyleSheet("QLabel { background: #ffebee; color: #b71c1c; padding: 6px; font-weight: bold; }")
        self.banner.setWordWrap(True)
        self.banner.hide()
        self.loading = QLabel("Starting the simulation…", self)
        self.loading.setObjectName("loadingLabel")

        splitter = QSplitter(Qt.Orientation.Horizontal, self)
        splitter.setObjectName("mainSplitter")
        splitter.addWidget(self.tabs)
        splitter.addWidget(self.map_panel)
        splitter.setStretchFactor(0, 3)
        splitter.setStretchFactor(1, 2)
        splitter.setChildrenCollapsible(False)
        splitter.setSizes([1060, 540])
        self.splitter = splitter
        central = QWidget(self)
        layout = QVBoxLayout(central)
        layout.setContentsMargins(4, 4, 4, 4)
        layout.addWidget(self.banner)
        layout.addWidget(self.loading)
        layout.addWidget(splitter, 1)
        self.setCentralWidget(central)

        self.notifications = NotificationLog(self)
        dock = QDockWidget("Notifications", self)
        dock.setObjectName("notificationDock")
        dock.setWidget(self.notifications)
        dock.setFeatures(QDockWidget.DockWidgetFeature.DockWidgetMovable | QDockWidget.DockWidgetFeature.DockWidgetFloatable)
        self.addDockWidget(Qt.DockWidgetArea.BottomDockWidgetArea, dock)
        self.notification_dock = dock
        self.resizeDocks([dock], [110], Qt.Orientation.Vertical)

        status = self.statusBar()
        status.setObjectName("statusBar")
        self.sim_time_label = QLabel("sim 0:00.0", self)
        self.sim_time_label.setObjectName("simTimeLabel")
        self.rtf_label = QLabel("×0.0", self)
        self.rtf_label.setObjectName("realTimeFactorLabel")
        self.fps_label = QLabel("map 0 fps", self)
        self.fps_label.setObjectName("mapFpsLabel")
        for label in (self.sim_time_label, self.rtf_label, self.fps_label):
            label.setMinimumWidth(110)
            status.addPermanentWidget(label)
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
        self.toolbar.paused_changed.connect(self.controller.set_paused)
        self.toolbar.speed_changed.connect(self.controller.set_speed)
        self.toolbar.emergency_stop_changed.connect(self._on_estop_toggled)
        self.map.station_clicked.connect(self._on_station_clicked)
        self.map_panel.lidar_robots_changed.connect(self.controller.set_lidar_robots)
        self.tabs.currentChanged.connect(self._on_tab_changed)

    # --- life cycle ----------------------------------------------------------------------------------
    def start(self) -> None:
        """Start the worker thread (the engine is built there) and the status timer."""
        self.controller.set_speed(self.toolbar.speed())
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
        return self.controller.stop(SHUTDOWN_TIMEOUT_MS)

    def closeEvent(self, event) -> None:  # noqa: N802 (Qt override)
        self.shutdown()
        super().closeEvent(event)

    # --- commands ------------------------------------------------------------------------------------
    def submit(self, command: Any, origin: Any = None) -> None:
        """Send an operator command to the engine; its outcome goes back to `origin`."""
        self._origins[id(command)] = (command, origin)
        self.controller.submit(command)

    def robot_tab(self, name: str) -> RobotTab:
        return self.robot_tabs[name]

    # --- worker signals ------------------------------------------------------------------------------
    def _on_world_ready(self, world: Any) -> None:
        self.world = world
        robots = world_info.robot_names(world)
        stations = world_info.stations(world)
        self.model.set_station_names({s.id: s.name for s in stations})
        self.form.set_choices(robots, stations, world_info.task_types(world))
        self.tasks_view.set_robots(robots)
        graph = world_info.state_graph(world)
        for name in robots:
            tab = RobotTab(name, self.model, graph, self)
            tab.command_requested.connect(lambda cmd, t=tab: self.submit(cmd, t))
            self.robot_tabs[name] = tab
            self.tabs.addTab(tab, name)
        self.map.set_world(world.grid, world_info.rooms(world), stations)
        self.map_panel.set_robots(robots)
        name = getattr(world, "name", "") or ""
        if name:
            self.setWindowTitle(f"hospital-fleet console — {name}")
        self.loading.hide()

    def _on_tasks_loaded(self, tasks: list) -> None:
        self.model.set_tasks(tasks)
        for tab in self.robot_tabs.values():
            tab.track_tasks(tasks)
        if tasks:
            self.notifications.add("info", f"Restored {len(tasks)} tasks from the database")

    def _on_snapshot(self, snap: Any) -> None:
        first = self.latest_snapshot is None
        self.latest_snapshot = snap
        for task, previous in self.model.upsert(snap.task_updates):
            message = task_change_message(task, previous)
            if message is not None:
                kind, text = message
                self.notifications.add(kind, text, snap.sim_time_s)
                self.statusBar().showMessage(text, 8000)
        if snap.task_updates:
            for tab in self.robot_tabs.values():
                tab.track_tasks(snap.task_updates)
        for event in snap.events:
            if isinstance(event, StateEvent):
                tab = self.robot_tabs.get(event.robot)
                if tab is not None:
                    tab.add_state_event(event.t_s, event.dest)
        current = self.tabs.currentWidget()
        for robot in snap.robots:
            tab = self.robot_tabs.get(robot.name)
            if tab is None:
                continue
            if tab is current:
                tab.update_robot(robot, snap.sim_time_s)
            else:
                tab.timeline.set_now(snap.sim_time_s)
        self.map.set_snapshot(snap)
        if self._estop_requests == 0 and snap.emergency_stop != self.toolbar.emergency_stop.isChecked():
            self.toolbar.set_emergency_stop_shown(snap.emergency_stop)
        self.sim_time_label.setText(f"sim {format_time_s(snap.sim_time_s)}")
        if first:
            self._on_tab_changed(self.tabs.currentIndex())
            self.ready.emit()

    def _on_command_applied(self, command: Any, result: Any) -> None:
        _, origin = self._origins.pop(id(command), (None, None))
        if isinstance(command, (EmergencyStop, ReleaseEmergencyStop)):
            self._estop_requests = max(0, self._estop_requests - 1)
        if isinstance(command, AssignTask) and result is not None:
            self.model.upsert([result])
            if origin is self.form:
                self.form.show_accepted(result)

    def _on_command_failed(self, command: Any, message: str) -> None:
        _, origin = self._origins.pop(id(command), (None, None))
        if isinstance(command, (EmergencyStop, ReleaseEmergencyStop)):
            self._estop_requests = max(0, self._estop_requests - 1)
        if origin is self.form:
            self.form.show_rejection(message)
        elif isinstance(origin, RobotTab):
            origin.show_command_error(message)
        self.statusBar().showMessage(f"Refused: {message}", 8000)
        self.notifications.add("error", f"Refused: {message}")

    def _on_failed(self, message: str) -> None:
        self.failure = message
        self.loading.hide()
        self.banner.setText(message)
        self.banner.show()
        self.notifications.add("error", message)
        self.statusBar().showMessage(message)
        self.failed.emit(message)

    # --- widget signals ------------------------------------------------------------------------------
    def _on_estop_toggled(self, engaged: bool) -> None:
        self._estop_requests += 1
        self.submit(EmergencyStop() if engaged else ReleaseEmergencyStop(), self.toolbar)
        self.statusBar().showMessage("EMERGENCY STOP engaged" if engaged else "Emergency stop released", 5000)

    def _on_station_clicked(self, station_id: str) -> None:
        if self.form.set_station(station_id):
            self.statusBar().showMessage(f"Station {station_id} chosen for the next task", 3000)

    def _on_tab_changed(self, _index: int) -> None:
        tab = self.tabs.currentWidget()
        if isinstance(tab, RobotTab) and self.latest_snapshot is not None:
            try:
                tab.update_robot(self.latest_snapshot.robot(tab.name), self.latest_snapshot.sim_time_s)
            except KeyError:
                pass

    def _refresh_status(self) -> None:
        snap = self.latest_snapshot
        rtf = snap.real_time_factor if snap is not None and not self.toolbar.is_paused() else 0.0
        self.rtf_label.setText(f"×{rtf:.1f} real time")
        self.fps_label.setText(f"map {self.map.frame_rate():.0f} fps")


def create_main_window(scenario_path: str | Path | None = None, db_path: str | Path | None = None, *,
                       engine_factory: Callable[[], Any] | None = None,
                       worker_options: dict | None = None) -> MainWindow:
    """Build, show and start the console on a scenario (None: the bundled hospital) and a task
    database (None: whatever the engine does without one). Returns once the world is shown (or
    the start failed: see `window.failure`); the caller owns closing it."""
    factory = engine_factory or engine_factory_for(scenario_path, db_path)
    window = MainWindow(factory, worker_options=worker_options)
    window.resize(1600, 1000)
    window.show()
    window.start()
    window.wait_until_ready()
    return window
