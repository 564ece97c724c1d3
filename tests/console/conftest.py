"""Console test fixtures: a `make_console` factory that owns cleanup, and a guard against dangling
QThreads (napari's `_dangling_qthreads` idea): a test that leaves a QThread running fails."""

from __future__ import annotations

from pathlib import Path

import pytest

pytest.register_assert_rewrite("console_behaviour")  # the shared suite's asserts explain themselves

from fakes import FakeEngine  # noqa: E402
from PySide6.QtCore import QThread  # noqa: E402

HERE = Path(__file__).parent
# The offscreen platform plugin warns on every top-level window with size constraints; it is the
# headless plugin talking, not the console (under X11 it does not appear).
OFFSCREEN_NOISE = r"This plugin does not support propagateSizeHints\(\)"


def pytest_collection_modifyitems(config, items) -> None:
    for item in items:
        if HERE in Path(str(item.path)).parents:
            item.add_marker(pytest.mark.qt_log_ignore(OFFSCREEN_NOISE))


@pytest.fixture(autouse=True)
def private_settings(tmp_path):
    """Each test keeps the console's QSettings (geometry, splitters) in its own folder."""
    from PySide6.QtCore import QSettings

    QSettings.setPath(QSettings.Format.IniFormat, QSettings.Scope.UserScope, str(tmp_path / "settings"))
    yield tmp_path / "settings"


@pytest.fixture(autouse=True)
def no_dangling_qthreads(monkeypatch):
    """Fail the test if a QThread it started is still running at its end."""
    started: list[QThread] = []
    original = QThread.start

    def tracking_start(self, *args, **kwargs):
        started.append(self)
        return original(self, *args, **kwargs)

    monkeypatch.setattr(QThread, "start", tracking_start)
    yield started
    monkeypatch.setattr(QThread, "start", original)
    running = [t for t in started if t.isRunning()]
    for t in running:  # do not leave them behind for the next test either
        t.quit()
        t.wait(5000)
    assert not running, f"{len(running)} QThread(s) still running after the test: {[t.objectName() for t in running]}"


@pytest.fixture
def make_console(qtbot):
    """``make_console(engine_factory=None, scenario=None, db=None, **worker_options)`` -> a ready
    MainWindow; every window made is closed (and its worker thread checked) at the end."""
    from console.main_window import create_main_window

    windows = []

    def make(engine_factory=None, *, scenario=None, db=None, allow_failure=False, **worker_options):
        window = create_main_window(scenario, db, engine_factory=engine_factory, worker_options=worker_options)
        windows.append(window)
        if not allow_failure:
            assert window.failure is None, window.failure
        return window

    yield make
    for window in windows:
        window.close()
        assert not window.controller.is_running(), "the worker thread outlived its window"
        window.deleteLater()


@pytest.fixture
def fake_store(tmp_path) -> Path:
    """The task database the fake engines of one test share (it survives their "restarts")."""
    return tmp_path / "fake_tasks.sqlite3"


@pytest.fixture
def fake_factory(fake_store):
    """A factory building FakeEngines on one shared store; `.engines` lists those built."""

    class Factory:
        def __init__(self) -> None:
            self.engines: list[FakeEngine] = []
            self.kwargs: dict = {}

        def __call__(self) -> FakeEngine:
            engine = FakeEngine(store_path=fake_store, **self.kwargs)
            self.engines.append(engine)
            return engine

    return Factory()
