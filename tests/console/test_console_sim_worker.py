"""The worker: engine built in its own thread, paced steps, throttled and merged snapshots,
commands through Engine.submit with their outcome as signals, clean stop."""

from __future__ import annotations

import threading
import time

import pytest
from fakes import FakeEngine

from console.sim_worker import SimController, SimWorker
from sim.contract.commands import AssignTask, CancelTask


def test_engine_is_built_and_stepped_in_the_worker_thread(qtbot, fake_factory):
    controller = SimController(fake_factory)
    worker = controller  # the GUI-thread relay of the worker's signals
    with qtbot.waitSignals([worker.world_ready, worker.tasks_loaded, worker.snapshot_ready], timeout=5000):
        controller.start()
    try:
        engine = fake_factory.engines[0]
        assert engine.owner != threading.get_ident()
        qtbot.waitUntil(lambda: len(engine.step_calls) > 3, timeout=5000)
    finally:
        assert controller.stop()
    assert engine.closed
    assert not controller.is_running()


def test_stop_is_quick_and_hands_the_worker_back(qtbot, fake_factory):
    controller = SimController(fake_factory)
    with qtbot.waitSignal(controller.world_ready, timeout=5000):
        controller.start()
    controller.set_speed(50.0)
    qtbot.waitUntil(lambda: fake_factory.engines[0].sim_time_s > 1.0, timeout=5000)
    t0 = time.perf_counter()
    with qtbot.waitSignal(controller.stopped, timeout=2000):
        assert controller.stop()
    assert time.perf_counter() - t0 < 2.0
    assert controller.worker.thread() is controller.thread()


def test_commands_come_back_as_signals(qtbot, fake_factory):
    controller = SimController(fake_factory)
    worker = controller
    with qtbot.waitSignal(worker.world_ready, timeout=5000):
        controller.start()
    try:
        good = AssignTask("tiago_1", "S1", 5, "delivery")
        with qtbot.waitSignal(worker.command_applied, timeout=5000) as blocker:
            controller.submit(good)
        command, result = blocker.args
        assert command is good and result.id == 1 and result.goal_id == "S1"
        bad = AssignTask("tiago_1", "S99", 5, "delivery")
        with qtbot.waitSignal(worker.command_failed, timeout=5000) as blocker:
            controller.submit(bad)
        assert blocker.args[0] is bad and "unknown station 'S99'" in blocker.args[1]
    finally:
        controller.stop()


def test_a_broken_engine_reports_failed_not_a_crash(qtbot):
    from fsm.config.errors import ConfigError

    def broken():
        raise ConfigError("unknown map 'nowhere'", file="s.yaml", line=3, field="map")

    controller = SimController(broken)
    with qtbot.waitSignal(controller.failed, timeout=5000) as blocker:
        controller.start()
    assert blocker.args == ["s.yaml:3: map: unknown map 'nowhere'"]
    assert controller.stop()


class _Direct:
    """A worker driven in this thread (the 'synchronous mode' of STYLE.md) with a FakeEngine."""

    def __init__(self, qtbot, **options):
        self.engine = None

        def factory():
            self.engine = FakeEngine()
            return self.engine

        self.worker = SimWorker(factory, **options)
        self.snapshots = []
        self.worker.snapshot_ready.connect(self.snapshots.append)
        self.worker.start()

    def close(self):
        self.worker.stop()


@pytest.fixture
def direct(qtbot):
    d = _Direct(qtbot)
    yield d
    d.close()


def test_pacing_follows_the_speed_factor(qtbot, direct):
    t0 = time.perf_counter()
    qtbot.waitUntil(lambda: direct.engine.sim_time_s >= 0.5, timeout=5000)
    wall = time.perf_counter() - t0
    assert wall >= 0.3  # at 1x, half a sim second takes about half a wall second
    direct.worker.set_speed(20.0)
    start_sim, t0 = direct.engine.sim_time_s, time.perf_counter()
    qtbot.waitUntil(lambda: direct.engine.sim_time_s - start_sim >= 4.0, timeout=5000)
    assert time.perf_counter() - t0 < 1.5


def test_only_whole_physics_steps_are_asked_for(qtbot, direct):
    direct.worker.set_speed(0.5)
    qtbot.waitUntil(lambda: len(direct.engine.step_calls) >= 5, timeout=5000)
    dt = direct.engine.world.physics_dt_s
    assert all(abs(c / dt - round(c / dt)) < 1e-6 and c > 0 for c in direct.engine.step_calls)


def test_snapshots_are_throttled_and_merged(qtbot):
    d = _Direct(qtbot, max_rate_hz=5.0, tick_ms=5)
    try:
        d.worker.set_speed(10.0)
        for station in ("S1", "S2", "S3", "S4"):
            d.worker.submit(AssignTask("tiago_1", station, 5, "delivery"))
        qtbot.waitUntil(lambda: d.engine.sim_time_s > 2.0, timeout=5000)
        d.worker.submit(CancelTask(4))
        d.snapshots.clear()
        t0 = time.perf_counter()
        qtbot.wait(1000)
        rate = len(d.snapshots) / (time.perf_counter() - t0)
        assert rate <= 6.5
        assert len(d.engine.step_calls) > 3 * len(d.snapshots)  # many steps per emitted snapshot
        seen = {t.id for s in d.snapshots for t in s.task_updates}
        assert 4 in seen  # the cancel's update survived the merging
        events = [e for s in d.snapshots for e in s.events if e.kind == "state"]
        times = [e.t_s for e in events]
        assert times == sorted(times)
    finally:
        d.close()


def test_pause_stops_time_but_commands_still_apply(qtbot, direct):
    qtbot.waitUntil(lambda: direct.engine.sim_time_s > 0.2, timeout=5000)
    direct.worker.set_paused(True)
    frozen = direct.engine.sim_time_s
    qtbot.wait(200)
    assert direct.engine.sim_time_s == frozen
    applied = []
    direct.worker.command_applied.connect(lambda c, r: applied.append(r))
    direct.worker.submit(AssignTask("tiago_2", "S2", 3, "pickup"))
    qtbot.waitUntil(lambda: bool(applied), timeout=2000)
    assert direct.engine.sim_time_s <= frozen + direct.engine.world.physics_dt_s + 1e-9
    direct.worker.set_paused(False)
    qtbot.waitUntil(lambda: direct.engine.sim_time_s > frozen + 0.2, timeout=5000)


def test_real_time_factor_is_measured(qtbot, direct):
    direct.worker.set_speed(5.0)
    qtbot.waitUntil(lambda: bool(direct.snapshots) and direct.snapshots[-1].real_time_factor > 0, timeout=5000)
    qtbot.wait(700)
    assert 2.5 < direct.snapshots[-1].real_time_factor < 7.5
