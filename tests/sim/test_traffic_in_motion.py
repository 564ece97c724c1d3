"""The paper's traffic rules (Sect. 4.2) in motion, on the bundled hospital's corridors."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sim.engine.engine import Engine
from sim.world.scenario import load_scenario
from tests.sim.scenario_factory import CROSS_CORRIDOR_X, NORTH_CORRIDOR_Y, robot, task, write_scenario

Y = NORTH_CORRIDOR_Y


def run(path, **overrides) -> Engine:
    engine = Engine(load_scenario(path), **overrides)
    engine.run()
    return engine


def states_entered(engine: Engine, name: str) -> set[str]:
    return {e["to"] for e in engine.events_log if e.get("event") == "state" and e["robot"] == name}


def give_way_events(engine: Engine, state: str) -> list[dict]:
    return [e for e in engine.events_log if e.get("event") == "state" and e["to"] == state]


def head_on(tmp_path, east_priority: int, west_priority: int, east_goal="north_east_end", west_goal="north_west_end",
            **options):
    path = write_scenario(
        tmp_path, f"head_on_{east_priority}_{west_priority}_{east_goal}_{west_goal}",
        [robot("east", "tiago_base", 14.0, Y, 0.0), robot("west", "tiago_base", 40.0, Y, math.pi)],
        [task("east", east_goal, east_priority), task("west", west_goal, west_priority)], **options)
    return run(path)


@pytest.fixture(scope="module")
def head_on_east_urgent(tmp_path_factory):
    return head_on(tmp_path_factory.mktemp("head_on"), east_priority=8, west_priority=3)


def test_lower_priority_robot_yields_head_on(head_on_east_urgent):
    e = head_on_east_urgent
    assert e.finished
    assert "YIELD" in states_entered(e, "west")
    yields = give_way_events(e, "YIELD")
    assert [(y["robot"], y["other"]) for y in yields] == [("west", "east")]


def test_higher_priority_robot_keeps_its_course(head_on_east_urgent):
    e = head_on_east_urgent
    assert states_entered(e, "east") <= {"NAVIGATE_TO_GOAL", "EXECUTING_GOAL", "WAIT_FOR_GOAL"}
    east_task = next(t for t in e.fleet.manager.tasks() if t.robot_name == "east")
    straight = 46.5 - 14.0
    assert e.metrics.task_path_length_m[east_task.id] <= 1.05 * straight
    assert e.robot_robot_collisions == 0


def test_swapped_priorities_swap_roles(tmp_path):
    e = head_on(tmp_path, east_priority=2, west_priority=6)
    assert e.finished
    assert [(y["robot"], y["other"]) for y in give_way_events(e, "YIELD")] == [("east", "west")]
    assert "YIELD" not in states_entered(e, "west")


@pytest.mark.parametrize(("east_goal", "west_goal", "yielder"), [
    ("north_east_end", "north_x20", "west"),   # east has 32.5 m to go, west only 20 m: west yields
    ("north_x40", "north_west_end", "east"),   # east has 26 m, west 27 m: east yields
])
def test_equal_priorities_robot_with_less_remaining_path_yields(tmp_path, east_goal, west_goal, yielder):
    e = head_on(tmp_path, 5, 5, east_goal=east_goal, west_goal=west_goal)
    assert e.finished
    assert [y["robot"] for y in give_way_events(e, "YIELD")] == [yielder]


def crossing_scenario(tmp_path, hpr_priority: int, lpr_priority: int, *, with_lpr: bool = True, **options):
    robots = [robot("corridor", "tiago_base", 14.0, Y, 0.0)]
    tasks = [task("corridor", "north_east_end", hpr_priority)]
    if with_lpr:
        robots.append(robot("crosser", "tiago_base", CROSS_CORRIDOR_X, 11.0, math.pi / 2))
        tasks.append(task("crosser", "ward_a", lpr_priority, at=7.0))
    return write_scenario(tmp_path, f"crossing_{with_lpr}_{hpr_priority}_{lpr_priority}", robots, tasks, **options)


def test_crossing_lower_priority_robot_passes_and_does_not_delay(tmp_path):
    e = run(crossing_scenario(tmp_path, 8, 2))
    alone = run(crossing_scenario(tmp_path, 8, 2, with_lpr=False))
    assert e.finished and alone.finished
    assert [(p["robot"], p["other"]) for p in give_way_events(e, "PASS")] == [("crosser", "corridor")]
    assert "PASS" not in states_entered(e, "corridor") and "YIELD" not in states_entered(e, "corridor")
    hpr = next(t for t in e.fleet.manager.tasks() if t.robot_name == "corridor")
    hpr_alone = next(t for t in alone.fleet.manager.tasks() if t.robot_name == "corridor")
    assert hpr.arrived_at - hpr.started_at <= (hpr_alone.arrived_at - hpr_alone.started_at) + 0.2
    assert e.robot_robot_collisions == 0


def test_without_rules_nobody_gives_way(tmp_path):
    e = head_on(tmp_path, east_priority=8, west_priority=3, traffic_rules=False)
    assert not give_way_events(e, "YIELD") and not give_way_events(e, "PASS")


@pytest.mark.parametrize("parked_model", ["tiago_base", "ridgeback"])
def test_an_idle_robot_in_the_corridor_makes_way_for_a_busy_one(tmp_path, parked_model):
    path = write_scenario(tmp_path, f"idle_{parked_model}", [robot("busy", "tiago_base", 14.0, Y, 0.0),
                                                              robot("parked", parked_model, 27.0, Y, math.pi / 2)],
                          [task("busy", "north_east_end", 5)])
    e = run(path)
    assert e.finished
    (t,) = e.fleet.manager.tasks()
    assert t.status.value == "completed"
    made_way = [ev for ev in e.events_log if ev.get("event") == "make_way"]
    assert made_way and made_way[0]["robot"] == "parked" and made_way[0]["other"] == "busy"
    assert states_entered(e, "parked") == set()  # it has no task: it stays in WAIT_FOR_GOAL
    assert e.robot_robot_collisions == 0
    assert e.metrics.task_path_length_m[t.id] <= 1.05 * (46.5 - 14.0)  # the busy robot kept its course


@pytest.mark.parametrize("gap_m, blocked", [(1.1, (True, True)), (1.2, (False, True))])
def test_of_two_ridgebacks_at_rest_whose_turning_circles_overlap_only_the_first_may_turn(tmp_path, gap_m, blocked):
    """A hospital soak's standstill (seed 86420, #20): a Ridgeback yielding in a doorway had to
    turn into line with the door, and the Ridgeback it yielded to stood 1.25 m away, inside the
    reach of their two turning circles (1.24 m, plus the margin), though 0.1 m clear of the
    yielding one's circle: neither moved for 400 s. Turning is now held back by the other's body
    where it stands at rest; of two circles that overlap, only the more urgent robot's sweeps."""
    robots = [robot("a", "ridgeback", 14.0, NORTH_CORRIDOR_Y, 0.0),
              robot("b", "ridgeback", 14.0 + gap_m, NORTH_CORRIDOR_Y)]
    e = Engine(load_scenario(write_scenario(tmp_path, "turning_pair", robots)))
    try:
        e.step(0.2)
        assert (e.robots["a"].nav.turn_blocked, e.robots["b"].nav.turn_blocked) == blocked
    finally:
        e.close()


def test_a_ridgeback_turning_on_the_spot_claims_the_circle_its_corners_sweep(tmp_path):
    """A Ridgeback allowed to turn sweeps its bounding circle, which its body claim does not
    cover: while it turns that circle is claimed too, so nobody drives into a swinging corner."""
    from sim.traffic.robot_claims import claim_request

    e = Engine(load_scenario(write_scenario(tmp_path, "turn_back", [robot("a", "ridgeback", 20.0, Y, 0.0)],
                                            [task("a", "north_west_end", 5)])))
    try:
        r = e.robots["a"]
        grid = e.traffic._claims
        beside = grid.cells_of_points(np.array([[20.0, Y + 0.58]]), 0.0).ravel()  # off the body, in the circle
        for _ in range(40):
            e.step(0.05)
            if r.nav.follower.aligning:
                break
        assert r.nav.follower.aligning and not r.nav.turn_blocked  # it turns on the spot to face west
        pose = e.physics.pose("a")
        assert set(beside) <= set(claim_request(grid, r, pose, (0.0,)).body_cells.tolist())
        r.nav.turn_blocked = True  # where it may not turn, it claims its body alone
        assert not set(beside) & set(claim_request(grid, r, pose, (0.0,)).body_cells.tolist())
    finally:
        e.close()


def test_a_standing_robot_claims_along_its_new_path_at_once(tmp_path):
    """A robot standing still reuses last tick's path samples (`robot_claims._path_ahead`): a new
    path, even one with the same points, or a step along it, gives new samples at once."""
    from sim.traffic.claims import resample_path
    from sim.traffic.robot_claims import claim_request

    e = Engine(load_scenario(write_scenario(tmp_path, "standing", [robot("a", "tiago_base", 20.0, Y, 0.0)],
                                            [task("a", "north_east_end", 5)])))
    try:
        e.step(0.1)
        r, grid = e.robots["a"], e.traffic._claims
        pose = e.physics.pose("a")
        first = claim_request(grid, r, pose, (0.0,)).path_xy
        assert len(first) > 10 and first[-1, 0] > first[0, 0]  # east, along the corridor
        assert claim_request(grid, r, pose, (0.0,)).path_xy is first  # the same tick's samples again
        assert not first.flags.writeable  # shared: nobody may change them
        west = np.array([[pose[0], pose[1]], [pose[0] - 5.0, pose[1]]])
        r.nav.follower.reset(west)
        turned = claim_request(grid, r, pose, (0.0,)).path_xy
        assert np.array_equal(turned, resample_path(west))  # west now, from the same spot
        r.nav.follower.reset(west.copy())  # a new path with the same points: built again, equal
        again = claim_request(grid, r, pose, (0.0,)).path_xy
        assert again is not turned and np.array_equal(again, turned)
        on = (pose[0] - 0.5, pose[1], pose[2])  # half a metre along it
        ahead = claim_request(grid, r, on, (0.0,)).path_xy
        assert np.allclose(ahead[0], on[:2]) and np.array_equal(ahead, resample_path(np.array([on[:2], west[1]])))
        # a hairpin: at one spot, the way out and the way back differ only by the progress made
        x0, y0 = pose[0], pose[1]
        r.nav.follower.reset(np.array([[x0, y0], [x0 + 4.0, y0], [x0 + 4.0, y0 + 0.4], [x0, y0 + 0.4]]))
        spot = (x0 + 1.0, y0 + 0.25, 0.0)
        out = claim_request(grid, r, spot, (0.0,)).path_xy
        r.nav.follower.progress_m = 7.0  # the robot has come round the bend
        back = claim_request(grid, r, spot, (0.0,)).path_xy
        assert out[-1, 0] > spot[0] + 2.0 and back[-1, 0] < spot[0]  # east on the way out, west on the way back
    finally:
        e.close()


@pytest.mark.parametrize("gap_m, blocked", [(1.1, True), (1.4, False)])
def test_a_ridgeback_does_not_turn_on_the_spot_with_a_robot_inside_its_turning_circle(tmp_path, gap_m, blocked):
    """An AWS soak's contacts: a Ridgeback turning on the spot swung a corner into the Ridgeback
    1.1 m away (their turning circles are 0.62 m each); no claim covers a turn, so the traffic
    layer forbids it while another robot is inside the circle. A TIAGo (round) may always turn."""
    robots = [robot("a", "ridgeback", 14.0, NORTH_CORRIDOR_Y, 0.0),
              robot("b", "ridgeback", 14.0 + gap_m, NORTH_CORRIDOR_Y),
              robot("t", "tiago_base", 14.0 - 0.7, NORTH_CORRIDOR_Y)]
    e = Engine(load_scenario(write_scenario(tmp_path, "turning", robots)))
    try:
        e.step(0.2)
        assert (e.robots["a"].nav.turn_blocked, e.robots["b"].nav.turn_blocked) == (True, blocked)
        assert e.robots["t"].nav.turn_blocked is False
    finally:
        e.close()
