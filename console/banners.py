"""The window's banners above the tabs: a start or run failure, the emergency stop."""

from __future__ import annotations

from PySide6.QtWidgets import QLabel, QWidget

ERROR_BANNER_STYLE = "QLabel { background: #ffebee; color: #b71c1c; padding: 6px; font-weight: bold; }"
EMERGENCY_BANNER_STYLE = ("QLabel { background: #c62828; color: white; padding: 8px;"
                          " font-weight: bold; font-size: 15px; }")
EMERGENCY_STOP_TEXT = ("EMERGENCY STOP — every robot is halted. New tasks are queued but nothing moves until "
                       "you press Release.")


def make_banner(object_name: str, style: str, parent: QWidget) -> QLabel:
    """A hidden, word-wrapped banner label."""
    banner = QLabel(parent)
    banner.setObjectName(object_name)
    banner.setStyleSheet(style)
    banner.setWordWrap(True)
    banner.hide()
    return banner
