"""The live map (pyqtgraph): occupancy image, rooms, stations, robots, paths, give-way lines, lidar.

Every plot item is made once and then fed with ``setData``; the whole fleet is one item
(`FleetItem`, painted with QPainter), all planned paths one curve, all give-way lines one curve,
all lidar rays one curve. Snapshots only replace `_latest`; a QTimer repaints from the latest one
at up to `max_fps`, so the map costs the same whatever the physics rate. Auto-range is off: the view
moves only when the operator zooms/pans, presses "Fit", or follows a robot.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections import deque
from typing import Any

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import QPointF, QRectF, Qt, QTimer, Signal
from PySide6.QtGui import QColor, QFont, QFontMetricsF, QResizeEvent
from PySide6.QtWidgets import QGraphicsItem, QWidget

from console.fleet_item import FleetItem
from console.label_layout import place_labels
from console.map_labels import LABEL_GAP_PX, LabelsItem, label_size_px
from fsm.traffic_rules import wrap_angle
from sim.contract.snapshot import RobotSnapshot, Snapshot
from sim.world.world_info import WorldInfo

FREE_RGBA = (250, 250, 247, 255)
OCCUPIED_RGBA = (69, 90, 100, 255)


# Snapshots farther apart than this (paused, a stall) are not interpolated between [s].
INTERPOLATION_MAX_INTERVAL_S = 0.25
STATION_SYMBOL_PX = 13


def occupancy_rgba(occupied: np.ndarray) -> np.ndarray:
    """RGBA uint8 image ``[iy, ix, 4]`` of a bool occupancy array (row 0 at the bottom)."""
    occ = np.asarray(occupied, dtype=bool)
    out = np.empty((*occ.shape, 4), dtype=np.uint8)
    out[...] = FREE_RGBA
    out[occ] = OCCUPIED_RGBA
    return out


class FleetMapView(pg.PlotWidget):
    """The map plot itself (objectName ``mapView``)."""

    station_clicked = Signal(str)
    """The operator clicked a station; carries its id."""
    frame_rendered = Signal()
    """One repaint from a new snapshot was done."""

    def __init__(self, parent: QWidget | None = None, max_fps: float = 30.0) -> None:
        super().__init__(parent, background="#ffffff")
        self.setObjectName("mapView")
        self.setAntialiasing(True)
        plot = self.getPlotItem()
        plot.setMenuEnabled(False)
        plot.hideButtons()
        plot.setLabel("bottom", "x", units="m")
        plot.setLabel("left", "y", units="m")
        self._vb = plot.getViewBox()
        self._vb.setAspectLocked(True)
        self._vb.disableAutoRange()
        self._bounds = QRectF(0, 0, 10, 10)
        self._image = pg.ImageItem(axisOrder="row-major")
        self._image.setZValue(-10)
        # the map never changes: keep its scaled pixmap (re-rendered on zoom, not on every frame)
        self._image.setCacheMode(QGraphicsItem.CacheMode.DeviceCoordinateCache)
        plot.addItem(self._image)
        room_font = QFont(self.font())
        room_font.setItalic(True)
        # a light fill: a room's top-left corner is usually on a wall, where grey text would vanish
        self._room_labels = LabelsItem(room_font, "#607d8b", fill=QColor(*FREE_RGBA[:3], 210), anchor=(0.0, 0.0),
                                       offset_px=(2.0, 2.0))
        self._room_labels.setZValue(-5)
        plot.addItem(self._room_labels)
        self._station_labels = LabelsItem(self.font(), "#004d40", fill=QColor(255, 255, 255, 190), anchor=(0.0, 1.0),
                                          offset_px=(7.0, -5.0))
        self._station_labels.setZValue(11)
        plot.addItem(self._station_labels)
        self._station_ids: list[str] = []
        self._stations = pg.ScatterPlotItem(symbol="s", size=13, pen=pg.mkPen("#004d40", width=1.5),
                                            brush=pg.mkBrush("#26a69a"), hoverable=True,
                                            hoverBrush=pg.mkBrush("#ffca28"), tip=None)
        self._stations.setZValue(10)
        self._stations.sigClicked.connect(self._station_clicked)
        plot.addItem(self._stations)
        self._paths = pg.PlotCurveItem(pen=pg.mkPen(QColor(30, 136, 229, 170), width=2, style=Qt.PenStyle.DashLine),
                                       connect="finite")
        self._paths.setZValue(15)
        plot.addItem(self._paths)
        self._give_way = pg.PlotCurveItem(pen=pg.mkPen(QColor("#d84315"), width=3), connect="pairs")
        self._give_way.setZValue(25)
        plot.addItem(self._give_way)
        self._lidar = pg.PlotCurveItem(pen=pg.mkPen(QColor(229, 57, 53, 90), width=1), connect="pairs")
        self._lidar.setZValue(12)
        plot.addItem(self._lidar)
        self._fleet = FleetItem(self._bounds, self.font())
        self._fleet.plot_area_px = self.plot_area_px
        plot.addItem(self._fleet)
        # the robots repaint the whole map every frame: the static layers above the image are kept
        # as pixmaps too, instead of calling into Python (which must win the GIL from the engine
        # thread) to draw them again each time
        for item in (self._room_labels, self._station_labels, self._stations):
            item.setCacheMode(QGraphicsItem.CacheMode.DeviceCoordinateCache)

        self._latest: Snapshot | None = None
        self._latest_at = 0.0
        self._previous: Snapshot | None = None  # the snapshot before, to move robots smoothly between the two
        self._previous_at = 0.0
        self._final_drawn = True
        self._dirty = False
        self._follow: str | None = None
        self._frame_times: deque[float] = deque(maxlen=240)
        self.frames_rendered = 0
        self._timer = QTimer(self)
        self._timer.setInterval(max(1, int(1000 / max_fps)))
        self._timer.timeout.connect(self.render_latest)
        self._timer.start()
        self._layout_timer = QTimer(self)  # labels are placed again after a zoom, pan or resize
        self._layout_timer.setSingleShot(True)
        self._layout_timer.setInterval(30)
        self._layout_timer.timeout.connect(self.layout_labels)
        self._vb.sigRangeChanged.connect(lambda *_: self._layout_timer.start())

    # --- static world ----------------------------------------------------------------------------
    def set_world(self, world: WorldInfo) -> None:
        """Draw the occupancy grid, room names and stations (once per world)."""
        grid, stations = world.grid, list(world.stations.values())
        self._image.setImage(occupancy_rgba(grid.occupied), autoLevels=False, levels=(0, 255))
        x0, y0 = grid.origin_x_m, grid.origin_y_m
        w, h = grid.occupied.shape[1] * grid.resolution_m, grid.occupied.shape[0] * grid.resolution_m
        self._image.setRect(QRectF(x0, y0, w, h))
        self._bounds = QRectF(x0, y0, w, h)
        self._fleet.prepareGeometryChange()
        self._fleet._bounds = self._bounds.adjusted(-5, -5, 5, 5)
        label_bounds = self._bounds.adjusted(-5, -5, 5, 5)
        # room names in the top-left corner of each room: stations usually sit in the middle
        self._room_labels.set_labels([(min(x0_m, x1_m), max(y0_m, y1_m), name, abs(x1_m - x0_m))
                                      for name, x0_m, y0_m, x1_m, y1_m in world.rooms], label_bounds)
        self._station_ids = [s.id for s in stations]
        self._stations.setData(x=[s.x_m for s in stations], y=[s.y_m for s in stations], data=self._station_ids)
        self._station_labels.set_labels([(s.x_m, s.y_m, s.id, None) for s in stations], label_bounds)
        self.fit()

    def fit(self) -> None:
        """Show the whole map."""
        self._vb.setRange(self._bounds, padding=0.02)

    def plot_area_px(self) -> QRectF:
        """The data area (inside the axes) in viewport pixels: labels are placed within it."""
        return QRectF(self.mapFromScene(self._vb.sceneBoundingRect()).boundingRect()).intersected(
            QRectF(self.viewport().rect()))

    def map_aspect(self) -> float:
        """Height over width of the map."""
        return self._bounds.height() / max(1e-9, self._bounds.width())

    def resizeEvent(self, event: QResizeEvent) -> None:  # a Qt override
        super().resizeEvent(event)
        timer = self.__dict__.get("_layout_timer")  # None while pyqtgraph builds the widget
        if timer is not None:
            timer.start()

    def layout_labels(self) -> None:
        """Place station labels (then room names) where they cover no station, no other label
        and do not run off the view; those with no such spot are hidden. Robot names are placed
        a few times a second, over these."""
        self._fleet.relayout_names()
        view_rect = self.plot_area_px()
        to_device = self._vb.mapViewToDevice
        stations = self._station_labels.labels()
        if not stations and not self._room_labels.labels():
            return
        anchors = [QPointF(to_device(QPointF(x, y))) for x, y, *_ in stations]  # viewport pixels
        half = STATION_SYMBOL_PX / 2
        taken = [QRectF(p.x() - half, p.y() - half, 2 * half, 2 * half) for p in anchors]
        metrics = QFontMetricsF(self._station_labels.font())
        sizes = [label_size_px(metrics, text) for _, _, text, *_ in stations]
        spots = place_labels([(p, w, h) for p, (w, h) in zip(anchors, sizes, strict=True)], view_rect, taken,
                             LABEL_GAP_PX)
        self._station_labels.set_spots([None if s is None else s.translated(-p)
                                        for s, p in zip(spots, anchors, strict=True)])
        placed = taken + [s for s in spots if s is not None]
        # room names keep their corner: shown, elided to the room's width, where they cover nothing
        room_metrics = QFontMetricsF(self._room_labels.font())
        room_spots: list[QRectF | None] = []
        for x, y, text, width_m in self._room_labels.labels():
            p = QPointF(to_device(QPointF(x, y)))
            right = QPointF(to_device(QPointF(x + (width_m or 0.0), y)))
            text = room_metrics.elidedText(text, Qt.TextElideMode.ElideRight, abs(right.x() - p.x()) - 8)
            w, h = label_size_px(room_metrics, text)
            rect = QRectF(p.x() + 2, p.y() + 2, w, h)
            ok = len(text) >= 2 and view_rect.contains(rect) and not any(rect.intersects(o) for o in placed)
            room_spots.append(rect.translated(-p) if ok else None)
        self._room_labels.set_spots(room_spots)

    # --- live data -------------------------------------------------------------------------------
    def set_snapshot(self, snapshot: Snapshot) -> None:
        """Remember the latest snapshot; the next timer ticks draw it."""
        now = time.perf_counter()
        if self._latest is not None:
            self._previous, self._previous_at = self._latest, self._latest_at
        self._latest, self._latest_at = snapshot, now
        self._dirty = True

    def set_follow(self, robot: str | None) -> None:
        self._follow = robot
        self._dirty = True

    def follow(self) -> str | None:
        return self._follow

    def set_lidar_visible(self, visible: bool) -> None:
        self._lidar.setVisible(visible)
        if not visible:
            self._lidar.setData([], [])

    def frame_rate(self) -> float:
        """Frames drawn per second over the last ~2 s (0 when nothing changed)."""
        now = time.perf_counter()
        recent = [t for t in self._frame_times if now - t <= 2.0]
        if len(recent) < 2:
            return 0.0
        return (len(recent) - 1) / max(1e-6, now - recent[0]) if now - recent[-1] < 0.5 else 0.0

    def stop(self) -> None:
        """Stop the repaint timer (before the window goes away)."""
        self._timer.stop()

    def _interpolated_robots(self) -> tuple[RobotSnapshot, ...] | None:
        """Robots between the previous and the latest snapshot, as far along as the time since
        the latest one arrived, over the interval between the two (the picture lags one snapshot,
        ~50 ms at 1x, and moves at the timer's rate rather than the physics rate); None when
        nothing moved or the interval is over."""
        prev, last = self._previous, self._latest
        if prev is None or last is None:
            return None
        period = self._latest_at - self._previous_at
        if not 1e-3 < period <= INTERPOLATION_MAX_INTERVAL_S:
            return None
        alpha = (time.perf_counter() - self._latest_at) / period
        if alpha >= 1.0:
            return None
        before = {r.name: r for r in prev.robots}
        out, moved = [], False
        for r in last.robots:
            b = before.get(r.name)
            if b is None or (b.x_m, b.y_m, b.yaw_rad) == (r.x_m, r.y_m, r.yaw_rad):
                out.append(r)
                continue
            moved = True
            turn = wrap_angle(r.yaw_rad - b.yaw_rad)
            out.append(dataclasses.replace(r, x_m=b.x_m + alpha * (r.x_m - b.x_m), y_m=b.y_m + alpha * (r.y_m - b.y_m),
                                           yaw_rad=b.yaw_rad + alpha * turn))
        return tuple(out) if moved else None

    def render_latest(self) -> None:
        """Draw what is new since the last frame (the timer's slot): robots moving between the
        last two snapshots, or the latest snapshot once more when it is new or was not yet shown
        exactly."""
        if self._latest is None:
            return
        moving = self._interpolated_robots()
        if moving is None and not self._dirty and self._final_drawn:
            return
        snap = self._latest
        robots = moving if moving is not None else snap.robots
        self._final_drawn = moving is None
        self._fleet.set_robots(robots, self._follow)
        if self._dirty:  # paths, give-way lines and rays change with the snapshot only
            self._dirty = False
            self._update_paths(snap.robots)
            self._update_give_way(snap.robots)
            if self._lidar.isVisible():
                self._update_lidar(snap.robots)
        if self._follow:
            for r in robots:
                if r.name == self._follow:
                    center = self._vb.viewRect().center()
                    self._vb.translateBy(x=r.x_m - center.x(), y=r.y_m - center.y())
                    break
        self.frames_rendered += 1
        self._frame_times.append(time.perf_counter())
        self.frame_rendered.emit()

    def _update_paths(self, robots: tuple[RobotSnapshot, ...]) -> None:
        chunks_x: list[np.ndarray | list[float]] = []
        chunks_y: list[np.ndarray | list[float]] = []
        for r in robots:
            if not r.path_xy:
                continue
            pts = np.asarray(((r.x_m, r.y_m), *tuple(r.path_xy)), dtype=float)
            chunks_x += [pts[:, 0], [np.nan]]
            chunks_y += [pts[:, 1], [np.nan]]
        if chunks_x:
            self._paths.setData(np.concatenate(chunks_x), np.concatenate(chunks_y))
        else:
            self._paths.setData([], [])

    def _update_give_way(self, robots: tuple[RobotSnapshot, ...]) -> None:
        by_name = {r.name: r for r in robots}
        xs, ys = [], []
        for r in robots:
            other = by_name.get(r.giving_way_to) if r.giving_way_to else None
            if other is not None:
                xs += [r.x_m, other.x_m]
                ys += [r.y_m, other.y_m]
        self._give_way.setData(np.asarray(xs, dtype=float), np.asarray(ys, dtype=float))

    def _update_lidar(self, robots: tuple[RobotSnapshot, ...]) -> None:
        chunks_x, chunks_y = [], []
        for r in robots:
            if not r.lidar_ranges_m or not r.lidar_angles_rad:
                continue
            ranges = np.asarray(r.lidar_ranges_m, dtype=float)
            angles = np.asarray(r.lidar_angles_rad, dtype=float) + r.yaw_rad
            ok = np.isfinite(ranges)
            ranges, angles = ranges[ok], angles[ok]
            n = len(ranges)
            xs = np.empty(2 * n)
            ys = np.empty(2 * n)
            xs[0::2], ys[0::2] = r.x_m, r.y_m
            xs[1::2] = r.x_m + ranges * np.cos(angles)
            ys[1::2] = r.y_m + ranges * np.sin(angles)
            chunks_x.append(xs)
            chunks_y.append(ys)
        if chunks_x:
            self._lidar.setData(np.concatenate(chunks_x), np.concatenate(chunks_y))
        else:
            self._lidar.setData([], [])

    def _station_clicked(self, item: Any, points: Any, ev: Any = None) -> None:
        if len(points):
            self.station_clicked.emit(str(points[0].data()))

    # --- reading (tests) -------------------------------------------------------------------------
    def fleet_item(self) -> FleetItem:
        return self._fleet

    def station_label_rects(self) -> list[QRectF]:
        """The shown station labels' rectangles in viewport pixels (tests)."""
        return self._station_labels.placed_rects(self._vb.mapViewToDevice)

    def shown_station_labels(self) -> list[str]:
        return self._station_labels.shown_labels()

    def pixels_per_metre(self) -> float:
        a, b = self._vb.mapViewToDevice(QPointF(0, 0)), self._vb.mapViewToDevice(QPointF(1, 0))
        return math.hypot(b.x() - a.x(), b.y() - a.y())

    def give_way_segments(self) -> int:
        x, _ = self._give_way.getData()
        return 0 if x is None else len(x) // 2

    def path_point_count(self) -> int:
        x, _ = self._paths.getData()
        return 0 if x is None else int(np.isfinite(x).sum())

    def lidar_ray_count(self) -> int:
        x, _ = self._lidar.getData()
        return 0 if x is None or not self._lidar.isVisible() else len(x) // 2

    def station_positions(self) -> dict[str, tuple[float, float]]:
        xs, ys = self._stations.getData()
        return {sid: (float(x), float(y)) for sid, x, y in zip(self._station_ids, xs, ys, strict=False)}

    def click_station(self, station_id: str) -> None:
        """Act as if the operator clicked this station (tests, keyboard users)."""
        self.station_clicked.emit(station_id)
