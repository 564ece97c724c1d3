"""The shift report's PNG plots (matplotlib, Agg canvas, no pyplot state), from a `ShiftSummary`."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from sim.shift_report.shift_metrics import ShiftSummary

PLOT_FILES = {"deliveries": "deliveries_by_type_and_priority.png", "times": "delivery_times.png",
              "utilisation": "robot_utilisation.png"}


def _figure(width_in: float, height_in: float) -> Figure:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width_in, height_in), dpi=110)
    FigureCanvasAgg(fig)
    return fig


def plot_deliveries(summary: ShiftSummary, path: Path) -> None:
    """Completed tasks per task type, stacked by priority (most urgent on top)."""
    fig = _figure(8.0, 3.8)
    ax = fig.add_subplot()
    types = sorted({t for t, _ in summary.deliveries}) or ["(none)"]
    priorities = sorted({p for _, p in summary.deliveries})
    bottom = [0] * len(types)
    from matplotlib import colormaps

    colours = colormaps["viridis"]
    for i, p in enumerate(priorities):
        counts = [summary.deliveries.get((t, p), 0) for t in types]
        ax.bar(types, counts, bottom=bottom, label=f"priority {p}",
               color=colours(i / max(1, len(priorities) - 1)))
        bottom = [b + c for b, c in zip(bottom, counts, strict=True)]
    ax.set_ylabel("deliveries (completed tasks)")
    ax.set_title("Deliveries by task type and priority")
    if priorities:
        handles, labels = ax.get_legend_handles_labels()  # most urgent on top, beside the bars
        ax.legend(handles[::-1], labels[::-1], fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    fig.tight_layout()
    fig.savefig(path)


def plot_times(summary: ShiftSummary, path: Path) -> None:
    """Histograms of assignment-to-completion and waiting time, with p50 and p95 marked."""
    from sim.shift_report.shift_metrics import percentile

    fig = _figure(8.0, 3.6)
    for i, (values, title) in enumerate(((summary.assign_to_done_s, "assignment → completion"),
                                         (summary.wait_s, "waiting (assigned → started)"))):
        ax = fig.add_subplot(1, 2, i + 1)
        if values:
            ax.hist(values, bins=min(20, max(5, len(values) // 2)), color="#1f77b4", alpha=0.8)
            for q, style in ((50, "-"), (95, "--")):
                v = percentile(values, q) or 0.0
                ax.axvline(v, color="#d62728", linestyle=style, label=f"p{q} {v:.0f} s")
            ax.legend(fontsize=8)
        else:
            ax.text(0.5, 0.5, "no tasks", ha="center", va="center", transform=ax.transAxes)
        ax.set_xlabel("fleet seconds")
        ax.set_ylabel("tasks")
        ax.set_title(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(path)


def plot_utilisation(summary: ShiftSummary, path: Path) -> None:
    """Each robot's share of the window with an ongoing task."""
    robots = list(summary.utilisation) or ["(none)"]
    fig = _figure(max(4.0, 0.9 * len(robots) + 2.0), 3.4)
    ax = fig.add_subplot()
    shares = [100.0 * summary.utilisation.get(r, 0.0) for r in robots]
    bars = ax.bar(robots, shares, color="#2ca02c")
    for bar, share in zip(bars, shares, strict=True):
        ax.text(bar.get_x() + bar.get_width() / 2, share + 1, f"{share:.0f}%", ha="center", fontsize=8)
    ax.set_ylim(0, 105)
    ax.set_ylabel("% of the window with a task")
    ax.set_title("Robot utilisation")
    fig.tight_layout()
    fig.savefig(path)


def write_plots(summary: ShiftSummary, out: Path) -> dict[str, str]:
    """Every plot into `out`; returns {key: file name}."""
    plot_deliveries(summary, out / PLOT_FILES["deliveries"])
    plot_times(summary, out / PLOT_FILES["times"])
    plot_utilisation(summary, out / PLOT_FILES["utilisation"])
    return dict(PLOT_FILES)
