"""Map labels (room names, station ids, robot names) drawn as one item each, upright and at a fixed
pixel size whatever the zoom."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import pyqtgraph as pg
from PySide6.QtCore import QPointF, QRectF, Qt
from PySide6.QtGui import QColor, QFont, QFontMetricsF, QPainter, QPen

LABEL_GAP_PX = 9.0
"""Between a label and its anchor: beyond half a station square or a small robot [px]."""


Label = tuple[float, float, str, float | None]
"""A map label: (x_m, y_m, text, the map width [m] it is elided to: a room's; None: not elided)."""


def _draw_labels(painter: QPainter, labels: Sequence[Label], font: QFont, color: QColor, fill: QColor | None,
                 anchor: tuple[float, float], offset_px: tuple[float, float]) -> None:
    """Text at map points, upright and at a fixed pixel size, whatever the zoom (one painter pass).
    A label ``(x, y, text, width_m)`` with a width is elided to that map width (a room's), or left out if even
    "…" does not fit, so that a narrow room's name does not run into its neighbour's."""
    to_device = painter.transform()
    painter.save()
    painter.resetTransform()
    painter.setFont(font)
    metrics = QFontMetricsF(font)
    painter.setPen(QPen(color))
    for x, y, text, width_m in labels:
        p = to_device.map(QPointF(x, y))
        if width_m is not None:
            room_px = abs(to_device.map(QPointF(x + width_m, y)).x() - p.x()) - abs(offset_px[0]) - 6
            text = metrics.elidedText(text, Qt.TextElideMode.ElideRight, room_px)
            if len(text) < 2:
                continue
        w, h = metrics.horizontalAdvance(text) + 4, metrics.height()
        rect = QRectF(p.x() + offset_px[0] - anchor[0] * w, p.y() + offset_px[1] - anchor[1] * h, w, h)
        if fill is not None:
            painter.fillRect(rect, fill)
        painter.drawText(rect, Qt.AlignmentFlag.AlignCenter, text)
    painter.restore()


class LabelsItem(pg.GraphicsObject):  # type: ignore[misc]  # pyqtgraph is untyped (as in map_view)
    """Many static text labels (rooms, stations) as ONE item: pyqtgraph's TextItem costs a few
    bounding-rect computations per label per frame, which adds up over dozens of labels."""

    def __init__(self, font: QFont, color: str, fill: QColor | None = None, anchor: tuple[float, float] = (0.0, 0.0),
                 offset_px: tuple[float, float] = (0.0, 0.0)) -> None:
        super().__init__()
        self._font = QFont(font)
        self._color = QColor(color)
        self._fill = fill
        self._anchor = anchor
        self._offset = offset_px
        self._labels: list[Label] = []
        self._bounds = QRectF()
        self._spots: list[QRectF | None] | None = None  # per label, its rectangle relative to its anchor [px]

    def set_labels(self, labels: Sequence[Label], bounds: QRectF) -> None:
        self.prepareGeometryChange()
        self._labels = list(labels)
        self._bounds = QRectF(bounds)
        self._spots = None
        self.update()

    def labels(self) -> list[Label]:
        return list(self._labels)

    def font(self) -> QFont:
        return QFont(self._font)

    def set_spots(self, spots: list[QRectF | None] | None) -> None:
        """Where each label goes relative to its anchor [px] (None: hidden); None: the default spot."""
        self._spots = spots
        self.update()

    def placed_rects(self, to_device: Callable[[QPointF], QPointF]) -> list[QRectF]:
        """Where the shown labels are, in the pixels `to_device(QPointF)` maps to (tests)."""
        spots = self._spots or []
        return [spot.translated(QPointF(to_device(QPointF(x, y))))
                for (x, y, *_), spot in zip(self._labels, spots, strict=False)
                if spot is not None]

    def shown_labels(self) -> list[str]:
        """Texts of the labels drawn (tests)."""
        if self._spots is None:
            return [label[2] for label in self._labels]
        return [label[2] for label, spot in zip(self._labels, self._spots, strict=False) if spot is not None]

    def boundingRect(self) -> QRectF:
        return self._bounds

    def paint(self, painter: QPainter, option: Any, widget: Any = None) -> None:
        if self._spots is None:
            _draw_labels(painter, self._labels, self._font, self._color, self._fill, self._anchor, self._offset)
        else:
            draw_placed_labels(painter, self._labels, self._spots, self._font,
                         self._color, self._fill)


def draw_placed_labels(painter: QPainter, labels: Sequence[Label], spots: Sequence[QRectF | None], font: QFont,
                 color: QColor, fill: QColor | None) -> None:
    """Labels at pixel rectangles relative to their map anchors (from `place_labels`)."""
    to_device = painter.transform()
    painter.save()
    painter.resetTransform()
    painter.setFont(font)
    painter.setPen(QPen(color))
    metrics = QFontMetricsF(font)
    for (x, y, text, _), spot in zip(labels, spots, strict=False):
        if spot is None:
            continue
        rect = spot.translated(to_device.map(QPointF(x, y)))
        if fill is not None:
            painter.fillRect(rect, fill)
        if metrics.horizontalAdvance(text) + 4 > rect.width() + 0.5:  # a room's name, elided to its room
            text = metrics.elidedText(text, Qt.TextElideMode.ElideRight, rect.width() - 4)
        painter.drawText(rect, Qt.AlignmentFlag.AlignCenter, text)
    painter.restore()


def label_size_px(metrics: QFontMetricsF, text: str) -> tuple[float, float]:
    return metrics.horizontalAdvance(text) + 4, metrics.height()

