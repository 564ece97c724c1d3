"""`ScheduleTableModel`: the fleet's recurring schedules (`fsm.schedules.Schedule`), one per row,
from the snapshots' `extra["schedules"]`, with the time of each one's next run."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from PySide6.QtCore import QAbstractTableModel, QModelIndex, QPersistentModelIndex, Qt

from console.task_form import ANY_ROBOT_LABEL
from console.task_table_model import format_time_s, format_wait_s
from fsm.schedules import Schedule

COLUMNS: tuple[str, ...] = ("ID", "Robot", "Station", "Every (s)", "From", "Until", "Priority", "Type",
                            "Wait (s)", "Next run", "State")
SCHEDULE_ID_ROLE = Qt.ItemDataRole.UserRole + 1
"""Role holding the row's schedule id (any column)."""
ANY_ROBOT_SHORT = ANY_ROBOT_LABEL.split(" (")[0]  # "Any robot"


def schedule_state(schedule: Schedule) -> str:
    """"paused", "active", or "finished" (no run to come)."""
    if schedule.next_at_s is None:
        return "finished"
    return "paused" if schedule.paused else "active"


def schedule_cells(schedule: Schedule) -> tuple[str, ...]:
    """The row's display texts, in `COLUMNS` order."""
    next_run = "" if schedule.paused or schedule.next_at_s is None else format_time_s(schedule.next_at_s)
    return (str(schedule.id), schedule.robot or ANY_ROBOT_SHORT, schedule.goal_id, f"{schedule.every_s:g}",
            format_time_s(schedule.from_s), format_time_s(schedule.until_s) or "no end", str(schedule.priority),
            schedule.task_type, format_wait_s(schedule.wait_time), next_run, schedule_state(schedule))


class ScheduleTableModel(QAbstractTableModel):
    """Every schedule, in id order; `set_schedules` replaces them (a handful of rows)."""

    def __init__(self, parent: Any = None) -> None:
        super().__init__(parent)
        self._schedules: tuple[Schedule, ...] = ()
        self._cells: list[tuple[str, ...]] = []

    def schedules(self) -> tuple[Schedule, ...]:
        return self._schedules

    def schedule_at(self, row: int) -> Schedule:
        return self._schedules[row]

    def row_of(self, schedule_id: int) -> int | None:
        return next((i for i, s in enumerate(self._schedules) if s.id == schedule_id), None)

    def set_schedules(self, schedules: Sequence[Schedule]) -> None:
        """Show `schedules`; rows change in place while the same schedules are listed (the
        selection stays), and the table is rebuilt when one is added or deleted."""
        new = tuple(schedules)
        if new == self._schedules:
            return
        same_rows = [s.id for s in new] == [s.id for s in self._schedules]
        if not same_rows:
            self.beginResetModel()
        self._schedules = new
        self._cells = [schedule_cells(s) for s in new]
        if same_rows:
            self.dataChanged.emit(self.index(0, 0), self.index(len(new) - 1, len(COLUMNS) - 1))
        else:
            self.endResetModel()

    # --- Qt model API ------------------------------------------------------------------------
    def rowCount(self, parent: QModelIndex | QPersistentModelIndex = QModelIndex()) -> int:  # noqa: B008
        return 0 if parent.isValid() else len(self._schedules)

    def columnCount(self, parent: QModelIndex | QPersistentModelIndex = QModelIndex()) -> int:  # noqa: B008
        return 0 if parent.isValid() else len(COLUMNS)

    def headerData(self, section: int, orientation: Qt.Orientation, role: int = Qt.ItemDataRole.DisplayRole) -> Any:
        if role == Qt.ItemDataRole.DisplayRole and orientation == Qt.Orientation.Horizontal:
            return COLUMNS[section]
        return None

    def data(self, index: QModelIndex | QPersistentModelIndex, role: int = Qt.ItemDataRole.DisplayRole) -> Any:
        if not index.isValid() or not 0 <= index.row() < len(self._schedules):
            return None
        if role == Qt.ItemDataRole.DisplayRole:
            return self._cells[index.row()][index.column()]
        if role == SCHEDULE_ID_ROLE:
            return self._schedules[index.row()].id
        if role == Qt.ItemDataRole.ToolTipRole:
            return self._schedules[index.row()].describe()
        return None
