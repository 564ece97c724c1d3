"""A live diagram of one robot's hierarchical state machine, drawn with QGraphicsView.

Built from the engine's state-graph data ``{"states": [{name, parent, initial}], "transitions":
[{source, dest, trigger}]}``: container states (those that are some state's parent, e.g. TASK) are
boxes holding their children, leaves are rounded rectangles, transitions are arrows labelled with
their triggers. `set_active_state` highlights the current leaf (filled with its palette colour) and
the container it sits in.
"""

from __future__ import annotations

import math
from collections import defaultdict
from typing import Any

from PySide6.QtCore import QPointF, QRectF, Qt
from PySide6.QtGui import (
    QBrush,
    QColor,
    QFont,
    QFontMetricsF,
    QPainter,
    QPainterPath,
    QPen,
    QPolygonF,
    QResizeEvent,
    QShowEvent,
    QTransform,
)
from PySide6.QtWidgets import (
    QGraphicsEllipseItem,
    QGraphicsItem,
    QGraphicsPathItem,
    QGraphicsRectItem,
    QGraphicsScene,
    QGraphicsSimpleTextItem,
    QGraphicsView,
    QSizePolicy,
    QStyleOptionGraphicsItem,
    QWidget,
)

from console.label_layout import place_labels
from console.state_colors import TASK_CONTAINER_COLOR, state_qcolor, state_text_color
from fsm.robot_states import RobotState

# Positions (x, y, width, height) for the paper's states; anything else is laid out in a row below.
_LEAF_W, _LEAF_H = 170.0, 60.0
_KNOWN_LAYOUT: dict[str, tuple[float, float]] = {  # RobotState keys
    RobotState.PAUSED: (0.0, 0.0),
    RobotState.WAIT_FOR_GOAL: (150.0, 170.0),
    RobotState.EMERGENCY_STOP: (0.0, 340.0),
    RobotState.NAVIGATE_TO_GOAL: (590.0, 60.0),
    RobotState.YIELD: (480.0, 170.0),
    RobotState.PASS: (700.0, 170.0),
    RobotState.EXECUTING_GOAL: (590.0, 280.0),
}
_CONTAINER_MARGIN = 26.0
_INACTIVE_BRUSH = QBrush(QColor("#ffffff"))
_TEXT_DARK = QColor("#212121")
_EDGE_COLOR = QColor("#546e7a")
ARROW_LABEL_MIN_PT = 8.0
"""Arrow labels are at least this big, whatever the diagram's scale."""


def _two_lines(name: str) -> str:
    """A state name split at the underscore nearest its middle ("NAVIGATE\nTO_GOAL"), or whole."""
    cuts = [i for i, ch in enumerate(name) if ch == "_"]
    if not cuts:
        return name
    i = min(cuts, key=lambda k: abs(k - len(name) / 2))
    return f"{name[:i]}\n{name[i + 1:]}"


def _border_point(rect: QRectF, toward: QPointF) -> QPointF:
    """Where the ray from the rect's centre toward `toward` leaves the rect."""
    c = rect.center()
    dx, dy = toward.x() - c.x(), toward.y() - c.y()
    if dx == 0 and dy == 0:
        return c
    sx = (rect.width() / 2) / abs(dx) if dx else math.inf
    sy = (rect.height() / 2) / abs(dy) if dy else math.inf
    s = min(sx, sy)
    return QPointF(c.x() + dx * s, c.y() + dy * s)


class _StateBox(QGraphicsRectItem):
    """A leaf state: a rounded rectangle."""

    def paint(self, painter: QPainter, option: QStyleOptionGraphicsItem, widget: QWidget | None = None) -> None:
        painter.setPen(self.pen())
        painter.setBrush(self.brush())
        painter.drawRoundedRect(self.rect(), 9, 9)


class StateDiagram(QGraphicsView):
    """The state machine of one robot with its active state highlighted."""

    def __init__(self, graph: dict[str, Any], parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.setRenderHint(QPainter.RenderHint.Antialiasing)
        self.setRenderHint(QPainter.RenderHint.TextAntialiasing)
        self.setHorizontalScrollBarPolicy(Qt.ScrollBarPolicy.ScrollBarAlwaysOff)
        self.setVerticalScrollBarPolicy(Qt.ScrollBarPolicy.ScrollBarAlwaysOff)
        self.setSizePolicy(QSizePolicy.Policy.Expanding, QSizePolicy.Policy.Expanding)
        self.setMinimumHeight(140)
        self.setBackgroundBrush(QBrush(QColor("#fafafa")))
        self._scene = QGraphicsScene(self)
        self.setScene(self._scene)
        self._leaves: dict[str, QGraphicsRectItem] = {}
        self._labels: dict[str, QGraphicsSimpleTextItem] = {}
        self._containers: dict[str, QGraphicsRectItem] = {}
        self._parent_of: dict[str, str | None] = {}
        self._alias: dict[str, str] = {}
        self._active: str | None = None
        self._edge_labels: list[tuple[QGraphicsSimpleTextItem, QGraphicsRectItem]] = []
        self._build(graph)
        self.set_active_state(None)

    # --- reading (tests, tooltips) -----------------------------------------------------------------
    def active_state(self) -> str | None:
        return self._active

    def state_names(self) -> list[str]:
        return list(self._leaves)

    def container_names(self) -> list[str]:
        return list(self._containers)

    def state_fill(self, name: str) -> QColor:
        """The fill colour the state is drawn with right now."""
        item = self._leaves.get(name) or self._containers[name]
        return item.brush().color()

    def is_highlighted(self, name: str) -> bool:
        item = self._leaves.get(name) or self._containers.get(name)
        return bool(item is not None and item.data(0))

    def transition_count(self) -> int:
        return self._edge_count

    def edge_label_height_px(self) -> float:
        """How tall an arrow label is on screen [px] (they do not shrink with the diagram)."""
        return min((t.boundingRect().height() for t, _ in self._edge_labels), default=0.0)

    def shown_edge_labels(self) -> list[str]:
        return [t.text() for t, _ in self._edge_labels if t.isVisible()]

    def _layout_edge_labels(self) -> None:
        """Hide the arrow labels that would cover a state or another label at this scale (their
        arrows keep the tooltip); every label shows when there is room."""
        taken = [QRectF(self.mapFromScene(item.sceneBoundingRect()).boundingRect())
                 for item in list(self._leaves.values())]
        spots = []
        for text, _ in self._edge_labels:
            br = text.boundingRect()
            centre = QPointF(self.mapFromScene(text.pos()))
            spots.append((QPointF(centre.x() - br.width() / 2, centre.y() - br.height() / 2), br.width(), br.height()))
        # one spot only (gap 0, right-above of the bottom-left corner): the label stays on its arrow
        placed = place_labels([(QPointF(p.x(), p.y() + h), w, h) for p, w, h in spots],
                              QRectF(self.viewport().rect()), taken, gap=0.0, spots=1)
        for (text, bg), spot in zip(self._edge_labels, placed, strict=False):
            text.setVisible(spot is not None)
            bg.setVisible(spot is not None)

    # --- updating ------------------------------------------------------------------------------------
    def set_active_state(self, state: str | None) -> None:
        """Highlight `state` (a leaf name; a nested name like ``TASK_YIELD`` works too)."""
        state = self._alias.get(state, state) if state else None
        if state == self._active and self._leaves:
            return
        self._active = state
        active_parents = set()
        p = self._parent_of.get(state) if state else None
        while p:
            active_parents.add(p)
            p = self._parent_of.get(p)
        for name, item in self._leaves.items():
            on = name == state
            color = state_qcolor(name)
            item.setBrush(QBrush(color) if on else _INACTIVE_BRUSH)
            item.setPen(QPen(color.darker(130) if on else color, 4 if on else 2))
            item.setData(0, on)
            self._labels[name].setBrush(QBrush(QColor(state_text_color(name)) if on else _TEXT_DARK))
        for name, item in self._containers.items():
            on = name in active_parents
            item.setBrush(QBrush(QColor(TASK_CONTAINER_COLOR) if on else QColor("#f3f6f8")))
            item.setPen(QPen(QColor("#1565c0") if on else QColor("#90a4ae"), 3 if on else 1.5, Qt.PenStyle.DashLine))
            item.setData(0, on)

    # --- building ------------------------------------------------------------------------------------
    def _build(self, graph: dict[str, Any]) -> None:
        states = list(graph.get("states", []))
        parents = {s.get("parent") for s in states if s.get("parent")}
        for s in states:
            self._parent_of[s["name"]] = s.get("parent")
            if s.get("parent"):
                for sep in ("_", ".", "/"):
                    self._alias[f"{s['parent']}{sep}{s['name']}"] = s["name"]
        leaves = [s["name"] for s in states if s["name"] not in parents]
        rects: dict[str, QRectF] = {}
        spare_x = 0.0
        for name in leaves:
            if name in _KNOWN_LAYOUT:
                x, y = _KNOWN_LAYOUT[name]
            else:
                x, y = spare_x, 360.0
                spare_x += _LEAF_W + 30
            rects[name] = QRectF(x, y, _LEAF_W, _LEAF_H)
        # containers enclose their children (innermost first)
        container_rects: dict[str, QRectF] = {}
        for name in sorted(parents, key=lambda n: -self._depth(n)):
            found = [rects.get(c) or container_rects.get(c) for c, p in self._parent_of.items() if p == name]
            children = [r for r in found if r is not None]
            if not children:
                continue
            box = children[0]
            for r in children[1:]:
                box = box.united(r)
            container_rects[name] = box.adjusted(-_CONTAINER_MARGIN, -_CONTAINER_MARGIN - 14, _CONTAINER_MARGIN,
                                                 _CONTAINER_MARGIN)
        title_font = QFont(self.font())
        title_font.setBold(True)
        for name, r in container_rects.items():
            item = self._scene.addRect(r)
            item.setZValue(-1 - self._depth(name))
            item.setToolTip(f"{name}: nested state machine")
            self._containers[name] = item
            title = self._scene.addSimpleText(name, title_font)
            title.setBrush(QBrush(QColor("#1565c0")))
            title.setPos(r.left() + 8, r.top() + 4)
        leaf_font = QFont(self.font())
        leaf_font.setBold(True)
        # as big as the longest state name allows in its box, on two lines (NAVIGATE / TO_GOAL):
        # the diagram is scaled down to fit small screens, and a name that fills its box stays
        # readable longest
        lines = {n: _two_lines(n) for n in rects}
        metrics = QFontMetricsF(leaf_font)
        widest = max((metrics.horizontalAdvance(part) for t in lines.values() for part in t.split("\n")),
                     default=1.0)
        by_width = (_LEAF_W - 16) / max(widest, 1.0)
        by_height = (_LEAF_H - 8) / max(2.0 * metrics.lineSpacing(), 1.0)
        leaf_font.setPointSizeF(max(7.0, leaf_font.pointSizeF() * min(by_width, by_height)))
        for name, r in rects.items():
            item = _StateBox(r)
            item.setToolTip(name)
            self._scene.addItem(item)
            item.setZValue(1)
            self._leaves[name] = item
            label = self._scene.addSimpleText(lines[name], leaf_font)
            label.setZValue(2)
            br = label.boundingRect()
            label.setPos(r.center().x() - br.width() / 2, r.center().y() - br.height() / 2)
            self._labels[name] = label
        all_rects = {**rects, **container_rects}
        self._draw_initial_markers(states, all_rects)
        self._draw_transitions(graph.get("transitions", []), all_rects)
        bounds = self._scene.itemsBoundingRect().adjusted(-10, -10, 10, 10)
        self._scene.setSceneRect(bounds)

    def _depth(self, name: str) -> int:
        d, p = 0, self._parent_of.get(name)
        while p:
            d, p = d + 1, self._parent_of.get(p)
        return d

    def _resolve(self, name: str) -> str:
        return self._alias.get(name, name)

    def _draw_initial_markers(self, states: list[dict[str, Any]], rects: dict[str, QRectF]) -> None:
        pen = QPen(_TEXT_DARK, 1.5)
        for s in states:
            if not s.get("initial") or s["name"] not in rects:
                continue
            r = rects[s["name"]]
            start = QPointF(r.left() + 18, r.top() - 26) if s.get("parent") else QPointF(r.center().x(), r.top() - 40)
            end = QPointF(start.x(), r.top())
            dot = QGraphicsEllipseItem(start.x() - 5, start.y() - 5, 10, 10)
            dot.setBrush(QBrush(_TEXT_DARK))
            dot.setPen(QPen(Qt.PenStyle.NoPen))
            dot.setToolTip(f"initial state: {s['name']}")
            self._scene.addItem(dot)
            self._add_arrow(QPointF(start.x(), start.y() + 5), end, pen, 0)

    def _draw_transitions(self, transitions: list[dict[str, Any]], rects: dict[str, QRectF]) -> None:
        triggers: dict[tuple[str, str], list[str]] = defaultdict(list)
        wildcard: dict[str, list[str]] = defaultdict(list)
        for t in transitions:
            sources = t["source"] if isinstance(t["source"], (list, tuple)) else [t["source"]]
            dest = self._resolve(t["dest"])
            for source in sources:
                source = self._resolve(source)
                if source == "*":
                    if t["trigger"] not in wildcard[dest]:
                        wildcard[dest].append(t["trigger"])
                    continue
                if source == dest or source not in rects or dest not in rects:
                    continue
                if t["trigger"] not in triggers[(source, dest)]:
                    triggers[(source, dest)].append(t["trigger"])
        triggers = self._collapse_into_containers(triggers, rects)
        self._edge_count = len(triggers)
        pen = QPen(_EDGE_COLOR, 1.4)
        font = QFont(self.font())
        font.setPointSizeF(max(ARROW_LABEL_MIN_PT, font.pointSizeF() * 0.85))
        for (source, dest), names in triggers.items():
            a, b = rects[source], rects[dest]
            start = _border_point(a, b.center())
            end = _border_point(b, a.center())
            if a.contains(b) or b.contains(a):  # a container and its own child: short vertical hop
                continue
            offset = 7.0 if (dest, source) in triggers else 0.0
            label_pos = self._add_arrow(start, end, pen, offset)
            # the label keeps its size in pixels when the diagram is scaled down to fit a small
            # screen (scaled with it, it was ~7 px high at 1280x720)
            text = self._scene.addSimpleText(", ".join(names), font)
            text.setBrush(QBrush(_EDGE_COLOR))
            text.setZValue(3)
            br = text.boundingRect()
            centre = QTransform.fromTranslate(-br.width() / 2, -br.height() / 2)
            text.setTransform(centre)
            text.setFlag(QGraphicsItem.GraphicsItemFlag.ItemIgnoresTransformations)
            text.setPos(label_pos)
            text.setToolTip(f"{source} → {dest}: {', '.join(names)}")
            bg = self._scene.addRect(br.adjusted(-2, 0, 2, 0), QPen(Qt.PenStyle.NoPen),
                                     QBrush(QColor(250, 250, 250, 220)))
            bg.setTransform(centre)
            bg.setFlag(QGraphicsItem.GraphicsItemFlag.ItemIgnoresTransformations)
            bg.setPos(label_pos)
            bg.setZValue(2.5)
            self._edge_labels.append((text, bg))
        if wildcard:
            note = "; ".join(f"any state —{', '.join(tr)}→ {dest}" for dest, tr in wildcard.items())
            item = self._scene.addSimpleText(note, font)
            item.setBrush(QBrush(_EDGE_COLOR))
            bounds = self._scene.itemsBoundingRect()
            item.setPos(bounds.left(), bounds.bottom() + 8)

    def _collapse_into_containers(self, triggers: dict[tuple[str, str], list[str]],
                                  rects: dict[str, QRectF]) -> dict[tuple[str, str], list[str]]:
        """Edges with one trigger from a state to several children of a container it is not in
        (e.g. PAUSED -resume-> each TASK sub-state) become one edge to the container; likewise
        from several children to one outside state."""
        out: dict[tuple[str, str], list[str]] = defaultdict(list)
        by_source: dict[tuple[str, str, str], list[str]] = defaultdict(list)  # (source, trigger, parent) -> dests
        by_dest: dict[tuple[str, str, str], list[str]] = defaultdict(list)
        for (source, dest), names in triggers.items():
            for trig in names:
                pd, ps = self._parent_of.get(dest), self._parent_of.get(source)
                if pd and pd != source and pd != ps:
                    by_source[(source, trig, pd)].append(dest)
                if ps and ps != dest and ps != pd:
                    by_dest[(dest, trig, ps)].append(source)
        merged: set[tuple[str, str, str]] = set()
        for (source, trig, parent), dests in by_source.items():
            if len(dests) >= 2 and parent in rects:
                merged.update((source, d, trig) for d in dests)
                if trig not in out[(source, parent)]:
                    out[(source, parent)].append(trig)
        for (dest, trig, parent), sources in by_dest.items():
            if len(sources) >= 2 and parent in rects:
                merged.update((src, dest, trig) for src in sources)
                if trig not in out[(parent, dest)]:
                    out[(parent, dest)].append(trig)
        for (source, dest), names in triggers.items():
            for trig in names:
                if (source, dest, trig) not in merged and trig not in out[(source, dest)]:
                    out[(source, dest)].append(trig)
        return {k: v for k, v in out.items() if v}

    def _add_arrow(self, start: QPointF, end: QPointF, pen: QPen, offset: float) -> QPointF:
        """Draw an arrow start→end shifted `offset` to its right; returns a point for its label."""
        dx, dy = end.x() - start.x(), end.y() - start.y()
        length = math.hypot(dx, dy) or 1.0
        ux, uy = dx / length, dy / length
        nx, ny = -uy * offset, ux * offset
        s = QPointF(start.x() + nx, start.y() + ny)
        e = QPointF(end.x() + nx, end.y() + ny)
        path = QPainterPath(s)
        path.lineTo(e)
        line = QGraphicsPathItem(path)
        line.setPen(pen)
        line.setZValue(0.5)
        self._scene.addItem(line)
        head = QPolygonF([e, QPointF(e.x() - ux * 10 - uy * 4.5, e.y() - uy * 10 + ux * 4.5),
                          QPointF(e.x() - ux * 10 + uy * 4.5, e.y() - uy * 10 - ux * 4.5)])
        tip = self._scene.addPolygon(head, QPen(Qt.PenStyle.NoPen), QBrush(pen.color()))
        tip.setZValue(0.5)
        # labels sit nearer the source when the edge has a twin going back, so the two do not collide
        at = 0.38 if offset else 0.5
        return QPointF(s.x() + dx * at + nx * 1.8, s.y() + dy * at + ny * 1.8)

    # --- Qt overrides --------------------------------------------------------------------------------
    def resizeEvent(self, event: QResizeEvent) -> None:
        super().resizeEvent(event)
        self.fitInView(self._scene.sceneRect(), Qt.AspectRatioMode.KeepAspectRatio)
        self._layout_edge_labels()

    def showEvent(self, event: QShowEvent) -> None:
        super().showEvent(event)
        self.fitInView(self._scene.sceneRect(), Qt.AspectRatioMode.KeepAspectRatio)
        self._layout_edge_labels()
