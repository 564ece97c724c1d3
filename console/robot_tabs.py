"""Spreading the fleet's news over the robot tabs (one per robot, paper Fig. 2), keyed by robot name."""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence

from PySide6.QtWidgets import QWidget

from console.event_feed import StateChange
from console.robot_tab import RobotTab
from fsm.task import Task
from sim.contract.snapshot import RobotSnapshot


def track_tasks(tabs: Mapping[str, RobotTab], tasks: Sequence[Task]) -> None:
    """Every tab sees these task records (each keeps its own robot's)."""
    for tab in tabs.values():
        tab.track_tasks(tasks)


def add_state_changes(tabs: Mapping[str, RobotTab], changes: Iterable[StateChange]) -> None:
    """Each state change goes to its robot's timeline (robots with no tab are skipped)."""
    for change in changes:
        if change.robot in tabs:
            tabs[change.robot].add_state_event(change.time_s, change.state)


def set_out_of_service(tabs: Mapping[str, RobotTab], out: frozenset[str]) -> None:
    """The tabs of the robots in `out` say they are out of service; the others, that they are not."""
    for name, tab in tabs.items():
        tab.set_out_of_service(name in out)


def show_robots(tabs: Mapping[str, RobotTab], robots: Iterable[RobotSnapshot], sim_time_s: float,
                current: QWidget | None) -> None:
    """The visible tab (`current`) shows its robot as it is now; the others only move their timeline's clock on."""
    for robot in robots:
        if robot.name not in tabs:
            continue
        tab = tabs[robot.name]
        if tab is current:
            tab.update_robot(robot, sim_time_s)
        else:
            tab.timeline.set_now(sim_time_s)
