"""The whole fleet as one plot item: every robot's footprint, heading and name, coloured by state."""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from typing import Any

import pyqtgraph as pg
from PySide6.QtCore import QPointF, QRectF, Qt
from PySide6.QtGui import QBrush, QColor, QFont, QFontMetricsF, QPainter, QPen, QPolygonF

from console.label_layout import place_labels
from console.map_labels import LABEL_GAP_PX, draw_placed_labels, label_size_px
from console.robot_footprint import footprint_of
from console.state_colors import state_qcolor
from sim.contract.snapshot import RobotSnapshot

MIN_ROBOT_PX = 12.0
"""A robot is drawn at least this wide on screen, whatever the zoom, so its state colour shows."""
WAIT_ARROW_COLOR = QColor("#e65100")
"""The dashed arrow from a robot that waits to the robot it waits for (the robot tab's "Why" line)."""
NAME_LAYOUT_INTERVAL_S = 0.2
"""How often robot names are placed again (between placements each moves with its robot) [s]."""


def footprint_scale(footprint: tuple[str, float, float], px_per_m: float) -> float:
    """How much a footprint is enlarged on screen so that its narrowest side is at least
    MIN_ROBOT_PX (1: drawn to scale)."""
    across_px = 2 * footprint_of(footprint).inscribed_radius_m * px_per_m
    return max(1.0, MIN_ROBOT_PX / across_px) if across_px > 0 else 1.0


def robot_label(robot: RobotSnapshot) -> str:
    """A robot's name on the map, with "awaiting recipient" while its secure task waits for the PIN."""
    return f"{robot.name} · awaiting recipient" if robot.awaiting_recipient else robot.name


class FleetItem(pg.GraphicsObject):  # type: ignore[misc]  # pyqtgraph is untyped (as in map_view)
    """Every robot as its true footprint (rectangle or circle) with a heading nose, coloured by state."""

    def __init__(self, bounds: QRectF, font: QFont | None = None) -> None:
        super().__init__()
        self._bounds = QRectF(bounds)
        self._robots: tuple[RobotSnapshot, ...] = ()
        self._highlight: str | None = None
        self._font = QFont(font) if font is not None else QFont()
        self._font.setBold(True)
        self.show_names = True
        self.placed_names: list[str] = []  # robot names drawn in the last frame (tests)
        self.wait_arrows: list[tuple[str, str]] = []  # (robot, the robot it waits for) drawn in the last frame
        self.plot_area_px: Callable[[], QRectF] | None = None  # the data area in viewport pixels (names stay inside)
        self._name_spots: dict[str, QRectF | None] = {}  # robot -> its label relative to it [px]
        self._placed_at = -1.0
        self.setZValue(20)

    def set_robots(self, robots: tuple[RobotSnapshot, ...], highlight: str | None = None) -> None:
        self._robots = robots
        self._highlight = highlight
        self.update()

    def robots(self) -> tuple[RobotSnapshot, ...]:
        return self._robots

    def boundingRect(self) -> QRectF:
        return self._bounds

    def paint(self, painter: QPainter, option: Any, widget: Any = None) -> None:
        painter.setRenderHint(QPainter.RenderHint.Antialiasing)
        outline = QPen(QColor("#263238"), 1.5)
        outline.setCosmetic(True)
        bold = QPen(QColor("#000000"), 3.0)
        bold.setCosmetic(True)
        nose_pen = QPen(QColor("#ffffff"), 2.0)
        nose_pen.setCosmetic(True)
        t = painter.transform()
        px_per_m = math.hypot(t.m11(), t.m12()) or 1.0
        self._draw_waits(painter, px_per_m)
        for r in self._robots:
            fp = footprint_of(r.footprint)
            painter.save()
            painter.translate(r.x_m, r.y_m)
            painter.rotate(math.degrees(r.yaw_rad))
            grow = footprint_scale(r.footprint, px_per_m)
            if grow > 1.0:  # zoomed out: keep the footprint's shape, not its size
                painter.scale(grow, grow)
            painter.setPen(bold if r.name == self._highlight else outline)
            painter.setBrush(QBrush(state_qcolor(r.state, 230)))
            if fp.is_circle:
                painter.drawEllipse(QPointF(0, 0), fp.radius_m, fp.radius_m)
            else:
                painter.drawRect(QRectF(-fp.length_m / 2, -fp.width_m / 2, fp.length_m, fp.width_m))
            front = fp.front_m
            # heading: a white line from the centre to the front and a small arrowhead
            painter.setPen(nose_pen)
            painter.drawLine(QPointF(0, 0), QPointF(front, 0))
            size = max(0.08, 0.35 * min(front, fp.half_width_m))
            painter.setBrush(QBrush(QColor("#ffffff")))
            painter.drawPolygon(QPolygonF([QPointF(front, 0), QPointF(front - size, size * 0.6),
                                           QPointF(front - size, -size * 0.6)]))
            painter.restore()
        if self.show_names and self._robots:
            self._draw_names(painter, widget)

    def _draw_waits(self, painter: QPainter, px_per_m: float) -> None:
        """The wait-for chains: a dashed arrow from each robot that waits to the robot it waits for
        (under the footprints, from centre to the other's outline), where the map's give-way line
        (a robot in YIELD or PASS to the robot it gives way to) does not join them already."""
        by_name = {r.name: r for r in self._robots}
        arrows = [(r, by_name[r.waiting_for]) for r in self._robots
                  if r.waiting_for is not None and r.waiting_for in by_name and r.waiting_for != r.name
                  and r.waiting_for != r.giving_way_to]
        self.wait_arrows = []
        if not arrows:
            return
        pen = QPen(WAIT_ARROW_COLOR, 2.0, Qt.PenStyle.DashLine)
        pen.setCosmetic(True)
        painter.setPen(pen)
        painter.setBrush(QBrush(WAIT_ARROW_COLOR))
        head_m = 8.0 / px_per_m  # the arrowhead is 8 px long at any zoom
        for a, b in arrows:
            dx, dy = b.x_m - a.x_m, b.y_m - a.y_m
            d = math.hypot(dx, dy)
            end_m = d - footprint_of(b.footprint).inscribed_radius_m * footprint_scale(b.footprint, px_per_m)
            if end_m <= head_m:
                continue  # touching: the footprints show it
            self.wait_arrows.append((a.name, b.name))
            ux, uy = dx / d, dy / d
            tip = QPointF(a.x_m + ux * end_m, a.y_m + uy * end_m)
            painter.drawLine(QPointF(a.x_m, a.y_m), tip)
            bx, by = tip.x() - ux * head_m, tip.y() - uy * head_m
            painter.drawPolygon(QPolygonF([tip, QPointF(bx - uy * head_m * 0.5, by + ux * head_m * 0.5),
                                           QPointF(bx + uy * head_m * 0.5, by - ux * head_m * 0.5)]))

    def _draw_names(self, painter: QPainter, widget: Any) -> None:
        """Robot names: the followed robot's first, then in fleet order; one that would cover
        another is moved around its robot, or hidden."""
        robots = sorted(self._robots, key=lambda r: r.name != self._highlight)
        now = time.perf_counter()
        if now - self._placed_at >= NAME_LAYOUT_INTERVAL_S or any(r.name not in self._name_spots for r in robots):
            # placed again a few times a second; in between each name moves with its robot
            self._placed_at = now
            metrics = QFontMetricsF(self._font)
            t = painter.transform()
            anchors = [t.map(QPointF(r.x_m, r.y_m)) for r in robots]
            view = self.plot_area_px() if self.plot_area_px is not None else (
                QRectF(widget.rect()) if widget is not None else QRectF(-1e6, -1e6, 2e6, 2e6))
            sizes = [label_size_px(metrics, robot_label(r)) for r in robots]
            spots = place_labels([(p, w, h) for p, (w, h) in zip(anchors, sizes, strict=False)], view, gap=LABEL_GAP_PX)
            self._name_spots = {r.name: None if spot is None else spot.translated(-p)
                                for r, spot, p in zip(robots, spots, anchors, strict=False)}
            self.placed_names = [r.name for r, spot in zip(robots, spots, strict=False) if spot is not None]
        draw_placed_labels(painter, [(r.x_m, r.y_m, robot_label(r), None) for r in robots],
                     [self._name_spots.get(r.name) for r in robots],
                     self._font, QColor("#102027"), QColor(255, 255, 255, 225))

    def relayout_names(self) -> None:
        """Place the names again at the next paint (after a zoom or pan)."""
        self._placed_at = -1.0
