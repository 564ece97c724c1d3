"""A robot's states over sim time: one lane coloured by state, with a time axis and a legend.

Fed from the snapshots' `StateEvent`s (the robot entered `dest` at `t_s`) and the current sim
time; painted with QPainter over the last `window_s` seconds of sim time.
"""

from __future__ import annotations

import bisect
from collections import deque

from PySide6.QtCore import QRectF, QSize
from PySide6.QtGui import QColor, QPainter, QPaintEvent, QPen
from PySide6.QtWidgets import QSizePolicy, QWidget

from console.state_colors import STATE_COLORS, state_qcolor

_NICE_STEPS_S = (1, 2, 5, 10, 15, 30, 60, 120, 300, 600, 900, 1800, 3600, 7200)
MAX_TRANSITIONS = 20_000
"""Older transitions are forgotten (the lane shows a window anyway)."""
MIN_SPAN_S = 60.0
"""The lane spans at least this much sim time, so a young session does not fill it at once."""


def _format_tick(t: float) -> str:
    m, s = divmod(round(t), 60)
    return f"{m}:{s:02d}" if m else f"{s}s"


class StateTimeline(QWidget):
    """One lane: which state the robot was in, when."""

    def __init__(self, window_s: float = 300.0, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.window_s = float(window_s)
        self._starts: deque[float] = deque(maxlen=MAX_TRANSITIONS)
        self._states: deque[str] = deque(maxlen=MAX_TRANSITIONS)
        self._now_s = 0.0
        self.setSizePolicy(QSizePolicy.Policy.Expanding, QSizePolicy.Policy.Fixed)
        self.setFixedHeight(self.sizeHint().height())

    # --- feeding -------------------------------------------------------------------------------------
    def add_transition(self, t_s: float, state: str) -> None:
        """The robot entered `state` at sim time `t_s` (out-of-order times are put in place)."""
        t_s = float(t_s)
        if self._states and self._states[-1] == state and (not self._starts or self._starts[-1] <= t_s):
            return
        if not self._starts or t_s >= self._starts[-1]:
            self._starts.append(t_s)
            self._states.append(state)
        else:  # rare: an event older than the last one
            starts, states = list(self._starts), list(self._states)
            i = bisect.bisect_right(starts, t_s)
            starts.insert(i, t_s)
            states.insert(i, state)
            self._starts, self._states = deque(starts, maxlen=MAX_TRANSITIONS), deque(states, maxlen=MAX_TRANSITIONS)
        self._now_s = max(self._now_s, t_s)
        self.update()

    def set_now(self, t_s: float) -> None:
        if t_s != self._now_s:
            self._now_s = max(self._now_s, float(t_s))
            self.update()

    def current_state(self) -> str | None:
        return self._states[-1] if self._states else None

    def segments(self) -> list[tuple[float, float, str]]:
        """``(start_s, end_s, state)`` for every remembered stretch; the last ends now."""
        starts = list(self._starts)
        ends = [*starts[1:], max(self._now_s, starts[-1])] if starts else []
        return [(s, e, st) for s, e, st in zip(starts, ends, self._states, strict=False)]

    # --- painting ------------------------------------------------------------------------------------
    def sizeHint(self) -> QSize:
        hint = super().sizeHint()
        hint.setHeight(self._lane_top() + 24 + 2 * self.fontMetrics().height() + 10)
        return hint

    def _lane_top(self) -> int:
        return 4

    def paintEvent(self, event: QPaintEvent) -> None:
        painter = QPainter(self)
        fm = self.fontMetrics()
        left, right = 8, self.width() - 8
        lane_top, lane_h = self._lane_top(), 24
        lane = QRectF(left, lane_top, max(1, right - left), lane_h)
        painter.fillRect(lane, QColor("#eceff1"))
        t1 = max(self._now_s, min(self.window_s, MIN_SPAN_S))  # grows to the window, then scrolls
        t0 = max(0.0, t1 - self.window_s)
        span = max(1e-6, t1 - t0)

        def x_of(t: float) -> float:
            return left + (t - t0) / span * lane.width()

        for start, end, state in self.segments():
            if end < t0:
                continue
            xa, xb = x_of(max(start, t0)), x_of(min(end, t1))
            painter.fillRect(QRectF(xa, lane_top, max(1.0, xb - xa), lane_h), state_qcolor(state))
        painter.setPen(QPen(QColor("#90a4ae"), 1))
        painter.drawRect(lane)
        # time axis
        step = next((s for s in _NICE_STEPS_S if span / s <= max(2, lane.width() / 70)), _NICE_STEPS_S[-1])
        painter.setPen(QPen(QColor("#37474f"), 1))
        tick = (int(t0 // step) + 1) * step if t0 % step else t0
        axis_y = lane_top + lane_h
        while tick <= t1 + 1e-9:
            x = x_of(tick)
            painter.drawLine(int(x), axis_y, int(x), axis_y + 4)
            text = _format_tick(tick)
            w = fm.horizontalAdvance(text)
            painter.drawText(int(min(max(left, x - w / 2), right - w)), axis_y + 4 + fm.ascent(), text)
            tick += step
        # legend
        y = axis_y + 8 + fm.height() + fm.ascent()
        x = left
        for state in STATE_COLORS:
            w = fm.horizontalAdvance(state)
            if x + 14 + w > right:
                break
            painter.fillRect(QRectF(x, y - fm.ascent() + 1, 10, 10), state_qcolor(state))
            painter.drawText(x + 14, y, state)
            x += 14 + w + 14
        painter.end()

