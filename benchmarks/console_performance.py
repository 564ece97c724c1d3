"""Console performance: 50 robots at 1x (map frame rate, GUI-thread worst stall), and a table of
10,000 tasks (insert, scroll, filter, sort, in-place updates). Prints JSON.

    python benchmarks/console_performance.py [--robots 50] [--seconds 15] [--tasks 10000]

Runs offscreen unless a display is set (under Xvfb it measures real X11 painting). The stall probe
is a 5 ms QTimer in the GUI thread: its worst lateness is the longest the GUI could not react.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import random
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
if not os.environ.get("DISPLAY"):
    os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")


class StallProbe:
    """A fast GUI-thread timer; records how late each tick fires."""

    def __init__(self, interval_ms: int = 5) -> None:
        from PySide6.QtCore import Qt, QTimer

        self.interval_s = interval_ms / 1000.0
        self.worst_s = 0.0
        self.lates: list[float] = []
        self._last = time.perf_counter()
        self._timer = QTimer()
        self._timer.setTimerType(Qt.TimerType.PreciseTimer)
        self._timer.timeout.connect(self._tick)
        self._timer.start(interval_ms)

    def _tick(self) -> None:
        now = time.perf_counter()
        late = max(0.0, now - self._last - self.interval_s)
        self._last = now
        self.lates.append(late)
        self.worst_s = max(self.worst_s, late)

    def stop(self) -> dict:
        self._timer.stop()
        lates = sorted(self.lates) or [0.0]
        return {"worst_stall_ms": round(self.worst_s * 1000, 1),
                "p99_stall_ms": round(lates[int(0.99 * (len(lates) - 1))] * 1000, 1),
                "median_stall_ms": round(lates[len(lates) // 2] * 1000, 2), "probe_ticks": len(self.lates)}


def spin(seconds: float) -> None:
    from PySide6.QtCore import QEventLoop, QTimer

    loop = QEventLoop()
    QTimer.singleShot(int(seconds * 1000), loop.quit)
    loop.exec()


def fleet_scenario(directory: Path, n_robots: int, seed: int = 1) -> Path:
    """The bundled hospital with `n_robots` TIAGo Base robots on free floor, each sent to a station."""
    import yaml

    from sim.maps.map_loader import load_map

    loaded = load_map("hospital", ROOT / "resources" / "scenarios")
    grid = loaded.grid
    free = ~grid.inflated(0.7)
    rng = random.Random(seed)
    iy, ix = free.nonzero()
    cells = list(zip(ix.tolist(), iy.tolist(), strict=True))
    rng.shuffle(cells)
    starts: list[tuple[float, float]] = []
    for cx, cy in cells:
        x, y = grid.cell_center(cx, cy)
        if all(math.hypot(x - a, y - b) >= 1.6 for a, b in starts):
            starts.append((x, y))
        if len(starts) == n_robots:
            break
    stations = list(loaded.stations)
    robots = [{"name": f"r{i:02d}", "model": "tiago_base", "start": {"x": round(x, 2), "y": round(y, 2), "yaw": 0.0}}
              for i, (x, y) in enumerate(starts)]
    tasks = [{"robot": r["name"], "goal": rng.choice(stations), "priority": rng.randint(0, 9), "task_type": "delivery",
              "at": round(rng.uniform(0, 5), 2)} for r in robots]
    path = directory / "fleet.yaml"
    path.write_text(yaml.safe_dump({"name": f"fleet of {len(robots)}", "map": "hospital", "robots": robots,
                                    "tasks": tasks, "options": {"max_sim_time": 3600}}, sort_keys=False))
    return path


def bench_fleet(n_robots: int, seconds: float) -> dict:
    from console.main_window import create_main_window

    with tempfile.TemporaryDirectory() as tmp:
        scenario = fleet_scenario(Path(tmp), n_robots)
        t0 = time.perf_counter()
        window = create_main_window(scenario, Path(tmp) / "tasks.sqlite3")
        startup_s = time.perf_counter() - t0
        if window.failure:
            raise SystemExit(window.failure)
        snapshots = []
        window.controller.snapshot_ready.connect(lambda s: snapshots.append((time.perf_counter(), s.sim_time_s)))
        spin(1.0)  # settle
        snapshots.clear()
        frames0, sim0, wall0 = window.map.frames_rendered, window.latest_snapshot.sim_time_s, time.perf_counter()
        probe = StallProbe()
        spin(seconds)
        stalls = probe.stop()
        wall = time.perf_counter() - wall0
        frames = window.map.frames_rendered - frames0
        sim = window.latest_snapshot.sim_time_s - sim0
        moving = sum(1 for r in window.latest_snapshot.robots if r.speed_mps > 0.01)
        t_close = time.perf_counter()
        window.close()
        close_s = time.perf_counter() - t_close
        return {"robots": len(window.robot_tabs), "speed_requested": 1.0, "wall_s": round(wall, 2),
                "real_time_factor": round(sim / wall, 3), "map_fps": round(frames / wall, 1),
                "snapshots_per_s": round(len(snapshots) / wall, 1), "robots_moving_at_end": moving,
                "startup_s": round(startup_s, 2), "close_s": round(close_s, 3), **stalls}


def bench_table(n_tasks: int) -> dict:
    from PySide6.QtCore import Qt
    from PySide6.QtWidgets import QApplication

    from console.task_table_model import TaskTableModel
    from console.tasks_view import TasksView
    from fsm.task import Task, TaskStatus

    rng = random.Random(2)
    robots = [f"r{i:02d}" for i in range(20)]
    statuses = list(TaskStatus)
    tasks = [Task(id=i, goal_id=f"station_{rng.randrange(17)}", task_type="delivery", robot_name=rng.choice(robots),
                  priority=rng.randrange(10), wait_time=rng.choice([None, 2.0, 5.0]), status=rng.choice(statuses),
                  assigned_at=i * 0.5, started_at=i * 0.5 + 1) for i in range(1, n_tasks + 1)]
    model = TaskTableModel()
    view = TasksView(model)
    view.resize(1100, 800)
    view.show()
    view.set_robots(robots)
    app = QApplication.instance()
    app.processEvents()
    out: dict = {"tasks": n_tasks}

    def timed(key, fn, repaint=True):
        t = time.perf_counter()
        fn()
        if repaint:
            view.table.viewport().repaint()
        app.processEvents()
        out[key] = round((time.perf_counter() - t) * 1000, 1)

    timed("insert_all_ms", lambda: model.upsert(tasks))
    bar = view.table.verticalScrollBar()

    def scroll():
        steps = 200
        for i in range(steps + 1):
            bar.setValue(bar.maximum() * i // steps)
            view.table.viewport().repaint()

    timed("scroll_top_to_bottom_200_pages_ms", scroll, repaint=False)
    out["scroll_per_page_ms"] = round(out["scroll_top_to_bottom_200_pages_ms"] / 201, 2)
    timed("filter_robot_ms", lambda: view.robot_filter.setCurrentIndex(view.robot_filter.findData("r07")))
    out["rows_after_robot_filter"] = view.proxy.rowCount()
    timed("filter_status_ms", lambda: view.status_filter.setCurrentIndex(view.status_filter.findData("pending")))
    out["rows_after_both_filters"] = view.proxy.rowCount()
    timed("clear_filters_ms", lambda: (view.robot_filter.setCurrentIndex(0), view.status_filter.setCurrentIndex(0)))
    timed("sort_by_priority_ms", lambda: view.table.sortByColumn(4, Qt.SortOrder.DescendingOrder))
    updates = [Task(**{**t.__dict__, "status": TaskStatus.COMPLETED, "finished_at": 9999.0})
               for t in rng.sample(tasks, min(500, len(tasks)))]
    timed("update_500_rows_in_place_ms", lambda: model.upsert(updates))
    view.close()
    return out


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robots", type=int, default=50)
    parser.add_argument("--seconds", type=float, default=15.0)
    parser.add_argument("--tasks", type=int, default=10_000)
    args = parser.parse_args()
    from console.app import ensure_application

    app = ensure_application()
    result = {"platform": app.platformName(), "fleet": bench_fleet(args.robots, args.seconds),
              "table": bench_table(args.tasks)}
    print(json.dumps(result, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
