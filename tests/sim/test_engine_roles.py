"""Roles through the engine (issue 13): the engine's task manager is held to the roles it was given,
a scenario's own priority-9 task is made by the timetable (not refused for an operator at the
console), and ChangeRoles is checked in the core."""

from __future__ import annotations

import getpass

import pytest

from fsm.config.errors import TaskRejected
from fsm.roles import NotPermitted, Roles
from sim.contract import commands as cmds
from sim.engine.engine import Engine
from sim.world.scenario import load_scenario
from tests.sim.scenario_factory import NORTH_CORRIDOR_Y, robot, task, write_scenario

USER = getpass.getuser()


@pytest.fixture
def engine(tmp_path):
    path = write_scenario(tmp_path, "roles", [robot("r", "tiago_base", 14.0, NORTH_CORRIDOR_Y)],
                          [task("r", "north_east_end", 9)])
    e = Engine(load_scenario(path), roles=Roles.of(["bob"], [USER], tmp_path / "roles.yaml"))
    yield e
    e.close()


def test_an_operator_at_the_engine_is_refused_and_scenario_tasks_are_the_timetables(engine):
    engine.step(0.5)
    (stat,) = engine.fleet.manager.tasks()
    assert stat.priority == 9  # the scenario's, allowed
    assigned = [r for r in engine.fleet.manager.audit_rows() if r.action == "assigned"]
    assert [(r.operator, r.role) for r in assigned] == [("scenario", "supervisor")]
    f_stat = engine.submit(cmds.AssignTask("r", "north_west_end", 9, "delivery"))
    engine.submit(cmds.EmergencyStop())
    engine.step(0.5)
    f_release = engine.submit(cmds.ReleaseEmergencyStop("clear"))
    f_roles = engine.submit(cmds.ChangeRoles((USER,), ()))
    engine.step(0.5)
    for future in (f_stat, f_release, f_roles):
        assert isinstance(future.exception(timeout=0), NotPermitted)
    assert engine.emergency_stop and engine.fleet.robots["r"].state == "EMERGENCY_STOP"
    refused = [(r.operator, r.role) for r in engine.fleet.manager.audit_rows() if r.action == "refused"]
    assert refused == [(USER, "operator")] * 3


def test_change_roles_with_a_user_in_both_lists_is_one_line(tmp_path):
    path = write_scenario(tmp_path, "r2", [robot("r", "tiago_base", 14.0, NORTH_CORRIDOR_Y)])
    e = Engine(load_scenario(path), roles=Roles(path=str(tmp_path / "roles.yaml")))  # no file: a supervisor
    try:
        bad = e.submit(cmds.ChangeRoles(("bob",), ("bob",)))
        good = e.submit(cmds.ChangeRoles(("bob",), (USER,)))
        e.step(0.1)
        assert isinstance(bad.exception(timeout=0), TaskRejected)
        assert str(bad.exception(timeout=0)) == "roles: 'bob' cannot be both a supervisor and an operator"
        assert good.result(timeout=0).role_of(USER).value == "operator"
        assert (tmp_path / "roles.yaml").read_text().count(USER) == 1
        assert e.fleet.manager.role.value == "operator"  # the change is in force at once
    finally:
        e.close()
