"""The Notifications log: every event the console tells the operator about, newest first, each
stamped with the event's own sim time and the time of day (see console.event_feed)."""

from __future__ import annotations

import enum
from datetime import datetime

from PySide6.QtCore import Qt
from PySide6.QtGui import QBrush, QColor
from PySide6.QtWidgets import QListWidget, QListWidgetItem, QWidget

from console.task_table_model import format_time_s


class NoticeKind(enum.StrEnum):
    """What a notification is about, which sets its colour (the console's own classes)."""

    COMPLETED = "completed"  # a task completed
    FAILED = "failed"  # a task failed, or a collision
    CANCELLED = "cancelled"  # a task was cancelled
    WARNING = "warning"  # worth a look: preempted, restored, reassigned, paused, out of service, ...
    ESTOP = "estop"  # the emergency stop engaged or released (bold)
    INFO = "info"  # everything else the fleet did
    ERROR = "error"  # a refused command, or the simulation failed


_KIND_COLORS = {NoticeKind.COMPLETED: "#1b5e20", NoticeKind.FAILED: "#b71c1c", NoticeKind.CANCELLED: "#455a64",
                NoticeKind.ERROR: "#b71c1c", NoticeKind.WARNING: "#e65100", NoticeKind.ESTOP: "#b71c1c",
                NoticeKind.INFO: "#263238"}
MAX_ENTRIES = 2000
KIND_ROLE = Qt.ItemDataRole.UserRole
TIME_ROLE = Qt.ItemDataRole.UserRole + 1


def stamp(sim_time_s: float | None, wall: datetime | None) -> str:
    """``[0:34.8 · 14:21:07] `` (either part left out when unknown)."""
    parts = ([format_time_s(sim_time_s)] if sim_time_s is not None else []) + \
        ([f"{wall:%H:%M:%S}"] if wall is not None else [])
    return f"[{' · '.join(parts)}] " if parts else ""


class NotificationLog(QListWidget):
    """Newest-first list of notifications, coloured by kind; an older event that arrives late is
    put in its place by sim time."""

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.setObjectName("notificationLog")
        self.setAlternatingRowColors(True)
        # one line per entry (the whole text in its tooltip): uniform rows keep inserting cheap
        # while 50 robots report, where wrapped rows are laid out again on every insert
        self.setWordWrap(False)
        self.setUniformItemSizes(True)
        self.setTextElideMode(Qt.TextElideMode.ElideRight)

    def add(self, kind: NoticeKind, text: str, sim_time_s: float | None = None, wall: datetime | None = None) -> None:
        item = QListWidgetItem(f"{stamp(sim_time_s, wall)}{text}")
        item.setToolTip(item.text())
        item.setData(KIND_ROLE, kind)
        item.setData(TIME_ROLE, sim_time_s)
        item.setForeground(QBrush(QColor(_KIND_COLORS[kind])))
        if kind is NoticeKind.ESTOP:
            font = item.font()
            font.setBold(True)
            item.setFont(font)
        row = 0
        if sim_time_s is not None:  # keep newest first by sim time (a batch holds events in order)
            while row < self.count():
                t = self.item(row).data(TIME_ROLE)
                if t is None or t <= sim_time_s:
                    break
                row += 1
        self.insertItem(row, item)
        while self.count() > MAX_ENTRIES:
            self.takeItem(self.count() - 1)

    def messages(self, kind: str | None = None) -> list[str]:
        """Texts, newest first (tests)."""
        return [self.item(i).text() for i in range(self.count())
                if kind is None or self.item(i).data(KIND_ROLE) == kind]
