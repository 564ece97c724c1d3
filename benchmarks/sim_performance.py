"""Simulation speed on this machine, printed as one JSON object.

    python benchmarks/sim_performance.py [--quick] [--sim-time 60] [--pairs 300] [--seed 0]

* ``paper``: real-time factor (sim s per wall s) of resources/scenarios/paper.yaml, headless, to
  the end (or --sim-time in --quick mode).
* ``fleet``: real-time factor of 10, 30 and 100 robots on the bundled hospital (generated: robots at
  distinct stations and free points at least 1.6 m apart, every fourth a Ridgeback, the rest TIAGo
  Base, two tasks each to random stations with random priorities; fixed seed), --sim-time sim s each.
* ``planning``: global planning latency, `sim.motion.path_planner.GridPlanner` on the hospital grid with
  the engine's TIAGo Base radius and margin, over random station pairs: all requests, and split into
  the first request per goal (a new cost-to-go field) and the rest (cached field).
* ``overhead``: our loop against a bare pybullet loop on the same bodies (same walls, same robot
  bodies at the same starts) casting the same rays (the engine's ray counts, rates and start
  offsets; one numpy-built rayTestBatch per step for the due lidars), with no planning, rules or
  state machines. ``engine_speed_over_bare`` = engine steps per wall s / bare steps per wall s.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from sim.engine.engine import PHYSICS_DT_S, Engine  # noqa: E402
from sim.engine.world_setup import PLANNING_MARGIN_M, planning_radius_m  # noqa: E402
from sim.maps.map_loader import load_map  # noqa: E402
from sim.maps.wall_rectangles import rectangles_world  # noqa: E402
from sim.motion.path_planner import GridPlanner  # noqa: E402
from sim.physics.lidar import MAX_BATCH, angles as lidar_angles, start_offsets  # noqa: E402
from sim.physics.physics_world import PhysicsWorld  # noqa: E402
from sim.physics.pybullet_client import pybullet  # noqa: E402
from sim.robots.robot_model import load_robot_model  # noqa: E402
from sim.world.scenario import load_scenario, parse_scenario  # noqa: E402

PAPER = ROOT / "resources" / "scenarios" / "paper.yaml"


def machine() -> dict:
    return {"platform": platform.platform(), "machine": platform.machine(), "processor": platform.processor(),
            "python": platform.python_version(), "cpu_count": os.cpu_count(),
            "pybullet_api": pybullet.getAPIVersion()}


def run_engine(engine: Engine, sim_time_s: float | None) -> dict:
    """Run to the end (or `sim_time_s`); real-time factor and what happened."""
    t0 = time.perf_counter()
    if sim_time_s is None:
        engine.run()
    else:
        steps = round(sim_time_s / PHYSICS_DT_S)
        engine.step(steps * PHYSICS_DT_S)
    wall = time.perf_counter() - t0
    tasks = engine.fleet.manager.tasks()
    return {"robots": len(engine.robots), "sim_time_s": round(engine.sim_time_s, 2), "wall_s": round(wall, 3),
            "real_time_factor": round(engine.sim_time_s / wall, 2),
            "steps_per_wall_s": round(engine.step_index / wall, 1),
            "tasks_completed": sum(t.status.value == "completed" for t in tasks), "tasks": len(tasks),
            "robot_robot_collisions": engine.robot_robot_collisions,
            "lidar_rays_per_scan": {m.name: m.lidar.rays for m in engine.world.robot_models.values()}}


def fleet_scenario(n: int, seed: int):
    """n robots at distinct stations / free points of the hospital, two random tasks each."""
    return parse_scenario(fleet_scenario_data(n, seed), file=f"<generated {n} robots>", base_dir=ROOT)


def fleet_scenario_data(n: int, seed: int) -> dict:
    """The scenario of `fleet_scenario` as plain data (a scenario file's contents)."""
    loaded = load_map("hospital")
    grid = loaded.grid
    rng = np.random.default_rng(seed)
    stations = list(loaded.stations.values())
    free = np.argwhere(~grid.inflated(0.7))
    points: list[tuple[float, float]] = []
    for st in stations:
        if all(math.hypot(st.x_m - x, st.y_m - y) >= 1.6 for x, y in points):
            points.append((st.x_m, st.y_m))
    tries = 0
    while len(points) < n and tries < 200000:
        iy, ix = free[rng.integers(len(free))]
        x, y = grid.cell_center(int(ix), int(iy))
        tries += 1
        if all(math.hypot(x - px, y - py) >= 1.6 for px, py in points):
            points.append((x, y))
    if len(points) < n:
        raise RuntimeError(f"found only {len(points)} start points for {n} robots")
    order = rng.permutation(len(points))[:n]
    robots, tasks = [], []
    for k, i in enumerate(order.tolist()):
        name = f"r{k:03d}"
        x, y = points[i]
        robots.append({"name": name, "model": "ridgeback" if k % 4 == 3 else "tiago_base",
                       "start": {"x": float(x), "y": float(y), "yaw": float(rng.uniform(-math.pi, math.pi))}})
        for j in range(2):
            goal = stations[int(rng.integers(len(stations)))].id
            tasks.append({"robot": name, "goal": goal, "priority": int(rng.integers(1, 10)),
                          "task_type": "delivery", "at": float(j * rng.uniform(0, 10))})
    data = {"name": f"hospital-{n}-robots", "map": "hospital", "robots": robots, "tasks": tasks,
            "options": {"max_sim_time": 3600, "seed": 0}}
    return data


def bench_planning(pairs: int, seed: int) -> dict:
    loaded = load_map("hospital")
    model = load_robot_model("tiago_base")
    t0 = time.perf_counter()
    radius_m = round(planning_radius_m(model, loaded.grid.resolution_m), 3)
    planner = GridPlanner(loaded.grid, robot_radius_m=radius_m, margin_m=PLANNING_MARGIN_M)
    build = time.perf_counter() - t0
    stations = [(s.x_m, s.y_m) for s in loaded.stations.values()]
    rng = np.random.default_rng(seed)
    seen: set[int] = set()
    cold, warm, failed = [], [], 0
    for _ in range(pairs):
        a, b = rng.choice(len(stations), size=2, replace=False)
        t = time.perf_counter()
        path = planner.plan(stations[a], stations[b])
        dt = time.perf_counter() - t
        (warm if b in seen else cold).append(dt)
        seen.add(int(b))
        failed += path is None

    def stats(v):
        ms = np.asarray(v) * 1e3
        if ms.size == 0:
            return {"n": 0}
        return {"n": int(ms.size), "median_ms": round(float(np.median(ms)), 3),
                "p95_ms": round(float(np.percentile(ms, 95)), 3), "max_ms": round(float(ms.max()), 3)}

    return {"robot": "tiago_base", "radius_m": planner.robot_radius_m, "build_ms": round(build * 1e3, 1),
            "station_pairs": stats(cold + warm), "first_request_per_goal": stats(cold),
            "cached_goal": stats(warm), "unreachable": failed}


def bare_loop(scenario, steps: int) -> dict:
    """The same bodies and rays as the engine's world, stepped by raw pybullet calls only."""
    probe = Engine(scenario)  # for the resolved world: starts and the lidar models the engine casts
    world = probe.world
    probe.close()
    phys = PhysicsWorld(rectangles_world(world.grid), timestep_s=PHYSICS_DT_S)
    try:
        names = list(world.robot_models)
        for name in names:
            x, y, yaw = world.start_poses[name]
            phys.add_robot(name, world.robot_models[name], x, y, yaw)
        c = phys.client_id
        bodies = [phys.body_id(n) for n in names]
        models = [world.robot_models[n] for n in names]
        ang = [lidar_angles(m.lidar) for m in models]
        t0s = [start_offsets(m, m.lidar) for m in models]
        period = np.array([1.0 / m.lidar.rate_hz for m in models])
        next_scan = np.zeros(len(names))
        z = 0.5 * min([m.height_m for m in models] + [phys.wall_height_m])
        rng = np.random.default_rng(0)
        wz = rng.uniform(-0.4, 0.4, len(names))  # turn on the spot: bodies move, nobody leaves its place
        rays = 0
        t_start = time.perf_counter()
        for k in range(steps):
            now = k * PHYSICS_DT_S
            for b, w in zip(bodies, wz.tolist(), strict=True):
                pybullet.resetBaseVelocity(b, (0.0, 0.0, 0.0), (0.0, 0.0, w), physicsClientId=c)
            pybullet.stepSimulation(physicsClientId=c)
            raw = [pybullet.getBasePositionAndOrientation(b, physicsClientId=c) for b in bodies]
            due = np.flatnonzero(now + 1e-9 >= next_scan)
            if due.size:
                fr, to = [], []
                for i in due.tolist():
                    (px, py, _), q = raw[i]
                    yaw = 2.0 * math.atan2(q[2], q[3])
                    ox = models[i].lidar_offset_x_m
                    sx, sy = px + ox * math.cos(yaw), py + ox * math.sin(yaw)
                    d = np.column_stack([np.cos(ang[i] + yaw), np.sin(ang[i] + yaw)])
                    s = np.empty((len(d), 3))
                    s[:, :2] = (sx, sy) + d * t0s[i][:, None]
                    s[:, 2] = z
                    e = np.empty((len(d), 3))
                    e[:, :2] = (sx, sy) + d * models[i].lidar.range_m
                    e[:, 2] = z
                    fr.append(s)
                    to.append(e)
                fr_a, to_a = np.concatenate(fr), np.concatenate(to)
                for j in range(0, len(fr_a), MAX_BATCH):
                    pybullet.rayTestBatch(fr_a[j:j + MAX_BATCH], to_a[j:j + MAX_BATCH], numThreads=0,
                                          physicsClientId=c)
                rays += len(fr_a)
                next_scan[due] = now + period[due]
        wall = time.perf_counter() - t_start
    finally:
        phys.close()
    return {"steps": steps, "wall_s": round(wall, 3), "steps_per_wall_s": round(steps / wall, 1),
            "real_time_factor": round(steps * PHYSICS_DT_S / wall, 2),
            "rays_per_sim_s": round(rays / (steps * PHYSICS_DT_S))}


def bench_overhead(scenario, sim_time_s: float) -> dict:
    engine = Engine(scenario)
    try:
        ours = run_engine(engine, sim_time_s)
    finally:
        engine.close()
    bare = bare_loop(scenario, round(sim_time_s / PHYSICS_DT_S))
    return {"scenario": scenario.name, "sim_time_s": sim_time_s, "engine_steps_per_wall_s": ours["steps_per_wall_s"],
            "bare_steps_per_wall_s": bare["steps_per_wall_s"], "bare": bare,
            "engine_speed_over_bare": round(ours["steps_per_wall_s"] / bare["steps_per_wall_s"], 3),
            "python_overhead_factor": round(bare["steps_per_wall_s"] / ours["steps_per_wall_s"], 2)}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="short runs: 10 sim s, 60 planning pairs, 10/30 robots")
    ap.add_argument("--sim-time", type=float, default=None, metavar="S", help="sim seconds per fleet run (default 60)")
    ap.add_argument("--pairs", type=int, default=None, help="planning requests (default 300)")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    sim_time = args.sim_time or (10.0 if args.quick else 60.0)
    pairs = args.pairs or (60 if args.quick else 300)
    sizes = (10, 30) if args.quick else (10, 30, 100)

    out: dict = {"machine": machine(), "physics_dt_s": PHYSICS_DT_S, "quick": args.quick}
    paper = load_scenario(PAPER)
    engine = Engine(paper)
    try:
        out["paper"] = run_engine(engine, sim_time if args.quick else None)
    finally:
        engine.close()
    fleet = []
    for n in sizes:
        engine = Engine(fleet_scenario(n, args.seed))
        try:
            fleet.append(run_engine(engine, sim_time))
        finally:
            engine.close()
    out["fleet"] = fleet
    out["planning"] = bench_planning(pairs, args.seed)
    out["overhead"] = [bench_overhead(paper, sim_time if args.quick else 60.0),
                       bench_overhead(fleet_scenario(30, args.seed), sim_time)]
    print(json.dumps(out, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
