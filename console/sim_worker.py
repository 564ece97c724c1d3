"""The worker thread that owns the simulation engine, and the GUI-side controller that drives it.

`SimWorker` is a QObject moved to a QThread with no parent. It builds the engine INSIDE that thread
(the pybullet client belongs to the thread that created it), steps it paced at real time × a speed
factor, and emits immutable snapshots at most `max_rate_hz` times a second. Snapshots it does not
emit are merged into the next one (their task updates and events are kept), so nothing is lost by
throttling. Commands reach the engine through `Engine.submit`; their outcome comes back as signals.

`SimController` lives in the GUI thread: it owns the thread and the worker, and its methods only
emit queued signals, so the GUI never calls the engine directly.
"""

from __future__ import annotations

import functools
import logging
import math
import sys
import time
from collections.abc import Callable, Iterable
from concurrent.futures import Future
from typing import Any

from PySide6.QtCore import QCoreApplication, QObject, Qt, QThread, QTimer, Signal, Slot

from fsm.config.errors import FleetInputError
from fsm.task import Task
from sim.contract.commands import Command
from sim.contract.engine_api import EngineAPI
from sim.contract.events import EngineEvent
from sim.contract.real_time import real_time_factor
from sim.contract.snapshot import Changes, Snapshot

log = logging.getLogger(__name__)

SPEED_FACTORS: tuple[float, ...] = (0.5, 1.0, 2.0, 5.0, 10.0, 20.0, 50.0)
"""The speed factors the toolbar offers (pause is separate)."""

GIL_SWITCH_INTERVAL_S = 0.001
"""How soon a thread waiting for the GIL gets it (see `SimController.start`)."""

MAX_WALL_PER_TICK_S = 0.1
"""Wall time one tick may make up for: a slow step lowers the achieved speed instead of
snowballing into ever longer steps that would freeze the worker (and a clean shutdown)."""


class SimWorker(QObject):
    """Owns an engine in its own thread; see the module docstring."""

    world_ready = Signal(object)
    """The engine exists; carries its static `WorldInfo`."""
    tasks_loaded = Signal(object)
    """Every task the engine knows at start (restored from the database); a list of `Task`."""
    snapshot_ready = Signal(object)
    """A new `Snapshot` (task updates and events merged since the previous one)."""
    command_applied = Signal(object, object)
    """A command was applied: (command, result — the Task or None)."""
    command_failed = Signal(object, str)
    """A command was refused: (command, one-line reason)."""
    failed = Signal(str)
    """The engine could not be built, or a step raised; the worker has stopped stepping."""
    stopped = Signal()
    """The engine is closed and the thread is about to finish."""

    def __init__(self, engine_factory: Callable[[], EngineAPI], *, max_rate_hz: float = 30.0,
                 tick_ms: int = 10, speed: float = 1.0, paused: bool = False) -> None:
        super().__init__()  # no parent: it is moved to its own thread
        self._engine_factory = engine_factory
        self._min_emit_interval_s = 1.0 / max_rate_hz
        self._tick_ms = tick_ms
        self._speed = float(speed)
        self._paused = bool(paused)
        self._engine: EngineAPI | None = None
        self._timer: QTimer | None = None
        self._backlog: list[Command] = []  # commands that arrived before the engine existed
        self._lidar: set[str] | None = None
        self._pending: Snapshot | None = None  # the latest snapshot not yet emitted (merged)
        self._pending_updates: dict[int, Task] = {}
        self._pending_events: list[EngineEvent] = []
        self._last_tick_s = 0.0
        self._last_emit_s = 0.0
        self._rtf_wall_start_s = 0.0
        self._rtf_sim_start_s = 0.0
        self._rtf = 0.0
        self._physics_dt_s = 0.0
        self._owed_s = 0.0  # sim time due but not yet stepped (less than one physics step)

    # --- slots, run in the worker thread -------------------------------------------------------
    @Slot()
    def start(self) -> None:
        """Build the engine and start stepping (connected to `QThread.started`)."""
        try:
            self._engine = self._engine_factory()
        except FleetInputError as exc:
            self.failed.emit(str(exc))
            return
        except Exception as exc:  # a bug or a broken installation: say so, keep the GUI alive
            log.exception("could not start the simulation engine")
            self.failed.emit(f"could not start the simulation: {type(exc).__name__}: {exc}")
            return
        engine = self._engine
        self._physics_dt_s = engine.world.physics_dt_s
        self.world_ready.emit(engine.world)
        self.tasks_loaded.emit(list(engine.all_tasks()))
        if self._lidar is not None:
            engine.set_lidar_robots(self._lidar)
        first = engine.snapshot().with_changes(engine.drain_changes())
        self._rtf_sim_start_s = first.sim_time_s
        self.snapshot_ready.emit(first)
        for command in self._backlog:
            self._submit_now(command)
        self._backlog.clear()
        now = time.perf_counter()
        self._last_tick_s = self._last_emit_s = self._rtf_wall_start_s = now
        self._timer = QTimer(self)
        self._timer.setTimerType(Qt.TimerType.PreciseTimer)
        self._timer.timeout.connect(self._tick)
        self._timer.start(self._tick_ms)

    @Slot(float)
    def set_speed(self, factor: float) -> None:
        """Sim seconds per wall second while running."""
        if not (factor > 0 and math.isfinite(factor)):
            raise ValueError(f"speed factor must be a positive number, got {factor!r}")
        self._speed = float(factor)
        self._restart_rtf_window()

    @Slot(bool)
    def set_paused(self, paused: bool) -> None:
        """Stop (True) or resume (False) advancing sim time; commands still apply while paused."""
        self._paused = bool(paused)
        self._last_tick_s = time.perf_counter()
        self._owed_s = 0.0
        self._restart_rtf_window()

    @Slot(object)
    def submit(self, command: Command) -> None:
        """Queue an operator command to the engine (applied at its next step)."""
        if self._engine is None:
            self._backlog.append(command)
        else:
            self._submit_now(command)

    @Slot(object)
    def set_lidar_robots(self, names: Iterable[str]) -> None:
        """Robots whose lidar rays go into snapshots."""
        self._lidar = set(names)
        if self._engine is not None:
            self._engine.set_lidar_robots(set(self._lidar))

    @Slot()
    def stop(self) -> None:
        """Stop stepping, close the engine, hand this object back to the GUI thread, end the thread."""
        if self._timer is not None:
            self._timer.stop()
            self._timer.deleteLater()
            self._timer = None
        if self._engine is not None:
            try:
                self._engine.close()
            except Exception:
                log.exception("closing the engine failed")
            self._engine = None
        self.stopped.emit()
        thread = QThread.currentThread()
        app = QCoreApplication.instance()
        if app is not None and thread is not app.thread():
            self.moveToThread(app.thread())  # so the GUI thread may delete it later
            thread.quit()

    # --- internals -----------------------------------------------------------------------------
    def _submit_now(self, command: Command) -> None:
        if self._engine is None:
            return
        try:
            future = self._engine.submit(command)
        except FleetInputError as exc:
            self.command_failed.emit(command, str(exc))
            return
        future.add_done_callback(functools.partial(self._command_done, command))
        if self._paused:
            self._advance(0.0, emit_now=True)  # step(0): apply the command, sim time stands still

    def _command_done(self, command: Command, future: Future[Any]) -> None:
        exc = future.exception()
        if exc is None:
            self.command_applied.emit(command, future.result())
        elif isinstance(exc, FleetInputError):
            self.command_failed.emit(command, str(exc))
        else:
            log.error("command %r raised", command, exc_info=exc)
            self.command_failed.emit(command, f"{type(exc).__name__}: {exc}")

    def _restart_rtf_window(self) -> None:
        self._rtf_wall_start_s = time.perf_counter()
        if self._pending is not None:
            self._rtf_sim_start_s = self._pending.sim_time_s
        elif self._engine is not None:
            self._rtf_sim_start_s = self._engine.snapshot().sim_time_s

    def _tick(self) -> None:
        now = time.perf_counter()
        wall_s = now - self._last_tick_s
        self._last_tick_s = now
        if self._paused or self._engine is None:
            return
        self._owed_s += min(wall_s, MAX_WALL_PER_TICK_S) * self._speed
        emit_now = now - self._last_emit_s >= self._min_emit_interval_s
        if self._physics_dt_s > 0:
            # whole physics steps only: the engine rounds any dt up to at least one step
            steps = int((self._owed_s + 1e-9) // self._physics_dt_s)
            if steps == 0:
                if emit_now:
                    self._emit_pending()
                return
            dt = steps * self._physics_dt_s
        else:
            dt = self._owed_s
        self._owed_s -= dt
        self._advance(dt, emit_now=emit_now)

    def _advance(self, dt_s: float, *, emit_now: bool) -> None:
        if self._engine is None:
            return
        try:
            snap = self._engine.step(dt_s)
        except Exception as exc:
            log.exception("simulation step failed")
            if self._timer is not None:
                self._timer.stop()
            self.failed.emit(f"the simulation stopped: {type(exc).__name__}: {exc}")
            return
        changes = self._engine.drain_changes()
        for task in changes.task_updates:
            self._pending_updates.pop(task.id, None)
            self._pending_updates[task.id] = task
        self._pending_events.extend(changes.events)
        self._pending = snap
        if emit_now:
            self._emit_pending()

    def _emit_pending(self) -> None:
        snap = self._pending
        if snap is None:
            return
        now = time.perf_counter()
        wall = now - self._rtf_wall_start_s
        if wall >= 0.5:  # the factor achieved over the last half second or more
            self._rtf = real_time_factor(snap.sim_time_s - self._rtf_sim_start_s, wall)
            self._rtf_wall_start_s, self._rtf_sim_start_s = now, snap.sim_time_s
        elif self._paused:
            self._rtf = 0.0
        merged = snap.with_changes(Changes(tuple(self._pending_updates.values()), tuple(self._pending_events)),
                                   real_time_factor=self._rtf)
        self._pending = None
        self._pending_updates = {}
        self._pending_events = []
        self._last_emit_s = now
        self.snapshot_ready.emit(merged)


class SimController(QObject):
    """GUI-thread handle on a `SimWorker` in its own thread (the only way the GUI reaches the engine).

    It re-emits the worker's signals from the GUI thread (queued), so anything may connect to
    them, plain Python callables included, without running in the worker thread."""

    world_ready = Signal(object)
    """As `SimWorker.world_ready`, in the GUI thread."""
    tasks_loaded = Signal(object)
    """As `SimWorker.tasks_loaded`, in the GUI thread."""
    snapshot_ready = Signal(object)
    """As `SimWorker.snapshot_ready`, in the GUI thread."""
    command_applied = Signal(object, object)
    """As `SimWorker.command_applied`, in the GUI thread."""
    command_failed = Signal(object, str)
    """As `SimWorker.command_failed`, in the GUI thread."""
    failed = Signal(str)
    """As `SimWorker.failed`, in the GUI thread."""
    stopped = Signal()
    """As `SimWorker.stopped`, in the GUI thread."""

    _speed_requested = Signal(float)
    _paused_requested = Signal(bool)
    _command_requested = Signal(object)
    _lidar_requested = Signal(object)
    _stop_requested = Signal()

    def __init__(self, engine_factory: Callable[[], EngineAPI], parent: QObject | None = None,
                 **worker_options: Any) -> None:
        super().__init__(parent)
        self.worker = SimWorker(engine_factory, **worker_options)
        self._thread = QThread()  # no parent; this controller waits for it before letting go
        self._thread.setObjectName("SimWorkerThread")
        self.worker.moveToThread(self._thread)
        self._thread.started.connect(self.worker.start)
        queued = Qt.ConnectionType.QueuedConnection
        self._speed_requested.connect(self.worker.set_speed, queued)
        self._paused_requested.connect(self.worker.set_paused, queued)
        self._command_requested.connect(self.worker.submit, queued)
        self._lidar_requested.connect(self.worker.set_lidar_robots, queued)
        self._stop_requested.connect(self.worker.stop, queued)
        for name in ("world_ready", "tasks_loaded", "snapshot_ready", "command_applied", "command_failed", "failed",
                     "stopped"):
            getattr(self.worker, name).connect(getattr(self, name), queued)
        self._stopping = False

    def start(self) -> None:
        """Start the thread; the worker builds the engine there and emits `world_ready`."""
        # The engine is CPU-bound Python holding the GIL; by default a waiting thread gets it back
        # only after 5 ms, for every GIL hand-over the GUI makes (each Qt call). At 1 ms the map
        # of 50 robots stalls the GUI three times less (benchmarks/console_performance.py).
        sys.setswitchinterval(min(sys.getswitchinterval(), GIL_SWITCH_INTERVAL_S))
        self._thread.start()

    def is_running(self) -> bool:
        return self._thread.isRunning()

    def set_speed(self, factor: float) -> None:
        self._speed_requested.emit(float(factor))

    def set_paused(self, paused: bool) -> None:
        self._paused_requested.emit(bool(paused))

    def submit(self, command: Command) -> None:
        self._command_requested.emit(command)

    def set_lidar_robots(self, names: set[str]) -> None:
        self._lidar_requested.emit(set(names))

    def stop(self, timeout_ms: int = 2000) -> bool:
        """Ask the worker to close the engine and end its thread; wait up to `timeout_ms`.
        True when the thread has finished."""
        if not self._thread.isRunning():
            return True
        if not self._stopping:
            self._stopping = True
            self._stop_requested.emit()
        finished = self._thread.wait(timeout_ms)
        if not finished:
            log.warning("the simulation thread did not stop within %d ms", timeout_ms)
        return finished
