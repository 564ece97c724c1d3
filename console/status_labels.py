"""The status bar's permanent labels: sim time and time of day, real-time factor, map frame rate."""

from __future__ import annotations

from datetime import datetime

from PySide6.QtWidgets import QLabel, QStatusBar, QWidget

from console.task_table_model import format_time_s


class StatusLabels:
    """Three labels added to `status` (objectNames ``simTimeLabel``, ``realTimeFactorLabel``, ``mapFpsLabel``)."""

    def __init__(self, status: QStatusBar, parent: QWidget) -> None:
        self.sim_time = QLabel("sim 0:00.0", parent)
        self.sim_time.setObjectName("simTimeLabel")
        self.sim_time.setToolTip("Sim time since this start · time of day")
        self.rtf = QLabel("×0.0", parent)
        self.rtf.setObjectName("realTimeFactorLabel")
        self.fps = QLabel("map 0 fps", parent)
        self.fps.setObjectName("mapFpsLabel")
        for label in (self.sim_time, self.rtf, self.fps):
            label.setMinimumWidth(110)
            status.addPermanentWidget(label)

    def show_sim_time(self, sim_time_s: float) -> None:
        """The latest snapshot's sim time, and the time of day now."""
        self.sim_time.setText(f"sim {format_time_s(sim_time_s)} · {datetime.now():%H:%M:%S}")

    def show_rates(self, real_time_factor: float, map_fps: float) -> None:
        self.rtf.setText(f"×{real_time_factor:.1f} real time")
        self.fps.setText(f"map {map_fps:.0f} fps")
