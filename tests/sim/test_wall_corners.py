"""A round robot near a wall's corner: it neither sweeps its side over the corner (the coarse scan
can miss it, `DiscWallSweep`) nor stands for ever where its path turns beside a wall (pure
pursuit cut the corner towards the wall, `PurePursuitFollower.hug_path` and the navigator's creep)."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterator
from contextlib import contextmanager

import numpy as np
import pytest

from fsm.config.fleet_config import StartPose
from sim.engine import engine as engine_module
from sim.motion.local_obstacles import WALL_MARGIN_M, ObstacleView
from sim.motion.navigation import WALL_CREEP_SPEED_MPS, RobotNavigator, Velocity
from sim.motion.path_follower import TURN_ON_THE_SPOT_MPS
from sim.motion.path_planner import GridPlanner
from sim.motion.wall_sweep import DiscWallSweep
from sim.robots.robot_model import load_robot_model
from sim.world.scenario import RobotSpec, ScheduledTask, load_scenario
from tests.sim.test_traffic_in_motion import give_way_events
from tests.sim.test_wall_sweep import grid_with_wall  # a 3 x 3 m room with one wall block

TIAGO = load_robot_model("tiago_base")
R_M = TIAGO.footprint.radius_m

# A block whose top-left corner is at (1.5, 1.0): a TIAGo driving along +x at y = 1.2 passes it
# 0.2 m above, less than its radius: its side meets the corner.
BLOCK = (1.5, 2.0, 0.5, 1.0)


@contextmanager
def ran_on_the_hospital(name: str, robots: tuple[RobotSpec, ...], tasks: tuple[ScheduledTask, ...],
                        max_sim_time_s: float) -> Iterator[engine_module.Engine]:
    """The engine after running these robots and tasks on the bundled hospital (rules on)."""
    base = load_scenario("paper")
    scenario = dataclasses.replace(base, name=name, map="hospital", stations=(), robots=robots, tasks=tasks,
                                   options=dataclasses.replace(base.options, max_sim_time_s=max_sim_time_s))
    engine = engine_module.Engine(scenario)
    try:
        engine.run()
        yield engine
    finally:
        engine.close()


def test_the_drive_past_a_corner_beside_it_ends_where_the_side_meets_it():
    sweep = DiscWallSweep(grid_with_wall(*BLOCK), R_M)
    pose = (0.8, 1.2, 0.0)
    travel = sweep.swept_m(pose, 0.0, WALL_MARGIN_M, 2.0)
    # the disc grown by the margin touches the corner when its centre is at x = 1.5 - sqrt(R^2 - 0.2^2)
    expected = 1.5 - math.sqrt((R_M + WALL_MARGIN_M) ** 2 - 0.2 ** 2) - pose[0]
    assert travel == pytest.approx(expected, abs=0.025)


def test_a_corner_the_side_passes_clear_of_is_not_met():
    sweep = DiscWallSweep(grid_with_wall(*BLOCK), R_M)
    assert sweep.swept_m((0.8, 1.0 + R_M + WALL_MARGIN_M + 0.03, 0.0), 0.0, WALL_MARGIN_M, 2.0) is None


def test_driving_along_or_away_from_a_wall_it_stands_close_to_is_free():
    sweep = DiscWallSweep(grid_with_wall(*BLOCK), R_M)
    beside = (1.75, 1.0 + R_M + 0.01, 0.0)  # 1 cm above the block's top face
    assert sweep.swept_m(beside, 0.0, WALL_MARGIN_M, 0.2) is None  # along it
    assert sweep.swept_m(beside, math.pi / 2, WALL_MARGIN_M, 1.0) is None  # away from it
    travel = sweep.swept_m(beside, -math.pi / 2, WALL_MARGIN_M, 1.0)  # into it
    assert travel is not None and travel <= 0.02


def test_a_tiago_leaves_the_slot_whose_way_out_turns_beside_the_lobby_wall():
    """Soak 31415 #52 and #58: a TIAGo started in the slot between two benches by the hospital
    lobby's west wall; its path leaves west and turns north at once into the 0.7 m gap beside
    the wall. Pure pursuit aimed it diagonally at the wall, and the leg into the corner ends
    closer to the wall than the stop gap: it stood there until every task failed as stuck."""
    with ran_on_the_hospital("slot", (RobotSpec("tiago", "tiago_base", StartPose(1.07, 7.93, -0.794)),),
                             (ScheduledTask("tiago", "nurses_station", 6, "delivery", 0.0, 0.0),), 120.0) as engine:
        task = engine.all_tasks()[0]
        assert (task.status.value, task.reason) == ("completed", None)
        assert engine.metrics.robot_wall_collisions == 0


@pytest.mark.parametrize("tiago_start", [
    StartPose(29.9, 8.35, -0.23),  # coming east along the corridor's middle
    StartPose(32.336, 7.917, -0.195),  # where the soak's TIAGo stood: on its path, by the jamb
])
def test_a_tiago_passes_a_ridgeback_yielding_to_it_where_the_way_runs_close_beside_the_wall(tiago_start):
    """Soak 918273 hospital #58 (and #167, AWS #0): a p5 Ridgeback yields to a p6 TIAGo in the
    2.3 m south corridor; the TIAGo's way past it runs 5 cm off the south wall, by a door jamb.
    The wall ahead held it at rest, and its creep along the path was refused: a robot was within
    1 m (the Ridgeback standing aside, 0.87 m away), and the way ran at the planner's own clearance,
    not 2 cm more. It stood there until its task failed "stuck" after 60 s."""
    robots = (RobotSpec("tiago", "tiago_base", tiago_start),
              RobotSpec("ridgeback", "ridgeback", StartPose(33.69, 8.98, 3.13)))
    tasks = (ScheduledTask("tiago", "storage_b", 6, "delivery", 0.0, 0.0),
             ScheduledTask("ridgeback", "reception", 5, "delivery", 0.0, 0.0))
    with ran_on_the_hospital("past_the_yield", robots, tasks, 150.0) as engine:
        yields = give_way_events(engine, "YIELD")
        assert [(e["robot"], e["other"]) for e in yields] == [("ridgeback", "tiago")]  # where it stands
        tiago = next(t for t in engine.all_tasks() if t.robot_name == "tiago")
        assert (tiago.status.value, tiago.reason) == ("completed", None)
        assert tiago.finished_at is not None and tiago.finished_at < 40.0  # not after a 60 s stall and a re-plan
        assert engine.metrics.robot_wall_collisions == 0
        assert engine.metrics.robot_robot_collisions == 0


def held_by_a_wall_ahead(robot_clearance_m: float | None = None, wall_clearance_m: float = 0.05) -> ObstacleView:
    """A scan with a wall inside the stop gap ahead (and beside: `wall_clearance_m`)."""
    return ObstacleView(ahead_m=0.1, clearance_m=wall_clearance_m, wall_clearance_m=wall_clearance_m,
                        robot_clearance_m=robot_clearance_m)


@pytest.mark.parametrize(("view", "creeps"), [
    (held_by_a_wall_ahead(), True),
    (held_by_a_wall_ahead(robot_clearance_m=0.8), True),  # a robot out of the creep's reach
    (held_by_a_wall_ahead(robot_clearance_m=0.3), False),  # one within it
    (held_by_a_wall_ahead(wall_clearance_m=0.01), False),  # a wall within the contact guard
], ids=["alone", "robot_0.8_m_off", "robot_0.3_m_off", "wall_1_cm_off"])
def test_a_tiago_a_wall_holds_creeps_along_its_path_only_clear_of_robots_and_of_the_wall_guard(view, creeps):
    """The creep along the path (`RobotNavigator._creep_along_path_mps`) overrides a wall's hold on
    a path the planner drew beside the block's top face at its own clearance; never towards a robot
    within the creep's reach plus WALL_CREEP_ROBOT_GAP_M, never with a wall inside the guard."""
    grid = grid_with_wall(*BLOCK)
    planner = GridPlanner(grid, R_M)
    y_m = 1.0 + planner.fine.hard_m + 0.01  # beside the block's top face, at the planner's clearance
    nav = RobotNavigator("tiago", TIAGO, planner)
    nav.follow(np.array([(1.0, y_m), (2.8, y_m)]))
    pose = (1.2, y_m, 0.0)
    speeds = [nav.command(pose, 0.05, view)[0].speed_mps for _ in range(10)]
    if creeps:
        assert 0.0 < max(speeds) <= WALL_CREEP_SPEED_MPS + 1e-9
    else:
        assert max(speeds) == 0.0


def test_a_tiago_held_ahead_at_speed_turns_towards_its_path_only_once_braked():
    """Held at rest ahead (a wall, a robot 0.3 m off: no creep), the navigator turns a
    differential robot on the spot towards its path (move_base's rotate recovery); a robot still
    at 0.75 m/s would sweep an arc, not a spot: it brakes straight first, then turns."""
    grid = grid_with_wall(*BLOCK)
    nav = RobotNavigator("tiago", TIAGO, GridPlanner(grid, R_M))
    nav.follow(np.array([(1.0, 0.5), (1.0, 0.3)]))  # its path lies behind and below it
    pose = [1.0, 0.6, 0.0]
    nav.velocity = Velocity(0.75, 0.0, 0.0)
    view = held_by_a_wall_ahead(robot_clearance_m=0.3)
    turned_at = []
    for _ in range(60):
        v = nav.command((pose[0], pose[1], pose[2]), 0.05, view)[0]
        if abs(v.wz_radps) > 1e-6:
            turned_at.append(nav.velocity.speed_mps)
        pose = [pose[0] + v.vx_mps * 0.05, pose[1] + v.vy_mps * 0.05, pose[2] + v.wz_radps * 0.05]
    assert turned_at  # it does turn, in the end
    assert max(turned_at) <= TURN_ON_THE_SPOT_MPS  # but never faster than on the spot
