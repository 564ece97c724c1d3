"""One robot at a station at a time: who the station is for, and who queues for it."""

from __future__ import annotations

import math

from sim.engine.engine import Engine
from sim.world.scenario import load_scenario
from tests.sim.scenario_factory import robot, task, write_scenario


def test_a_robot_giving_way_to_a_more_urgent_one_does_not_take_the_station_from_it(tmp_path):
    """From a hospital soak (seed 1618033, #48): a p3 TIAGo yielding to a p8 Ridgeback in the
    pharmacy's doorway, both bound for the pharmacy. Yielding, it borrowed the p8's precedence, so
    the station was counted as the p3's and the p8 queued for it; the robots leaving the room
    waited for the p8 and the p3 for them, to the end of the run. The station goes by the robots'
    own priorities: the p8 holds it, and the p3 queues."""
    robots = [robot("urgent", "ridgeback", 31.0, 21.2, math.pi / 2), robot("low", "tiago_base", 30.05, 21.47, 2.97)]
    tasks = [task("urgent", "pharmacy", 8), task("low", "pharmacy", 3)]
    e = Engine(load_scenario(write_scenario(tmp_path, "pharmacy_door", robots, tasks, stations=[])))
    try:
        e.step(0.1)
        stage = e.traffic
        rows = stage._poses().tolist()
        assert stage._give_way("low", "urgent", e.sim_time_s, rows, stage._ranks(rows),
                               (stage._keepout("urgent", "low", rows),), lambda _name: None)
        e.step(1.0)  # the p8 drives on, 2.6 m from the station: the p3 still borrows its precedence
        gw = stage.giving.get("urgent")
        assert gw is None or gw.station is None, "the p8 queues for the robot yielding to it"
    finally:
        e.physics.close()


def test_at_equal_priority_the_station_is_for_the_robot_nearer_it(tmp_path):
    """From an AWS soak (seed 5150 #127): TIAGos of one priority for the elevator lobby came in one
    behind the other, the one behind following the one in front. The station went to the one
    with more path left, behind, so the one in front queued for it and it could not get past:
    with a third, each queued or waited for another, none at the station, to the end of the run.
    At equal priority the station is for the robot nearer it; a more urgent one still comes first."""
    sx, sy = 30.8, 23.8  # the pharmacy counter
    robots = [robot("front", "tiago_base", 31.0, 22.0, math.pi / 2),
              robot("behind", "tiago_base", 31.0, 21.2, math.pi / 2)]
    for behind_priority, holder in ((5, "front"), (8, "behind")):
        tasks = [task("front", "pharmacy", 5), task("behind", "pharmacy", behind_priority)]
        e = Engine(load_scenario(write_scenario(tmp_path, f"pharmacy_{behind_priority}", robots, tasks, stations=[])))
        try:
            e.step(0.05)
            stage = e.traffic
            rows = stage._poses().tolist()
            own = stage._own_rank_by_name(rows)
            if behind_priority == 5:
                assert own("behind") < own("front")  # more path left: first in an encounter
            got = stage._queues.holder("pharmacy", rows, own, {})
            assert got is not None and got.name == holder
            assert math.hypot(rows[got.index][0] - sx, rows[got.index][1] - sy) < 3.0
        finally:
            e.physics.close()
