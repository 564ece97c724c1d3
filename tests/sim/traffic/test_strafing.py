"""Strafing a manoeuvre: an omnidirectional robot drives a straight route without turning only
where its outline, at its heading, stays off the walls (soak: a Ridgeback strafing diagonally
to a refuge touched a wall with a corner its planning disc did not cover)."""

from __future__ import annotations

import numpy as np

from sim.engine.engine import Engine
from sim.traffic.way_out import may_strafe
from sim.world.scenario import load_scenario
from tests.sim.scenario_factory import NORTH_CORRIDOR_Y, robot, write_scenario


def test_a_ridgeback_strafes_only_where_its_corners_stay_off_the_walls(tmp_path) -> None:
    robots = [robot("rb", "ridgeback", 14.0, NORTH_CORRIDOR_Y, 0.0),
              robot("tb", "tiago_base", 20.0, NORTH_CORRIDOR_Y)]
    e = Engine(load_scenario(write_scenario(tmp_path, "strafe", robots)))
    try:
        grid = e.traffic._grid
        rb, tb = e.robots["rb"], e.robots["tb"]
        along = np.array([[14.0, NORTH_CORRIDOR_Y], [16.0, NORTH_CORRIDOR_Y]])
        assert may_strafe(grid, rb, (14.0, NORTH_CORRIDOR_Y, 0.0), along)
        # a leg that takes its outline into the corridor's wall is refused ...
        into_wall = np.array([[14.0, NORTH_CORRIDOR_Y], [14.0, NORTH_CORRIDOR_Y + 3.0]])
        assert not may_strafe(grid, rb, (14.0, NORTH_CORRIDOR_Y, 0.0), into_wall)
        # ... a planned route of several legs is driven aligned where the robot may turn, and a
        # differential robot never strafes
        legs = np.array([[14.0, NORTH_CORRIDOR_Y], [15.0, NORTH_CORRIDOR_Y], [16.0, NORTH_CORRIDOR_Y]])
        assert not may_strafe(grid, rb, (14.0, NORTH_CORRIDOR_Y, 0.0), legs)
        assert not may_strafe(grid, tb, (20.0, NORTH_CORRIDOR_Y, 0.0), along + 6.0)
        # a robot that may not turn (another inside its turning circle) strafes a route of several
        # legs where its outline fits all along (a Ridgeback askew in a doorway, with the robot it
        # makes way for beside it, may fit through the door as it stands) ...
        rb.nav.turn_blocked = True
        assert may_strafe(grid, rb, (14.0, NORTH_CORRIDOR_Y, 0.0), legs)
        # ... and not where a leg takes its outline into a wall
        bend = np.array([[14.0, NORTH_CORRIDOR_Y], [15.0, NORTH_CORRIDOR_Y], [15.0, NORTH_CORRIDOR_Y + 3.0]])
        assert not may_strafe(grid, rb, (14.0, NORTH_CORRIDOR_Y, 0.0), bend)
    finally:
        e.close()


def test_a_bend_of_a_strafed_route_leaves_room_for_the_obstacle_check_ahead(tmp_path) -> None:
    """Strafing towards a wall and turning along it, the robot's obstacle check still looks
    STOP_GAP_M on past the bend: a route whose bend leaves less room than that before the wall
    is driven aligned, or the robot stops short of the bend and stays there."""
    y = NORTH_CORRIDOR_Y  # the corridor's north wall runs at y 20.5 from x 12.0 to 15.4
    e = Engine(load_scenario(write_scenario(tmp_path, "bend", [robot("rb", "ridgeback", 13.0, y, 0.0)])))
    try:
        grid, rb = e.traffic._grid, e.robots["rb"]
        rb.nav.turn_blocked = True  # (where it may turn, a route of several legs is driven aligned anyway)
        # its side ~0.15 m off the wall at the bend (its outline fits, with the 3 cm margin) ...
        near_the_wall = np.array([[13.0, y], [13.0, 19.9], [14.5, 19.9]])
        assert not may_strafe(grid, rb, (13.0, y, 0.0), near_the_wall)
        room = np.array([[13.0, y], [13.0, 19.7], [14.5, 19.7]])  # ... 0.35 m off it
        assert may_strafe(grid, rb, (13.0, y, 0.0), room)
    finally:
        e.close()
