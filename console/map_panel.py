"""The map with its controls: follow a robot, show lidar rays, fit the whole map, state legend."""

from __future__ import annotations

from PySide6.QtCore import Signal
from PySide6.QtWidgets import QCheckBox, QComboBox, QHBoxLayout, QLabel, QPushButton, QVBoxLayout, QWidget

from console.map_view import FleetMapView
from console.state_colors import STATE_COLORS

NOBODY = "Nobody"


class MapPanel(QWidget):
    """The map with its controls: follow a robot, show lidar rays, fit the whole map, state legend."""

    lidar_robots_changed = Signal(object)
    """The set of robots whose lidar rays the map wants in snapshots."""

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.setObjectName("mapPanel")
        self.view = FleetMapView(self)
        self.follow_combo = QComboBox(self)
        self.follow_combo.setObjectName("mapFollowCombo")
        self.follow_combo.addItem(NOBODY, None)
        self.lidar_check = QCheckBox("Lidar rays", self)
        self.lidar_check.setObjectName("mapLidarCheck")
        self.fit_button = QPushButton("Fit map", self)
        self.fit_button.setObjectName("mapFitButton")
        legend = QLabel(self)
        legend.setObjectName("mapLegend")
        legend.setText(" ".join(
            f"<span style='background:{c}; color:{c};'>&nbsp;&nbsp;&nbsp;</span>"
            f"&nbsp;{s.replace('_', ' ').lower()}&nbsp;&nbsp;"
            for s, c in STATE_COLORS.items()) + "<span style='color:#d84315'><b>━</b></span>&nbsp;gives way to")
        legend.setWordWrap(True)
        self.legend = legend

        controls = QHBoxLayout()
        controls.addWidget(QLabel("<b>Live map</b>", self))
        controls.addStretch(1)
        follow_label = QLabel("&Follow:", self)
        follow_label.setBuddy(self.follow_combo)
        controls.addWidget(follow_label)
        controls.addWidget(self.follow_combo)
        controls.addWidget(self.lidar_check)
        controls.addWidget(self.fit_button)
        layout = QVBoxLayout(self)
        layout.setContentsMargins(0, 0, 0, 0)
        layout.addLayout(controls)
        layout.addWidget(self.view, 1)
        layout.addWidget(legend)
        self._robots: list[str] = []

        self.follow_combo.currentIndexChanged.connect(self._follow_changed)
        self.lidar_check.toggled.connect(self._lidar_toggled)
        self.fit_button.clicked.connect(self.view.fit)

    def set_robots(self, names: list[str]) -> None:
        self._robots = list(names)
        self.follow_combo.blockSignals(True)
        self.follow_combo.clear()
        self.follow_combo.addItem(NOBODY, None)
        for name in names:
            self.follow_combo.addItem(name, name)
        self.follow_combo.blockSignals(False)

    def lidar_robots(self) -> set[str]:
        """Whose rays to show: the followed robot, or every robot when following nobody."""
        if not self.lidar_check.isChecked():
            return set()
        follow = self.view.follow()
        return {follow} if follow else set(self._robots)

    def _follow_changed(self) -> None:
        self.view.set_follow(self.follow_combo.currentData())
        if self.lidar_check.isChecked():
            self.lidar_robots_changed.emit(self.lidar_robots())

    def _lidar_toggled(self, on: bool) -> None:
        self.view.set_lidar_visible(on)
        self.lidar_robots_changed.emit(self.lidar_robots())
