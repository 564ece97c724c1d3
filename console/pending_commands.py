"""Operator commands sent to the engine and not yet answered: who sent each, which alert an
acknowledgement is for, how many emergency-stop requests are on their way."""

from __future__ import annotations

from PySide6.QtCore import QObject

from sim.contract.commands import AcknowledgeAlert, Command, EmergencyStop, ReleaseEmergencyStop


class PendingCommands:
    """The window's book of commands in flight (keyed by the command object's identity)."""

    def __init__(self) -> None:
        self._origins: dict[int, tuple[Command, QObject | None]] = {}  # id(command) -> (command, widget that sent it)
        self._estop_requests = 0
        self._ack_keys: dict[int, tuple[str, AcknowledgeAlert]] = {}  # id(AcknowledgeAlert) -> (alert key, command)

    def add(self, command: Command, origin: QObject | None) -> None:
        """`origin` sent `command`; its outcome goes back there."""
        self._origins[id(command)] = (command, origin)

    def add_emergency_stop_request(self) -> None:
        """The operator engaged or released the stop: the engine's state lags until it answers."""
        self._estop_requests += 1

    def add_acknowledgement(self, command: AcknowledgeAlert, alert_key: str) -> None:
        """`command` acknowledges the alert `alert_key`."""
        self._ack_keys[id(command)] = (alert_key, command)

    def emergency_stop_in_flight(self) -> bool:
        """An emergency-stop request of the operator is on its way (the engine's state is older)."""
        return self._estop_requests != 0

    def settle(self, command: Command) -> tuple[QObject | None, str | None]:
        """The engine answered `command`: forget it; returns (the widget that sent it, the alert key
        of an acknowledgement), each None when unknown."""
        _, origin = self._origins.pop(id(command), (None, None))
        if isinstance(command, (EmergencyStop, ReleaseEmergencyStop)):
            self._estop_requests = max(0, self._estop_requests - 1)
        key = None
        if isinstance(command, AcknowledgeAlert):
            key, _ = self._ack_keys.pop(id(command), (None, None))
        return origin, key
