"""One palette for robot states, shared by the map, the state diagram and the timeline.

Colours are hex strings so that this module stays importable without a QApplication; use
`state_qcolor` to get a `QColor`.
"""

from __future__ import annotations

from PySide6.QtGui import QColor

from fsm.robot_states import RobotState

# Leaf states by their paper names (Table 2) plus the console-level ones.
STATE_COLORS: dict[str, str] = {  # RobotState keys
    RobotState.WAIT_FOR_GOAL: "#9e9e9e",  # grey: idle
    RobotState.NAVIGATE_TO_GOAL: "#1e88e5",  # blue: driving
    RobotState.YIELD: "#fb8c00",  # orange: drives aside for a higher-priority robot
    RobotState.PASS: "#8e24aa",  # purple: stops until a higher-priority robot has crossed
    RobotState.EXECUTING_GOAL: "#43a047",  # green: at the station, doing the job
    RobotState.PAUSED: "#fdd835",  # yellow: paused by the operator
    RobotState.EMERGENCY_STOP: "#e53935",  # red: fleet-wide emergency stop
}
TASK_CONTAINER_COLOR = "#e3f2fd"  # the nested TASK machine's box
UNKNOWN_STATE_COLOR = "#607d8b"  # a state this palette does not know yet

# States whose colour is light enough that text drawn on it must be dark.
_LIGHT_STATES = frozenset({RobotState.PAUSED, RobotState.WAIT_FOR_GOAL})


def state_color(state: str | None) -> str:
    """Hex colour of a robot state (leaf name); unknown states share one slate colour."""
    if state is None:
        return UNKNOWN_STATE_COLOR
    return STATE_COLORS.get(state, UNKNOWN_STATE_COLOR)


def state_qcolor(state: str | None, alpha: int = 255) -> QColor:
    """`state_color` as a `QColor` with the given alpha (0-255)."""
    color = QColor(state_color(state))
    color.setAlpha(alpha)
    return color


def state_text_color(state: str | None) -> str:
    """A text colour readable on `state_color(state)`."""
    return "#212121" if state in _LIGHT_STATES else "#ffffff"
