"""Python's cyclic garbage collection kept on the GUI thread while a simulation worker runs.

With automatic collection on, a collection can start in whichever thread happens to allocate;
in the simulation worker it may free Qt objects left over from closed windows and dialogs, and
PySide6 then hands their deletion to the GUI thread while holding a Qt lock the GUI thread is
waiting for: both threads stop for good (seen in the console tests: the worker parsing the map,
the GUI thread in its map timer). pyqtgraph's `GarbageCollector` turns automatic collection off
and collects on a GUI-thread timer instead; it is held for as long as any window's worker runs,
and automatic collection comes back, after a last collection on the GUI thread, when the last
one stops.
"""

from __future__ import annotations

import gc

from pyqtgraph.util.garbage_collector import GarbageCollector

#: how often the GUI thread collects while a worker runs [s]
COLLECT_EVERY_S = 1.0

_holders = 0
_collector: GarbageCollector | None = None


def hold() -> None:
    """A worker thread is about to start: collect on the GUI thread only (call from it)."""
    global _holders, _collector
    _holders += 1
    if _collector is None:
        _collector = GarbageCollector(interval=COLLECT_EVERY_S)


def release() -> None:
    """A worker thread has stopped: the last one back restores automatic collection."""
    global _holders, _collector
    if _holders == 0:
        return
    _holders -= 1
    if _holders == 0 and _collector is not None:
        _collector.timer.stop()
        _collector = None
        gc.collect()
        gc.enable()


def held() -> bool:
    """Whether collection is kept on the GUI thread now."""
    return _collector is not None
