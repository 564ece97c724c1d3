"""One robot's panel (paper Fig. 2): its ongoing task, queue, finished tasks, state and controls.

Shows the current state and how long it has lasted, whom the robot gives way to (in YIELD/PASS,
with that robot's priority), the live state-machine diagram, and the timeline of states. The
controls (pause/resume, cancel the ongoing task, cancel or re-prioritise a queued one) emit
`command_requested`; the tab itself never touches the engine.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import Any, TypeVar

from PySide6.QtCore import QModelIndex, Qt, Signal
from PySide6.QtWidgets import (
    QAbstractItemView,
    QComboBox,
    QGridLayout,
    QGroupBox,
    QHBoxLayout,
    QHeaderView,
    QLabel,
    QPushButton,
    QSplitter,
    QTableWidget,
    QTableWidgetItem,
    QVBoxLayout,
    QWidget,
)

from console.state_colors import state_color, state_text_color
from console.state_diagram import StateDiagram
from console.state_timeline import StateTimeline
from console.task_table_model import (
    TaskFilterProxy,
    TaskTableModel,
    format_eta_s,
    format_time_s,
    format_wait_s,
)
from console.tasks_view import make_task_table
from fsm.constants import PRIORITY_MAX, PRIORITY_MIN
from fsm.robot_states import RobotState
from fsm.task import Task, TaskStatus
from sim.contract.commands import CancelTask, PauseRobot, Reprioritise, ResumeRobot, SetOutOfService
from sim.contract.snapshot import RobotSnapshot
from sim.traffic.explain import who

QUEUE_COLUMNS = ("#", "ID", "Station", "Type", "Priority", "Wait (s)", "Assigned", "ETA")
_FINAL = tuple(s for s in TaskStatus if s.is_final)
_W = TypeVar("_W", bound=QWidget)


def _format_duration(seconds: float) -> str:
    seconds = max(0.0, seconds)
    if seconds < 60:
        return f"{seconds:.1f} s"
    m, s = divmod(int(seconds), 60)
    return f"{m} min {s:02d} s"


def _custody_words(robot: RobotSnapshot) -> bool:
    """Whether the robot's waiting reason is its secure task's (shown in the custody line)."""
    return bool(robot.waiting_reason) and (robot.awaiting_recipient or "drawer locked" in (robot.waiting_reason or ""))


def why_line(robot: RobotSnapshot) -> str:
    """The traffic layer's reason the robot waits, for the tab's "Why" line: "" where it has none,
    where it is the custody line's, or where it says only what the giving-way line says already
    ("yielding to tiago_2 (p8)" beside "Yielding to tiago_2 (priority 8)")."""
    reason = robot.waiting_reason
    if not reason or _custody_words(robot):
        return ""
    if robot.state in (RobotState.YIELD, RobotState.PASS) and robot.giving_way_to is not None:
        other = who(robot.giving_way_to, robot.giving_way_priority)
        if reason in (f"yielding to {other}", f"waiting for {other}"):
            return ""
    return f"Why: {reason}"


class RobotTab(QWidget):
    """Everything about one robot."""

    command_requested = Signal(object)
    """The operator asked for a command (PauseRobot, ResumeRobot, CancelTask, Reprioritise)."""
    pin_requested = Signal(str)
    """The recipient wants this robot's touch screen (the PIN dialog) for its secure task."""

    def __init__(self, name: str, model: TaskTableModel, state_graph: dict[str, Any],
                 parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.name = name
        self._model = model
        self.setObjectName(f"robotTab_{name}")
        self._robot: RobotSnapshot | None = None
        self._sim_time_s = 0.0
        self._queue_key: tuple[object, ...] = ()
        self._queue_ids: list[int] = []

        # --- status -------------------------------------------------------------------------------
        self.state_label = self._named(QLabel(self), "robotStateLabel")
        self.state_label.setAlignment(Qt.AlignmentFlag.AlignCenter)
        self.state_label.setMinimumWidth(170)
        self.state_time_label = self._named(QLabel(self), "robotStateTimeLabel")
        self.giving_way_label = self._named(QLabel(self), "robotGivingWayLabel")
        self.giving_way_label.setWordWrap(True)
        self.ongoing_label = self._named(QLabel(self), "robotOngoingLabel")
        self.ongoing_label.setWordWrap(True)
        self.motion_label = self._named(QLabel(self), "robotMotionLabel")
        self.feedback_label = self._named(QLabel(self), "robotFeedbackLabel")
        self.feedback_label.setStyleSheet("color: #b71c1c;")
        self.feedback_label.setWordWrap(True)
        self.pause_button = self._named(QPushButton("Pause this robot", self), "robotPauseButton")
        self.pause_button.setToolTip(f"Hold {name} where it is (the simulation and the other robots go on)")
        self.cancel_ongoing_button = self._named(QPushButton("Cancel ongoing task", self), "robotCancelOngoingButton")
        self.service_button = self._named(QPushButton("Take out of service", self), "robotOutOfServiceButton")
        self.service_button.setCheckable(True)
        self.service_button.setToolTip(f"{name} takes no new task; its queued tasks are offered to the other robots")
        self._out_of_service = False
        self.waiting_label = self._named(QLabel(self), "robotWaitingLabel")
        self.waiting_label.setWordWrap(True)
        self.waiting_label.setStyleSheet("color: #e65100;")
        self.custody_label = self._named(QLabel(self), "robotCustodyLabel")
        self.custody_label.setWordWrap(True)
        self.custody_label.setStyleSheet("color: #6a1b9a; font-weight: bold;")
        self.pin_button = self._named(QPushButton("Recipient PIN…", self), "robotPinButton")
        self.pin_button.setToolTip(f"Open {name}'s touch screen: the recipient enters the PIN of its secure task")
        self.pin_button.setEnabled(False)
        self.pin_button.clicked.connect(lambda: self.pin_requested.emit(self.name))

        status_box = QGroupBox("State", self)
        grid = QGridLayout(status_box)
        grid.addWidget(self.state_label, 0, 0, 1, 2)  # its own row: the longest state name fits
        grid.addWidget(self.state_time_label, 1, 0)
        grid.addWidget(self.motion_label, 1, 1)
        grid.addWidget(self.giving_way_label, 2, 0, 1, 2)
        grid.addWidget(self.waiting_label, 3, 0, 1, 2)
        grid.addWidget(self.custody_label, 4, 0, 1, 2)
        grid.setColumnStretch(1, 1)
        ongoing_box = QGroupBox("Ongoing task", self)
        ongoing_layout = QVBoxLayout(ongoing_box)
        ongoing_layout.addWidget(self.ongoing_label)
        buttons = QHBoxLayout()
        buttons.addWidget(self.pause_button)
        buttons.addWidget(self.cancel_ongoing_button)
        buttons.addStretch(1)
        ongoing_layout.addLayout(buttons)
        ongoing_layout.addWidget(self.pin_button)
        ongoing_layout.addWidget(self.service_button)
        ongoing_layout.addWidget(self.feedback_label)

        # --- queue --------------------------------------------------------------------------------
        self.queue_view = self._named(QTableWidget(0, len(QUEUE_COLUMNS), self), "robotQueueView")
        self.queue_view.setHorizontalHeaderLabels(QUEUE_COLUMNS)
        self.queue_view.verticalHeader().setVisible(False)
        self.queue_view.setSelectionBehavior(QAbstractItemView.SelectionBehavior.SelectRows)
        self.queue_view.setSelectionMode(QAbstractItemView.SelectionMode.SingleSelection)
        self.queue_view.setEditTriggers(QAbstractItemView.EditTrigger.NoEditTriggers)
        self.queue_view.horizontalHeader().setStretchLastSection(False)
        self.queue_view.horizontalHeader().setSectionResizeMode(QHeaderView.ResizeMode.ResizeToContents)
        # the station takes what width is left (elided when narrow): eight columns fit at 1280 x 720
        self.queue_view.horizontalHeader().setSectionResizeMode(QUEUE_COLUMNS.index("Station"),
                                                                QHeaderView.ResizeMode.Stretch)
        self.queue_view.verticalHeader().setSectionResizeMode(QHeaderView.ResizeMode.Fixed)
        self.queue_view.verticalHeader().setDefaultSectionSize(self.queue_view.fontMetrics().height() + 6)
        self.priority_combo = self._named(QComboBox(self), "robotPriorityCombo")
        for p in range(PRIORITY_MIN, PRIORITY_MAX + 1):
            self.priority_combo.addItem(str(p), p)
        self.reprioritise_button = self._named(QPushButton("Set priority", self), "robotReprioritiseButton")
        self.cancel_queued_button = self._named(QPushButton("Cancel task", self), "robotCancelQueuedButton")
        queue_box = QGroupBox("Queue (execution order)", self)
        queue_layout = QVBoxLayout(queue_box)
        queue_layout.addWidget(self.queue_view)
        queue_buttons = QHBoxLayout()
        new_priority = QLabel("New priority:", self)
        new_priority.setBuddy(self.priority_combo)
        queue_buttons.addWidget(new_priority)
        queue_buttons.addWidget(self.priority_combo)
        queue_buttons.addWidget(self.reprioritise_button)
        queue_buttons.addWidget(self.cancel_queued_button)
        queue_buttons.addStretch(1)
        queue_layout.addLayout(queue_buttons)

        # --- finished -----------------------------------------------------------------------------
        # its own small model: the fleet's big one sorts itself for the main table
        self.finished_model = TaskTableModel(parent=self)
        self.finished_proxy = TaskFilterProxy(self)
        self.finished_proxy.setSourceModel(self.finished_model)
        self.finished_view = make_task_table(self.finished_proxy, f"robotFinishedView_{name}", self)
        self.finished_view.sortByColumn(9, Qt.SortOrder.DescendingOrder)  # latest finished first
        for col in (1, 3, 5, 7, 8):  # robot (obvious here), type, wait, assigned, started: keep it narrow
            self.finished_view.hideColumn(col)
        finished_box = QGroupBox("Finished tasks", self)
        QVBoxLayout(finished_box).addWidget(self.finished_view)

        # --- state machine --------------------------------------------------------------------------
        self.diagram = self._named(StateDiagram(state_graph, self), "robotStateDiagram")
        self.timeline = self._named(StateTimeline(parent=self), "robotTimeline")
        diagram_box = QGroupBox("State machine", self)
        QVBoxLayout(diagram_box).addWidget(self.diagram)
        timeline_box = QGroupBox("States over sim time", self)
        QVBoxLayout(timeline_box).addWidget(self.timeline)

        top_left = QWidget(self)
        top_left_layout = QVBoxLayout(top_left)
        top_left_layout.setContentsMargins(0, 0, 0, 0)
        top_left_layout.addWidget(status_box)
        top_left_layout.addWidget(ongoing_box)
        top_left_layout.addStretch(1)
        top_left.setMinimumWidth(300)
        top_left.setMaximumWidth(340)  # the diagram beside it needs the width more
        top = QWidget(self)
        top_layout = QHBoxLayout(top)
        top_layout.setContentsMargins(0, 0, 0, 0)
        top_layout.addWidget(top_left)
        top_layout.addWidget(diagram_box, 1)
        bottom = QSplitter(Qt.Orientation.Horizontal, self)
        bottom.setObjectName(f"robotTaskSplitter_{name}")
        bottom.addWidget(queue_box)
        bottom.addWidget(finished_box)
        bottom.setChildrenCollapsible(False)
        splitter = QSplitter(Qt.Orientation.Vertical, self)
        splitter.setObjectName(f"robotSplitter_{name}")
        splitter.addWidget(top)
        splitter.addWidget(bottom)
        splitter.setStretchFactor(0, 1)
        splitter.setStretchFactor(1, 1)
        splitter.setChildrenCollapsible(False)
        splitter.addWidget(timeline_box)
        splitter.setStretchFactor(2, 0)
        self._splitters = [splitter, bottom]
        layout = QVBoxLayout(self)
        layout.setContentsMargins(4, 4, 4, 4)
        layout.addWidget(splitter, 1)

        self.pause_button.clicked.connect(self._toggle_pause)
        self.service_button.clicked.connect(self._toggle_service)
        self.cancel_ongoing_button.clicked.connect(self._cancel_ongoing)
        self.cancel_queued_button.clicked.connect(self._cancel_selected)
        self.reprioritise_button.clicked.connect(self._reprioritise_selected)
        self.queue_view.itemSelectionChanged.connect(self._selection_changed)
        model.dataChanged.connect(self._tasks_changed)
        initial = next((st["name"] for st in state_graph.get("states", ())
                        if st.get("initial") and st.get("parent") is None), None)
        if initial:  # every run starts there at 0:00: the lane is never blank before the first event
            self.timeline.add_transition(0.0, initial)
        self.track_tasks(model.tasks())
        self._selection_changed()
        self._show_state(None)

    def _named(self, widget: _W, prefix: str) -> _W:
        widget.setObjectName(f"{prefix}_{self.name}")
        return widget

    # --- feeding -------------------------------------------------------------------------------------
    def update_robot(self, robot: RobotSnapshot, sim_time_s: float) -> None:
        """Show the robot's latest snapshot (called at most at the snapshot rate)."""
        previous = self._robot
        self._robot = robot
        self._sim_time_s = sim_time_s
        if previous is None:
            self.timeline.add_transition(robot.state_since_s, robot.state)
        elif previous.state != robot.state and self.timeline.current_state() != robot.state:
            # the event stream is the source of the timeline; this covers a missed event
            self.timeline.add_transition(robot.state_since_s, robot.state)
        self.timeline.set_now(sim_time_s)
        if previous is None or previous.state != robot.state:
            self._show_state(robot.state)
            self.diagram.set_active_state(robot.state)
        self.state_time_label.setText(f"for {_format_duration(sim_time_s - robot.state_since_s)}")
        self.motion_label.setText(f"{robot.speed_mps:.2f} m/s · driven {robot.path_length_m:.1f} m")
        if robot.state.gives_way and robot.giving_way_to:
            prio = "" if robot.giving_way_priority is None else f" (priority {robot.giving_way_priority})"
            verb = "Yielding to" if robot.state == RobotState.YIELD else "Letting pass"
            self.giving_way_label.setText(f"{verb} <b>{robot.giving_way_to}</b>{prio}")
        else:
            self.giving_way_label.setText("")
        why = why_line(robot)
        if self.waiting_label.text() != why:
            self.waiting_label.setText(why)
        self._show_custody(robot)
        self._show_ongoing()
        self._refresh_queue()

    def _show_custody(self, robot: RobotSnapshot) -> None:
        """A secure task: awaiting its recipient (the PIN button is live), or going back locked."""
        text = (robot.waiting_reason or "") if _custody_words(robot) else ""
        if self.custody_label.text() != text:
            self.custody_label.setText(text)
        self.pin_button.setEnabled(robot.awaiting_recipient)

    def track_tasks(self, tasks: Iterable[Task]) -> None:
        """Pick this robot's finished tasks out of a batch of task records."""
        mine = [t for t in tasks if t.robot_name == self.name and t.status in _FINAL]
        if mine:
            self.finished_model.upsert(mine)

    def add_state_event(self, t_s: float, state: str) -> None:
        """A state event from the engine: the robot entered `state` at sim time `t_s`."""
        self.timeline.add_transition(t_s, state)

    def show_command_error(self, message: str) -> None:
        self.feedback_label.setText(message)

    def set_out_of_service(self, out: bool) -> None:
        """Show whether the robot is out of service (from the snapshots)."""
        if out == self._out_of_service:
            return
        self._out_of_service = out
        self.service_button.setChecked(out)
        self.service_button.setText("Put back in service" if out else "Take out of service")
        self.service_button.setStyleSheet("QPushButton { background: #ffe0b2; font-weight: bold; }" if out else "")
        self._show_state(self._robot.state if self._robot is not None else None)

    def is_out_of_service(self) -> bool:
        return self._out_of_service

    def splitters(self) -> list[QSplitter]:
        """The tab's splitters (their positions are saved with the window's)."""
        return list(self._splitters)

    def task_views(self) -> list[QAbstractItemView]:
        """The tables that show tasks (each gets the task context menu)."""
        return [self.queue_view, self.finished_view]

    # --- reading (tests) -----------------------------------------------------------------------------
    def queue_task_ids(self) -> list[int]:
        return list(self._queue_ids)

    # --- internals -----------------------------------------------------------------------------------
    def _show_state(self, state: str | None) -> None:
        text = state or "—"
        if self._out_of_service:
            text += "\nout of service"
        self.state_label.setText(text)
        self.state_label.setStyleSheet(
            f"QLabel {{ background: {state_color(state)}; color: {state_text_color(state)}; font-weight: bold;"
            " padding: 6px 10px; border-radius: 4px; }")
        paused = state == RobotState.PAUSED
        self.pause_button.setText("Resume this robot" if paused else "Pause this robot")

    def _show_ongoing(self) -> None:
        robot = self._robot
        task = self._model.task(robot.task_id) if robot and robot.task_id is not None else None
        self.cancel_ongoing_button.setEnabled(robot is not None and robot.task_id is not None)
        if robot is None or robot.task_id is None:
            text = "none"
        elif task is None:
            text = f"task {robot.task_id} → {robot.goal_id or '?'} (priority {robot.task_priority})"
        else:
            wait = f", wait {format_wait_s(task.wait_time)} s" if task.wait_time is not None else ""
            if task.wait_time is not None and task.arrived_at is not None:  # waiting at the station now
                left_s = max(0.0, task.arrived_at + task.wait_time - self._sim_time_s)
                wait = f", waiting: {left_s:.0f} s of {format_wait_s(task.wait_time)} s left"
            eta = format_eta_s(robot.task_eta_s)
            text = (f"<b>task {task.id}</b> → station <b>{task.goal_id}</b>, {task.task_type}, "
                    f"priority {task.priority}{wait}; started {format_time_s(task.started_at)}"
                    + (f"; ETA {eta}" if eta else ""))
        if self.ongoing_label.text() != text:
            self.ongoing_label.setText(text)

    def _refresh_queue(self, force: bool = False) -> None:
        ids = list(self._robot.queue_ids) if self._robot else []
        tasks = [self._model.task(i) for i in ids]
        etas = [format_eta_s(e) for e in self._robot.queue_etas_s] if self._robot else []
        etas += [""] * (len(ids) - len(etas))
        key = tuple((i, eta, None if t is None else (t.priority, t.goal_id, t.task_type, t.wait_time, t.assigned_at))
                    for i, eta, t in zip(ids, etas, tasks, strict=False))
        if key == self._queue_key and not force:
            return
        self._queue_key = key
        selected = self._selected_task_id()
        self._queue_ids = ids
        view = self.queue_view
        view.setUpdatesEnabled(False)
        view.setRowCount(len(ids))
        for row, (task_id, task) in enumerate(zip(ids, tasks, strict=False)):
            values = [str(row + 1), str(task_id)]
            if task is None:
                values += ["", "", "", "", ""]
            else:
                values += [task.goal_id, task.task_type, str(task.priority), format_wait_s(task.wait_time),
                           format_time_s(task.assigned_at)]
            values.append(etas[row])
            for col, value in enumerate(values):
                item = view.item(row, col)
                if item is None:
                    item = QTableWidgetItem()
                    view.setItem(row, col, item)
                item.setText(value)
                item.setData(Qt.ItemDataRole.UserRole, task_id)
        if selected in ids:
            view.selectRow(ids.index(selected))
        else:
            view.clearSelection()
        view.setUpdatesEnabled(True)
        self._selection_changed()

    def _tasks_changed(self, top_left: QModelIndex, bottom_right: QModelIndex, roles: Sequence[int] = ()) -> None:
        if not self._queue_ids or self._robot is None:
            return
        rows = range(top_left.row(), bottom_right.row() + 1)
        for task_id in self._queue_ids:
            row = self._model.row_of(task_id)
            if row is not None and row in rows:
                self._refresh_queue()
                return

    def _selected_task_id(self) -> int | None:
        rows = self.queue_view.selectionModel().selectedRows()
        if not rows:
            return None
        item = self.queue_view.item(rows[0].row(), 0)
        task_id = None if item is None else item.data(Qt.ItemDataRole.UserRole)
        return None if task_id is None else int(task_id)

    def _selection_changed(self) -> None:
        task_id = self._selected_task_id()
        self.reprioritise_button.setEnabled(task_id is not None)
        self.cancel_queued_button.setEnabled(task_id is not None)
        task: Task | None = self._model.task(task_id) if task_id is not None else None
        self.priority_combo.setEnabled(task is not None)
        if task is not None:
            self.priority_combo.setCurrentIndex(self.priority_combo.findData(task.priority))
        else:  # nothing to re-prioritise: no stale value that looks like a task
            self.priority_combo.setCurrentIndex(-1)

    def _toggle_pause(self) -> None:
        self.feedback_label.clear()
        paused = self._robot is not None and self._robot.state == RobotState.PAUSED
        self.command_requested.emit(ResumeRobot(self.name) if paused else PauseRobot(self.name))

    def _toggle_service(self) -> None:
        self.feedback_label.clear()
        want_out = not self._out_of_service
        self.service_button.setChecked(self._out_of_service)  # the snapshot confirms the change
        self.command_requested.emit(SetOutOfService(self.name, want_out))

    def _cancel_ongoing(self) -> None:
        self.feedback_label.clear()
        if self._robot is not None and self._robot.task_id is not None:
            self.command_requested.emit(CancelTask(self._robot.task_id))

    def _cancel_selected(self) -> None:
        self.feedback_label.clear()
        task_id = self._selected_task_id()
        if task_id is not None:
            self.command_requested.emit(CancelTask(task_id))

    def _reprioritise_selected(self) -> None:
        self.feedback_label.clear()
        task_id = self._selected_task_id()
        if task_id is not None:
            self.command_requested.emit(Reprioritise(task_id, int(self.priority_combo.currentData())))
