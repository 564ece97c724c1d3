"""The recipient's PIN dialog: it stands in for the touch screen of a robot that carries a secure
task (issue 13, `fsm.custody`). The recipient picks a robot awaiting a recipient at its station,
gives their name and enters the PIN (masked); the engine's answer is shown: accepted, rejected
with the tries left, or sent back to where it was loaded.

Built from snapshots: `set_robots(snapshot.robots)` lists the robots awaiting a recipient. A valid
entry emits `pin_entered(EnterPin)`; the window submits it and hands the answer back to
`show_result` (a `PinResult`) or `show_error` (a refusal). The PIN field is cleared as soon as it
is sent: the dialog never keeps a PIN.
"""

from __future__ import annotations

import getpass
from collections.abc import Iterable

from PySide6.QtCore import QRegularExpression, Qt, Signal
from PySide6.QtGui import QRegularExpressionValidator
from PySide6.QtWidgets import (
    QComboBox,
    QDialog,
    QDialogButtonBox,
    QFormLayout,
    QLabel,
    QLineEdit,
    QPushButton,
    QVBoxLayout,
    QWidget,
)

from fsm.custody import PIN_MAX_DIGITS, PIN_MIN_DIGITS, PinResult
from sim.contract.commands import EnterPin
from sim.contract.snapshot import RobotSnapshot

__all__ = ["PinDialog", "PIN_ACTION_TEXT", "pin_line_edit"]

PIN_ACTION_TEXT = "Recipient &PIN…"
_OK_STYLE = "color: #1b5e20; font-weight: bold;"
_ERROR_STYLE = "color: #b71c1c; font-weight: bold;"
_WARN_STYLE = "color: #e65100; font-weight: bold;"


def pin_line_edit(object_name: str, placeholder: str, parent: QWidget) -> QLineEdit:
    """A masked field that takes only digits, at most PIN_MAX_DIGITS of them."""
    edit = QLineEdit(parent)
    edit.setObjectName(object_name)
    edit.setEchoMode(QLineEdit.EchoMode.Password)
    edit.setMaxLength(PIN_MAX_DIGITS)
    edit.setValidator(QRegularExpressionValidator(QRegularExpression(f"[0-9]{{0,{PIN_MAX_DIGITS}}}"), edit))
    edit.setPlaceholderText(placeholder)
    return edit


def _who_default() -> str:
    try:
        return getpass.getuser()
    except Exception:  # no user name in this environment
        return ""


class PinDialog(QDialog):
    """A robot's touch screen for the recipient of a secure task."""

    pin_entered = Signal(object)
    """The recipient entered a well-formed PIN; carries the `EnterPin` command."""

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.setObjectName("pinDialog")
        self.setWindowTitle("Recipient PIN — robot touch screen")
        self.setModal(False)
        self._stations: dict[str, str] = {}  # robot -> the station where it awaits
        self.robot_combo = QComboBox(self)
        self.robot_combo.setObjectName("pinRobotCombo")
        self.robot_combo.setMinimumContentsLength(24)
        self.robot_combo.setSizeAdjustPolicy(QComboBox.SizeAdjustPolicy.AdjustToMinimumContentsLengthWithIcon)
        self.who_edit = QLineEdit(_who_default(), self)
        self.who_edit.setObjectName("pinWhoEdit")
        self.who_edit.setPlaceholderText("your name")
        self.pin_edit = pin_line_edit("pinEdit", f"{PIN_MIN_DIGITS} to {PIN_MAX_DIGITS} digits", self)
        self.enter_button = QPushButton("&Enter PIN", self)
        self.enter_button.setObjectName("pinEnterButton")
        self.enter_button.setDefault(True)
        self.result_label = QLabel(self)
        self.result_label.setObjectName("pinResultLabel")
        self.result_label.setWordWrap(True)
        self.result_label.setMinimumHeight(2 * self.result_label.fontMetrics().height())
        self.none_label = QLabel("No robot is awaiting a recipient at its station.", self)
        self.none_label.setObjectName("pinNoRobotLabel")
        self.none_label.setStyleSheet("color: #546e7a;")

        intro = QLabel("The robot opens its drawer only for the PIN its sender set. "
                       "Three wrong PINs and it takes the item back.", self)
        intro.setWordWrap(True)
        form = QFormLayout()
        for text, widget in (("&Robot", self.robot_combo), ("&Your name", self.who_edit), ("P&IN", self.pin_edit)):
            buddy = QLabel(text, self)
            buddy.setBuddy(widget)
            form.addRow(buddy, widget)
        close = QDialogButtonBox(QDialogButtonBox.StandardButton.Close, self)
        close.rejected.connect(self.reject)
        layout = QVBoxLayout(self)
        layout.addWidget(intro)
        layout.addWidget(self.none_label)
        layout.addLayout(form)
        layout.addWidget(self.enter_button, 0, Qt.AlignmentFlag.AlignRight)
        layout.addWidget(self.result_label)
        layout.addWidget(close)

        self.enter_button.clicked.connect(self.enter)
        self.pin_edit.returnPressed.connect(self.enter)
        self.pin_edit.textChanged.connect(lambda _text: self._refresh_enabled())
        self.robot_combo.currentIndexChanged.connect(lambda _i: self._refresh_enabled())
        self._refresh_enabled()

    # --- feeding -------------------------------------------------------------------------------
    def set_robots(self, robots: Iterable[RobotSnapshot]) -> None:
        """List the robots awaiting a recipient (from a snapshot); keeps the current choice."""
        stations = {r.name: r.goal_id or "?" for r in robots if r.awaiting_recipient}
        if stations == self._stations:
            return
        current = self.robot_combo.currentData()
        self._stations = stations
        self.robot_combo.blockSignals(True)
        self.robot_combo.clear()
        for name, station in stations.items():
            self.robot_combo.addItem(f"{name} at {station}", name)
        index = self.robot_combo.findData(current)
        self.robot_combo.setCurrentIndex(index if index >= 0 else 0 if stations else -1)
        self.robot_combo.blockSignals(False)
        self._refresh_enabled()

    def choose_robot(self, name: str) -> bool:
        """Pick `name` (e.g. opened from its robot tab); False when it awaits no recipient."""
        index = self.robot_combo.findData(name)
        if index >= 0:
            self.robot_combo.setCurrentIndex(index)
        return index >= 0

    def awaiting_robots(self) -> list[str]:
        return [self.robot_combo.itemData(i) for i in range(self.robot_combo.count())]

    # --- entering ------------------------------------------------------------------------------
    def enter(self) -> None:
        """Emit `pin_entered` for a well-formed PIN (then clear the field), or say what is wrong."""
        robot = self.robot_combo.currentData()
        pin = self.pin_edit.text()
        who = self.who_edit.text().strip()
        if robot is None:
            self._show("No robot is awaiting a recipient.", _ERROR_STYLE)
            return
        if not (PIN_MIN_DIGITS <= len(pin) <= PIN_MAX_DIGITS):
            self._show(f"A PIN has {PIN_MIN_DIGITS} to {PIN_MAX_DIGITS} digits.", _ERROR_STYLE)
            return
        if not who:
            self._show("Give your name: it goes into the custody record.", _ERROR_STYLE)
            return
        self.pin_edit.clear()
        self._show(f"Checking the PIN on {robot}…", "")
        self.enter_button.setEnabled(False)
        self.pin_entered.emit(EnterPin(robot=robot, pin=pin, who=who))

    def show_result(self, result: PinResult) -> None:
        """The engine's answer to the last PIN entered."""
        style = _OK_STYLE if result.accepted else _WARN_STYLE if result.returning else _ERROR_STYLE
        self._show(result.message, style)
        self._refresh_enabled()

    def show_error(self, message: str) -> None:
        """The engine refused the entry (e.g. the robot no longer awaits a recipient)."""
        self._show(f"Not entered: {message}", _ERROR_STYLE)
        self._refresh_enabled()

    def result_text(self) -> str:
        return self.result_label.text()

    def _show(self, text: str, style: str) -> None:
        self.result_label.setStyleSheet(style)
        self.result_label.setText(text)

    def _refresh_enabled(self) -> None:
        has_robot = self.robot_combo.count() > 0
        self.none_label.setVisible(not has_robot)
        self.robot_combo.setEnabled(has_robot)
        self.pin_edit.setEnabled(has_robot)
        self.enter_button.setEnabled(has_robot and len(self.pin_edit.text()) >= PIN_MIN_DIGITS)
