"""report.md and its PNG plots for an experiment (`sim.experiment.runner`), readable on its own.

Plots (matplotlib, Agg canvas, no pyplot state): task time per priority class and condition (box
plots), ratio to free flow per priority (median bars, whiskers to the 5th/95th percentile), and the
trajectories of the first seed of `rules` and `no_rules` over the occupancy map with the YIELD and
PASS entry points marked.
"""

from __future__ import annotations

import logging
import math
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from sim.experiment.records import Trajectory
    from sim.experiment.results import ExperimentResult
    from sim.maps.occupancy_grid import OccupancyGrid

log = logging.getLogger(__name__)

CONDITION_COLOURS = {"rules": "#1f77b4", "no_rules": "#d62728", "free_flow": "#2ca02c"}
PLOT_FILES = {"time": "task_time_by_priority.png", "ratio": "ratio_to_free_flow.png",
              "trajectories": "trajectories.png"}
NO_VALUE = "\N{EN DASH}"
"""What a table cell or the seed range shows where there is no number."""


def _fmt(v: Any, digits: int = 2, suffix: str = "") -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return NO_VALUE
    return f"{v:.{digits}f}{suffix}"


def _priorities(summary: dict) -> list[str]:
    keys = set()
    for c in summary["conditions"].values():
        keys |= {k for k in c["by_priority"] if k != "all"}
    return sorted(keys, key=int, reverse=True)


def verdict(summary: dict) -> list[str]:
    """Sentences computed from the numbers, including the unflattering ones."""
    conds = summary["conditions"]
    prios = _priorities(summary)
    out: list[str] = []
    if not prios:
        return ["No task completed in any condition; there is nothing to compare."]

    def ratio(cond: str, key: str) -> float | None:
        return conds[cond]["by_priority"].get(key, {}).get("time_ratio_to_free_flow", {}).get("median")

    def done(cond: str, key: str) -> tuple[int, int]:
        b = conds[cond]["by_priority"].get(key, {"completed": 0, "tasks": 0})
        return b["completed"], b["tasks"]

    top, low = prios[0], prios[-1]
    r, n = ratio("rules", top), ratio("no_rules", top)
    if r is not None and n is not None:
        out.append(f"With the rules on, the priority-{top} tasks took {r:.2f}x their free-flow time (median), "
                   f"against {n:.2f}x without rules.")
        if r < n - 0.01:
            out.append("So the highest-priority tasks were faster with the rules on than without.")
        elif r > n + 0.01:
            out.append(f"The highest-priority tasks were NOT faster with the rules on: they took longer "
                       f"({r:.2f}x vs {n:.2f}x free flow) than without rules.")
        else:
            out.append("For the highest-priority tasks the rules made no measurable difference (within 1%).")
    else:
        for cond, v, label in (("rules", r, "With the rules on"), ("no_rules", n, "Without rules")):
            k, total = done(cond, top)
            if v is not None:
                out.append(f"{label}, the priority-{top} tasks took {v:.2f}x their free-flow time (median; "
                           f"{k} of {total} completed).")
            else:
                out.append(f"{label}, no priority-{top} task could be compared with free flow "
                           f"({k} of {total} completed).")
    for cond, label in (("rules", "with the rules on"), ("no_rules", "without rules")):
        k, total = done(cond, top)
        if k < total and (r is not None and n is not None):
            out.append(f"Only {k} of {total} priority-{top} tasks completed {label}.")
    if low != top:
        r, n = ratio("rules", low), ratio("no_rules", low)
        if r is not None and n is not None:
            cost = "more than" if r > n + 0.01 else ("less than" if r < n - 0.01 else "about as long as")
            out.append(f"The lowest-priority tasks (priority {low}) took {r:.2f}x their free-flow time with the "
                       f"rules and {n:.2f}x without ({cost} without rules).")
    ra, na = ratio("rules", "all"), ratio("no_rules", "all")
    if ra is not None and na is not None:
        out.append(f"Over all tasks the median was {ra:.2f}x free flow with rules and {na:.2f}x without.")
    cr, cn = conds["rules"]["robot_collisions"], conds["no_rules"]["robot_collisions"]
    out.append(f"Robot-robot collisions: {cr['total']} in {cr['runs_with_collisions']} of "
               f"{conds['rules']['runs']} runs with the rules, {cn['total']} in {cn['runs_with_collisions']} of "
               f"{conds['no_rules']['runs']} runs without"
               + (" (the rules did not prevent all contacts)." if cr["total"] else "."))
    incomplete = {c: conds[c]["by_priority"]["all"]["tasks"] - conds[c]["by_priority"]["all"]["completed"]
                  for c in conds}
    if any(incomplete.values()):
        out.append("Tasks not completed: " + ", ".join(f"{c} {k}" for c, k in incomplete.items()) + ".")
    bad = summary["not_finished"]
    if bad:
        out.append(f"{len(bad)} run(s) did not finish (crashed or timed out); see the list below. Their completed "
                   "tasks are included, the rest are missing from the statistics.")
    return out


def _table(summary: dict) -> list[str]:
    lines = ["| condition | priority | tasks done | time mean [s] | time median [s] | time p95 [s] | "
             "path median [m] | time / free flow (median) | time / free flow (p95) | path / free flow (median) |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for cond, c in summary["conditions"].items():
        for key in [*_priorities(summary), "all"]:
            b = c["by_priority"].get(key)
            if b is None:
                continue
            tt, pl = b["task_time_s"], b["path_length_m"]
            rt, rp = b["time_ratio_to_free_flow"], b["path_ratio_to_free_flow"]
            lines.append(f"| {cond} | {key} | {b['completed']}/{b['tasks']} | {_fmt(tt['mean'], 1)} | "
                         f"{_fmt(tt['median'], 1)} | {_fmt(tt['p95'], 1)} | {_fmt(pl['median'], 1)} | "
                         f"{_fmt(rt['median'], 3, 'x')} | {_fmt(rt['p95'], 3, 'x')} | {_fmt(rp['median'], 3, 'x')} |")
    return lines


def _runs_table(summary: dict) -> list[str]:
    lines = ["| condition | runs | finished | timed out | crashed | robot-robot collisions (runs with any) | "
             "robot-wall contacts | yields | passes |", "|---|---|---|---|---|---|---|---|---|"]
    for cond, c in summary["conditions"].items():
        rc = c["robot_collisions"]
        lines.append(f"| {cond} | {c['runs']} | {c['runs_finished']} | {c['runs_timeout']} | {c['runs_crashed']} | "
                     f"{rc['total']} ({rc['runs_with_collisions']}) | {c['robot_wall_collisions']['total']} | "
                     f"{c['yields']} | {c['passes']} |")
    return lines


def write_report(result: ExperimentResult, out_dir: str | Path, *, plots: bool = True) -> Path:
    """Write DIR/report.md (and the plots unless `plots` is False); returns the report's path."""
    out = Path(out_dir)
    s = result.summary
    plot_files: dict[str, str] = {}
    if plots:
        try:
            plot_files = write_plots(result, out)
        except Exception:  # a plot must not lose the numbers
            log.exception("plotting failed; the report is written without plots")
    m = s["machine"]
    first, last = (s["seeds"][0], s["seeds"][-1]) if s["seeds"] else (NO_VALUE, NO_VALUE)
    lines = [
        f"# Experiment: {s['scenario']}",
        "",
        f"Scenario `{s['scenario_file']}`, seeds {first}..{last} "
        f"({len(s['seeds'])} seeds) in three conditions: **rules** (traffic rules on), **no_rules** (off: robots "
        "rely on local obstacle handling alone — slow down, stop, replan) and **free_flow** (each robot alone on the "
        "map with its own tasks: the physical bound on each task's time and path).",
        "",
        f"Seeds: seed 0 is the nominal scenario; every seed used here (1..N) jitters each start pose by up to "
        f"{s['seed_jitter']['start_pose_m'] * 100:.0f} cm and each task's release time by up to "
        f"{s['seed_jitter']['release_time_s']:g} s. The free-flow run of a seed uses exactly that seed's jittered "
        "starts and release times, so each free-flow task is the same problem minus the other robots.",
        "",
        f"{s['simulations']} simulations (free flow: one per robot) on {s['jobs']} worker process(es): "
        f"**{s['wall_time_s']:.1f} s wall time** ({s['cpu_time_s']:.1f} s summed over the runs), on "
        f"{m['platform']}, {m['cpu_count']} CPUs, Python {m['python']}. Max sim time per run "
        f"{s['max_sim_time_s']:g} s, wall-clock limit per run {s['run_timeout_s']:g} s.",
        "",
        "## Verdict",
        "",
        " ".join(verdict(s)),
        "",
        "## Task time and path per priority class",
        "",
        "Task time = the task's start to its finish (including the waiting time at the goal). Ratios to free flow "
        "are computed per task (matched by seed and scenario task index), then aggregated. Only completed tasks "
        "enter the statistics; a task started after an earlier task of its robot failed starts from somewhere "
        "else than in free flow, so it gets no ratio (its time and path still count in the time and path columns).",
        "",
        *_table(s),
        "",
        "## Runs",
        "",
        *_runs_table(s),
        "",
        "Yields and passes: YIELD / PASS entries ordered by the traffic rules, summed over robots and runs. "
        "Collisions: robot-robot contact episodes.",
        "",
    ]
    if s["not_finished"]:
        lines += ["### Runs that did not finish", "", "| condition | seed | status | reason |", "|---|---|---|---|"]
        for r in s["not_finished"]:
            reason = (r["reason"] or "").replace("|", "\\|").replace("\n", " ")
            lines.append(f"| {r['condition']} | {r['seed']} | {r['status']} | {reason} |")
        lines.append("")
    if plot_files:
        lines += ["## Plots", ""]
        captions = {"time": "Task time per priority class and condition (box: quartiles, whiskers 5-95%).",
                    "ratio": "Task time and path length relative to free flow per priority class (bar: median, "
                             "whiskers 5th-95th percentile). 1.0 = as fast as alone on the map.",
                    "trajectories": "Trajectories of the first seed, rules (left) and no rules (right): one colour "
                                    "per robot, ▲ YIELD entry, ■ PASS entry, ○ start, × end."}
        for key, name in plot_files.items():
            lines += [captions[key], "", f"![{key}]({name})", ""]
    lines += ["## Files", "",
              "- `runs.csv`: one row per task per run. `task_time_s` = start to finish, `arrival_time_s` = start to "
              "arrival; `yields`/`passes` = YIELD/PASS entries of the task's robot during the whole run "
              "(`task_yields`/`task_passes`: during this task); `robot_collisions` = the run's robot-robot collision "
              "count; `task_index` = the task's index in the scenario (the key for matching with free flow); "
              "`run_status` finished / timeout / crashed; status `not_run` = a task the run never released; "
              "`after_unfinished_task` = 1: an earlier task of the robot failed, so no ratio to free flow; "
              "`longest_stand_s` = the longest the robot was under way for the task (driving, in PASS or YIELD) "
              "without getting nearer its station.",
              "- `summary.json`: these statistics, every run's status and reason, the machine.",
              "- `trajectories.json`: the sampled poses behind the trajectory plot.", ""]
    path = out / "report.md"
    path.write_text("\n".join(lines), encoding="utf-8")
    return path


# ---------------------------------------------------------------------------------------------- plots
def _figure(w: float, h: float):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(w, h), dpi=110)
    FigureCanvasAgg(fig)
    return fig


def write_plots(result: ExperimentResult, out: Path) -> dict[str, str]:
    import matplotlib

    matplotlib.use("Agg", force=False)
    files = {}
    rows = result.rows
    prios = sorted({r.task.priority for r in rows}, reverse=True)
    conds = ["rules", "no_rules", "free_flow"]

    # 1. task time per priority class
    fig = _figure(max(6.0, 1.6 * len(prios) + 2), 4.2)
    ax = fig.add_subplot(111)
    width = 0.8 / len(conds)
    for k, cond in enumerate(conds):
        data = [[r.task.task_time_s for r in rows if r.condition == cond and r.task.priority == p
                 and r.task.task_time_s is not None] or [math.nan] for p in prios]
        pos = np.arange(len(prios)) + (k - 1) * width
        bp = ax.boxplot(data, positions=pos, widths=width * 0.85, whis=(5, 95), patch_artist=True,
                        showfliers=True, manage_ticks=False, medianprops={"color": "k"})
        for box in bp["boxes"]:
            box.set_facecolor(CONDITION_COLOURS[cond])
            box.set_alpha(0.6)
        ax.plot([], [], "s", color=CONDITION_COLOURS[cond], label=cond)
    ax.set_xticks(np.arange(len(prios)), [f"priority {p}" for p in prios])
    ax.set_ylabel("task time [s] (start to finish)")
    ax.set_title(f"{result.summary['scenario']}: task time per priority, {len(result.summary['seeds'])} seeds")
    ax.legend()
    ax.grid(axis="y", alpha=0.3)
    fig.tight_layout()
    fig.savefig(out / PLOT_FILES["time"])
    files["time"] = PLOT_FILES["time"]

    # 2. ratio to free flow
    fig = _figure(max(7.0, 1.8 * len(prios) + 2), 4.2)
    axes = [fig.add_subplot(1, 2, 1), fig.add_subplot(1, 2, 2)]
    for ax, col, label in zip(axes, ("time_ratio_to_free_flow", "path_ratio_to_free_flow"),
                              ("task time", "path length"), strict=True):
        for k, cond in enumerate(("rules", "no_rules")):
            med, lo, hi = [], [], []
            for p in prios:
                v = [getattr(r, col) for r in rows
                     if r.condition == cond and r.task.priority == p and getattr(r, col) is not None]
                if v:
                    m = float(np.median(v))
                    med.append(m)
                    lo.append(m - float(np.percentile(v, 5)))
                    hi.append(float(np.percentile(v, 95)) - m)
                else:
                    med.append(math.nan)
                    lo.append(0.0)
                    hi.append(0.0)
            pos = np.arange(len(prios)) + (k - 0.5) * 0.38
            ax.bar(pos, med, 0.36, yerr=[lo, hi], capsize=3, color=CONDITION_COLOURS[cond], alpha=0.75, label=cond)
        ax.axhline(1.0, color=CONDITION_COLOURS["free_flow"], ls="--", lw=1, label="free flow")
        ax.set_xticks(np.arange(len(prios)), [str(p) for p in prios])
        ax.set_xlabel("priority")
        ax.set_ylabel(f"{label} / free flow")
        ax.grid(axis="y", alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle("Ratio to free flow per task (median, 5-95%)")
    fig.tight_layout()
    fig.savefig(out / PLOT_FILES["ratio"])
    files["ratio"] = PLOT_FILES["ratio"]

    # 3. trajectories
    trajectories = {r.condition: r.trajectory for r in result.runs if r.trajectory}
    if trajectories:
        grid = result.grid
        panels = [c for c in ("rules", "no_rules") if c in trajectories]
        ratio = grid.height_m / grid.width_m if grid is not None else 0.6
        fig = _figure(7.5 * len(panels), 7.5 * ratio + 1.2)
        for i, cond in enumerate(panels):
            ax = fig.add_subplot(1, len(panels), i + 1)
            _draw_trajectories(ax, grid, trajectories[cond])
            seed = next(r.seed for r in result.runs if r.condition == cond and r.trajectory)
            ax.set_title(f"{cond}, seed {seed}")
        fig.tight_layout()
        fig.savefig(out / PLOT_FILES["trajectories"])
        files["trajectories"] = PLOT_FILES["trajectories"]
    return files


def _draw_trajectories(ax: Any, grid: OccupancyGrid | None, traj: Trajectory) -> None:
    if grid is not None:
        x0, y0 = grid.origin_x_m, grid.origin_y_m
        extent = (x0, x0 + grid.nx * grid.resolution_m, y0, y0 + grid.ny * grid.resolution_m)
        ax.imshow(grid.occupied.astype(float), origin="lower", extent=extent, cmap="Greys", vmin=0, vmax=1.6,
                  interpolation="nearest")
    names = list(traj.x_m)
    colours = {n: f"C{i % 10}" for i, n in enumerate(names)}
    for n in names:
        x, y = np.asarray(traj.x_m[n]), np.asarray(traj.y_m[n])
        if x.size == 0:
            continue
        ax.plot(x, y, "-", color=colours[n], lw=1.6, label=n)
        ax.plot(x[0], y[0], "o", mfc="none", color=colours[n], ms=7)
        ax.plot(x[-1], y[-1], "x", color=colours[n], ms=7)
    for mark in traj.marks:
        ax.plot(mark.x_m, mark.y_m, "^" if mark.state == "YIELD" else "s", ms=9,
                color=colours.get(mark.robot, "k"), mec="k", mew=1.0)
    ax.plot([], [], "^", color="w", mec="k", label="YIELD")
    ax.plot([], [], "s", color="w", mec="k", label="PASS")
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.legend(fontsize=8, loc="best")
