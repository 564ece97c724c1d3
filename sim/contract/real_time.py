"""The real-time factor, defined once: the CLI's progress line, summary.json and the console's
worker all measure it this way."""

from __future__ import annotations


def real_time_factor(sim_s: float, wall_s: float) -> float:
    """Sim seconds per wall second (0 before any wall time has passed)."""
    return sim_s / wall_s if wall_s > 0 else 0.0
