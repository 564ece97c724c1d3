"""`EventOutbox`: the task manager's observers, and delivery of its events to them in commit order.

If an observer calls back into the manager (a robot state machine starting its next task on
"assigned"), the new change's events are queued behind the ones still being delivered, so every
observer sees the same order. A failing observer is logged; the others are still called.
"""

from __future__ import annotations

import logging
import threading
from collections import deque
from collections.abc import Callable

from fsm.fleet_events import FleetEvent

__all__ = ["EventOutbox", "Observer"]

logger = logging.getLogger(__name__)

Observer = Callable[[FleetEvent], None]


class EventOutbox:
    """Observers of committed changes; `lock` guards subscribing (the manager's lock)."""

    def __init__(self, lock: threading.RLock) -> None:
        self._lock = lock
        self._observers: list[Observer] = []
        self._outbox: deque[FleetEvent] = deque()
        self._dispatching = False

    def subscribe(self, callback: Observer) -> Callable[[], None]:
        """Call `callback(event)` after every committed change; returns an unsubscribe function."""
        with self._lock:
            self._observers.append(callback)

        def unsubscribe() -> None:
            with self._lock:
                if callback in self._observers:
                    self._observers.remove(callback)
        return unsubscribe

    def emit(self, events: list[FleetEvent]) -> None:
        """Deliver `events` to every observer, after any still being delivered."""
        self._outbox.extend(events)
        if self._dispatching:
            return  # an observer called back into us; the outer loop delivers these next
        self._dispatching = True
        try:
            while self._outbox:
                event = self._outbox.popleft()
                for callback in list(self._observers):
                    try:
                        callback(event)
                    except Exception:
                        logger.exception("fleet observer %r failed on %s event", callback,
                                         event.kind)
        finally:
            self._dispatching = False
