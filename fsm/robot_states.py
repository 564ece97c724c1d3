"""The robot state machine as plain data (Safin et al. 2021, Sect. 4.1 / Table 2): its states by
their paper names (`RobotState`), the `STATES` and `TRANSITIONS` lists `fsm.robot_fsm` builds its
`transitions` machine from, the triggers valid in each state, and the graph for the live diagram.
"""

from __future__ import annotations

import enum
from typing import Any

__all__ = [
    "RobotState",
    "STATES",
    "TRANSITIONS",
    "SEPARATOR",
    "WAIT_FOR_GOAL",
    "TASK",
    "NAVIGATE_TO_GOAL",
    "YIELD",
    "PASS",
    "EXECUTING_GOAL",
    "PAUSED",
    "EMERGENCY_STOP",
    "LEAF_STATES",
    "VALID_TRIGGERS",
    "in_task",
    "leaf_of",
    "state_graph",
]

SEPARATOR = "/"


class RobotState(enum.StrEnum):
    """A state by its paper name; a `str`, so JSON, events and the audit keep the paper's names."""

    # Table 2 (paper names)
    WAIT_FOR_GOAL = "WAIT_FOR_GOAL"
    NAVIGATE_TO_GOAL = "NAVIGATE_TO_GOAL"
    YIELD = "YIELD"
    PASS = "PASS"
    EXECUTING_GOAL = "EXECUTING_GOAL"
    # Sect. 5: "NAVIGATE_TO_GOAL of the nested TASK state machine"
    TASK = "TASK"
    # ours: operator pause and fleet emergency stop
    PAUSED = "PAUSED"
    EMERGENCY_STOP = "EMERGENCY_STOP"

    @property
    def in_task(self) -> bool:
        """A sub-state of TASK: the robot holds a task it is working on."""
        return self in _TASK_LEAVES

    @property
    def gives_way(self) -> bool:
        """YIELD or PASS: standing aside or waiting for another robot."""
        return self is RobotState.YIELD or self is RobotState.PASS


_TASK_LEAVES = frozenset({RobotState.NAVIGATE_TO_GOAL, RobotState.YIELD, RobotState.PASS, RobotState.EXECUTING_GOAL})

# The machine's data below is built from the plain names (transitions would treat enum members as
# enum states, with other naming rules for nested states).
WAIT_FOR_GOAL = RobotState.WAIT_FOR_GOAL.value
NAVIGATE_TO_GOAL = RobotState.NAVIGATE_TO_GOAL.value
YIELD = RobotState.YIELD.value
PASS = RobotState.PASS.value
EXECUTING_GOAL = RobotState.EXECUTING_GOAL.value
TASK = RobotState.TASK.value
PAUSED = RobotState.PAUSED.value
EMERGENCY_STOP = RobotState.EMERGENCY_STOP.value

LEAF_STATES = (WAIT_FOR_GOAL, NAVIGATE_TO_GOAL, YIELD, PASS, EXECUTING_GOAL, PAUSED, EMERGENCY_STOP)


def in_task(leaf: str) -> str:
    """The full name of a TASK sub-state: "TASK/YIELD"."""
    return f"{TASK}{SEPARATOR}{leaf}"


_NAV = in_task(NAVIGATE_TO_GOAL)
_YIELD = in_task(YIELD)
_PASS = in_task(PASS)
_EXEC = in_task(EXECUTING_GOAL)
# The states a pause or an emergency stop can interrupt and later return to.
_WORKING = (WAIT_FOR_GOAL, _NAV, _YIELD, _PASS, _EXEC)

STATES: list[dict[str, Any]] = [
    {"name": WAIT_FOR_GOAL, "on_enter": "_on_enter_wait_for_goal"},
    {"name": TASK, "initial": NAVIGATE_TO_GOAL, "children": [
        {"name": NAVIGATE_TO_GOAL},
        {"name": YIELD},
        {"name": PASS},
        {"name": EXECUTING_GOAL, "on_enter": "_on_enter_executing", "on_exit": "_on_exit_executing"},
    ]},
    {"name": PAUSED},
    {"name": EMERGENCY_STOP},
]

# Where several transitions share a trigger and a source, the first whose conditions hold wins.
# dest None: an internal transition (no state change, not recorded in the history).
TRANSITIONS: list[dict[str, Any]] = [
    # Fig. 4 flow: a task appears, the robot navigates, executes, and takes the next one.
    {"trigger": "start_next", "source": WAIT_FOR_GOAL, "dest": _NAV,
     "conditions": "_has_next", "before": "_begin_next_task"},
    {"trigger": "arrived", "source": _NAV, "dest": _EXEC, "before": "_on_arrived"},
    {"trigger": "complete", "source": _EXEC, "dest": _NAV,
     "conditions": "_has_next", "before": ["_finish_executed", "_begin_next_task"]},
    {"trigger": "complete", "source": _EXEC, "dest": WAIT_FOR_GOAL, "before": "_finish_executed"},
    # Sect. 4.2 movement rules
    {"trigger": "yield_to", "source": _NAV, "dest": _YIELD, "before": "_set_giving_way"},
    {"trigger": "pass_for", "source": _NAV, "dest": _PASS, "before": "_set_giving_way"},
    {"trigger": "clear", "source": [_YIELD, _PASS], "dest": _NAV, "before": "_clear_giving_way"},
    # The robot gave up (navigation failed): from any TASK sub-state.
    {"trigger": "fail", "source": TASK, "dest": _NAV,
     "conditions": "_has_next", "before": ["_finish_failed", "_begin_next_task"]},
    {"trigger": "fail", "source": TASK, "dest": WAIT_FOR_GOAL, "before": "_finish_failed"},
    # A loaded secure task goes back to where it was loaded (fsm.custody): drive to its origin.
    {"trigger": "return_item", "source": TASK, "dest": _NAV, "before": "_start_return"},
    {"trigger": "return_item", "source": [PAUSED, EMERGENCY_STOP], "dest": None,
     "conditions": "_holds_task", "before": "_start_return_suspended"},
    # The manager took the ongoing task away (cancelled or preempted).
    {"trigger": "drop_task", "source": TASK, "dest": _NAV,
     "conditions": "_has_next", "before": ["_finish_dropped", "_begin_next_task"]},
    {"trigger": "drop_task", "source": TASK, "dest": WAIT_FOR_GOAL, "before": "_finish_dropped"},
    # While suspended the task can still end; the robot then resumes to WAIT_FOR_GOAL.
    {"trigger": "fail", "source": [PAUSED, EMERGENCY_STOP], "dest": None,
     "conditions": "_holds_task", "before": "_finish_failed_suspended"},
    {"trigger": "drop_task", "source": [PAUSED, EMERGENCY_STOP], "dest": None,
     "conditions": "_holds_task", "before": "_finish_dropped_suspended"},
    # Operator pause (ours)
    {"trigger": "pause", "source": [WAIT_FOR_GOAL, TASK], "dest": PAUSED, "before": "_suspend_pause"},
    {"trigger": "pause", "source": EMERGENCY_STOP, "dest": None, "before": "_mark_paused"},
    *[{"trigger": "resume", "source": PAUSED, "dest": dest, "conditions": "_is_resume_target",
       "before": "_unmark_paused"} for dest in _WORKING],
    {"trigger": "resume", "source": EMERGENCY_STOP, "dest": None, "before": "_unmark_paused"},
    # Fleet emergency stop (ours)
    {"trigger": "emergency_stop", "source": [WAIT_FOR_GOAL, TASK, PAUSED], "dest": EMERGENCY_STOP,
     "before": "_suspend_estop"},
    {"trigger": "release", "source": EMERGENCY_STOP, "dest": PAUSED, "conditions": "_still_paused",
     "before": "_note_release"},
    *[{"trigger": "release", "source": EMERGENCY_STOP, "dest": dest,
       "conditions": "_is_resume_target", "unless": "_still_paused", "before": "_note_release"}
      for dest in _WORKING],
]


def _valid_triggers() -> dict[str, frozenset[str]]:
    """For each leaf (full name): the triggers with a transition from it or from its parent."""
    leaves = [WAIT_FOR_GOAL, *(in_task(c["name"]) for c in STATES[1]["children"]), PAUSED,
              EMERGENCY_STOP]
    valid: dict[str, set[str]] = {leaf: set() for leaf in leaves}
    for t in TRANSITIONS:
        for source in t["source"] if isinstance(t["source"], list) else [t["source"]]:
            for leaf in leaves:
                if leaf == source or leaf.startswith(source + SEPARATOR):
                    valid[leaf].add(t["trigger"])
    return {leaf: frozenset(triggers) for leaf, triggers in valid.items()}


VALID_TRIGGERS = _valid_triggers()
"""For each leaf (full name): the triggers that can fire from it; others are ignored."""


def leaf_of(full_state: str) -> str:
    """The leaf of a full state name: "TASK/YIELD" -> "YIELD"."""
    return full_state.rsplit(SEPARATOR, 1)[-1]


def state_graph() -> dict[str, list[dict[str, Any]]]:
    """The machine's structure as plain data for a live diagram.

    `states`: [{name, parent (or None), initial}] with leaf names; `transitions`:
    [{source, dest, trigger}] with leaf names (a source "TASK" means any TASK sub-state);
    internal transitions (no state change) are left out.
    """
    states: list[dict[str, Any]] = []

    def walk(defs: list[dict[str, Any]], parent: str | None, initial: str) -> None:
        for d in defs:
            states.append({"name": d["name"], "parent": parent, "initial": d["name"] == initial})
            if "children" in d:
                walk(d["children"], d["name"], d["initial"])

    walk(STATES, None, WAIT_FOR_GOAL)
    seen: set[tuple[str, str, str]] = set()
    transitions: list[dict[str, Any]] = []
    for t in TRANSITIONS:
        if t["dest"] is None:
            continue
        sources = t["source"] if isinstance(t["source"], list) else [t["source"]]
        for source in sources:
            key = (leaf_of(source), leaf_of(t["dest"]), t["trigger"])
            if key not in seen:
                seen.add(key)
                transitions.append({"source": key[0], "dest": key[1], "trigger": key[2]})
    return {"states": states, "transitions": transitions}
