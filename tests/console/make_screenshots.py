"""Regenerate docs/screenshots/*.png: the console on the paper's scenario, caught during a YIELD,
at 1600x1000 and at 1280x720 (the smallest screen it is laid out for).

    xvfb-run -s "-screen 0 1600x1000x24" python tests/console/make_screenshots.py [OUT_DIR]

(offscreen works too: QT_QPA_PLATFORM=offscreen). Not a test: a script that drives the real engine.
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def spin(predicate, timeout_s: float) -> bool:
    from console.app import _spin_until

    return _spin_until(predicate, timeout_s)


def main(out_dir: Path) -> int:
    from PySide6.QtCore import QSettings

    from console.app import ensure_application
    from console.main_window import create_main_window

    app = ensure_application()
    out_dir.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        # the operator's saved geometry and splitters must not shape the pictures
        QSettings.setPath(QSettings.Format.IniFormat, QSettings.Scope.UserScope, str(Path(tmp) / "settings"))
        window = create_main_window(ROOT / "resources" / "scenarios" / "paper.yaml", Path(tmp) / "tasks.sqlite3")
        window.resize(1600, 1000)
        if window.failure:
            print(window.failure, file=sys.stderr)
            return 1
        window.toolbar.set_speed(5.0)
        # a few operator tasks on top of the scenario's, so that the table and queues have rows
        form = window.form
        for robot, station, prio, wait in (("tiago_1", "lab", 6, ""), ("tiago_2", "reception", 8, "4"),
                                           ("tiago_1", "ward_d", 1, "2"), ("ridgeback_1", "admissions", 4, "")):
            form.set_robot(robot)
            form.set_station(station)
            form.priority_combo.setCurrentIndex(form.priority_combo.findData(prio))
            form.wait_edit.setText(wait)
            form.send()
            if form.confirmation_text():  # a robot parked at the station: send anyway
                form.confirm_button.click()
        form.wait_edit.setText("soon")
        form.send()  # shows the inline refusal in the main-tab screenshot

        def yielding():
            snap = window.latest_snapshot
            return snap is not None and any(r.state == "YIELD" for r in snap.robots)

        if not spin(yielding, 120):
            print("no YIELD happened", file=sys.stderr)
        window.toolbar.play_pause.setChecked(True)  # freeze the moment
        spin(lambda: False, 0.5)
        snap = window.latest_snapshot
        yielder = next((r for r in snap.robots if r.state == "YIELD"), snap.robots[0])
        window.map_panel.lidar_check.setChecked(True)
        window.map_panel.follow_combo.setCurrentIndex(window.map_panel.follow_combo.findData(yielder.name))
        window.map.getPlotItem().getViewBox().setRange(xRange=(yielder.x_m - 7, yielder.x_m + 7),
                                                       yRange=(yielder.y_m - 6, yielder.y_m + 6), padding=0)
        window.toolbar.play_pause.setChecked(False)
        spin(lambda: False, 0.4)
        window.toolbar.play_pause.setChecked(True)
        spin(lambda: False, 0.5)
        window.map_panel.grab().save(str(out_dir / "map_yield.png"))
        window.tabs.setCurrentIndex(0)
        spin(lambda: False, 0.3)
        window.grab().save(str(out_dir / "main_tab.png"))
        window.tabs.setCurrentWidget(window.robot_tab(yielder.name))
        spin(lambda: False, 0.3)
        window.grab().save(str(out_dir / "robot_tab.png"))
        window.resize(1280, 720)
        window.fit_map_height()
        window.side_tabs.setCurrentWidget(window.alerts)
        spin(lambda: False, 0.5)
        window.grab().save(str(out_dir / "robot_tab_1280x720.png"))
        window.tabs.setCurrentIndex(0)
        window.side_tabs.setCurrentWidget(window.notifications)
        window.toolbar.emergency_stop.setChecked(True)
        spin(lambda: window.emergency_banner.isVisible(), 5)
        spin(lambda: False, 0.5)
        window.grab().save(str(out_dir / "main_tab_1280x720_emergency_stop.png"))
        window.close()
        print(f"screenshots in {out_dir} ({yielder.name} yielding to {yielder.giving_way_to})")
    app.quit()
    return 0


if __name__ == "__main__":
    sys.exit(main(Path(sys.argv[1]) if len(sys.argv) > 1 else ROOT / "docs" / "screenshots"))
