"""State diagram (highlight follows the state, nested TASK box) and timeline (lanes from events)."""

from __future__ import annotations

import pytest
from fakes import STATE_GRAPH
from PySide6.QtGui import QColor

from console.state_colors import STATE_COLORS, state_color, state_qcolor
from console.state_diagram import StateDiagram
from console.state_timeline import StateTimeline

LEAVES = ["WAIT_FOR_GOAL", "NAVIGATE_TO_GOAL", "YIELD", "PASS", "EXECUTING_GOAL", "PAUSED", "EMERGENCY_STOP"]

# the shape of RobotStateMachine.graph(): resume/release go back into any TASK sub-state
REAL_LIKE_GRAPH = {
    "states": STATE_GRAPH["states"],
    "transitions": [
        {"source": "WAIT_FOR_GOAL", "dest": "NAVIGATE_TO_GOAL", "trigger": "start_next"},
        {"source": "NAVIGATE_TO_GOAL", "dest": "YIELD", "trigger": "yield_to"},
        {"source": "YIELD", "dest": "NAVIGATE_TO_GOAL", "trigger": "clear"},
        {"source": "TASK", "dest": "PAUSED", "trigger": "pause"},
    ] + [{"source": "PAUSED", "dest": d, "trigger": "resume"}
         for d in ("WAIT_FOR_GOAL", "NAVIGATE_TO_GOAL", "YIELD", "PASS", "EXECUTING_GOAL")],
}


def test_palette_has_a_distinct_colour_per_state():
    assert set(STATE_COLORS) == set(LEAVES)
    assert len(set(STATE_COLORS.values())) == len(STATE_COLORS)
    assert state_color("SOMETHING_NEW") == state_color(None)
    assert state_qcolor("YIELD", 100).alpha() == 100


@pytest.fixture
def diagram(qtbot):
    d = StateDiagram(STATE_GRAPH)
    qtbot.addWidget(d)
    d.resize(600, 300)
    d.show()
    return d


def test_diagram_has_every_state_and_the_nested_task_box(diagram):
    assert sorted(diagram.state_names()) == sorted(LEAVES)
    assert diagram.container_names() == ["TASK"]
    assert diagram.transition_count() >= 8


@pytest.mark.parametrize("state", LEAVES)
def test_highlight_follows_the_state(diagram, state):
    diagram.set_active_state(state)
    assert diagram.active_state() == state
    assert diagram.is_highlighted(state)
    assert diagram.state_fill(state) == QColor(STATE_COLORS[state])
    others = [s for s in LEAVES if s != state]
    assert not any(diagram.is_highlighted(s) for s in others)
    assert all(diagram.state_fill(s) == QColor("#ffffff") for s in others)
    in_task = state in ("NAVIGATE_TO_GOAL", "YIELD", "PASS", "EXECUTING_GOAL")
    assert diagram.is_highlighted("TASK") == in_task


def test_nested_names_are_understood(diagram):
    diagram.set_active_state("TASK_YIELD")
    assert diagram.active_state() == "YIELD"


def test_transitions_into_every_task_substate_collapse_into_one_arrow(qtbot):
    d = StateDiagram(REAL_LIKE_GRAPH)
    qtbot.addWidget(d)
    # start_next, yield_to, clear, TASK->PAUSED, PAUSED->WAIT, PAUSED->TASK (four resumes as one)
    assert d.transition_count() == 6


def test_diagram_paints(diagram):
    diagram.set_active_state("YIELD")
    image = diagram.grab().toImage()
    assert not image.isNull() and image.width() > 100


def test_timeline_segments_from_transitions(qtbot):
    t = StateTimeline()
    qtbot.addWidget(t)
    t.add_transition(0.0, "WAIT_FOR_GOAL")
    t.add_transition(2.0, "NAVIGATE_TO_GOAL")
    t.add_transition(5.0, "YIELD")
    t.add_transition(5.0, "YIELD")  # repeated: ignored
    t.add_transition(7.5, "NAVIGATE_TO_GOAL")
    t.set_now(10.0)
    assert t.segments() == [(0.0, 2.0, "WAIT_FOR_GOAL"), (2.0, 5.0, "NAVIGATE_TO_GOAL"), (5.0, 7.5, "YIELD"),
                            (7.5, 10.0, "NAVIGATE_TO_GOAL")]
    assert t.current_state() == "NAVIGATE_TO_GOAL"


def test_timeline_puts_a_late_event_in_place(qtbot):
    t = StateTimeline()
    qtbot.addWidget(t)
    t.add_transition(0.0, "WAIT_FOR_GOAL")
    t.add_transition(4.0, "EXECUTING_GOAL")
    t.add_transition(1.0, "NAVIGATE_TO_GOAL")
    assert [s[2] for s in t.segments()] == ["WAIT_FOR_GOAL", "NAVIGATE_TO_GOAL", "EXECUTING_GOAL"]


def test_timeline_lane_is_painted_in_state_colours(qtbot):
    t = StateTimeline(window_s=100.0)
    qtbot.addWidget(t)
    t.resize(400, t.height())
    t.add_transition(0.0, "NAVIGATE_TO_GOAL")
    t.add_transition(50.0, "YIELD")
    t.set_now(100.0)
    t.show()
    image = t.grab().toImage()
    y = 4 + 12  # the middle of the lane
    assert image.pixelColor(int(8 + 0.25 * (400 - 16)), y) == QColor(STATE_COLORS["NAVIGATE_TO_GOAL"])
    assert image.pixelColor(int(8 + 0.75 * (400 - 16)), y) == QColor(STATE_COLORS["YIELD"])
