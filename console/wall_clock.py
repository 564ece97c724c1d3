"""The time of day of a sim time: snapshots' arrivals remembered as (sim time, time of day) anchors."""

from __future__ import annotations

import bisect
import time
from collections import deque
from datetime import datetime

CLOCK_ANCHORS = 256
"""Snapshots remembered (sim time, time of day) to date events between them."""


class WallClock:
    """(sim time [s], time of day [s since the epoch]) per snapshot, to date events between them."""

    def __init__(self, max_anchors: int = CLOCK_ANCHORS) -> None:
        self._anchors: deque[tuple[float, float]] = deque(maxlen=max_anchors)  # (sim, wall) per snapshot

    def record(self, sim_time_s: float, paused: bool) -> None:
        """A snapshot at `sim_time_s` arrived now (`paused`: the operator paused the simulation)."""
        if not self._anchors or sim_time_s > self._anchors[-1][0]:
            self._anchors.append((sim_time_s, time.time()))
        elif paused:  # sim time stands still: what happens now, happens now
            self._anchors[-1] = (sim_time_s, time.time())

    def wall_time_of(self, sim_time_s: float, speed: float) -> datetime:
        """The time of day when the simulation was at `sim_time_s` of this run: interpolated
        between the arrivals of the two snapshots around it (an event happens between the
        snapshot before and the one that brings it); before the first, extrapolated at `speed`."""
        anchors = self._anchors
        if not anchors:
            return datetime.now()
        i = bisect.bisect_left(anchors, (sim_time_s, -1.0))
        if i == 0:
            sim_s, wall_s = anchors[0]
            return datetime.fromtimestamp(wall_s - (sim_s - sim_time_s) / max(speed, 1e-6))
        if i == len(anchors):
            return datetime.fromtimestamp(anchors[-1][1])
        (s0, w0), (s1, w1) = anchors[i - 1], anchors[i]
        share = 1.0 if s1 <= s0 else (sim_time_s - s0) / (s1 - s0)
        return datetime.fromtimestamp(w0 + share * (w1 - w0))
