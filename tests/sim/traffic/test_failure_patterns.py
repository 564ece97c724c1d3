"""The traffic failure patterns of issue 10, each as a small scenario that used to fail.

Every test asserts what a hospital needs: every task arrives, nobody touches anybody, and the
urgent robot is the one that keeps moving.
"""

from __future__ import annotations

import itertools
import math
from pathlib import Path

import pytest

from sim.engine.engine import Engine
from sim.world.scenario import load_scenario
from tests.sim.scenario_factory import CROSS_CORRIDOR_X, robot, task, write_scenario

pytestmark = pytest.mark.slow


def run(path, **overrides) -> Engine:
    e = Engine(load_scenario(path), **overrides)
    try:
        e.run()
    finally:
        e.physics.close()
    return e


def assert_all_delivered_without_contact(e: Engine) -> None:
    tasks = e.all_tasks()
    assert e.finished, "ran out of sim time"
    assert [(t.id, t.status.value, t.reason) for t in tasks if t.status.value != "completed"] == []
    assert e.metrics.robot_robot_collisions == 0
    assert e.metrics.robot_wall_collisions == 0


def events(e: Engine, kind: str) -> list[dict]:
    return [ev for ev in e.events_log if ev["event"] == kind]


def test_four_robots_sent_to_one_station_all_arrive_one_at_a_time(tmp_path):
    """Occupied goal: one robot at a station at a time; the others queue near it and take turns."""
    starts = [(12.0, 19.25), (20.0, 19.25), (24.0, 16.5), (27.0, 19.25)]
    robots = [robot(f"r{i}", "tiago_base", x, y, 0.0) for i, (x, y) in enumerate(starts)]
    tasks = [task(f"r{i}", "ward_b", 5 + i, wait_time=3.0) for i in range(4)]
    e = run(write_scenario(tmp_path, "four_to_one", robots, tasks, stations=[], max_sim_time=400))
    assert_all_delivered_without_contact(e)
    # never two robots working at the station at once
    spans = sorted((t.arrived_at, t.finished_at) for t in e.all_tasks())
    assert all(a[1] <= b[0] + 1e-6 for a, b in itertools.pairwise(spans))


def test_two_robots_queueing_for_the_same_holder_go_in_by_priority_once_it_leaves(tmp_path):
    """Occupied goal, from an AWS soak (seed 8675309, #38): two robots queued for a station while
    the same robot worked there. Both borrowed that robot's precedence while giving way, so on
    the tie each waited for the other to go first, from 265 s to the end of the run. The queue
    goes by the robots' own priorities: the p7 works first, then the p5, then the p3."""
    robots = [robot("h", "tiago_base", 24.0, 21.3, math.pi / 2), robot("a", "ridgeback", 21.6, 22.2, 0.0),
              robot("b", "ridgeback", 26.4, 22.2, math.pi)]
    tasks = [task("h", "ward_b", 5, wait_time=12.0), task("a", "ward_b", 3, at=1.0, wait_time=2.0),
             task("b", "ward_b", 7, at=1.0, wait_time=2.0)]
    e = run(write_scenario(tmp_path, "two_queue", robots, tasks, stations=[], max_sim_time=200))
    assert_all_delivered_without_contact(e)
    assert [t.robot_name for t in sorted(e.all_tasks(), key=lambda t: t.arrived_at)] == ["b", "h", "a"]


def test_two_robots_swapping_wards_both_arrive(tmp_path):
    """Swap: one robot goes from ward A to ward C while the other goes from ward C to ward A."""
    robots = [robot("a", "tiago_base", 16.0, 23.5, -math.pi / 2), robot("c", "ridgeback", 38.0, 23.5, -math.pi / 2)]
    tasks = [task("a", "ward_c", 4), task("c", "ward_a", 6)]
    e = run(write_scenario(tmp_path, "swap", robots, tasks, stations=[], max_sim_time=300))
    assert_all_delivered_without_contact(e)


def test_three_robots_in_a_cycle_all_arrive(tmp_path):
    """Cycle: three robots each bound for the next one's room."""
    robots = [robot("a", "tiago_base", 16.0, 23.5, -math.pi / 2), robot("b", "tiago_base", 24.0, 23.5, -math.pi / 2),
              robot("c", "ridgeback", 30.8, 23.8, math.pi)]
    tasks = [task("a", "ward_b", 3), task("b", "pharmacy", 3), task("c", "ward_a", 3)]
    e = run(write_scenario(tmp_path, "cycle", robots, tasks, stations=[], max_sim_time=300))
    assert_all_delivered_without_contact(e)


def test_a_robot_left_standing_in_a_doorway_is_no_obstacle(tmp_path):
    """Robots left in the way: an idle robot in the ward's doorway; the urgent one still gets in."""
    robots = [robot("idle", "tiago_base", 24.0, 21.0, math.pi / 2), robot("urgent", "ridgeback", 12.0, 19.25, 0.0)]
    tasks = [task("urgent", "ward_b", 9)]
    e = run(write_scenario(tmp_path, "doorway_idle", robots, tasks, stations=[], max_sim_time=200))
    assert_all_delivered_without_contact(e)
    assert any(ev["robot"] == "idle" for ev in events(e, "make_way"))


def test_head_on_in_a_doorway_the_urgent_robot_goes_through(tmp_path):
    """Yield with no room: the lower-priority robot meets the urgent one in a ward's doorway; it
    backs out to where there is room instead of blocking the door, and the urgent one is not held up."""
    robots = [robot("out", "tiago_base", 24.0, 23.0, -math.pi / 2), robot("urgent", "tiago_base", 18.0, 19.25, 0.0)]
    tasks = [task("out", "storage_c", 2), task("urgent", "ward_b", 9)]
    path = write_scenario(tmp_path, "door_head_on", robots, tasks, stations=[], max_sim_time=200)
    e = run(path)
    assert_all_delivered_without_contact(e)
    urgent = next(t for t in e.all_tasks() if t.robot_name == "urgent")
    alone = run(write_scenario(tmp_path, "door_alone", [robots[1]], [tasks[1]], stations=[], max_sim_time=200))
    alone_t = alone.all_tasks()[0]
    assert urgent.finished_at - urgent.started_at <= 1.10 * (alone_t.finished_at - alone_t.started_at)


def test_a_preempted_robot_turning_round_does_not_run_into_the_robot_beside_it(tmp_path):
    """Preemption turnaround: a robot gets an urgent task that sends it back the way it came, past
    a robot that was standing aside for it."""
    robots = [robot("turner", "tiago_base", 14.0, 19.25, 0.0), robot("aside", "tiago_base", 34.0, 19.25, math.pi)]
    tasks = [task("turner", "ward_c", 6), task("aside", "ward_a", 2),
             task("turner", "reception", 9, at=14.0)]
    e = run(write_scenario(tmp_path, "preempt_turn", robots, tasks, stations=[], max_sim_time=400))
    assert_all_delivered_without_contact(e)


def test_an_idle_ridgeback_beside_the_station_strafes_clear_and_the_urgent_robot_is_not_delayed(tmp_path):
    """Occupied goal, on the paper's world (a soak case): an idle Ridgeback stands 0.7 m from
    ward_e1, crosswise. It makes way by strafing (no turn on the spot) to a spot its rectangle,
    as it stands, keeps clear of the arriving robot's claims; the TIAGo's trip takes about its
    free-flow time (27.5 s alone), where it used to wait 90 s behind the Ridgeback's spin."""
    robots = [robot("tiago", "tiago_base", 1.12, 1.98, -1.095), robot("rb", "ridgeback", 7.62, -1.77, -0.226)]
    e = run(write_scenario(tmp_path, "idle_beside_goal", robots, [task("tiago", "ward_e1", 7, at=3.5)],
                           map_name="aws_hospital", stations=[], max_sim_time=120))
    assert_all_delivered_without_contact(e)
    (t,) = e.all_tasks()
    assert t.finished_at - t.started_at < 1.25 * 27.5
    (made_way,) = events(e, "make_way")
    assert made_way["robot"] == "rb" and made_way["to"] is not None


def test_a_ridgeback_standing_off_its_path_beside_a_wall_sets_off_along_the_path(tmp_path):
    """Stuck, from an AWS soak (4 of its 5 stuck tasks): a Ridgeback left 0.35 m off its path
    beside a wall. The way back onto the path points diagonally at the wall the path runs along;
    its obstacle check looked the same way, saw the wall 'ahead' and held it for 60 s until the
    task failed. Held at rest with room around, it now sets off along the path instead."""
    robots = [robot("rb", "ridgeback", 8.844, 1.683, -1.531)]
    e = run(write_scenario(tmp_path, "rb_side", robots, [task("rb", "ward_w2", 3)], map_name="aws_hospital",
                           stations=[], max_sim_time=150))
    assert_all_delivered_without_contact(e)


def test_two_ridgebacks_head_on_in_a_corridor_the_urgent_one_reaches_its_goal_at_the_corridor_end(tmp_path):
    """Yield with no room, in a 2.5 m corridor (the hospital's cross corridor, walls on both sides
    for 8 m) whose end is the urgent robot's goal: the less urgent Ridgeback backs out of it to a
    spot that clears the urgent one's footprint where it stops, whose front reaches past the end
    of its path (the refuge used to keep clear of the path's end by a half width only: the
    urgent robot stopped 0.15 m short of its station and waited 55 s)."""
    stations = [{"id": "cross_north", "x": CROSS_CORRIDOR_X, "y": 17.0, "name": "Cross corridor, north"},
                {"id": "cross_far_south", "x": CROSS_CORRIDOR_X, "y": 10.6, "name": "Cross corridor, south end"}]
    urgent = robot("urgent", "ridgeback", CROSS_CORRIDOR_X, 16.0, -math.pi / 2)
    low = robot("low", "ridgeback", CROSS_CORRIDOR_X, 11.6, math.pi / 2)
    tasks = [task("urgent", "cross_far_south", 8), task("low", "cross_north", 2)]
    e = run(write_scenario(tmp_path, "corridor_head_on", [urgent, low], tasks, stations=stations, max_sim_time=200))
    assert_all_delivered_without_contact(e)
    ut = next(t for t in e.all_tasks() if t.robot_name == "urgent")
    alone = run(write_scenario(tmp_path, "corridor_alone", [urgent], tasks[:1], stations=stations, max_sim_time=200))
    at = alone.all_tasks()[0]
    assert ut.finished_at - ut.started_at <= 1.25 * (at.finished_at - at.started_at)


def test_a_robot_waiting_for_an_idle_one_that_has_no_room_backs_out_for_it(tmp_path):
    """Swap at a corridor's mouth: an idle Ridgeback at the cross corridor's south end and a p2
    Ridgeback just south of it in the south corridor, bound north. The idle one finds no spot to
    make way to (the corridor's mouth leaves it no room past the other), and going home, east
    along the south corridor, it waits for the p2, which waits for it: they stood there to the end
    of the run. A pair that stands like this is a deadlock, which the p2 resolves by backing out
    of the idle one's way home (`test_deadlocks`); with the kerb pull-over the idle Ridgeback now
    pulls over before it comes to that. Either way both get where they are going."""
    stations = [{"id": "cross_north", "x": CROSS_CORRIDOR_X, "y": 17.0, "name": "Cross corridor, north"},
                {"id": "cross_far_south", "x": CROSS_CORRIDOR_X, "y": 10.6, "name": "Cross corridor, south end"}]
    idle = {**robot("idle", "ridgeback", CROSS_CORRIDOR_X, 11.6, -math.pi / 2), "home": "park_ward_f"}
    low = robot("low", "ridgeback", 29.05, 9.14, math.pi / 2)
    tasks = [task("idle", "cross_far_south", 8), task("low", "cross_north", 2, at=2.0)]
    e = run(write_scenario(tmp_path, "mouth_swap", [idle, low], tasks, stations=stations, max_sim_time=150))
    assert_all_delivered_without_contact(e)
    assert next(t for t in e.all_tasks() if t.robot_name == "low").finished_at < 90.0


def test_a_robot_on_its_way_out_has_a_less_urgent_one_in_its_way_make_way_in_turn(tmp_path):
    """Yield with no room, from a hospital soak (seed 1618033, #51; the same on every earlier
    code): four robots in the south corridor by Storage B's door. A p3 Ridgeback yielding to the
    p9 one heads for a refuge through the door, and a p0 TIAGo stands in its way, in PASS for it.
    A robot giving way was never itself given way to, so the p0 waited for the p3, the p3 for the
    p0, the p9 and a p8 behind them: 2 of 10 tasks done when the run ran out of time. The p0 now
    makes way for the p3 (priority inheritance), and all four get through."""
    robots = [robot("t1", "tiago_base", 39.29, 9.17, 3.05), robot("r2", "ridgeback", 37.23, 9.15, -0.03),
              robot("r3", "ridgeback", 38.43, 8.75, -0.12), robot("r4", "ridgeback", 35.65, 8.96, -0.02)]
    tasks = [task("t1", "nurses_station", 0), task("r2", "ward_f", 9), task("r3", "sterile_supply", 3),
             task("r4", "storage_b", 8)]
    e = run(write_scenario(tmp_path, "store_door", robots, tasks, stations=[], max_sim_time=300))
    assert_all_delivered_without_contact(e)
    assert min(e.all_tasks(), key=lambda t: t.finished_at).robot_name == "r2"  # the p9 is the first to arrive


def test_an_idle_robot_beside_the_station_makes_way_for_the_robot_its_corner_holds(tmp_path):
    """Occupied goal, from a hospital soak (seed 8675309, #65): an idle TIAGo stood 3 cm from the
    side of a p9 Ridgeback arriving at reception, 0.15 m short of it. The claims (discs along the
    path) did not reach that corner, so no one waited for anyone; the motion's contact guard held
    the Ridgeback, and its task failed as stuck after 60 s. A robot held so now waits for the robot
    beside it, and the idle one makes way."""
    robots = [robot("rb", "ridgeback", 6.11, 14.22, 2.43), robot("idle", "tiago_base", 4.39, 14.96, -1.81)]
    e = run(write_scenario(tmp_path, "beside_goal", robots, [task("rb", "reception", 9)], stations=[],
                           max_sim_time=100))
    assert_all_delivered_without_contact(e)
    assert e.all_tasks()[0].finished_at < 20.0
    assert [ev["robot"] for ev in events(e, "make_way")] == ["idle"]


def test_a_robot_between_two_urgent_ones_head_on_never_has_them_yield_to_it(tmp_path):
    """Priority still wins, from a hospital soak (seed 1618033, #13): a p5 Ridgeback in the south
    corridor between two p9 Ridgebacks coming at it from either end. On its way out of one p9's
    way it borrowed that one's precedence, and the other p9, blocking it, was made to yield to it
    (priority inheritance meant for less urgent robots only); then each waited for another to the
    end of the run. A robot inherits precedence only over robots less urgent by their own tasks:
    a p9 yields to the p5 only as the robot the p5 gives way to (after the p5, jammed beside it,
    stepped apart from it, or while the p5 yields to it with no way out: it makes the p5 room),
    never as a third robot; all three arrive."""
    robots = [robot("mid", "ridgeback", 21.08, 9.08, -3.06), robot("east_bound", "ridgeback", 11.83, 9.02, -0.10),
              robot("west_bound", "ridgeback", 26.42, 8.90, 3.12)]
    tasks = [task("mid", "ward_d", 5), task("east_bound", "storage_c", 9), task("west_bound", "waiting_area", 9)]
    e = run(write_scenario(tmp_path, "between_two", robots, tasks, stations=[], max_sim_time=300))
    assert_all_delivered_without_contact(e)
    steps = [ev for ev in events(e, "deadlock") if ev["robot"] == "mid" and ev["resolution"] == "steps apart"]
    states = events(e, "state")
    for ev in states:
        if ev["to"] == "YIELD" and ev["other"] == "mid":
            mid_now = [s for s in states if s["robot"] == "mid" and s["t"] <= ev["t"]][-1]
            gives_way_to_it = mid_now["to"] == "YIELD" and mid_now["other"] == ev["robot"]
            assert gives_way_to_it or any(ev["robot"] in s["robots"] and s["t"] <= ev["t"] for s in steps), ev


def test_an_idle_ridgeback_making_way_by_a_wall_drives_off_it_and_lets_the_other_by(tmp_path):
    """Robots left in the way, from a hospital soak (seed 8675309, #34): an idle Ridgeback beside
    Storage B's door in the south corridor makes way for a p2 TIAGo. Its way out leads past the
    door's jamb, which held it at rest; the drive off a wall worked only on a task's path, so it
    stood there, trying 14 spots in turn, and the TIAGo waited from 235 s to the end of the run.
    A robot held by a wall on its way out of another's way now drives off it too."""
    robots = [robot("idle", "ridgeback", 39.38, 8.11, -0.03), robot("t", "tiago_base", 41.94, 8.52, -3.03)]
    e = run(write_scenario(tmp_path, "store_kerb", robots, [task("t", "ward_e", 2)], stations=[], max_sim_time=150))
    assert_all_delivered_without_contact(e)
    assert e.all_tasks()[0].finished_at < 60.0


def test_a_ridgeback_with_no_refuge_pulls_over_and_the_urgent_one_drives_past_it():
    """Yield with no room, from a hospital soak (seed 9001, #49): a p0 Ridgeback meets a p8 one
    at the cross corridor's junction, with a TIAGo behind it; no spot keeps it out of the p8's
    whole corridor, so it stood in YIELD and the run ran out of time with 4 of 10 tasks done. It
    now pulls over where the p8 can plan a path past it (its footprint as two circles, not its
    circumscribed disc), and every task arrives."""
    e = run(Path(__file__).parent / "data" / "soak_hospital_9001_49.yaml")
    assert_all_delivered_without_contact(e)


def test_a_robot_told_to_yield_while_driving_claims_the_floor_it_rolls_over_as_it_brakes():
    """PASS/YIELD in the wrong place, from a hospital soak (seed 24680, #12): a TIAGo driving north
    at 1 m/s is told to YIELD to a refuge behind it; it rolls on 0.45 m towards the Ridgeback
    while it brakes and turns, and its claim (its new route, back) did not cover that floor, so
    the Ridgeback braked too late and touched it. The floor it rolls over is now claimed with its
    body: every task arrives, nobody touches."""
    e = run(Path(__file__).parent / "data" / "soak_hospital_24680_12.yaml")
    assert_all_delivered_without_contact(e)


def test_a_ridgeback_yielding_in_a_doorway_turns_into_line_beside_the_robot_it_yields_to():
    """A standstill from a hospital soak (seed 86420, #20; 8 robots, 22 tasks): a Ridgeback
    yielding to the priority-9 Ridgeback stood askew in a 1.4 m door and had to turn into line
    with it to back into the room. The priority-9 robot, at rest 1.25 m away, was inside the
    reach of their two turning circles, so the yielding one might not turn, and it waited for
    that robot, which waited for it: the run ran out of time with 6 tasks undone. Now every task
    arrives, and nobody touches."""
    e = run(Path(__file__).parent / "data" / "soak_hospital_86420_20.yaml")
    assert_all_delivered_without_contact(e)


def test_a_robot_turning_in_behind_one_that_crosses_its_way_keeps_its_stopping_stretch_in_its_claim():
    """A contact from a hospital soak (seed 20261221, #5; here its two TIAGos alone): a p5 turning
    south, then west, into the lane of a p3 that crossed its way just ahead. Their claims ended at
    each other's, but the speed cap let each robot's stopping stretch outgrow its claim as it
    drove on, so the next tick each cut the other's off at 0.8-0.9 m/s; the p3, told to yield at
    speed, and the p5 braked into each other. The cap now keeps the stretch inside the claim."""
    e = run(Path(__file__).parent / "data" / "soak_hospital_20261221_5_pair.yaml")
    assert_all_delivered_without_contact(e)
