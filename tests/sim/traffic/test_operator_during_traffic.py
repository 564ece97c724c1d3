"""Operator commands in the middle of an encounter: the give-way goes on where it left off."""

from __future__ import annotations

from importlib.resources import files

import pytest

from benchmarks import operator_soak
from benchmarks.soak import ScenarioMaker
from fsm.robot_states import RobotState
from sim.contract import commands as cmds
from sim.engine.engine import Engine
from sim.world.scenario import load_scenario
from tests.sim.scenario_factory import task
from tests.sim.traffic.stage_setup import DOOR_PAIR, after_one_step, no_one_giving_way


def _until_someone_yields(e: Engine) -> str:
    while not e.timed_out:
        e.step(0.1)
        yielding = [n for n, r in sorted(e.robots.items()) if r.machine.state == RobotState.YIELD]
        if yielding:
            return yielding[0]
    raise AssertionError("nobody yielded in paper.yaml")


@pytest.mark.parametrize("hold", ["pause", "emergency_stop"])
def test_a_robot_held_while_it_yields_is_released_once_it_runs_again(hold):
    # operator soak 1 #0: a TIAGo e-stopped in YIELD came back to YIELD with nothing left to
    # release it, and stood there 470 s with three robots waiting behind it
    e = Engine(load_scenario(files("resources.scenarios") / "paper.yaml"))
    name = _until_someone_yields(e)
    e.step(0.3)  # into its way out
    e.submit(cmds.PauseRobot(name) if hold == "pause" else cmds.EmergencyStop())
    e.step(5.0)
    assert e.robots[name].machine.state == (RobotState.PAUSED if hold == "pause" else RobotState.EMERGENCY_STOP)
    if hold == "emergency_stop":
        e.submit(cmds.ReleaseEmergencyStop("test: all clear"))
        for other in e.robots:
            e.submit(cmds.ResumeRobot(other))
    else:
        e.submit(cmds.ResumeRobot(name))
    e.step(0.2)
    assert e.robots[name].machine.state == RobotState.YIELD  # back where it was ...
    e.run()
    assert e.finished  # ... and released from there: every task arrives
    assert [t.status.value for t in e.all_tasks()] == ["completed"] * 6
    assert e.robot_robot_collisions == 0
    e.close()


def test_a_yield_the_rules_have_no_record_of_ends_at_the_next_tick(tmp_path):
    tasks = [task("ridgeback", "ward_e1", 8), task("tiago", "ward_e1", 2)]
    with after_one_step(tmp_path, "orphan", DOOR_PAIR, tasks) as e:
        no_one_giving_way(e)
        tiago = e.robots["tiago"]
        tiago.machine.yield_to("ridgeback", 8)
        assert tiago.machine.state == RobotState.YIELD and "tiago" not in e.traffic.giving
        e.traffic.apply(e.physics.pose_array(), e.sim_time_s, lambda _name: None)
        assert tiago.machine.state == RobotState.NAVIGATE_TO_GOAL


@pytest.mark.parametrize(("hold", "words"), [("pause", "paused by the operator"),
                                             ("emergency_stop", "stopped by the emergency stop")])
def test_a_robot_waiting_for_one_the_operator_holds_says_so(tmp_path, hold, words):
    tasks = [task("ridgeback", "ward_e1", 8), task("tiago", "ward_e1", 2)]
    with after_one_step(tmp_path, "held", DOOR_PAIR, tasks) as e:
        no_one_giving_way(e)
        getattr(e.robots["ridgeback"].machine, hold)()
        e.traffic.waits_for = {"tiago": "ridgeback"}
        assert e.traffic.reason("tiago") == f"waiting for ridgeback (p8), which is {words}"


@pytest.mark.slow
def test_a_jam_in_a_door_lobby_that_has_no_room_to_step_apart_is_resolved_by_the_more_urgent_robot_backing_out():
    # AWS operator soak 3 #27 (a pause and an out-of-service earlier in the run): an idle Ridgeback
    # making way for a p0 TIAGo stood in the lobby inside a door, its way out through the door, in
    # which a p1 TIAGo stood waiting for it. The pair had no room to step apart, every 10 s for
    # 470 s; now the p1 backs out after the second try, and is not sent back into the door while
    # the Ridgeback is told where to go next
    maker = ScenarioMaker("aws_hospital", (2, 8), (1, 4))
    run = operator_soak.run_scenario(maker, 3, 27, None)
    assert run["open"] == 0 and not run["out_of_time"] and run["failed_by_reason"] == {}
    assert run["longest_stand_s"] < 60.0
    assert run["robot_robot"] == 0 and run["robot_wall"] == 0
