"""Garbage collection stays on the GUI thread while a simulation worker runs (a collection in the
worker that frees Qt objects deadlocked the console tests: the worker parsing the map waited for
the GIL inside a QObject destructor, the GUI thread waited for that object's lock)."""

from __future__ import annotations

import gc
import weakref

import pytest

from console import gui_thread_gc


@pytest.fixture(autouse=True)
def automatic_gc_afterwards():
    yield
    while gui_thread_gc.held():
        gui_thread_gc.release()
    gc.enable()


class _Cycle:
    def __init__(self) -> None:
        self.me = self


def test_automatic_collection_is_off_while_held_and_back_after_the_last_release(qtbot):
    assert gc.isenabled()
    gui_thread_gc.hold()
    gui_thread_gc.hold()  # a second window
    assert not gc.isenabled() and gui_thread_gc.held()
    gui_thread_gc.release()
    assert not gc.isenabled(), "one window still runs its worker"
    gui_thread_gc.release()
    assert gc.isenabled() and not gui_thread_gc.held()
    gui_thread_gc.release()  # one too many: harmless
    assert gc.isenabled()


def test_while_held_the_gui_thread_timer_collects_cycles(qtbot):
    gui_thread_gc.hold()
    dead = []
    for _ in range(3 * gc.get_threshold()[0]):  # enough new objects for a generation-0 collection
        c = _Cycle()
        weakref.finalize(c, dead.append, True)
        del c
    assert not dead  # nothing collects them by itself now ...
    qtbot.waitUntil(lambda: bool(dead), timeout=5000)  # ... the timer does, on this thread


def test_a_console_window_holds_it_while_its_worker_runs(make_console):
    window = make_console()
    assert window.controller.is_running() and not gc.isenabled()
    assert window.shutdown()
    assert gc.isenabled()
