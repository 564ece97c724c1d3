"""The Qt application around the main window: start-up, the event loop, and the smoke test."""

from __future__ import annotations

import logging
import os
import sys
import time
from collections.abc import Callable
from typing import TYPE_CHECKING

from PySide6.QtCore import QEventLoop, QTimer
from PySide6.QtWidgets import QApplication

from console.xcb_libraries import check_xcb_libraries

if TYPE_CHECKING:
    from console.main_window import MainWindow

log = logging.getLogger(__name__)


def ensure_application(offscreen: bool = False) -> QApplication:
    """The process's QApplication (made on first use; `offscreen` picks the headless platform).

    Before Qt starts on X11, the libraries of its xcb plugin are checked: a missing one raises
    `MissingSystemLibraries` naming the `apt install` that fixes it (Qt itself would abort)."""
    if offscreen:
        os.environ["QT_QPA_PLATFORM"] = "offscreen"
    app = QApplication.instance()
    if app is None:
        check_xcb_libraries()
        app = QApplication(sys.argv[:1])
        app.setApplicationName("hospital-fleet")
        app.setApplicationDisplayName("hospital-fleet console")
        app.setOrganizationName("hospital-fleet")
    return app  # type: ignore[return-value]


def _spin_until(predicate: Callable[[], object], timeout_s: float) -> bool:
    """Process events until `predicate()` or the timeout; True when it came true."""
    deadline = time.monotonic() + timeout_s
    loop = QEventLoop()
    while not predicate():
        if time.monotonic() > deadline:
            return False
        QTimer.singleShot(20, loop.quit)
        loop.exec()
    return True


def run_smoke_test(window: MainWindow, sim_seconds: float = 3.0, timeout_s: float = 90.0) -> int:
    """Assign a task through the form, run `sim_seconds` of sim time fast, close; 0 when all went well."""
    if window.failure:
        print(f"smoke test: the simulation did not start: {window.failure}", file=sys.stderr)
        window.close()
        return 1
    window.toolbar.set_speed(10.0)
    start_rows = window.model.rowCount()
    window.form.send_button.click()
    if window.form.confirmation_text():  # e.g. a robot parked at the first station: send anyway
        window.form.confirm_button.click()
    made = _spin_until(lambda: window.model.rowCount() > start_rows or window.failure, timeout_s)
    start_time = window.latest_snapshot.sim_time_s if window.latest_snapshot else 0.0
    ran = made and _spin_until(
        lambda: window.failure or (window.latest_snapshot is not None
                                   and window.latest_snapshot.sim_time_s >= start_time + sim_seconds), timeout_s)
    problem = window.failure or (None if made else "no task was made") or (None if ran else "sim time did not advance")
    tasks = window.model.tasks()
    window.close()
    stopped = not window.controller.is_running()
    if problem or not stopped:
        print(f"smoke test failed: {problem or 'the simulation thread did not stop'}", file=sys.stderr)
        return 1
    last, snap = tasks[-1], window.latest_snapshot
    sim_s = snap.sim_time_s if snap is not None else 0.0
    print(f"smoke test passed: task {last.id} {last.status.value}, {sim_s:.1f} sim s, window closed cleanly")
    return 0
