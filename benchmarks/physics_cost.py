"""Measure PhysicsWorld and LidarScanner costs; prints one JSON object.

    python benchmarks/physics_cost.py [--steps 600] [--scans 20]

steps_per_wall_s: full ``PhysicsWorld.step()`` calls per wall second (commands applied, contacts
and poses read) for 3/30/100 robots wandering among the walls of a simple box world (a 30 x 30 m
hall with a 5 m grid of wall segments); real_time_factor = that x timestep. Ray throughput: one
``LidarScanner.scan_robots()`` for all robots (full-fidelity lidars), with 1 thread and all cores.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from sim.physics.lidar import LidarScanner
from sim.physics.physics_world import PhysicsWorld
from sim.robots.robot_model import load_robot_model


def box_world(size_m: float = 30.0, cell_m: float = 5.0) -> list[tuple[float, float, float, float]]:
    h = size_m / 2
    boxes = [(h, 0, h, 0.1), (h, size_m, h, 0.1), (0, h, 0.1, h), (size_m, h, 0.1, h)]
    k = int(size_m / cell_m)
    for i in range(1, k):
        for j in range(k):
            # wall segments with door gaps: 3 m of each 5 m cell edge
            boxes.append((i * cell_m, j * cell_m + 1.5, 0.05, 1.5))
            boxes.append((j * cell_m + 1.5, i * cell_m, 1.5, 0.05))
    return boxes


def make_world(n_robots: int, seed: int = 0) -> PhysicsWorld:
    models = [load_robot_model("tiago_base"), load_robot_model("ridgeback")]
    w = PhysicsWorld(box_world())
    rng = np.random.default_rng(seed)
    cells = rng.permutation(36)
    for i in range(n_robots):
        c = int(cells[i % 36])
        x = (c // 6) * 5 + 3.2 + (i // 36) * 0.0 + rng.uniform(-0.3, 0.3)
        y = (c % 6) * 5 + 3.2 + ((i // 36) - 1) * 1.1
        w.add_robot(f"r{i}", models[i % 2], x, y, rng.uniform(-3, 3))
    return w


def bench_steps(n_robots: int, steps: int) -> dict:
    rng = np.random.default_rng(1)
    with make_world(n_robots) as w:
        cmds = rng.uniform(-0.8, 0.8, size=(steps // 60 + 1, n_robots, 3))
        t0 = time.perf_counter()
        for s in range(steps):
            if s % 60 == 0:
                w.set_velocity_commands(cmds[s // 60])
            w.step()
            w.new_contacts()
        dt = time.perf_counter() - t0
        t1 = time.perf_counter()
        for _ in range(200):
            w.poses()
        poses_us = (time.perf_counter() - t1) / 200 * 1e6
        return {"robots": n_robots, "wall_boxes": w.wall_box_count, "steps_per_wall_s": round(steps / dt, 1),
                "real_time_factor": round(steps / dt * w.timestep_s, 1), "ms_per_step": round(dt / steps * 1e3, 3),
                "poses_dict_us": round(poses_us, 1),
                "contact_episodes": w.robot_robot_contacts + w.robot_wall_contacts}


def bench_rays(n_robots: int, scans: int, threads: int) -> dict:
    with make_world(n_robots) as w:
        sc = LidarScanner(w, num_threads=threads)
        sc.scan_robots()
        before = sc.rays_cast
        t0 = time.perf_counter()
        for _ in range(scans):
            sc.scan_robots()
        dt = time.perf_counter() - t0
        rays = sc.rays_cast - before
        return {"robots": n_robots, "threads": threads, "rays_per_scan": rays // scans,
                "rays_per_wall_s": int(rays / dt), "ms_per_scan_all_robots": round(dt / scans * 1e3, 2)}


def bench_wall_load(n_boxes: int) -> dict:
    rng = np.random.default_rng(2)
    boxes = np.column_stack([rng.uniform(0, 100, n_boxes), rng.uniform(0, 100, n_boxes),
                             rng.uniform(0.05, 0.5, n_boxes), rng.uniform(0.05, 0.5, n_boxes)])
    t0 = time.perf_counter()
    with PhysicsWorld(boxes) as w:
        load = time.perf_counter() - t0
        return {"wall_boxes": n_boxes, "bodies": len(w.wall_body_ids), "load_ms": round(load * 1e3, 1)}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", "--iterations", type=int, default=600, help="physics steps per case")
    ap.add_argument("--scans", type=int, default=20, help="lidar scans per case")
    args = ap.parse_args(argv)
    out = {
        "timestep_s": 1 / 60,
        "cpu_count": os.cpu_count(),
        "steps": [bench_steps(n, args.steps) for n in (3, 30, 100)],
        "rays": [bench_rays(n, args.scans, t) for n in (3, 30) for t in (1, 0)],
        "wall_load": [bench_wall_load(n) for n in (300, 3000)],
    }
    print(json.dumps(out, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
