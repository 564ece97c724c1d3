"""The task form of the main tab (paper Fig. 1, left): robot, station, priority, type, wait time,
an optional deadline (seconds from now, issue 13), secure + recipient PIN (issue 13: ticked by
itself for a secure task type; the PIN is masked and cleared once sent), Send.

The form validates what it can (the wait time) and refuses inline, next to the field, without
making a task; what only the engine can judge comes back as a `TaskRejected` message shown under
the Send button. A valid form emits `task_requested(AssignTask)`.
"""

from __future__ import annotations

import math
import re
import time
from collections.abc import Callable, Iterable, Sequence

from PySide6.QtCore import Qt, Signal
from PySide6.QtGui import QKeySequence, QShortcut, QStandardItemModel
from PySide6.QtWidgets import (
    QCheckBox,
    QComboBox,
    QFormLayout,
    QHBoxLayout,
    QLabel,
    QLineEdit,
    QPushButton,
    QSizePolicy,
    QVBoxLayout,
    QWidget,
)

from console.pin_dialog import pin_line_edit
from fsm.config.errors import clip
from fsm.config.fleet_config import Station
from fsm.config.limits import MAX_WAIT_TIME_S
from fsm.constants import PRIORITY_MAX, PRIORITY_MIN
from fsm.custody import PIN_MAX_DIGITS, PIN_MIN_DIGITS
from fsm.task import Task
from sim.contract.commands import AssignTask

_ERROR_STYLE = "color: #b71c1c;"
_OK_STYLE = "color: #1b5e20;"
_WARN_STYLE = "color: #e65100;"
ANY_ROBOT = "*any*"
"""The robot combo's data for "Any robot" (sent as `AssignTask(robot=None)`)."""
ANY_ROBOT_LABEL = "Any robot (soonest to finish)"
STATION_COMBO_MAX_PX = 300
"""The station drop-down grows to its longest "id — name", up to this width."""
DUPLICATE_WINDOW_S = 1.0
"""An identical task sent again within this many seconds asks for confirmation (a double click)."""


_SECONDS = re.compile(r"\+?(\d+(\.\d*)?|\.\d+)([eE][+-]?\d+)?")  # plain decimal, no "1_000"


def station_label(station: Station) -> str:
    """``id — name`` (just the id when the station has no name of its own)."""
    return station.id if not station.name or station.name == station.id else f"{station.id} — {station.name}"


def parse_wait_time(text: str) -> tuple[float | None, str | None]:
    """``(seconds or None, None)`` for a valid wait time, ``(None, reason)`` otherwise.
    Blank means no wait; anything else must be a plain decimal number of seconds from 0 to
    ``MAX_WAIT_TIME_S`` (24 h), the bound a scenario file and the task manager use too."""
    return parse_seconds(text, MAX_WAIT_TIME_S)


def parse_deadline(text: str) -> tuple[float | None, str | None]:
    """Like `parse_wait_time`, for a deadline in seconds from now: blank means none; else more
    than 0 and at most 24 h."""
    return parse_seconds(text, MAX_WAIT_TIME_S, positive=True)


def parse_seconds(text: str, maximum_s: float, *, positive: bool = False) -> tuple[float | None, str | None]:
    """``(seconds or None, None)`` for blank or a plain decimal number of seconds from 0 (more
    than 0 when `positive`) to `maximum_s`, ``(None, reason)`` otherwise (the wait time's rules,
    with another bound)."""
    text = text.strip()
    if not text:
        return None, None
    shown = clip(text, 20)
    if text.startswith("-") and _SECONDS.fullmatch(text[1:]):
        return None, "must be more than 0 s" if positive else "must be 0 s or more"
    try:
        value = float(text)
    except ValueError:
        value = None
    if value is not None and not math.isfinite(value):
        return None, "must be a finite number of seconds"
    if value is None or not _SECONDS.fullmatch(text):  # float() also takes "1_000"
        return None, f"“{shown}” is not a number of seconds"
    if value > maximum_s:
        return None, f"must be at most {maximum_s:g} s" + (" (24 h)" if maximum_s == MAX_WAIT_TIME_S else "")
    if positive and value <= 0.0:
        return None, "must be more than 0 s"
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
            label = (f"{p}  (most urgent)" if p == PRIORITY_MAX else f"{p}  (least urgent)" if p == PRIORITY_MIN
                     else str(p))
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
        self.deadline_edit = QLineEdit(self)
        self.deadline_edit.setObjectName("taskDeadlineEdit")
        self.deadline_edit.setPlaceholderText("blank: none")
        self.deadline_edit.setToolTip("Seconds from now by which the task must be done (a late one raises an alert)")
        self.deadline_edit.setClearButtonEnabled(True)
        self.secure_check = QCheckBox("Secure: locked drawer, recipient PIN", self)
        self.secure_check.setObjectName("taskSecureCheck")
        self.secure_check.setToolTip("The drawer opens only for the PIN you set here (chain of custody)")
        self.pin_edit = pin_line_edit("taskPinEdit", f"recipient PIN, {PIN_MIN_DIGITS}-{PIN_MAX_DIGITS} digits", self)
        self.pin_edit.setEnabled(False)
        self._secure_types: frozenset[str] = frozenset()
        self._secure_shown = True
        self.send_button = QPushButton("Send", self)
        self.send_button.setObjectName("taskSendButton")
        self.send_button.setToolTip("Send the task (Enter)")
        self.feedback = QLabel(self)
        self.feedback.setObjectName("taskFormFeedback")
        self.feedback.setWordWrap(True)
        self.feedback.setTextInteractionFlags(Qt.TextInteractionFlag.TextSelectableByMouse)
        self.stopped_note = QLabel("Emergency stop: a task sent now waits until the stop is released.", self)
        self.stopped_note.setObjectName("taskFormStoppedNote")
        self.stopped_note.setStyleSheet("color: #b71c1c; font-weight: bold;")
        self.stopped_note.setWordWrap(True)
        self.stopped_note.hide()
        # "send anyway?" for a duplicate or a doubtful destination: inline, so no dialog steals focus
        self.confirm_box = QWidget(self)
        self.confirm_box.setObjectName("taskConfirmBox")
        self.confirm_label = QLabel(self.confirm_box)
        self.confirm_label.setObjectName("taskConfirmLabel")
        self.confirm_label.setStyleSheet(_WARN_STYLE)
        self.confirm_label.setWordWrap(True)
        self.confirm_button = QPushButton("Send &anyway", self.confirm_box)
        self.confirm_button.setObjectName("taskConfirmButton")
        self.confirm_cancel = QPushButton("&Don't send", self.confirm_box)
        self.confirm_cancel.setObjectName("taskConfirmCancelButton")
        confirm_layout = QVBoxLayout(self.confirm_box)
        confirm_layout.setContentsMargins(0, 0, 0, 0)
        confirm_layout.addWidget(self.confirm_label)
        confirm_buttons = QHBoxLayout()
        confirm_buttons.addWidget(self.confirm_button)
        confirm_buttons.addWidget(self.confirm_cancel)
        confirm_layout.addLayout(confirm_buttons)
        self.confirm_box.hide()
        self._pending: AssignTask | None = None
        self._last_sent: tuple[AssignTask, float] | None = None
        self._destination_check: Callable[[AssignTask], str | None] | None = None
        self.clock: Callable[[], float] = time.monotonic
        # the inline wait-time error must not widen the form (and shift the table beside it)
        self.wait_error.setSizePolicy(QSizePolicy.Policy.Ignored, QSizePolicy.Policy.Preferred)
        self.feedback.setSizePolicy(QSizePolicy.Policy.Ignored, QSizePolicy.Policy.Preferred)

        for combo in (self.robot_combo, self.station_combo, self.type_combo):
            combo.setSizeAdjustPolicy(QComboBox.SizeAdjustPolicy.AdjustToMinimumContentsLengthWithIcon)
            combo.setMinimumContentsLength(14)
        self.station_combo.view().setTextElideMode(Qt.TextElideMode.ElideNone)  # the list shows whole names

        form = QFormLayout()
        form.setFieldGrowthPolicy(QFormLayout.FieldGrowthPolicy.AllNonFixedFieldsGrow)
        # labels above their fields: each drop-down gets the form's whole width, so a station's
        # "id — name" shows in full ("admissions — Admissi" was cut off beside its label)
        form.setRowWrapPolicy(QFormLayout.RowWrapPolicy.WrapAllRows)
        for text, widget in (("&Robot", self.robot_combo), ("S&tation", self.station_combo),
                             ("&Priority", self.priority_combo), ("Task t&ype", self.type_combo),
                             ("&Wait time (s)", self.wait_edit), ("Dead&line in (s)", self.deadline_edit)):
            buddy = QLabel(text, self)
            buddy.setBuddy(widget)
            form.addRow(buddy, widget)
        self._form_layout = form
        form.addRow("", self.wait_error)
        form.addRow(self.secure_check)
        pin_buddy = QLabel("Recipient P&IN", self)
        pin_buddy.setBuddy(self.pin_edit)
        form.addRow(pin_buddy, self.pin_edit)
        layout = QVBoxLayout(self)
        self.title = QLabel("<b>New task</b>", self)
        self.title.setObjectName("taskFormTitle")
        layout.addWidget(self.title)
        layout.addLayout(form)
        layout.addWidget(self.send_button)
        layout.addWidget(self.stopped_note)
        layout.addWidget(self.confirm_box)
        layout.addWidget(self.feedback)
        layout.addStretch(1)

        self.send_button.clicked.connect(self.send)
        self.confirm_button.clicked.connect(self._send_pending)
        self.confirm_cancel.clicked.connect(self._drop_pending)
        self.wait_edit.textEdited.connect(self._clear_wait_error)
        self.deadline_edit.textEdited.connect(self._clear_wait_error)
        self.secure_check.toggled.connect(self.pin_edit.setEnabled)
        self.type_combo.currentIndexChanged.connect(self._type_changed)
        for key in (Qt.Key.Key_Return, Qt.Key.Key_Enter):  # Enter anywhere in the form sends
            shortcut = QShortcut(QKeySequence(key), self)
            shortcut.setContext(Qt.ShortcutContext.WidgetWithChildrenShortcut)
            shortcut.activated.connect(self.send)

    # --- filling -------------------------------------------------------------------------------
    def set_choices(self, robots: Sequence[str], stations: Iterable[Station], task_types: Sequence[str]) -> None:
        """Fill the drop-down lists from the scenario."""
        self.robot_combo.clear()
        self.robot_combo.addItem(ANY_ROBOT_LABEL, ANY_ROBOT)
        for name in robots:
            self.robot_combo.addItem(name, name)
        self.station_combo.clear()
        labels = {st.id: station_label(st) for st in stations}
        for st_id, label in labels.items():
            self.station_combo.addItem(label, st_id)
            self.station_combo.setItemData(self.station_combo.count() - 1, label, Qt.ItemDataRole.ToolTipRole)
        widest = max((self.station_combo.fontMetrics().horizontalAdvance(label) for label in labels.values()),
                     default=0)
        self.station_combo.view().setMinimumWidth(widest + 40)  # the popup is as wide as the longest name
        self.station_combo.setMinimumWidth(min(widest + 44, STATION_COMBO_MAX_PX))
        self.type_combo.clear()
        for t in task_types:
            self.type_combo.addItem(t, t)
        self.priority_combo.setCurrentIndex(self.priority_combo.findData(5))

    def set_secure_types(self, task_types: Iterable[str]) -> None:
        """The task types that are secure: choosing one ticks "Secure" (the sender may untick it)."""
        self._secure_types = frozenset(task_types)
        self._type_changed()

    def _type_changed(self, _index: int = 0) -> None:
        self.secure_check.setChecked(self._secure_shown and self.type_combo.currentData() in self._secure_types)
        if not self._secure_shown:
            self.pin_edit.clear()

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

    def set_destination_check(self, check: Callable[[AssignTask], str | None]) -> None:
        """`check(command)` -> a warning about the task's destination, or None (asked before sending)."""
        self._destination_check = check

    def set_unavailable_robots(self, names: Iterable[str]) -> None:
        """Mark robots out of service in the robot list (they cannot take a task)."""
        out = set(names)
        model = self.robot_combo.model()
        for i in range(self.robot_combo.count()):
            name = self.robot_combo.itemData(i)
            if name == ANY_ROBOT:
                continue
            label = f"{name} (out of service)" if name in out else name
            if self.robot_combo.itemText(i) != label:
                self.robot_combo.setItemText(i, label)
                if isinstance(model, QStandardItemModel):
                    model.item(i).setEnabled(name not in out)

    def set_deadline_shown(self, shown: bool) -> None:
        """Show or hide the deadline field (a recurring run has none); hidden, nothing is sent in it."""
        self._form_layout.setRowVisible(self.deadline_edit, shown)
        if not shown:
            self.deadline_edit.clear()

    def set_secure_shown(self, shown: bool) -> None:
        """Show or hide Secure and the PIN (a recurring run cannot be secure); hidden, the form
        sends plain tasks only and keeps no PIN."""
        self._secure_shown = shown
        self._form_layout.setRowVisible(self.secure_check, shown)
        self._form_layout.setRowVisible(self.pin_edit, shown)
        self._type_changed()

    def set_fleet_stopped(self, stopped: bool) -> None:
        """Say, under Send, that a task sent now will wait for the emergency stop to be released."""
        self.stopped_note.setVisible(stopped)

    def confirmation_text(self) -> str:
        """The pending "send anyway?" question ('' when none)."""
        return self.confirm_label.text() if self.confirm_box.isVisibleTo(self) else ""

    # --- sending -------------------------------------------------------------------------------
    def send(self) -> None:
        """Validate the form and emit `task_requested`, or show why not (no task is made)."""
        wait, problem = parse_wait_time(self.wait_edit.text())
        if problem:
            self.show_wait_error(problem)
            return
        deadline, problem = parse_deadline(self.deadline_edit.text())
        if problem:
            self.show_wait_error(problem, self.deadline_edit, "Deadline")
            return
        self._clear_wait_error()
        missing = [what for what, combo in (("robot", self.robot_combo), ("station", self.station_combo),
                                            ("task type", self.type_combo)) if combo.currentData() is None]
        if missing:
            self.show_rejection(f"choose a {', '.join(missing)}")
            return
        robot = self.robot_combo.currentData()
        secure = self.secure_check.isChecked()
        pin = self.pin_edit.text() if secure else None
        if secure and not (PIN_MIN_DIGITS <= len(pin or "") <= PIN_MAX_DIGITS):
            self.show_rejection(f"a secure task needs the recipient PIN: {PIN_MIN_DIGITS} to {PIN_MAX_DIGITS} digits")
            self.pin_edit.setFocus()
            return
        task_type = self.type_combo.currentData()
        command = AssignTask(robot=None if robot == ANY_ROBOT else robot, station=self.station_combo.currentData(),
                             priority=int(self.priority_combo.currentData()), task_type=task_type,
                             wait_time_s=wait, secure=None if secure == (task_type in self._secure_types) else secure,
                             pin=pin, deadline_in_s=deadline)
        doubts = []
        last = self._last_sent
        if last is not None and last[0] == command and self.clock() - last[1] < DUPLICATE_WINDOW_S:
            doubts.append(f"the same task was sent {self.clock() - last[1]:.1f} s ago")
        warning = self._destination_check(command) if self._destination_check is not None else None
        if warning:
            doubts.append(warning)
        if doubts:
            self._pending = command
            self.confirm_label.setText(f"Check: {'; '.join(doubts)}. Send it anyway?")
            self.confirm_box.show()
            self.confirm_button.setFocus()
            self.feedback.clear()
            return
        self._emit(command)

    def _emit(self, command: AssignTask) -> None:
        self._drop_pending()
        self.pin_edit.clear()  # the form never keeps a PIN once it is sent
        self._last_sent = (command, self.clock())
        self.feedback.setStyleSheet("")
        self.feedback.setText("Sending…")
        self.task_requested.emit(command)

    def _send_pending(self) -> None:
        if self._pending is not None:
            self._emit(self._pending)

    def _drop_pending(self) -> None:
        self._pending = None
        self.confirm_box.hide()

    def show_wait_error(self, reason: str, edit: QLineEdit | None = None, what: str = "Wait time") -> None:
        """Say inline what is wrong with the wait time (or, with `edit`, another seconds field)."""
        self.wait_error.setText(f"{what} {reason}.")
        self.wait_error.show()
        (edit or self.wait_edit).setStyleSheet("QLineEdit { border: 1px solid #b71c1c; }")
        self.feedback.clear()

    def show_rejection(self, reason: str) -> None:
        """An error from the engine (`TaskRejected`) for the last task sent."""
        self.feedback.setStyleSheet(_ERROR_STYLE)
        self.feedback.setText(f"Not sent: {reason}")

    def show_note(self, text: str) -> None:
        """A success of the form's owner's own (e.g. "Schedule 2 added"), in the accepted colour."""
        self.feedback.setStyleSheet(_OK_STYLE)
        self.feedback.setText(text)

    def show_accepted(self, task: Task) -> None:
        """The engine made the task."""
        self.show_note(f"Task {task.id} sent to {task.robot_name} → {task.goal_id}.")

    def wait_error_text(self) -> str:
        return self.wait_error.text() if self.wait_error.isVisibleTo(self) else ""

    def _clear_wait_error(self) -> None:
        self.wait_error.clear()
        self.wait_error.hide()
        self.wait_edit.setStyleSheet("")
        self.deadline_edit.setStyleSheet("")
