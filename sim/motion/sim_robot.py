"""One simulated robot as the engine's stages see it: its name, its row in the physics arrays, its
drive (the navigator) and its state machine."""

from __future__ import annotations

from dataclasses import dataclass

from fsm.robot_fsm import RobotStateMachine
from sim.motion.navigation import RobotNavigator


@dataclass(frozen=True)
class SimRobot:
    name: str
    index: int  # row in the physics pose arrays
    nav: RobotNavigator  # the drive: navigate, side-step, hold, command
    machine: RobotStateMachine
