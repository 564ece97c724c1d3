"""A robot's tab: state, time in it, whom it gives way to, queue in execution order, controls."""

from __future__ import annotations

import pytest
from fakes import STATE_GRAPH, robot_snapshot, task
from PySide6.QtCore import Qt

from console.robot_tab import RobotTab
from console.task_table_model import TaskTableModel
from fsm.task import TaskStatus
from sim.contract.commands import CancelTask, PauseRobot, Reprioritise, ResumeRobot


@pytest.fixture
def model():
    m = TaskTableModel()
    m.upsert([task(1, status=TaskStatus.ONGOING, priority=4, started_at=1.0, goal_id="S2"),
              task(2, priority=9), task(3, priority=5, goal_id="S3"), task(4, priority=1),
              task(5, status=TaskStatus.COMPLETED, finished_at=3.0),
              task(6, robot="tiago_2", status=TaskStatus.COMPLETED)])
    return m


@pytest.fixture
def tab(qtbot, model):
    t = RobotTab("tiago_1", model, STATE_GRAPH)
    qtbot.addWidget(t)
    t.resize(1000, 700)
    t.show()
    return t


def _queue_column(tab, col):
    return [tab.queue_view.item(r, col).text() for r in range(tab.queue_view.rowCount())]


def test_widgets_are_named_after_the_robot(tab):
    for prefix in ("robotQueueView", "robotStateLabel", "robotStateDiagram", "robotTimeline", "robotPauseButton",
                   "robotCancelOngoingButton", "robotReprioritiseButton", "robotCancelQueuedButton",
                   "robotGivingWayLabel", "robotFinishedView"):
        assert tab.findChild(object, f"{prefix}_tiago_1") is not None, prefix


def test_state_time_in_state_and_ongoing_task(tab):
    tab.update_robot(robot_snapshot(state="NAVIGATE_TO_GOAL", state_since_s=2.0, task_id=1, task_priority=4,
                                    goal_id="S2"), 9.5)
    assert tab.state_label.text() == "NAVIGATE_TO_GOAL"
    assert tab.state_time_label.text() == "for 7.5 s"
    assert "task 1" in tab.ongoing_label.text() and "S2" in tab.ongoing_label.text()
    assert tab.diagram.active_state() == "NAVIGATE_TO_GOAL"
    assert tab.cancel_ongoing_button.isEnabled()
    assert tab.giving_way_label.text() == ""


@pytest.mark.parametrize(("state", "verb"), [("YIELD", "Yielding to"), ("PASS", "Letting pass")])
def test_giving_way_names_the_other_robot_and_its_priority(tab, state, verb):
    tab.update_robot(robot_snapshot(state=state, task_id=1, giving_way_to="ridgeback", giving_way_priority=9), 1.0)
    text = tab.giving_way_label.text()
    assert verb in text and "ridgeback" in text and "priority 9" in text
    assert tab.diagram.is_highlighted(state) and tab.diagram.is_highlighted("TASK")


def test_queue_in_execution_order_and_it_reorders(tab):
    tab.update_robot(robot_snapshot(state="NAVIGATE_TO_GOAL", task_id=1, queue_ids=(2, 3, 4)), 1.0)
    assert _queue_column(tab, 1) == ["2", "3", "4"]
    assert _queue_column(tab, 4) == ["9", "5", "1"]
    # task 4 re-prioritised to the top: the engine reports a new order
    tab._model.upsert([task(4, priority=9)])
    tab.update_robot(robot_snapshot(state="NAVIGATE_TO_GOAL", task_id=1, queue_ids=(2, 4, 3)), 1.5)
    assert _queue_column(tab, 1) == ["2", "4", "3"]
    assert _queue_column(tab, 4) == ["9", "9", "5"]


def test_priority_change_in_the_model_refreshes_the_queue_row(tab):
    tab.update_robot(robot_snapshot(queue_ids=(2, 3)), 1.0)
    tab._model.upsert([task(3, priority=7, goal_id="S3")])
    assert _queue_column(tab, 4) == ["9", "7"]


def test_finished_tasks_are_this_robot_s_final_ones(tab):
    proxy = tab.finished_proxy
    assert [proxy.data(proxy.index(r, 0)) for r in range(proxy.rowCount())] == ["5"]


def test_reprioritise_and_cancel_the_selected_queued_task(qtbot, tab):
    tab.update_robot(robot_snapshot(state="NAVIGATE_TO_GOAL", task_id=1, queue_ids=(2, 3, 4)), 1.0)
    assert not tab.reprioritise_button.isEnabled()
    tab.queue_view.selectRow(2)
    assert tab.priority_combo.currentData() == 1  # the selected task's priority
    tab.priority_combo.setCurrentIndex(tab.priority_combo.findData(8))
    with qtbot.waitSignal(tab.command_requested) as blocker:
        qtbot.mouseClick(tab.reprioritise_button, Qt.MouseButton.LeftButton)
    assert blocker.args == [Reprioritise(4, 8)]
    tab.queue_view.selectRow(1)
    with qtbot.waitSignal(tab.command_requested) as blocker:
        tab.cancel_queued_button.click()
    assert blocker.args == [CancelTask(3)]


def test_selection_survives_a_reorder(tab):
    tab.update_robot(robot_snapshot(queue_ids=(2, 3, 4)), 1.0)
    tab.queue_view.selectRow(2)  # task 4
    tab._model.upsert([task(4, priority=9)])
    tab.update_robot(robot_snapshot(queue_ids=(2, 4, 3)), 1.5)
    assert tab._selected_task_id() == 4


def test_pause_resume_and_cancel_ongoing(qtbot, tab):
    tab.update_robot(robot_snapshot(state="NAVIGATE_TO_GOAL", task_id=1), 1.0)
    with qtbot.waitSignal(tab.command_requested) as blocker:
        tab.pause_button.click()
    assert blocker.args == [PauseRobot("tiago_1")]
    tab.update_robot(robot_snapshot(state="PAUSED", task_id=1), 1.1)
    assert tab.pause_button.text() == "Resume this robot"
    with qtbot.waitSignal(tab.command_requested) as blocker:
        tab.pause_button.click()
    assert blocker.args == [ResumeRobot("tiago_1")]
    with qtbot.waitSignal(tab.command_requested) as blocker:
        tab.cancel_ongoing_button.click()
    assert blocker.args == [CancelTask(1)]
    tab.update_robot(robot_snapshot(state="WAIT_FOR_GOAL"), 1.2)
    assert not tab.cancel_ongoing_button.isEnabled()


def test_timeline_gets_events_and_the_first_state(tab):
    tab.update_robot(robot_snapshot(state="WAIT_FOR_GOAL", state_since_s=0.0), 0.5)
    tab.add_state_event(1.0, "NAVIGATE_TO_GOAL")
    tab.update_robot(robot_snapshot(state="NAVIGATE_TO_GOAL", state_since_s=1.0, task_id=1), 3.0)
    assert tab.timeline.segments() == [(0.0, 1.0, "WAIT_FOR_GOAL"), (1.0, 3.0, "NAVIGATE_TO_GOAL")]


def test_the_wait_time_left_counts_down_while_the_robot_waits(tab, model):
    model.upsert([task(1, status=TaskStatus.ONGOING, priority=4, started_at=1.0, goal_id="S2", wait_time=30.0)])
    tab.update_robot(robot_snapshot(state="NAVIGATE_TO_GOAL", task_id=1, goal_id="S2"), 5.0)
    assert "wait 30 s" in tab.ongoing_label.text()
    model.upsert([task(1, status=TaskStatus.ONGOING, priority=4, started_at=1.0, goal_id="S2", wait_time=30.0,
                       arrived_at=10.0)])
    tab.update_robot(robot_snapshot(state="EXECUTING_GOAL", task_id=1, goal_id="S2"), 22.0)
    assert "waiting: 18 s of 30 s left" in tab.ongoing_label.text()
    tab.update_robot(robot_snapshot(state="EXECUTING_GOAL", task_id=1, goal_id="S2"), 41.0)
    assert "waiting: 0 s of 30 s left" in tab.ongoing_label.text()


def test_the_why_line_shows_the_wait_for_chain_and_not_what_the_giving_way_line_says(tab):
    chain = "waiting for tiago_2 (p8), which waits for station lab"
    tab.update_robot(robot_snapshot(state="NAVIGATE_TO_GOAL", task_id=1, waiting_reason=chain,
                                    waiting_for="tiago_2"), 1.0)
    assert tab.waiting_label.text() == f"Why: {chain}"
    tab.update_robot(robot_snapshot(state="YIELD", task_id=1, giving_way_to="tiago_2", giving_way_priority=8,
                                    waiting_reason="yielding to tiago_2 (p8)", waiting_for="tiago_2"), 1.5)
    assert tab.waiting_label.text() == ""  # the giving-way line says it: "Yielding to tiago_2 (priority 8)"
    held = "yielding to tiago_2 (p8), which is paused by the operator"
    tab.update_robot(robot_snapshot(state="YIELD", task_id=1, giving_way_to="tiago_2", giving_way_priority=8,
                                    waiting_reason=held, waiting_for="tiago_2"), 2.0)
    assert tab.waiting_label.text() == f"Why: {held}"
    tab.update_robot(robot_snapshot(state="EXECUTING_GOAL", task_id=1, awaiting_recipient=True,
                                    waiting_reason="awaiting recipient (task 1, 60 s left)"), 2.5)
    assert tab.waiting_label.text() == ""  # the custody line's
    assert tab.custody_label.text() == "awaiting recipient (task 1, 60 s left)"
