"""Where map labels go so that none covers another: greedy placement in priority order (ours).

Each label is tried at a few spots around its anchor point (right-above first, where a station's
name has always been); the first spot that stays inside the view and overlaps nothing placed
before it wins, and a label with no such spot is hidden. Callers pass labels highest priority
first (robots before stations) and rectangles already taken (the station squares).
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

from PySide6.QtCore import QPointF, QRectF

# (dx, dy) of a label's top-left corner from its anchor, in units of (gap, gap) plus its own size:
# right-above, right-below, left-above, left-below, centred above, centred below
_SPOTS: tuple[tuple[float, float, float, float], ...] = (
    (1, -1, 0.0, -1.0), (1, 1, 0.0, 0.0), (-1, -1, -1.0, -1.0), (-1, 1, -1.0, 0.0),
    (0, -1, -0.5, -1.0), (0, 1, -0.5, 0.0))


def candidate_rects(anchor: QPointF, width: float, height: float, gap: float) -> list[QRectF]:
    """The spots tried for one label, in order of preference."""
    return [QRectF(anchor.x() + gx * gap + fw * width, anchor.y() + gy * gap + fh * height, width, height)
            for gx, gy, fw, fh in _SPOTS]


def place_labels(labels: Sequence[tuple[QPointF, float, float]], view: QRectF, taken: Iterable[QRectF] = (),
                 gap: float = 6.0, spots: int = len(_SPOTS)) -> list[QRectF | None]:
    """For each ``(anchor, width, height)`` [px], its rectangle, or None when it must be hidden;
    `spots` limits the spots tried (1: the label stays where it is, or is hidden)."""
    placed = [QRectF(r) for r in taken]
    out: list[QRectF | None] = []
    for anchor, width, height in labels:
        spot = None
        for rect in candidate_rects(anchor, width, height, gap)[:spots]:
            if view.contains(rect) and not any(rect.intersects(other) for other in placed):
                spot = rect
                break
        if spot is not None:
            placed.append(spot)
        out.append(spot)
    return out
