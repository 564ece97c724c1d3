"""The main window's size and splitter positions: fitted to the screen, remembered per user."""

from __future__ import annotations

from collections.abc import Sequence

from PySide6.QtCore import QByteArray, QRect, QSettings, Qt
from PySide6.QtWidgets import QMainWindow, QSplitter, QWidget

from console.map_panel import MapPanel

PREFERRED_SIZE_PX = (1600, 1000)
"""The window's smallest size on a screen with room for it; smaller screens get their available area."""
BIG_SCREEN_SHARE = 0.9
"""On a screen bigger than that, the window takes this share of it."""
SETTINGS_GROUP = "mainWindow"
MIN_SIDE_PANEL_PX = 150
"""The alerts/notifications pane under the map keeps at least this height when the map is fitted."""


def console_settings() -> QSettings:
    """Where the window keeps its geometry and splitter positions (per user)."""
    return QSettings(QSettings.Format.IniFormat, QSettings.Scope.UserScope, "hospital-fleet", "console")


def fit_geometry(window: QMainWindow, settings: QSettings, available: QRect | None) -> None:
    """Restore the last geometry if it fits `available`, else fill the available area up to
    PREFERRED_SIZE_PX, centred."""
    geometry = settings.value(f"{SETTINGS_GROUP}/geometry")
    restored = isinstance(geometry, QByteArray) and window.restoreGeometry(geometry)
    if available is not None and (not restored or not available.contains(window.frameGeometry())):
        frame_w = max(0, window.frameGeometry().width() - window.width())
        frame_h = max(0, window.frameGeometry().height() - window.height())
        # at least the preferred size (or the whole screen when smaller), 90 % of a big one
        width = min(max(PREFERRED_SIZE_PX[0], int(available.width() * BIG_SCREEN_SHARE)),
                    available.width() - frame_w)
        height = min(max(PREFERRED_SIZE_PX[1], int(available.height() * BIG_SCREEN_SHARE)),
                     available.height() - frame_h)
        window.resize(width, height)
        window.move(available.x() + (available.width() - width - frame_w) // 2,
                    available.y() + (available.height() - height - frame_h) // 2)


def make_splitter(name: str, orientation: Qt.Orientation, first: QWidget, second: QWidget,
                  stretch: tuple[int, int], parent: QWidget) -> QSplitter:
    """Two panes (objectName `name`) sharing the room by `stretch`, neither collapsible."""
    splitter = QSplitter(orientation, parent)
    splitter.setObjectName(name)
    splitter.addWidget(first)
    splitter.addWidget(second)
    splitter.setStretchFactor(0, stretch[0])
    splitter.setStretchFactor(1, stretch[1])
    splitter.setChildrenCollapsible(False)
    return splitter


def fit_map_height(map_splitter: QSplitter, map_panel: MapPanel) -> None:
    """Give the map as much height as its shape needs at the panel's width (no empty axis
    area above and below), and the rest of `map_splitter` to the pane under it."""
    view = map_panel.view
    total = sum(map_splitter.sizes())
    plot = view.getPlotItem()
    axes_w = plot.getAxis("left").width() + 12
    axes_h = plot.getAxis("bottom").height() + 12
    overhead = map_panel.height() - view.height()
    wanted = int((view.width() - axes_w) * view.map_aspect()) + axes_h + overhead
    wanted = max(int(total * 0.35), min(wanted, total - MIN_SIDE_PANEL_PX))
    map_splitter.setSizes([wanted, total - wanted])
    view.fit()


def _splitter_key(splitter: QSplitter) -> str:
    return f"{SETTINGS_GROUP}/splitters/{splitter.objectName()}"


def has_saved_position(settings: QSettings, splitter: QSplitter) -> bool:
    """Whether an earlier run remembered where this splitter was."""
    return settings.value(_splitter_key(splitter)) is not None


def restore_splitters(settings: QSettings, splitters: Sequence[QSplitter]) -> None:
    """Put back the remembered positions of these splitters (those with one)."""
    for splitter in splitters:
        state = settings.value(_splitter_key(splitter))
        if isinstance(state, QByteArray):
            splitter.restoreState(state)


def save_layout(window: QMainWindow, settings: QSettings, splitters: Sequence[QSplitter]) -> None:
    """Remember the window's geometry and every splitter's position for the next start."""
    settings.setValue(f"{SETTINGS_GROUP}/geometry", window.saveGeometry())
    for splitter in splitters:
        settings.setValue(_splitter_key(splitter), splitter.saveState())
    settings.sync()
