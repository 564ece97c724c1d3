"""The task record of paper Table 1 and its JSON form."""

from __future__ import annotations

import json

import pytest

from fsm.task import Task, TaskStatus

PAPER_FIELDS = ["id", "isDone", "isCurrent", "goalId", "taskType", "robotName", "waitTime"]
OUR_FIELDS = ["priority", "status", "reason", "assignedAt", "startedAt", "arrivedAt", "finishedAt",
              "deadline", "secure", "origin", "scheduleId"]


@pytest.mark.parametrize("task", [
    Task(1, "ward_a", "delivery", "tiago_1", 5),
    Task(2, "lab", "lab_sample", "ridgeback_1", 9, 3.5, TaskStatus.ONGOING, None, 1.0, 2.0),
    Task(3, "pharmacy", "medication", "tiago_2", 0, 0.0, TaskStatus.COMPLETED, None, 0.0, 1.5, 20.25, 20.25),
    Task(4, "ward_c", "linen", "tiago_1", 7, None, TaskStatus.FAILED, "stuck: no progress for 60 s",
         3.0, 4.0, None, 64.0),
    Task(6, "pharmacy", "medication", "tiago_1", 9, None, TaskStatus.RETURNED, "3 wrong PINs",
         1.0, 2.0, 30.0, 95.0, deadline_s=60.0, secure=True, origin="lab",
         schedule_id=3),
    Task(5, "storage_a", "pickup", "tiago_2", 2, 10, TaskStatus.CANCELLED, "cancelled by operator",
         1.0, None, None, 2.0),
])
def test_json_round_trips_exactly(task):
    text = task.to_json()
    assert Task.from_json(text) == task
    data = json.loads(text)
    assert list(data) == PAPER_FIELDS + OUR_FIELDS  # the paper's names, then ours
    assert data["status"] == task.status.value


@pytest.mark.parametrize(("status", "done", "current"), [
    (TaskStatus.PENDING, False, False), (TaskStatus.ONGOING, False, True), (TaskStatus.COMPLETED, True, False),
    (TaskStatus.CANCELLED, False, False), (TaskStatus.FAILED, False, False),
])
def test_is_done_and_is_current_follow_the_status(status, done, current):
    task = Task(1, "ward_a", "delivery", "tiago_1", 5, status=status)
    assert (task.is_done, task.is_current) == (done, current)
    data = task.to_json_dict()
    assert (data["isDone"], data["isCurrent"]) == (done, current)
    assert status.is_final == (status in (TaskStatus.COMPLETED, TaskStatus.CANCELLED, TaskStatus.FAILED))


def test_json_that_contradicts_itself_or_has_unknown_fields_is_refused():
    data = Task(1, "ward_a", "delivery", "tiago_1", 5).to_json_dict()
    with pytest.raises(ValueError, match="isDone"):
        Task.from_json_dict({**data, "isDone": True})
    with pytest.raises(ValueError, match="colour"):
        Task.from_json_dict({**data, "colour": "red"})


def test_copy_is_independent():
    task = Task(1, "ward_a", "delivery", "tiago_1", 5)
    copy = task.copy()
    copy.priority = 9
    assert task.priority == 5


def test_the_pin_hash_never_leaves_in_json() -> None:
    task = Task(1, "pharmacy", "medication", "tiago_1", 5, secure=True, pin_hash="salt$hash")
    assert "salt$hash" not in task.to_json()
    assert "pin" not in " ".join(task.to_json_dict()).lower()


def test_returned_is_final() -> None:
    assert TaskStatus.RETURNED.is_final
