"""Planning latency on the bundled hospital: median and p95 [ms] per robot radius, printed as JSON.

    python benchmarks/planning_latency.py [--iterations 200] [--seed 0]

Three request kinds per robot: station -> station (cost-to-go fields cached per station, as in the
simulator), random free point -> station, and random free point -> random free point (goal never
seen before: a fresh, cost-bounded Dijkstra each time). Also reports the planner build time.
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from sim.maps.map_loader import load_map
from sim.motion.path_planner import GridPlanner

ROBOTS = {"tiago": 0.27, "ridgeback": 0.62}


def _stats(samples_s: list[float]) -> dict:
    ms = np.asarray(samples_s) * 1e3
    return {"n": int(ms.size), "median_ms": round(float(np.median(ms)), 3),
            "p95_ms": round(float(np.percentile(ms, 95)), 3), "max_ms": round(float(ms.max()), 3)}


def run(iterations: int, seed: int) -> dict:
    loaded = load_map("hospital")
    grid = loaded.grid
    stations = [(s.x_m, s.y_m) for s in loaded.stations.values()]
    rng = np.random.default_rng(seed)
    out: dict = {"map": loaded.name, "grid_shape": list(grid.shape), "iterations": iterations}
    for robot, radius in ROBOTS.items():
        t0 = time.perf_counter()
        planner = GridPlanner(grid, radius)
        build_s = time.perf_counter() - t0
        free_cells = np.argwhere(~grid.inflated(radius + 0.05))

        def free_point(free_cells: np.ndarray = free_cells) -> tuple[float, float]:
            iy, ix = free_cells[rng.integers(len(free_cells))]
            return grid.cell_center(int(ix), int(iy))

        kinds: dict[str, list[float]] = {"station_pairs": [], "free_to_station": [],
                                         "free_to_free": []}
        failures = 0
        for _ in range(iterations):
            a, b = rng.choice(len(stations), size=2, replace=False)
            requests = {"station_pairs": (stations[a], stations[b]),
                        "free_to_station": (free_point(), stations[b]),
                        "free_to_free": (free_point(), free_point())}
            for kind, (start, goal) in requests.items():
                t = time.perf_counter()
                path = planner.plan(start, goal)
                kinds[kind].append(time.perf_counter() - t)
                failures += path is None
        all_samples = [s for v in kinds.values() for s in v]
        out[robot] = {"radius_m": radius, "build_ms": round(build_s * 1e3, 1),
                      "unreachable": failures, "all": _stats(all_samples),
                      **{k: _stats(v) for k, v in kinds.items()}}
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--iterations", type=int, default=200)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    print(json.dumps(run(args.iterations, args.seed), indent=2))


if __name__ == "__main__":
    main()
