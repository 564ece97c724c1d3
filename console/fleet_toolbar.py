"""The fleet toolbar: play/pause the simulation, its speed, and the big red emergency stop."""

from __future__ import annotations

from PySide6.QtCore import QSize, Signal
from PySide6.QtWidgets import (
    QComboBox,
    QLabel,
    QPushButton,
    QSizePolicy,
    QStyle,
    QToolBar,
    QToolButton,
    QWidget,
)

from console.sim_worker import SPEED_FACTORS

_ESTOP_STYLE = """
QPushButton#emergencyStopButton {
    background: #c62828; color: white; font-weight: bold; font-size: 15px;
    border: 2px solid #7f0000; border-radius: 6px; padding: 6px 18px;
}
QPushButton#emergencyStopButton:hover { background: #e53935; }
QPushButton#emergencyStopButton:checked { background: #ffb300; color: #212121; border-color: #7f4f00; }
"""
_ALERTS_STYLE = {True: "QToolButton { background: #c62828; color: white; font-weight: bold; border-radius: 4px;"
                       " padding: 4px 10px; }",
                 False: "QToolButton { padding: 4px 10px; }"}


def speed_label(factor: float) -> str:
    """``0.5x``, ``1x``, ``20x``."""
    return f"{factor:g}x"


class FleetToolbar(QToolBar):
    """Simulation controls that act on the whole fleet."""

    paused_changed = Signal(bool)
    """The operator paused (True) or resumed (False) the simulation."""
    speed_changed = Signal(float)
    """The operator chose a new speed factor (sim seconds per wall second)."""
    emergency_stop_changed = Signal(bool)
    """The operator engaged (True) or released (False) the emergency stop."""

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__("Simulation", parent)
        self.setObjectName("fleetToolbar")
        self.setMovable(False)
        self.setIconSize(QSize(22, 22))
        self.play_pause = QPushButton(self)
        self.play_pause.setObjectName("playPauseButton")
        self.play_pause.setCheckable(True)  # checked = paused
        self.play_pause.setMinimumWidth(150)
        self.speed_combo = QComboBox(self)
        self.speed_combo.setObjectName("speedCombo")
        self.speed_combo.setToolTip("Simulation speed (sim time per wall time)")
        for factor in SPEED_FACTORS:
            self.speed_combo.addItem(speed_label(factor), factor)
        self.speed_combo.setCurrentIndex(self.speed_combo.findData(1.0))
        self.emergency_stop = QPushButton(self)
        self.emergency_stop.setObjectName("emergencyStopButton")
        self.emergency_stop.setCheckable(True)
        self.emergency_stop.setStyleSheet(_ESTOP_STYLE)
        self.emergency_stop.setMinimumHeight(36)

        self.alerts_button = QToolButton(self)
        self.alerts_button.setObjectName("alertCountButton")
        self.alerts_button.setToolTip("Unacknowledged alerts: click to show them")
        self.roles_button = QToolButton(self)
        self.roles_button.setObjectName("rolesButton")
        self.roles_button.setText("Roles…")  # the window shows "<user> · <role>" here
        self.roles_button.setToolTip("You and your role; click for the roles: who is a supervisor and who an "
                                     "operator (only a supervisor may change them)")

        self.addWidget(self.play_pause)
        self.addWidget(QLabel("  Speed: ", self))
        self.addWidget(self.speed_combo)
        self.addWidget(QLabel("   ", self))
        self.addWidget(self.alerts_button)
        self.addWidget(self.roles_button)
        spacer = QWidget(self)
        spacer.setSizePolicy(QSizePolicy.Policy.Expanding, QSizePolicy.Policy.Preferred)
        self.spacer_action = self.addWidget(spacer)  # insertAction(spacer_action, ...) adds before the stop
        self.addWidget(self.emergency_stop)

        self.play_pause.toggled.connect(self._on_play_pause)
        self.speed_combo.currentIndexChanged.connect(lambda _i: self.speed_changed.emit(self.speed()))
        self.emergency_stop.toggled.connect(self._on_estop)
        self._show_play_pause(False)
        self._show_estop(False)

    def is_paused(self) -> bool:
        return self.play_pause.isChecked()

    def speed(self) -> float:
        return float(self.speed_combo.currentData())

    def set_speed(self, factor: float) -> bool:
        index = self.speed_combo.findData(float(factor))
        if index >= 0:
            self.speed_combo.setCurrentIndex(index)
        return index >= 0

    def set_alert_count(self, count: int) -> None:
        """Show how many alerts wait for an acknowledgement."""
        self.alerts_button.setText(f"⚠ {count} alert{'s' if count != 1 else ''}" if count else "No alerts")
        self.alerts_button.setStyleSheet(_ALERTS_STYLE[count > 0])

    def alert_count_text(self) -> str:
        return self.alerts_button.text()

    def set_emergency_stop_shown(self, engaged: bool) -> None:
        """Show the engine's emergency-stop state without emitting a request."""
        self.emergency_stop.blockSignals(True)
        self.emergency_stop.setChecked(engaged)
        self.emergency_stop.blockSignals(False)
        self._show_estop(engaged)

    def _on_play_pause(self, paused: bool) -> None:
        self._show_play_pause(paused)
        self.paused_changed.emit(paused)

    def _on_estop(self, engaged: bool) -> None:
        self._show_estop(engaged)
        self.emergency_stop_changed.emit(engaged)

    def _show_play_pause(self, paused: bool) -> None:
        icon = QStyle.StandardPixmap.SP_MediaPlay if paused else QStyle.StandardPixmap.SP_MediaPause
        self.play_pause.setIcon(self.style().standardIcon(icon))
        # "simulation", not just "Pause": a robot tab has its own "Pause <robot>"
        self.play_pause.setText("Run simulation" if paused else "Pause simulation")
        self.play_pause.setToolTip("Resume the simulation (the whole world)" if paused
                                   else "Freeze the whole simulation clock (every robot, every timer)")

    def _show_estop(self, engaged: bool) -> None:
        self.emergency_stop.setText("Release" if engaged else "EMERGENCY STOP")
        self.emergency_stop.setToolTip("Release the emergency stop (supervisors only, with a reason): "
                                       "every robot stays paused until you resume it" if engaged
                                       else "Halt every robot at the next step")
