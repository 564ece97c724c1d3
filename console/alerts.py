"""The alerts panel: problems the operator must acknowledge (a failed or stuck task, a robot
waiting too long, a resolved deadlock), each with its time, robot, task and reason.

Acknowledge emits `acknowledge_requested(alert)`; the window turns it into a command whose audit
row records who acknowledged it, and calls `mark_acknowledged` when the engine confirms.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from datetime import datetime

from PySide6.QtCore import Qt, Signal
from PySide6.QtGui import QBrush, QColor
from PySide6.QtWidgets import (
    QAbstractItemView,
    QHBoxLayout,
    QHeaderView,
    QLabel,
    QPushButton,
    QTableWidget,
    QTableWidgetItem,
    QVBoxLayout,
    QWidget,
)

from console.event_feed import Alert
from console.task_table_model import format_time_s
from sim.contract.snapshot import RobotSnapshot

ROBOT_WAIT_ALERT_S = 60.0
"""A robot giving way (YIELD or PASS) for longer than this [sim s] raises an alert (ours)."""
COLUMNS = ("Time", "Robot", "Task", "Reason", "Acknowledged")
(COL_TIME, COL_ROBOT, COL_TASK, COL_REASON, COL_ACK) = range(len(COLUMNS))
MAX_ALERTS = 1000
_OPEN = QBrush(QColor("#ffebee"))
_DONE = QBrush(QColor("#f5f5f5"))


def waiting_alerts(robots: Iterable[RobotSnapshot], now_s: float,
                   threshold_s: float = ROBOT_WAIT_ALERT_S) -> list[Alert]:
    """An alert for each robot that has been giving way for more than `threshold_s`."""
    out = []
    for r in robots:
        waited = now_s - r.state_since_s
        if r.state.gives_way and waited > threshold_s:
            whom = f" for {r.giving_way_to}" if r.giving_way_to else ""
            out.append(Alert(r.state_since_s + threshold_s, r.name, r.task_id,
                             f"waiting ({r.state}{whom}) for more than {threshold_s:.0f} s",
                             key=f"waiting:{r.name}:{r.state_since_s:.3f}"))
    return out


class AlertsPanel(QWidget):
    """Newest-first table of alerts with an Acknowledge button."""

    acknowledge_requested = Signal(object)
    """The operator acknowledged an alert (carries the `Alert`)."""
    count_changed = Signal(int)
    """The number of unacknowledged alerts changed."""

    def __init__(self, wall_time_of: Callable[[float], datetime] | None = None,
                 parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.setObjectName("alertsPanel")
        self._wall_time_of = wall_time_of
        self._alerts: list[Alert] = []  # oldest first; row i of the table is self._alerts[-1 - i]
        self._keys: set[str] = set()
        self._acknowledged: dict[str, str] = {}  # key -> who
        self._requested: set[str] = set()
        self.view = QTableWidget(0, len(COLUMNS), self)
        self.view.setObjectName("alertsView")
        self.view.setHorizontalHeaderLabels(COLUMNS)
        self.view.verticalHeader().setVisible(False)
        self.view.setSelectionBehavior(QAbstractItemView.SelectionBehavior.SelectRows)
        self.view.setSelectionMode(QAbstractItemView.SelectionMode.ExtendedSelection)
        self.view.setEditTriggers(QAbstractItemView.EditTrigger.NoEditTriggers)
        self.view.setWordWrap(False)
        self.view.setMinimumHeight(60)  # a short pane under the map must still show its buttons
        header = self.view.horizontalHeader()
        for col in (COL_TIME, COL_ROBOT, COL_TASK):
            header.setSectionResizeMode(col, QHeaderView.ResizeMode.ResizeToContents)
        header.setSectionResizeMode(COL_REASON, QHeaderView.ResizeMode.Stretch)
        header.setSectionResizeMode(COL_ACK, QHeaderView.ResizeMode.ResizeToContents)
        self.ack_button = QPushButton("&Acknowledge", self)
        self.ack_button.setObjectName("acknowledgeButton")
        self.ack_button.setToolTip("Acknowledge the selected alerts (recorded in the audit with your name)")
        self.ack_all_button = QPushButton("Acknowledge all", self)
        self.ack_all_button.setObjectName("acknowledgeAllButton")
        self.summary = QLabel(self)
        self.summary.setObjectName("alertsSummary")
        buttons = QHBoxLayout()
        buttons.addWidget(self.summary, 1)
        buttons.addWidget(self.ack_button)
        buttons.addWidget(self.ack_all_button)
        layout = QVBoxLayout(self)
        layout.setContentsMargins(0, 0, 0, 0)
        layout.addWidget(self.view, 1)
        layout.addLayout(buttons)
        self.ack_button.clicked.connect(self._acknowledge_selected)
        self.ack_all_button.clicked.connect(self._acknowledge_all)
        self.view.itemSelectionChanged.connect(self._update_buttons)
        self._update_buttons()

    # --- feeding -------------------------------------------------------------------------------
    def add(self, alerts: Iterable[Alert]) -> int:
        """Show new alerts (one already shown, by key, is skipped); returns how many were added."""
        added = 0
        for alert in alerts:
            if alert.key in self._keys:
                continue
            self._keys.add(alert.key)
            self._alerts.append(alert)
            self.view.insertRow(0)
            stamp = format_time_s(alert.time_s)
            if self._wall_time_of is not None:
                stamp += f" · {self._wall_time_of(alert.time_s):%H:%M:%S}"
            values = (stamp, alert.robot or "", "" if alert.task_id is None else str(alert.task_id),
                      alert.reason, "")
            for col, value in enumerate(values):
                item = QTableWidgetItem(value)
                item.setData(Qt.ItemDataRole.UserRole, alert.key)
                item.setBackground(_OPEN)
                if col == COL_REASON:
                    item.setToolTip(alert.reason)
                self.view.setItem(0, col, item)
            added += 1
        while len(self._alerts) > MAX_ALERTS:
            self._forget(self._alerts.pop(0))
            self.view.removeRow(self.view.rowCount() - 1)
        if added:
            self._changed()
        return added

    def mark_acknowledged(self, key: str, who: str) -> None:
        """The engine recorded the acknowledgement of alert `key` by `who`."""
        self._requested.discard(key)
        if key not in self._keys or key in self._acknowledged:
            return
        self._acknowledged[key] = who
        row = self._row_of(key)
        if row is not None:
            self._item(row, COL_ACK).setText(f"by {who}")
            for col in range(len(COLUMNS)):
                self._item(row, col).setBackground(_DONE)
        self._changed()

    def mark_failed(self, key: str | None) -> None:
        """The acknowledgement of `key` was refused: it may be tried again."""
        if key is not None:
            self._requested.discard(key)

    # --- reading -------------------------------------------------------------------------------
    def unacknowledged_count(self) -> int:
        return len(self._alerts) - len(self._acknowledged)

    def alerts(self) -> list[Alert]:
        """Every alert shown, newest first."""
        return list(reversed(self._alerts))

    def is_acknowledged(self, key: str) -> bool:
        return key in self._acknowledged

    def row_texts(self, row: int) -> list[str]:
        return [self._item(row, col).text() for col in range(len(COLUMNS))]

    # --- internals -----------------------------------------------------------------------------
    def _item(self, row: int, col: int) -> QTableWidgetItem:
        item = self.view.item(row, col)
        assert item is not None  # every cell of a row is filled when the row is made
        return item

    def _key_at(self, row: int) -> str:
        return str(self._item(row, 0).data(Qt.ItemDataRole.UserRole))

    def _row_of(self, key: str) -> int | None:
        for row in range(self.view.rowCount()):
            if self._key_at(row) == key:
                return row
        return None

    def _forget(self, alert: Alert) -> None:
        self._keys.discard(alert.key)
        self._acknowledged.pop(alert.key, None)

    def _request(self, keys: Iterable[str]) -> None:
        by_key = {a.key: a for a in self._alerts}
        for key in keys:
            if key in by_key and key not in self._acknowledged and key not in self._requested:
                self._requested.add(key)
                self.acknowledge_requested.emit(by_key[key])

    def _acknowledge_selected(self) -> None:
        rows = {i.row() for i in self.view.selectionModel().selectedRows()}
        self._request(self._key_at(r) for r in sorted(rows))

    def _acknowledge_all(self) -> None:
        self._request(a.key for a in self._alerts)

    def _changed(self) -> None:
        count = self.unacknowledged_count()
        self.summary.setText(f"{count} to acknowledge" if count else "Nothing to acknowledge")
        self._update_buttons()
        self.count_changed.emit(count)

    def _update_buttons(self) -> None:
        self.ack_button.setEnabled(bool(self.view.selectionModel().selectedRows()))
        self.ack_all_button.setEnabled(self.unacknowledged_count() > 0)
