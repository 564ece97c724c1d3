"""The "Recurring runs" dialog: lists the fleet's schedules with their next run, adds one (the
task form's fields plus every / from / until), pauses, resumes and deletes them.

It never touches the engine: each action is a command (`AddSchedule`, `SetSchedulePaused`,
`DeleteSchedule`) emitted as `command_requested`, which the main window submits through the
worker's thread-safe command path; the outcome comes back through `show_applied` /
`show_rejection`, and the list itself from every snapshot (`set_schedules`).
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

from PySide6.QtCore import Qt, Signal
from PySide6.QtGui import QKeyEvent
from PySide6.QtWidgets import (
    QAbstractItemView,
    QDialog,
    QFormLayout,
    QHBoxLayout,
    QHeaderView,
    QLabel,
    QLineEdit,
    QPushButton,
    QSizePolicy,
    QTableView,
    QVBoxLayout,
    QWidget,
)

from console.schedule_table_model import ScheduleTableModel
from console.task_form import TaskForm, parse_seconds
from fsm.config.fleet_config import Station
from fsm.config.limits import MAX_SIM_TIME_S
from fsm.schedules import MIN_EVERY_S, Schedule
from sim.contract.commands import AddSchedule, AssignTask, Command, DeleteSchedule, SetSchedulePaused

_ERROR_STYLE = "color: #b71c1c;"
_COLUMN_WIDTHS_PX = {0: 32, 1: 84, 3: 62, 4: 54, 5: 54, 6: 54, 7: 80, 8: 56, 9: 62, 10: 58}
_STRETCH_COLUMN = 2  # Station: takes what the others leave, so every column shows without scrolling


class ScheduleDialog(QDialog):
    """Lists, adds, pauses/resumes and deletes recurring schedules (see the module docstring)."""

    command_requested = Signal(object)
    """The operator asked for a schedule command; carries it (AddSchedule, SetSchedulePaused, DeleteSchedule)."""

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.setObjectName("scheduleDialog")
        self.setWindowTitle("Recurring runs")
        self.model = ScheduleTableModel(self)
        self.table = QTableView(self)
        self.table.setObjectName("scheduleTable")
        self.table.setModel(self.model)
        self.table.setSelectionBehavior(QAbstractItemView.SelectionBehavior.SelectRows)
        self.table.setSelectionMode(QAbstractItemView.SelectionMode.SingleSelection)
        self.table.setEditTriggers(QAbstractItemView.EditTrigger.NoEditTriggers)
        self.table.verticalHeader().hide()
        header = self.table.horizontalHeader()
        header.setSectionResizeMode(QHeaderView.ResizeMode.Interactive)
        for column, width in _COLUMN_WIDTHS_PX.items():
            header.resizeSection(column, width)
        header.setSectionResizeMode(_STRETCH_COLUMN, QHeaderView.ResizeMode.Stretch)
        self.empty_label = QLabel("No recurring runs yet: add one on the left.", self)
        self.empty_label.setObjectName("scheduleEmptyLabel")
        self.pause_button = QPushButton("&Pause", self)
        self.pause_button.setObjectName("schedulePauseButton")
        self.delete_button = QPushButton("&Delete", self)
        self.delete_button.setObjectName("scheduleDeleteButton")
        self.delete_button.setToolTip("Remove the schedule; the tasks it made stay")
        self.status = QLabel(self)
        self.status.setObjectName("scheduleStatus")
        self.status.setWordWrap(True)
        self.status.setSizePolicy(QSizePolicy.Policy.Ignored, QSizePolicy.Policy.Preferred)

        self.every_edit = QLineEdit(self)
        self.every_edit.setObjectName("scheduleEveryEdit")
        self.every_edit.setPlaceholderText("e.g. 1800 (30 min)")
        self.from_edit = QLineEdit(self)
        self.from_edit.setObjectName("scheduleFromEdit")
        self.from_edit.setPlaceholderText("blank: now")
        self.until_edit = QLineEdit(self)
        self.until_edit.setObjectName("scheduleUntilEdit")
        self.until_edit.setPlaceholderText("blank: no end")
        self.times_error = QLabel(self)
        self.times_error.setObjectName("scheduleTimesError")
        self.times_error.setStyleSheet(_ERROR_STYLE)
        self.times_error.setWordWrap(True)
        self.times_error.setSizePolicy(QSizePolicy.Policy.Ignored, QSizePolicy.Policy.Preferred)
        self.times_error.hide()
        self.form = TaskForm(self)  # robot (or any), station, priority, type, wait: as for one task
        self.form.title.setText("<b>New recurring run</b>")
        self.form.send_button.setText("&Add schedule")
        self.form.set_deadline_shown(False)  # a schedule's runs carry no deadline
        self.form.set_secure_shown(False)  # nor a recipient PIN (a secure task type is refused)
        self.form.send_button.setToolTip("Add the schedule (Enter); its first run is the first at or after now")

        times = QFormLayout()
        times.setRowWrapPolicy(QFormLayout.RowWrapPolicy.WrapAllRows)
        for text, widget in (("&Every (s)", self.every_edit), ("&From sim time (s)", self.from_edit),
                             ("&Until sim time (s)", self.until_edit)):
            buddy = QLabel(text, self)
            buddy.setBuddy(widget)
            times.addRow(buddy, widget)
        times.addRow(self.times_error)
        times.setContentsMargins(9, 0, 9, 0)
        left = QVBoxLayout()
        left.addWidget(self.form.title)
        left.addLayout(times)
        left.addWidget(self.form, 1)
        left_box = QWidget(self)
        left_box.setLayout(left)
        left_box.setFixedWidth(300)
        buttons = QHBoxLayout()
        buttons.addWidget(self.pause_button)
        buttons.addWidget(self.delete_button)
        buttons.addStretch(1)
        right = QVBoxLayout()
        right.addWidget(QLabel("<b>Schedules</b> (times are sim time)", self))
        right.addWidget(self.table, 1)
        right.addWidget(self.empty_label)
        right.addLayout(buttons)
        right.addWidget(self.status)
        layout = QHBoxLayout(self)
        layout.addWidget(left_box)
        layout.addLayout(right, 1)
        self.resize(1020, 460)

        self.form.task_requested.connect(self._on_form_sent)
        self.pause_button.clicked.connect(self._toggle_paused)
        self.delete_button.clicked.connect(self._delete)
        self.table.selectionModel().selectionChanged.connect(lambda *_: self._update_buttons())
        self.model.modelReset.connect(self._update_buttons)
        self.model.dataChanged.connect(lambda *_: self._update_buttons())
        for edit in (self.every_edit, self.from_edit, self.until_edit):
            edit.textEdited.connect(self._clear_times_error)
        self._update_buttons()

    # --- filling -------------------------------------------------------------------------------
    def set_choices(self, robots: Sequence[str], stations: Iterable[Station], task_types: Sequence[str]) -> None:
        """Fill the form's drop-down lists from the world."""
        self.form.set_choices(robots, stations, task_types)

    def set_schedules(self, schedules: Sequence[Schedule]) -> None:
        """Show the fleet's schedules (from a snapshot)."""
        self.model.set_schedules(schedules)

    def selected(self) -> Schedule | None:
        rows = self.table.selectionModel().selectedRows()
        return self.model.schedule_at(rows[0].row()) if rows else None

    def select(self, schedule_id: int) -> bool:
        row = self.model.row_of(schedule_id)
        if row is not None:
            self.table.selectRow(row)
        return row is not None

    # --- outcomes ------------------------------------------------------------------------------
    def show_applied(self, command: Command, result: object) -> None:
        """The engine carried out one of this dialog's commands."""
        if not isinstance(result, Schedule):
            return
        if isinstance(command, AddSchedule):
            self.form.show_note(f"Schedule {result.id} added: {result.label()}.")
            self.every_edit.clear()
            self.from_edit.clear()
            self.until_edit.clear()
            return
        verb = ("deleted" if isinstance(command, DeleteSchedule) else
                "paused" if result.paused else "resumed")
        self.status.setStyleSheet("")
        self.status.setText(f"Schedule {result.id} {verb}.")

    def show_rejection(self, command: Command, message: str) -> None:
        """The engine refused one of this dialog's commands (one line)."""
        if isinstance(command, AddSchedule):
            self.form.show_rejection(message)
        else:
            self.status.setStyleSheet(_ERROR_STYLE)
            self.status.setText(f"Refused: {message}")

    def times_error_text(self) -> str:
        return self.times_error.text() if self.times_error.isVisibleTo(self) else ""

    # --- actions -------------------------------------------------------------------------------
    def _on_form_sent(self, task: AssignTask) -> None:
        every, problem = parse_seconds(self.every_edit.text(), MAX_SIM_TIME_S)
        if problem is None and every is None:
            problem = "is needed"
        if problem is None and every is not None and every < MIN_EVERY_S:
            problem = f"must be at least {MIN_EVERY_S:g} s"
        if problem:
            self._show_times_error(f"Every {problem}.", self.every_edit)
            return
        start, problem = parse_seconds(self.from_edit.text(), MAX_SIM_TIME_S)
        if problem:
            self._show_times_error(f"From {problem}.", self.from_edit)
            return
        until, problem = parse_seconds(self.until_edit.text(), MAX_SIM_TIME_S)
        if problem is None and until is not None and start is not None and until < start:
            problem = f"must not be before From ({start:g} s)"
        if problem:
            self._show_times_error(f"Until {problem}.", self.until_edit)
            return
        assert every is not None
        self.command_requested.emit(AddSchedule(task.robot, task.station, task.priority, task.task_type,
                                                every_s=every, wait_time_s=task.wait_time_s, from_s=start,
                                                until_s=until))

    def _toggle_paused(self) -> None:
        schedule = self.selected()
        if schedule is not None:
            self.command_requested.emit(SetSchedulePaused(schedule.id, not schedule.paused))

    def _delete(self) -> None:
        schedule = self.selected()
        if schedule is not None:
            self.command_requested.emit(DeleteSchedule(schedule.id))

    def _update_buttons(self) -> None:
        schedule = self.selected()
        self.pause_button.setEnabled(schedule is not None and schedule.next_at_s is not None)
        self.pause_button.setText("&Resume" if schedule is not None and schedule.paused else "&Pause")
        self.delete_button.setEnabled(schedule is not None)
        empty = self.model.rowCount() == 0
        self.empty_label.setVisible(empty)

    def _show_times_error(self, text: str, edit: QLineEdit) -> None:
        self.times_error.setText(text)
        self.times_error.show()
        edit.setStyleSheet("QLineEdit { border: 1px solid #b71c1c; }")
        self.form.feedback.clear()

    def _clear_times_error(self) -> None:
        self.times_error.clear()
        self.times_error.hide()
        for edit in (self.every_edit, self.from_edit, self.until_edit):
            edit.setStyleSheet("")

    def keyPressEvent(self, event: QKeyEvent) -> None:
        """Enter adds the schedule (a dialog would close on it); only Escape closes the dialog."""
        if event.key() in (Qt.Key.Key_Return, Qt.Key.Key_Enter):
            self.form.send()
            return
        super().keyPressEvent(event)
