"""'Any robot' and out of service through the engine: the planner's trips decide."""

from __future__ import annotations

from sim.contract import commands as cmds
from sim.engine.engine import Engine
from sim.world.scenario import load_scenario
from tests.sim.scenario_factory import NORTH_CORRIDOR_Y, robot, task, write_scenario


def two_robots(tmp_path, tasks=()):
    path = write_scenario(tmp_path, "dispatch", [robot("west", "tiago_base", 6.0, NORTH_CORRIDOR_Y),
                                                 robot("east", "tiago_base", 40.0, NORTH_CORRIDOR_Y)], list(tasks))
    return Engine(load_scenario(path))


def test_scenario_robot_any_goes_to_the_nearer_robot_and_the_event_says_why(tmp_path):
    e = two_robots(tmp_path, [task("any", "north_east_end", 5)])
    e.step(0.05)
    (made,) = e.fleet.manager.tasks()
    assert made.robot_name == "east"
    assigned = [ev for ev in e.events_log if ev.get("kind") == "assigned"]
    assert assigned[0]["detail"].startswith("any robot: east finishes soonest")


def test_the_travel_time_is_the_planned_trip_at_top_speed(tmp_path):
    e = two_robots(tmp_path)
    near, far = e.travel_time_s("east", None, "north_east_end"), e.travel_time_s("west", None, "north_east_end")
    assert 0 < near < far and far - near > 20.0 / e.robots["west"].nav.model.max_speed_mps


def test_out_of_service_command_moves_the_queue_and_is_logged(tmp_path):
    e = two_robots(tmp_path)
    first = e.submit(cmds.AssignTask("east", "north_west_end", 5, "delivery"))
    second = e.submit(cmds.AssignTask("east", "north_east_end", 5, "delivery"))
    e.step(0.05)
    assert e.fleet.manager.ongoing("east").id == first.result().id  # east keeps its ongoing task
    out = e.submit(cmds.SetOutOfService("east", True))
    e.step(0.05)
    out.result()
    assert e.fleet.manager.task(second.result().id).robot_name == "west"  # its queue went to west
    assert e.fleet.manager.ongoing("east").id == first.result().id
    kinds = [ev.get("kind") for ev in e.events_log if ev.get("event") in ("fleet", "task")]
    assert "out_of_service" in kinds and "reassigned" in kinds
    ack = e.submit(cmds.AcknowledgeAlert("task failed: test", robot="east", task_id=second.result().id))
    e.step(0.0)
    assert ack.result() == e.fleet.manager.operator
    assert e.fleet.manager.audit_rows()[-1].action == "acknowledged"


def test_a_timetabled_task_for_a_robot_out_of_service_goes_to_the_fleet_and_the_event_says_why(tmp_path):
    # operator soak 2 #1: a scenario's task for a robot the operator had taken out of service was
    # refused, and that ward's order was lost
    e = two_robots(tmp_path, [task("east", "north_east_end", 5, at=2.0)])
    out = e.submit(cmds.SetOutOfService("east", True))
    e.step(0.05)
    out.result()
    assert "east" in e.fleet.manager.out_of_service_robots
    e.step(2.5)
    (made,) = e.fleet.manager.tasks()
    assert made.robot_name == "west"
    assigned = [ev for ev in e.events_log if ev.get("kind") == "assigned"]
    assert assigned[-1]["detail"].startswith("east out of service; any robot: west")
    assert not [ev for ev in e.events_log if ev.get("event") == "task_rejected"]
