"""`TaskTableModel`: every task as one row, updated in place by task id; and its filter proxy.

Built for thousands of rows: rows live in a list with an id → row index, an update replaces the
row and emits `dataChanged` for it (never a model reset), and new tasks are appended with one
`beginInsertRows` per batch. `TaskFilterProxy` sorts (by raw values, not display strings) and
filters by robot and by status.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

from PySide6.QtCore import QAbstractTableModel, QModelIndex, QPersistentModelIndex, QSortFilterProxyModel, Qt
from PySide6.QtGui import QBrush, QColor

from fsm.task import Task, TaskStatus

COLUMNS: tuple[str, ...] = ("ID", "Robot", "Station", "Type", "Priority", "Wait (s)", "Status",
                            "Assigned", "Started", "Finished")
(COL_ID, COL_ROBOT, COL_STATION, COL_TYPE, COL_PRIORITY, COL_WAIT, COL_STATUS,
 COL_ASSIGNED, COL_STARTED, COL_FINISHED) = range(len(COLUMNS))

STATUS_COLORS: dict[TaskStatus, str] = {
    TaskStatus.PENDING: "#fff1c2",  # light amber
    TaskStatus.ONGOING: "#cfe2ff",  # light blue
    TaskStatus.COMPLETED: "#d1e7dd",  # light green
    TaskStatus.CANCELLED: "#e2e3e5",  # light grey
    TaskStatus.FAILED: "#f8c9cd",  # light red
}
"""Row background per task status (dark text stays readable on all of them)."""

_STATUS_ORDER = {s: i for i, s in enumerate((TaskStatus.ONGOING, TaskStatus.PENDING, TaskStatus.COMPLETED,
                                              TaskStatus.FAILED, TaskStatus.CANCELLED))}
SORT_ROLE = Qt.ItemDataRole.UserRole + 1
"""Role holding a column's raw, comparable value (numbers as numbers; missing times sort last)."""
TASK_ID_ROLE = Qt.ItemDataRole.UserRole + 2
"""Role holding the row's task id (any column)."""

_NUMERIC_COLUMNS = {COL_ID, COL_PRIORITY, COL_WAIT, COL_ASSIGNED, COL_STARTED, COL_FINISHED}
_BRUSHES = {status: QBrush(QColor(color)) for status, color in STATUS_COLORS.items()}
_TEXT_BRUSH = QBrush(QColor("#212121"))


def format_time_s(t: float | None) -> str:
    """Sim time as ``m:ss.s`` (blank when unknown)."""
    if t is None:
        return ""
    minutes, seconds = divmod(max(0.0, float(t)), 60.0)
    return f"{int(minutes)}:{seconds:04.1f}"


def format_wait_s(wait: float | None) -> str:
    if wait is None:
        return ""
    return f"{wait:g}"


class TaskTableModel(QAbstractTableModel):
    """All tasks, one per row, in the order the console first saw them."""

    def __init__(self, station_names: dict[str, str] | None = None, parent: Any = None) -> None:
        super().__init__(parent)
        self._tasks: list[Task] = []
        self._row_of: dict[int, int] = {}
        self._station_names = dict(station_names or {})

    # --- reading -------------------------------------------------------------------------------
    def task(self, task_id: int) -> Task | None:
        row = self._row_of.get(task_id)
        return None if row is None else self._tasks[row]

    def task_at(self, row: int) -> Task:
        return self._tasks[row]

    def row_of(self, task_id: int) -> int | None:
        return self._row_of.get(task_id)

    def tasks(self) -> list[Task]:
        return list(self._tasks)

    def set_station_names(self, names: dict[str, str]) -> None:
        self._station_names = dict(names)
        if self._tasks:
            self.dataChanged.emit(self.index(0, COL_STATION), self.index(len(self._tasks) - 1, COL_STATION))

    # --- writing -------------------------------------------------------------------------------
    def set_tasks(self, tasks: Iterable[Task]) -> None:
        """Replace everything (start-up only: this is the one model reset)."""
        self.beginResetModel()
        self._tasks = [t.copy() for t in tasks]
        self._row_of = {t.id: i for i, t in enumerate(self._tasks)}
        self.endResetModel()

    def upsert(self, tasks: Iterable[Task]) -> list[tuple[Task, TaskStatus | None]]:
        """Update known tasks in place and append new ones. Returns ``(task, previous status)``
        for each task whose status changed (previous None for a task seen for the first time)."""
        changes: list[tuple[Task, TaskStatus | None]] = []
        new: dict[int, Task] = {}  # insertion-ordered; a task twice in one batch keeps its later record
        changed_rows: list[int] = []
        for task in tasks:
            row = self._row_of.get(task.id)
            if row is None:
                if task.id not in new:
                    changes.append((task, None))
                new[task.id] = task.copy()
                continue
            old = self._tasks[row]
            if old.status is not task.status:
                changes.append((task, old.status))
            if old != task:
                self._tasks[row] = task.copy()
                changed_rows.append(row)
        if changed_rows:
            last = len(COLUMNS) - 1
            # one signal per contiguous run of rows keeps the views' work proportional to the change
            changed_rows = sorted(set(changed_rows))
            start = prev = changed_rows[0]
            for row in changed_rows[1:] + [None]:  # type: ignore[list-item]
                if row is not None and row == prev + 1:
                    prev = row
                    continue
                self.dataChanged.emit(self.index(start, 0), self.index(prev, last))
                if row is not None:
                    start = prev = row
        if new:
            first = len(self._tasks)
            self.beginInsertRows(QModelIndex(), first, first + len(new) - 1)
            for i, task in enumerate(new.values()):
                self._tasks.append(task)
                self._row_of[task.id] = first + i
            self.endInsertRows()
        return changes

    # --- Qt model interface ----------------------------------------------------------------------
    def rowCount(self, parent: QModelIndex | QPersistentModelIndex = QModelIndex()) -> int:  # noqa: B008
        return 0 if parent.isValid() else len(self._tasks)

    def columnCount(self, parent: QModelIndex | QPersistentModelIndex = QModelIndex()) -> int:  # noqa: B008
        return 0 if parent.isValid() else len(COLUMNS)

    def headerData(self, section: int, orientation: Qt.Orientation, role: int = Qt.ItemDataRole.DisplayRole) -> Any:
        if orientation == Qt.Orientation.Horizontal and role == Qt.ItemDataRole.DisplayRole:
            return COLUMNS[section]
        return None

    def data(self, index: QModelIndex | QPersistentModelIndex, role: int = Qt.ItemDataRole.DisplayRole) -> Any:
        if not index.isValid():
            return None
        task = self._tasks[index.row()]
        col = index.column()
        if role == Qt.ItemDataRole.DisplayRole:
            return self._display(task, col)
        if role == Qt.ItemDataRole.BackgroundRole:
            return _BRUSHES.get(task.status)
        if role == Qt.ItemDataRole.ForegroundRole:
            return _TEXT_BRUSH
        if role == SORT_ROLE:
            return self._sort_value(task, col)
        if role == TASK_ID_ROLE:
            return task.id
        if role == Qt.ItemDataRole.TextAlignmentRole and col in _NUMERIC_COLUMNS:
            return int(Qt.AlignmentFlag.AlignRight | Qt.AlignmentFlag.AlignVCenter)
        if role == Qt.ItemDataRole.ToolTipRole:
            if col == COL_STATUS and task.reason:
                return f"{task.status.value}: {task.reason}"
            if col == COL_STATION:
                return self._station_names.get(task.goal_id) or None
        return None

    def _display(self, task: Task, col: int) -> str:
        if col == COL_ID:
            return str(task.id)
        if col == COL_ROBOT:
            return task.robot_name
        if col == COL_STATION:
            return task.goal_id
        if col == COL_TYPE:
            return task.task_type
        if col == COL_PRIORITY:
            return str(task.priority)
        if col == COL_WAIT:
            return format_wait_s(task.wait_time)
        if col == COL_STATUS:
            return task.status.value
        if col == COL_ASSIGNED:
            return format_time_s(task.assigned_at)
        if col == COL_STARTED:
            return format_time_s(task.started_at)
        if col == COL_FINISHED:
            return format_time_s(task.finished_at)
        return ""

    @staticmethod
    def _sort_value(task: Task, col: int) -> Any:
        def time_key(t: float | None) -> float:
            return float("inf") if t is None else float(t)

        return (
            task.id, task.robot_name, task.goal_id, task.task_type, task.priority,
            -1.0 if task.wait_time is None else float(task.wait_time),
            _STATUS_ORDER.get(task.status, 99),
            time_key(task.assigned_at), time_key(task.started_at), time_key(task.finished_at),
        )[col]


class TaskFilterProxy(QSortFilterProxyModel):
    """Sorts on `SORT_ROLE`; shows only rows of one robot and/or a set of statuses when asked."""

    def __init__(self, parent: Any = None) -> None:
        super().__init__(parent)
        self._robot: str | None = None
        self._statuses: frozenset[TaskStatus] | None = None
        self.setSortRole(SORT_ROLE)
        self.setDynamicSortFilter(True)

    def robot_filter(self) -> str | None:
        return self._robot

    def status_filter(self) -> frozenset[TaskStatus] | None:
        return self._statuses

    def set_robot_filter(self, robot: str | None) -> None:
        """Show only this robot's tasks (None: every robot)."""
        self.beginFilterChange()
        self._robot = robot
        self.endFilterChange(QSortFilterProxyModel.Direction.Rows)

    def set_status_filter(self, statuses: Iterable[TaskStatus | str] | TaskStatus | str | None) -> None:
        """Show only tasks with these statuses (None: all)."""
        self.beginFilterChange()
        if statuses is None:
            self._statuses = None
        elif isinstance(statuses, str):  # a TaskStatus, or its value (Qt item data turns it into a str)
            self._statuses = frozenset((TaskStatus(statuses),))
        else:
            self._statuses = frozenset(TaskStatus(s) for s in statuses)
        self.endFilterChange(QSortFilterProxyModel.Direction.Rows)

    def filterAcceptsRow(self, source_row: int, source_parent: QModelIndex | QPersistentModelIndex) -> bool:
        if self._robot is None and self._statuses is None:
            return True
        model = self.sourceModel()
        task = model.task_at(source_row)  # type: ignore[attr-defined]
        if self._robot is not None and task.robot_name != self._robot:
            return False
        return self._statuses is None or task.status in self._statuses
