"""The task form of the main tab (paper Fig. 1, left): robot, station, priority, type, wait time, Send.

The form validates what it can (the wait time) and refuses inline, next to the field, without
making a task; what only the engine can judge comes back as a `TaskRejected` message shown under
the Send button. A valid form emits `task_requested(AssignTask)`.
"""

from __future__ import annotations

import math
import re

from PySide6.QtCore import Qt, Signal
from PySide6.QtGui import QKeySequence, QShortcut
from PySide6.QtWidgets import QComboBox, QFormLayout, QLabel, QLineEdit, QPushButton, QVBoxLayout, QWidget

from console.world_info import StationInfo
from fsm.config.errors import clip
from fsm.config.limits import MAX_WAIT_TIME_S
from fsm.constants import PRIORITY_MAX, PRIORITY_MIN
from sim.contract.commands import AssignTask

_ERROR_STYLE = "color: #b71c1c;"
_OK_STYLE = "color: #1b5e20;"


_SECONDS = re.compile(r"\+?(\d+(\.\d*)?|\.\d+)([eE][+-]?\d+)?")  # plain decimal, no "1_000"


def parse_wait_time(text: str) -> tuple[float | None, str | None]:
    """``(seconds or None, None)`` for a valid wait time, ``(None, reason)`` otherwise.
    Blank means no wait; anything else must be a plain decimal number of seconds from 0 to
    ``MAX_WAIT_TIME_S`` (24 h), the bound a scenario file and the task manager use too."""
    text = text.strip()
    if not text:
        return None, None
    shown = clip(text, 20)
    if text.startswith("-") and _SECONDS.fullmatch(text[1:]):
        return None, "must be 0 s or more"
    try:
        value = float(text)
    except ValueError:
        value = None
    if value is not None and not math.isfinite(value):
        return None, "must be a finite number of seconds"
    if value is None or not _SECONDS.fullmatch(text):  # float() also takes "1_000"
        return None, f"“{shown}” is not a number of seconds"
    if value > MAX_WAIT_TIME_S:
        return None, f"must be at most {MAX_WAIT_TIME_S:g} s (24 h)"
    return value, None


class TaskForm(QWidget):
    """Assign a task to a robot."""

    task_requested = Signal(object)
    """The operator sent a valid form; carries the `AssignTask` command."""

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.setObjectName("taskForm")
        self.robot_combo = QComboBox(self)
        self.robot_combo.setObjectName("taskRobotCombo")
        self.station_combo = QComboBox(self)
        self.station_combo.setObjectName("taskStationCombo")
        self.priority_combo = QComboBox(self)
        self.priority_combo.setObjectName("taskPriorityCombo")
        for p in range(PRIORITY_MIN, PRIORITY_MAX + 1):
            label = f"{p}  (most urgent)" if p == PRIORITY_MAX else f"{p}  (least urgent)" if p == PRIORITY_MIN else str(p)
            self.priority_combo.addItem(label, p)
        self.type_combo = QComboBox(self)
        self.type_combo.setObjectName("taskTypeCombo")
        self.wait_edit = QLineEdit(self)
        self.wait_edit.setObjectName("taskWaitTimeEdit")
        self.wait_edit.setPlaceholderText("blank: none")
        self.wait_edit.setClearButtonEnabled(True)
        self.wait_error = QLabel(self)
        self.wait_error.setObjectName("taskWaitTimeError")
        self.wait_error.setStyleSheet(_ERROR_STYLE)
        self.wait_error.setWordWrap(True)
        self.wait_error.hide()
        self.send_button = QPushButton("Send", self)
        self.send_button.setObjectName("taskSendButton")
        self.send_button.setToolTip("Send the task (Enter)")
        self.feedback = QLabel(self)
        self.feedback.setObjectName("taskFormFeedback")
        self.feedback.setWordWrap(True)
        self.feedback.setTextInteractionFlags(Qt.TextInteractionFlag.TextSelectableByMouse)

        for combo in (self.robot_combo, self.station_combo, self.type_combo):
            combo.setSizeAdjustPolicy(QComboBox.SizeAdjustPolicy.AdjustToMinimumContentsLengthWithIcon)
            combo.setMinimumContentsLength(14)

        form = QFormLayout()
        form.setFieldGrowthPolicy(QFormLayout.FieldGrowthPolicy.AllNonFixedFieldsGrow)
        for text, widget in (("&Robot", self.robot_combo), ("S&tation", self.station_combo),
                             ("&Priority", self.priority_combo), ("Task t&ype", self.type_combo),
                             ("&Wait time (s)", self.wait_edit)):
            label = QLabel(text, self)
            label.setBuddy(widget)
            form.addRow(label, widget)
        form.addRow("", self.wait_error)
        layout = QVBoxLayout(self)
        title = QLabel("<b>New task</b>", self)
        layout.addWidget(title)
        layout.addLayout(form)
        layout.addWidget(self.send_button)
        layout.addWidget(self.feedback)
        layout.addStretch(1)

        self.send_button.clicked.connect(self.send)
        self.wait_edit.textEdited.connect(self._clear_wait_error)
        for key in (Qt.Key.Key_Return, Qt.Key.Key_Enter):  # Enter anywhere in the form sends
            shortcut = QShortcut(QKeySequence(key), self)
            shortcut.setContext(Qt.ShortcutContext.WidgetWithChildrenShortcut)
            shortcut.activated.connect(self.send)

    # --- filling -------------------------------------------------------------------------------
    def set_choices(self, robots: list[str], stations: list[StationInfo], task_types: list[str]) -> None:
        """Fill the drop-down lists from the scenario."""
        self.robot_combo.clear()
        for name in robots:
            self.robot_combo.addItem(name, name)
        self.station_combo.clear()
        for st in stations:
            self.station_combo.addItem(st.label, st.id)
        self.type_combo.clear()
        for t in task_types:
            self.type_combo.addItem(t, t)
        self.priority_combo.setCurrentIndex(self.priority_combo.findData(5))

    def set_station(self, station_id: str) -> bool:
        """Select a station (e.g. clicked on the map); False when unknown."""
        index = self.station_combo.findData(station_id)
        if index >= 0:
            self.station_combo.setCurrentIndex(index)
        return index >= 0

    def set_robot(self, name: str) -> bool:
        index = self.robot_combo.findData(name)
        if index >= 0:
            self.robot_combo.setCurrentIndex(index)
        return index >= 0

    # --- sending -------------------------------------------------------------------------------
    def send(self) -> None:
        """Validate the form and emit `task_requested`, or show why not (no task is made)."""
        wait, problem = parse_wait_time(self.wait_edit.text())
        if problem:
            self.show_wait_error(problem)
            return
        self._clear_wait_error()
        missing = [what for what, combo in (("robot", self.robot_combo), ("station", self.station_combo),
                                            ("task type", self.type_combo)) if combo.currentData() is None]
        if missing:
            self.show_rejection(f"choose a {', '.join(missing)}")
            return
        command = AssignTask(robot=self.robot_combo.currentData(), station=self.station_combo.currentData(),
                             priority=int(self.priority_combo.currentData()), task_type=self.type_combo.currentData(),
                             wait_time_s=wait)
        self.feedback.setStyleSheet("")
        self.feedback.setText("Sending…")
        self.task_requested.emit(command)

    def show_wait_error(self, reason: str) -> None:
        self.wait_error.setText(f"Wait time {reason}.")
        self.wait_error.show()
        self.wait_edit.setStyleSheet("QLineEdit { border: 1px solid #b71c1c; }")
        self.feedback.clear()

    def show_rejection(self, reason: str) -> None:
        """An error from the engine (`TaskRejected`) for the last task sent."""
        self.feedback.setStyleSheet(_ERROR_STYLE)
        self.feedback.setText(f"Not sent: {reason}")

    def show_accepted(self, task) -> None:
        """The engine made the task."""
        self.feedback.setStyleSheet(_OK_STYLE)
        self.feedback.setText(f"Task {task.id} sent to {task.robot_name} → {task.goal_id}.")

    def wait_error_text(self) -> str:
        return self.wait_error.text() if self.wait_error.isVisibleTo(self) else ""

    def _clear_wait_error(self) -> None:
        self.wait_error.clear()
        self.wait_error.hide()
        self.wait_edit.setStyleSheet("")
