"""Building a run's world once: seeded start poses, one planner per robot size, the physics bodies."""

from __future__ import annotations

import time
from collections.abc import Mapping

import numpy as np

from sim.maps.occupancy_grid import OccupancyGrid
from sim.motion import clearance
from sim.motion.path_planner import GridPlanner
from sim.robots.robot_model import RobotModel
from sim.world.world_info import WorldInfo

# Seeded variation (ours, for repeated experiments): seed 0 is the nominal scenario; any other
# seed moves each start by up to this much (the release jitter is in sim.engine.task_schedule).
START_JITTER_M = 0.05
# Planning (ours): the planner keeps a robot's centre at least its planning radius off walls, and
# prefers PLANNING_MARGIN_M more (a soft cost): wider than the local obstacle window
# (sim.motion.local_obstacles.LOCAL_MARGIN_M), so walls beside a planned path do not stop a robot.
PLANNING_MARGIN_M = 0.10


# A rectangle is planned no narrower than its inscribed radius plus this where it can (its
# circumscribed radius would shut it out of the hospital's 1.4 m doors)...
RECT_TURNING_ALLOWANCE_M = 0.10


def planning_radius_m(model: RobotModel, resolution_m: float) -> float:
    """The disc the global planner keeps clear of walls (before PLANNING_MARGIN_M) [m], on a map of
    `resolution_m`: the doorway rule's (`sim.motion.clearance.planning_radius_m`: the half width
    plus 5 cm), for a rectangle at least its inscribed radius plus RECT_TURNING_ALLOWANCE_M.

    A round robot planned with its bare radius ran, on a path round a robot standing aside, 5 mm
    off a wall, where its obstacle check held it until the task failed (hospital soak 1618033 #0).
    A Ridgeback planned with the rule alone everywhere found paths squeezing past a robot standing
    aside in the hospital's 2.5 m cross corridor, where it had no room to turn back onto its way
    (an urgent one took 17 s instead of 6: `test_two_ridgebacks_head_on_in_a_corridor...`).
    Where only the rule gets it there, it is planned with that (`tight_planning_radius_m`)."""
    rule = clearance.planning_radius_m(model, resolution_m)
    if model.footprint.is_circle:
        return rule
    return max(rule, model.inscribed_radius_m + RECT_TURNING_ALLOWANCE_M)


def tight_planning_radius_m(model: RobotModel, resolution_m: float) -> float | None:
    """... and where only the doorway rule's radius gets it there (a room behind one of the AWS
    world's 0.90 m single doors, which a Ridgeback fits with 5.5 cm a side), with that: crossed
    square to the door's narrowest chord (`sim.motion.tight_passages`), and with no turning round
    where it has no room (`sim.motion.path_follower`). None: the robot is planned with the rule."""
    rule = clearance.planning_radius_m(model, resolution_m)
    return rule if rule < planning_radius_m(model, resolution_m) else None


def jittered_starts(world: WorldInfo, seed: int, rng: np.random.Generator) -> dict[str, tuple[float, float, float]]:
    """The scenario's start poses; with a seed other than 0, each moved by up to START_JITTER_M
    to a free spot (the rng's first draws, so that a seed always gives the same run)."""
    starts = dict(world.start_poses)
    if seed == 0:
        return starts
    for name, (x, y, yaw) in starts.items():
        radius = world.robot_models[name].inscribed_radius_m
        for _ in range(20):
            dx, dy = rng.uniform(-START_JITTER_M, START_JITTER_M, size=2)
            if world.grid.footprint_free(x + dx, y + dy, radius):
                starts[name] = (float(x + dx), float(y + dy), yaw)
                break
    return starts


def model_planners(grid: OccupancyGrid, models: Mapping[str, RobotModel]
                   ) -> dict[str, tuple[GridPlanner, GridPlanner | None]]:
    """Each robot's planner and its tight one (`tight_planning_radius_m`; None: none), one planner
    per planning radius (robots of one size share it), no field built yet."""
    planners: dict[float, GridPlanner] = {}

    def planner(radius: float) -> GridPlanner:
        radius = round(radius, 3)
        if radius not in planners:
            planners[radius] = GridPlanner(grid, robot_radius_m=radius, margin_m=PLANNING_MARGIN_M)
        return planners[radius]

    by_robot: dict[str, tuple[GridPlanner, GridPlanner | None]] = {}
    res = grid.resolution_m
    for name, model in models.items():
        tight_m = tight_planning_radius_m(model, res)
        by_robot[name] = (planner(planning_radius_m(model, res)), None if tight_m is None else planner(tight_m))
    return by_robot


def build_planners(world: WorldInfo, models: Mapping[str, RobotModel]
                   ) -> tuple[dict[str, tuple[GridPlanner, GridPlanner | None]], float]:
    """`model_planners`, with every station's cost-to-go field built now, and the seconds the
    fields took.

    A field costs ~25 ms of C code that holds the GIL: built on a robot's first trip it would stall
    the console's GUI thread mid-run and make planning latency jumpy; afterwards a plan takes ~1-2 ms."""
    by_robot = model_planners(world.grid, models)
    t0 = time.perf_counter()
    goals = [(st.x_m, st.y_m) for st in world.stations.values()]
    pairs = {(roomy, tight) for roomy, tight in by_robot.values()}
    roomy_planners = {roomy for roomy, _ in pairs}
    for p in roomy_planners:
        p.warm(goals)
    # a tight planner serves the trips its roomy one does not make: its fields only for the goals
    # some station cannot reach with the roomy one (none on the bundled hospital: 0.6 s less at start)
    tight_goals: dict[GridPlanner, list[tuple[float, float]]] = {}
    for roomy, tight in pairs:
        if tight is None or tight in roomy_planners:
            continue
        wanted = tight_goals.setdefault(tight, [])
        wanted += [g for g in goals if g not in wanted and not all(roomy.reachable(o, g) for o in goals)]
    for tight, wanted in tight_goals.items():
        tight.warm(wanted)
    return by_robot, time.perf_counter() - t0
