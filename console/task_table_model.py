"""`TaskTableModel`: every task as one row, updated in place by task id; and its filter proxy.

Built for thousands of rows: rows live in a list with an id → row index, an update replaces the
row and emits `dataChanged` for it (never a model reset), and new tasks are appended with one
`beginInsertRows` per batch. `TaskFilterProxy` sorts (by raw values, not display strings) and
filters by robot and by status.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from typing import Any, cast

from PySide6.QtCore import (
    QAbstractTableModel,
    QModelIndex,
    QPersistentModelIndex,
    QSortFilterProxyModel,
    Qt,
)
from PySide6.QtGui import QBrush, QColor

from fsm.custody import is_returning
from fsm.schedules import Schedule
from fsm.task import Task, TaskStatus

COLUMNS: tuple[str, ...] = ("ID", "Robot", "Station", "Type", "Priority", "Wait (s)", "Status",
                            "Assigned", "Started", "Finished", "Deadline", "ETA", "Reason")
(COL_ID, COL_ROBOT, COL_STATION, COL_TYPE, COL_PRIORITY, COL_WAIT, COL_STATUS,
 COL_ASSIGNED, COL_STARTED, COL_FINISHED, COL_DEADLINE, COL_ETA, COL_REASON) = range(len(COLUMNS))
EARLIER_RUN_MARK = "↶"
"""Prefix of a time from an earlier run: the sim clock restarts at 0:00 on every start."""
EARLIER_RUN_OFFSET_S = -1e9
"""Times of an earlier run sort before every time of this one."""
_TIME_FIELDS = ("assigned_at", "started_at", "finished_at", "deadline_s")  # columns COL_ASSIGNED..COL_DEADLINE
HALTED_STATUS = "halted"
"""The Status cell of an ongoing task while the emergency stop holds the fleet."""
RETURNING_STATUS = "returning"
"""The Status cell of a secure task whose item goes back to where it was loaded (fsm.custody)."""
SECURE_MARK = "(secure)"
"""After the Type of a secure task (its item travels locked, for the recipient's PIN)."""

STATUS_COLORS: dict[TaskStatus, str] = {
    TaskStatus.PENDING: "#fff1c2",  # light amber
    TaskStatus.ONGOING: "#cfe2ff",  # light blue
    TaskStatus.COMPLETED: "#d1e7dd",  # light green
    TaskStatus.CANCELLED: "#e2e3e5",  # light grey
    TaskStatus.FAILED: "#f8c9cd",  # light red
    TaskStatus.RETURNED: "#e8d7f1",  # light purple: the item came back, undelivered
}
"""Row background per task status (dark text stays readable on all of them)."""

_STATUS_ORDER = {s: i for i, s in enumerate((TaskStatus.ONGOING, TaskStatus.PENDING, TaskStatus.COMPLETED,
                                              TaskStatus.FAILED, TaskStatus.RETURNED,
                                              TaskStatus.CANCELLED))}
SORT_ROLE = Qt.ItemDataRole.UserRole + 1
"""Role holding a column's raw, comparable value (numbers as numbers; missing times sort last)."""
TASK_ID_ROLE = Qt.ItemDataRole.UserRole + 2
CELL_ROLE = Qt.ItemDataRole.UserRole + 3
"""(display text, background brush, alignment) of a cell in one query, for `TaskCellDelegate`."""
"""Role holding the row's task id (any column)."""

_NUMERIC_COLUMNS = {COL_ID, COL_PRIORITY, COL_WAIT, COL_ASSIGNED, COL_STARTED, COL_FINISHED, COL_DEADLINE, COL_ETA}
_BRUSHES = {status: QBrush(QColor(color)) for status, color in STATUS_COLORS.items()}
_TEXT_BRUSH = QBrush(QColor("#212121"))


def format_time_s(t: float | None) -> str:
    """Sim time as ``m:ss.s`` (blank when unknown)."""
    if t is None:
        return ""
    minutes, seconds = divmod(round(max(0.0, float(t)), 1), 60.0)  # 119.99 s is 2:00.0, not 1:60.0
    return f"{int(minutes)}:{seconds:04.1f}"


def format_eta_s(eta: float | None) -> str:
    """An ETA like the other times (blank when not estimated; "no path" when it cannot be reached)."""
    if eta is None or math.isnan(eta):
        return ""
    return "no path" if math.isinf(eta) else format_time_s(eta)


def format_wait_s(wait: float | None) -> str:
    if wait is None:
        return ""
    return f"{wait:g}"


def _key(t: Task, col: int, earlier: frozenset[str] = frozenset(), eta_s: float | None = None) -> Any:
    """Column `col`'s comparable value for a task (numbers as numbers; missing times sort last)."""
    if col == COL_ETA:
        return float("inf") if eta_s is None or math.isnan(eta_s) else eta_s
    if col == COL_ID:
        return t.id
    if col == COL_ROBOT:
        return t.robot_name
    if col == COL_STATION:
        return t.goal_id
    if col == COL_TYPE:
        return t.task_type
    if col == COL_PRIORITY:
        return t.priority
    if col == COL_WAIT:
        return -1.0 if t.wait_time is None else float(t.wait_time)
    if col == COL_STATUS:
        return _STATUS_ORDER.get(t.status, 99)
    if col == COL_REASON:
        return t.reason or ""
    name = _TIME_FIELDS[col - COL_ASSIGNED]
    value = getattr(t, name)
    if value is None:
        return float("inf")
    return float(value) + (EARLIER_RUN_OFFSET_S if name in earlier else 0.0)


def _insert_position(keys: list[Any], key: Any, descending: bool) -> int:
    """Where `key` goes in `keys`, which is sorted ascending (or descending)."""
    lo, hi = 0, len(keys)
    while lo < hi:
        mid = (lo + hi) // 2
        if (keys[mid] > key) if descending else (keys[mid] < key):
            lo = mid + 1
        else:
            hi = mid
    return lo


class TaskTableModel(QAbstractTableModel):
    """All tasks, one per row, in the order the console first saw them."""

    def __init__(self, station_names: dict[str, str] | None = None, parent: Any = None) -> None:
        super().__init__(parent)
        self._tasks: list[Task] = []
        self._row_of: dict[int, int] = {}
        self._display_cache: dict[int, tuple[str, ...]] = {}  # task id -> display strings
        self._sort: tuple[int, Qt.SortOrder] | None = None
        self._station_names = dict(station_names or {})
        self._earlier: dict[int, frozenset[str]] = {}  # task id -> time fields set in an earlier run
        self._reasons: dict[int, str] = {}  # task id -> why it was preempted/restored (not in the Task)
        self._etas: dict[int, float] = {}  # task id -> ETA [sim s] of pending and ongoing tasks (from snapshots)
        self._fleet_stopped = False
        self._schedule_labels: dict[int, str] = {}  # schedule id -> "every 120 s (schedule 2)"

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

    def reason(self, task_id: int) -> str:
        """The Reason column of a task: the schedule that made it, and why it failed, was
        cancelled, preempted or restored."""
        task = self.task(task_id)
        own = task.reason if task is not None else None
        note = self._reasons.get(task_id)
        why = f"{own} (earlier: {note})" if own and note and own not in note else own or note or ""
        made_by = self.schedule_text(task) if task is not None else ""
        return f"{made_by}; {why}" if made_by and why else made_by or why

    def schedule_text(self, task: Task) -> str:
        """"every 120 s (schedule 2)" for a task a schedule made ("schedule 2" once it is gone), else ""."""
        if task.schedule_id is None:
            return ""
        return self._schedule_labels.get(task.schedule_id, f"schedule {task.schedule_id}")

    def eta_s(self, task_id: int) -> float | None:
        """The task's latest ETA [sim s] (None: not pending or ongoing, or not estimated yet)."""
        return self._etas.get(task_id)

    def is_earlier_run(self, task_id: int, field: str) -> bool:
        return field in self._earlier.get(task_id, ())

    # --- writing -------------------------------------------------------------------------------
    def set_reasons(self, reasons: dict[int, str]) -> None:
        """Why tasks were preempted, restored, failed or cancelled (from their events)."""
        for task_id, text in reasons.items():
            self._reasons[task_id] = text
            self._refresh_row(task_id)

    def set_schedules(self, schedules: Iterable[Schedule]) -> None:
        """The fleet's schedules (from a snapshot), for the Reason of the tasks they made; a
        deleted schedule keeps its label."""
        labels = {**self._schedule_labels, **{s.id: s.label() for s in schedules}}
        if labels == self._schedule_labels:
            return
        self._schedule_labels = labels
        for t in self._tasks:
            if t.schedule_id is not None:
                self._refresh_row(t.id)

    def set_etas(self, etas_s: dict[int, float]) -> None:
        """Every pending and ongoing task's ETA [sim s] (a snapshot's); others lose theirs. Only
        the rows whose ETA changed are repainted (and re-sorted when sorted by ETA)."""
        changed = {i for i in set(self._etas) | set(etas_s) if self._etas.get(i) != etas_s.get(i)}
        if not changed:
            return
        self._etas = dict(etas_s)
        for task_id in changed:
            row = self._row_of.get(task_id)
            if row is not None:
                self._display_cache.pop(task_id, None)
                self.dataChanged.emit(self.index(row, COL_ETA), self.index(row, COL_ETA))
        if self._sort is not None and self._sort[0] == COL_ETA:
            self.sort(*self._sort)

    def set_fleet_stopped(self, stopped: bool) -> None:
        """Show ongoing tasks as halted while the emergency stop holds the fleet."""
        if stopped == self._fleet_stopped:
            return
        self._fleet_stopped = stopped
        for t in self._tasks:
            if t.status is TaskStatus.ONGOING:
                self._refresh_row(t.id)

    def _refresh_row(self, task_id: int) -> None:
        row = self._row_of.get(task_id)
        if row is not None:
            self._display_cache.pop(task_id, None)
            self.dataChanged.emit(self.index(row, 0), self.index(row, len(COLUMNS) - 1))

    def _sort_key_of(self, col: int) -> Callable[[Task], tuple[Any, int]]:
        earlier, etas = self._earlier, self._etas
        empty: frozenset[str] = frozenset()
        return lambda t: (_key(t, col, earlier.get(t.id, empty), etas.get(t.id)), t.id)

    def set_tasks(self, tasks: Iterable[Task], earlier_run: bool = False) -> None:
        """Replace everything (start-up only: this is the one model reset). `earlier_run`: these
        tasks come from the database, so the times they already have belong to an earlier run."""
        self.beginResetModel()
        self._tasks = [t.copy() for t in tasks]
        self._earlier = {t.id: frozenset(f for f in _TIME_FIELDS if getattr(t, f) is not None)
                         for t in self._tasks} if earlier_run else {}
        if self._sort is not None:
            col, order = self._sort
            self._tasks.sort(key=self._sort_key_of(col), reverse=order == Qt.SortOrder.DescendingOrder)
        self._row_of = {t.id: i for i, t in enumerate(self._tasks)}
        self._display_cache.clear()
        self.endResetModel()

    def upsert(self, tasks: Iterable[Task]) -> list[tuple[Task, TaskStatus | None]]:
        """Update known tasks in place and append new ones. Returns ``(task, previous status)``
        for each task whose status changed (previous None for a task seen for the first time)."""
        changes: list[tuple[Task, TaskStatus | None]] = []
        new: dict[int, Task] = {}  # insertion-ordered; a task twice in one batch keeps its later record
        changed_rows: list[int] = []
        resort = False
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
                self._display_cache.pop(task.id, None)
                changed_rows.append(row)
                if self._sort is not None and _key(old, self._sort[0]) != _key(task, self._sort[0]):
                    resort = True
                if task.id in self._earlier:  # a time set again in this run is this run's
                    self._earlier[task.id] = frozenset(f for f in self._earlier[task.id]
                                                       if getattr(task, f) == getattr(old, f))
        if changed_rows:
            last = len(COLUMNS) - 1
            # one signal per contiguous run of rows keeps the views' work proportional to the change
            changed_rows = sorted(set(changed_rows))
            start = prev = changed_rows[0]
            for row in [*changed_rows[1:], None]:
                if row is not None and row == prev + 1:
                    prev = row
                    continue
                self.dataChanged.emit(self.index(start, 0), self.index(prev, last))
                if row is not None:
                    start = prev = row
        if new and (self._sort is None or len(new) > 64):
            first = len(self._tasks)
            self.beginInsertRows(QModelIndex(), first, first + len(new) - 1)
            for i, task in enumerate(new.values()):
                self._tasks.append(task)
                self._row_of[task.id] = first + i
            self.endInsertRows()
            resort = resort or self._sort is not None
        elif new and self._sort is not None:  # a few new rows into a sorted table: each goes straight to its place
            col, order = self._sort
            descending = order == Qt.SortOrder.DescendingOrder
            key_of = self._sort_key_of(col)
            keys = [key_of(t) for t in self._tasks]
            for task in new.values():
                k = key_of(task)
                pos = _insert_position(keys, k, descending)
                self.beginInsertRows(QModelIndex(), pos, pos)
                self._tasks.insert(pos, task)
                keys.insert(pos, k)
                self._row_of = {t.id: i for i, t in enumerate(self._tasks)}
                self.endInsertRows()
        if resort:
            self.sort(*self._sort)  # type: ignore[misc]
        return changes

    def sort(self, column: int, order: Qt.SortOrder = Qt.SortOrder.AscendingOrder) -> None:
        """Sort the rows themselves (a Python list sort: milliseconds for 10,000 rows, where a
        proxy would call back into Python for every comparison); ties keep task-id order."""
        if column < 0:
            self._sort = None
            return
        self._sort = (column, order)
        self.layoutAboutToBeChanged.emit()
        persistent = self.persistentIndexList()
        ids = [self._tasks[i.row()].id if i.isValid() else None for i in persistent]
        self._tasks.sort(key=self._sort_key_of(column), reverse=order == Qt.SortOrder.DescendingOrder)
        self._row_of = {t.id: i for i, t in enumerate(self._tasks)}
        self.changePersistentIndexList(
            persistent, [self.index(self._row_of[i], p.column()) if i is not None else QModelIndex()
                         for i, p in zip(ids, persistent, strict=False)])
        self.layoutChanged.emit()

    def sort_order(self) -> tuple[int, Qt.SortOrder] | None:
        return self._sort

    # --- Qt model interface ----------------------------------------------------------------------
    def index(self, row: int, column: int, parent: QModelIndex | QPersistentModelIndex = QModelIndex()) -> QModelIndex:  # noqa: B008
        # the stock one asks rowCount and columnCount (two more calls into Python) every time; the
        # proxy makes one for every cell it paints
        if parent.isValid() or not (0 <= row < len(self._tasks) and 0 <= column < len(COLUMNS)):
            return QModelIndex()
        return self.createIndex(row, column)

    def rowCount(self, parent: QModelIndex | QPersistentModelIndex = QModelIndex()) -> int:  # noqa: B008
        return 0 if parent.isValid() else len(self._tasks)

    def columnCount(self, parent: QModelIndex | QPersistentModelIndex = QModelIndex()) -> int:  # noqa: B008
        return 0 if parent.isValid() else len(COLUMNS)

    def headerData(self, section: int, orientation: Qt.Orientation, role: int = Qt.ItemDataRole.DisplayRole) -> Any:
        if orientation == Qt.Orientation.Horizontal and role == Qt.ItemDataRole.DisplayRole:
            return COLUMNS[section]
        return None

    # roles the views ask for on every cell that this model never sets: answered first, cheaply
    _UNUSED_ROLES = frozenset({int(Qt.ItemDataRole.DecorationRole), int(Qt.ItemDataRole.FontRole),
                               int(Qt.ItemDataRole.CheckStateRole), int(Qt.ItemDataRole.SizeHintRole)})
    _DISPLAY = int(Qt.ItemDataRole.DisplayRole)
    _BACKGROUND = int(Qt.ItemDataRole.BackgroundRole)
    _FOREGROUND = int(Qt.ItemDataRole.ForegroundRole)
    _ALIGN = int(Qt.ItemDataRole.TextAlignmentRole)
    _TOOLTIP = int(Qt.ItemDataRole.ToolTipRole)
    _RIGHT = int(Qt.AlignmentFlag.AlignRight | Qt.AlignmentFlag.AlignVCenter)
    _LEFT = int(Qt.AlignmentFlag.AlignLeft | Qt.AlignmentFlag.AlignVCenter)
    _CELL = int(CELL_ROLE)

    def data(self, index: QModelIndex | QPersistentModelIndex, role: int = Qt.ItemDataRole.DisplayRole) -> Any:
        # called for every visible cell and role on each repaint: keep the common paths short
        role = int(role)
        if role in self._UNUSED_ROLES:
            return None
        row = index.row()
        if role == self._CELL:  # the delegate's one query per cell (see TaskCellDelegate)
            col = index.column()
            return (self.display_row(row)[col], _BRUSHES.get(self._tasks[row].status),
                    self._RIGHT if col in _NUMERIC_COLUMNS else self._LEFT)
        if role == self._DISPLAY:
            return self.display_row(row)[index.column()]
        if role == self._BACKGROUND:
            return _BRUSHES.get(self._tasks[row].status)
        if role == self._FOREGROUND:
            return _TEXT_BRUSH
        if role == self._ALIGN:
            return self._RIGHT if index.column() in _NUMERIC_COLUMNS else None
        if role == SORT_ROLE:
            return self.sort_key(row, index.column())
        if role == TASK_ID_ROLE:
            return self._tasks[row].id
        if role == self._TOOLTIP:
            task = self._tasks[row]
            col = index.column()
            if col == COL_STATUS and self._fleet_stopped and task.status is TaskStatus.ONGOING:
                return "ongoing, halted by the emergency stop"
            if col in (COL_STATUS, COL_REASON) and self.reason(task.id):
                return f"{task.status.value}: {self.reason(task.id)}"
            if col == COL_STATION:
                return self._station_names.get(task.goal_id) or None
            if COL_ASSIGNED <= col <= COL_DEADLINE and self.is_earlier_run(task.id, _TIME_FIELDS[col - COL_ASSIGNED]):
                return "sim time of an earlier run (the sim clock restarts at 0:00 on every start)"
        return None

    def display_row(self, row: int) -> tuple[str, ...]:
        """The row's display strings (cached until the task changes)."""
        t = self._tasks[row]
        cached = self._display_cache.get(t.id)
        if cached is None:
            earlier = self._earlier.get(t.id, ())
            times = tuple(("" if f not in earlier or getattr(t, f) is None else EARLIER_RUN_MARK)
                          + format_time_s(getattr(t, f)) for f in _TIME_FIELDS)
            status = RETURNING_STATUS if is_returning(t) else t.status.value
            if self._fleet_stopped and t.status is TaskStatus.ONGOING:
                status = HALTED_STATUS
            task_type = f"{t.task_type} {SECURE_MARK}" if t.secure else t.task_type
            cached = (str(t.id), t.robot_name, t.goal_id, task_type, str(t.priority), format_wait_s(t.wait_time),
                      status, *times, format_eta_s(self._etas.get(t.id)), self.reason(t.id))
            self._display_cache[t.id] = cached
        return cached

    def sort_key(self, row: int, col: int) -> Any:
        """A column's raw, comparable value (numbers as numbers; missing times sort last)."""
        t = self._tasks[row]
        return _key(t, col, self._earlier.get(t.id, frozenset()), self._etas.get(t.id))


class TaskFilterProxy(QSortFilterProxyModel):
    """Shows only rows of one robot and/or a set of statuses when asked; sorts itself (fine for a
    few hundred rows) or, with ``source_sorts=True``, lets the source model sort (10,000 rows)."""

    def __init__(self, parent: Any = None, *, source_sorts: bool = False) -> None:
        super().__init__(parent)
        self._robot: str | None = None
        self._statuses: frozenset[TaskStatus] | None = None
        self._source_sorts = source_sorts
        self.setSortRole(SORT_ROLE)
        self.setDynamicSortFilter(True)

    def sort(self, column: int, order: Qt.SortOrder = Qt.SortOrder.AscendingOrder) -> None:
        """With `source_sorts`, the (big) source model sorts itself and this proxy keeps its order."""
        if self._source_sorts:
            self.sourceModel().sort(column, order)
        else:
            super().sort(column, order)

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

    def lessThan(self, left: QModelIndex | QPersistentModelIndex, right: QModelIndex | QPersistentModelIndex) -> bool:
        # one Python call per comparison instead of two data() round trips through QVariant
        model = cast(TaskTableModel, self.sourceModel())  # set in __init__; a check per comparison costs
        col = left.column()
        a, b = model.sort_key(left.row(), col), model.sort_key(right.row(), col)
        if a == b:
            return bool(model.sort_key(left.row(), COL_ID) < model.sort_key(right.row(), COL_ID))
        return bool(a < b)

    def filterAcceptsRow(self, source_row: int, source_parent: QModelIndex | QPersistentModelIndex) -> bool:
        if self._robot is None and self._statuses is None:
            return True
        model = self.sourceModel()
        task = model.task_at(source_row)  # type: ignore[attr-defined]
        if self._robot is not None and task.robot_name != self._robot:
            return False
        return self._statuses is None or task.status in self._statuses
