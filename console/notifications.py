"""Operator notifications: what the console tells about task outcomes, and the log that lists them."""

from __future__ import annotations

from PySide6.QtGui import QBrush, QColor
from PySide6.QtWidgets import QListWidget, QListWidgetItem, QWidget

from console.task_table_model import format_time_s
from fsm.task import Task, TaskStatus

_KIND_COLORS = {"completed": "#1b5e20", "failed": "#b71c1c", "cancelled": "#455a64", "error": "#b71c1c",
                "info": "#263238"}
MAX_ENTRIES = 2000


def task_change_message(task: Task, previous: TaskStatus | None) -> tuple[str, str] | None:
    """``(kind, text)`` worth telling the operator about this status change, or None."""
    if task.status is previous:
        return None
    if task.status is TaskStatus.COMPLETED:
        return "completed", f"Task {task.id} completed: {task.robot_name} at {task.goal_id}"
    if task.status is TaskStatus.FAILED:
        reason = task.reason or "no reason given"
        return "failed", f"Task {task.id} FAILED ({task.robot_name} → {task.goal_id}): {reason}"
    if task.status is TaskStatus.CANCELLED and previous is not None:
        why = f": {task.reason}" if task.reason else ""
        return "cancelled", f"Task {task.id} cancelled ({task.robot_name} → {task.goal_id}){why}"
    return None


class NotificationLog(QListWidget):
    """Newest-first list of notifications, coloured by kind."""

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.setObjectName("notificationLog")
        self.setAlternatingRowColors(True)
        self.setWordWrap(True)

    def add(self, kind: str, text: str, sim_time_s: float | None = None) -> None:
        stamp = f"[{format_time_s(sim_time_s)}] " if sim_time_s is not None else ""
        item = QListWidgetItem(f"{stamp}{text}")
        item.setData(256, kind)
        item.setForeground(QBrush(QColor(_KIND_COLORS.get(kind, _KIND_COLORS["info"]))))
        self.insertItem(0, item)
        while self.count() > MAX_ENTRIES:
            self.takeItem(self.count() - 1)

    def messages(self, kind: str | None = None) -> list[str]:
        """Texts, newest first (tests)."""
        return [self.item(i).text() for i in range(self.count()) if kind is None or self.item(i).data(256) == kind]
