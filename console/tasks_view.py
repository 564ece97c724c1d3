"""The "all tasks" table of the main tab, with its robot and status filters."""

from __future__ import annotations

from PySide6.QtCore import QAbstractItemModel, QModelIndex, QPersistentModelIndex, Qt
from PySide6.QtGui import QColor, QPainter, QPalette
from PySide6.QtWidgets import (
    QAbstractItemView,
    QComboBox,
    QHBoxLayout,
    QHeaderView,
    QLabel,
    QStyle,
    QStyledItemDelegate,
    QStyleOptionViewItem,
    QTableView,
    QVBoxLayout,
    QWidget,
)

from console.task_table_model import CELL_ROLE, COLUMNS, TaskFilterProxy, TaskTableModel
from fsm.task import TaskStatus

ALL = "All"
_COLUMN_WIDTHS = {"ID": 40, "Robot": 90, "Station": 92, "Type": 72, "Priority": 52, "Wait (s)": 56,
                  "Status": 100, "Assigned": 66, "Started": 66, "Finished": 66, "Deadline": 66, "ETA": 66,
                  "Reason": 200}


class TaskCellDelegate(QStyledItemDelegate):
    """Paints a task cell (status background, text, alignment) from ONE model query.

    The stock delegate asks the model for ~7 roles per cell, each a call from C++ into Python
    through the proxy (~10,000 calls, ~27 ms for one repaint of 40 visible rows). Every such call
    must take the GIL from the simulation thread, so a table repaint stalled the GUI by tens of
    ms while the engine stepped. One query and two paint calls per cell cost a fraction."""

    _TEXT = QColor("#212121")
    _MARGIN_PX = 3

    def paint(self, painter: QPainter, option: QStyleOptionViewItem,
              index: QModelIndex | QPersistentModelIndex) -> None:
        cell = index.data(CELL_ROLE)
        if cell is None:  # not a task model: the stock look
            super().paint(painter, option, index)
            return
        text, background, align = cell
        rect = option.rect
        if option.state & QStyle.StateFlag.State_Selected:
            painter.fillRect(rect, option.palette.brush(QPalette.ColorRole.Highlight))
            painter.setPen(option.palette.color(QPalette.ColorRole.HighlightedText))
        else:
            if background is not None:
                painter.fillRect(rect, background)
            painter.setPen(self._TEXT)
        inner = rect.adjusted(self._MARGIN_PX, 0, -self._MARGIN_PX, 0)
        if option.fontMetrics.horizontalAdvance(text) > inner.width():
            text = option.fontMetrics.elidedText(text, Qt.TextElideMode.ElideRight, inner.width())
        painter.drawText(inner, align, text)


def make_task_table(model_or_proxy: QAbstractItemModel, object_name: str, parent: QWidget | None = None) -> QTableView:
    """A read-only, sortable task table with fixed row heights (fast with thousands of rows)."""
    view = QTableView(parent)
    view.setObjectName(object_name)
    view.setModel(model_or_proxy)
    view.setItemDelegate(TaskCellDelegate(view))
    view.setSortingEnabled(True)
    view.setSelectionBehavior(QAbstractItemView.SelectionBehavior.SelectRows)
    view.setSelectionMode(QAbstractItemView.SelectionMode.SingleSelection)
    view.setEditTriggers(QAbstractItemView.EditTrigger.NoEditTriggers)
    view.setAlternatingRowColors(False)  # the background is the status colour
    view.setWordWrap(False)
    vheader = view.verticalHeader()
    vheader.setVisible(False)
    vheader.setSectionResizeMode(QHeaderView.ResizeMode.Fixed)
    vheader.setDefaultSectionSize(view.fontMetrics().height() + 6)
    hheader = view.horizontalHeader()
    hheader.setSectionResizeMode(QHeaderView.ResizeMode.Interactive)
    hheader.setStretchLastSection(True)
    for i, name in enumerate(COLUMNS):
        view.setColumnWidth(i, _COLUMN_WIDTHS.get(name, 80))
    return view


class TasksView(QWidget):
    """Filters (robot, status) above the sortable table of every task."""

    def __init__(self, model: TaskTableModel, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.setObjectName("tasksPanel")
        self.proxy = TaskFilterProxy(self, source_sorts=True)
        self.proxy.setSourceModel(model)

        self.robot_filter = QComboBox(self)
        self.robot_filter.setObjectName("taskRobotFilterCombo")
        self.robot_filter.addItem(ALL, None)
        self.robot_filter.setMinimumContentsLength(10)
        self.status_filter = QComboBox(self)
        self.status_filter.setObjectName("taskStatusFilterCombo")
        self.status_filter.addItem(ALL, None)
        for status in TaskStatus:
            self.status_filter.addItem(status.value, status.value)
        self.count_label = QLabel(self)
        self.count_label.setObjectName("taskCountLabel")

        self.table = make_task_table(self.proxy, "allTasksView", self)
        self.table.sortByColumn(0, Qt.SortOrder.DescendingOrder)  # newest first

        filters = QHBoxLayout()
        robot_label = QLabel("&Robot:", self)
        robot_label.setBuddy(self.robot_filter)
        status_label = QLabel("S&tatus:", self)
        status_label.setBuddy(self.status_filter)
        filters.addWidget(QLabel("<b>All tasks</b>", self))
        filters.addSpacing(12)
        filters.addWidget(robot_label)
        filters.addWidget(self.robot_filter)
        filters.addWidget(status_label)
        filters.addWidget(self.status_filter)
        filters.addStretch(1)
        filters.addWidget(self.count_label)
        layout = QVBoxLayout(self)
        layout.setContentsMargins(0, 0, 0, 0)
        layout.addLayout(filters)
        layout.addWidget(self.table)

        self.robot_filter.currentIndexChanged.connect(self._apply_robot_filter)
        self.status_filter.currentIndexChanged.connect(self._apply_status_filter)
        for sig in (self.proxy.rowsInserted, self.proxy.rowsRemoved, self.proxy.modelReset, self.proxy.layoutChanged):
            sig.connect(self._update_count)
        self._update_count()

    def set_robots(self, names: list[str]) -> None:
        current = self.robot_filter.currentData()
        self.robot_filter.blockSignals(True)
        self.robot_filter.clear()
        self.robot_filter.addItem(ALL, None)
        for name in names:
            self.robot_filter.addItem(name, name)
        index = self.robot_filter.findData(current)
        self.robot_filter.setCurrentIndex(max(0, index))
        self.robot_filter.blockSignals(False)
        self._apply_robot_filter()

    def _apply_robot_filter(self) -> None:
        self.proxy.set_robot_filter(self.robot_filter.currentData())
        self._update_count()

    def _apply_status_filter(self) -> None:
        self.proxy.set_status_filter(self.status_filter.currentData())
        self._update_count()

    def _update_count(self) -> None:
        shown = self.proxy.rowCount()
        total = self.proxy.sourceModel().rowCount() if self.proxy.sourceModel() else 0
        noun = "task" if total == 1 else "tasks"
        self.count_label.setText(f"{shown} of {total} {noun}" if shown != total else f"{total} {noun}")
