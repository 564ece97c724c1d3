"""RobotQueue: priority high to low, FIFO within a priority, front-of-priority inserts."""

from __future__ import annotations

import pytest

from fsm.task import Task
from fsm.task_queue import RobotQueue


def task(task_id: int, priority: int, robot: str = "r1") -> Task:
    return Task(id=task_id, goal_id="a", task_type="delivery", robot_name=robot, priority=priority)


def ids(queue: RobotQueue) -> list[int]:
    return [t.id for t in queue.ordered()]


@pytest.mark.parametrize(("priorities", "expected"), [
    ([5], [1]),
    ([1, 9, 5], [2, 3, 1]),
    ([5, 5, 5], [1, 2, 3]),  # FIFO within a priority
    ([0, 9, 0, 9, 4], [2, 4, 5, 1, 3]),
    ([3, 7, 3, 7, 3], [2, 4, 1, 3, 5]),
])
def test_order_priority_then_fifo(priorities, expected) -> None:
    queue = RobotQueue("r1")
    for i, p in enumerate(priorities, start=1):
        queue.push(task(i, p))
    assert ids(queue) == expected
    assert queue.peek().id == expected[0]
    assert len(queue) == len(expected)


def test_pop_drains_in_order() -> None:
    queue = RobotQueue("r1")
    for i, p in enumerate([2, 8, 5], start=1):
        queue.push(task(i, p))
    assert [queue.pop().id for _ in range(3)] == [2, 3, 1]
    assert queue.pop() is None and queue.peek() is None and len(queue) == 0


def test_push_front_goes_ahead_of_its_priority_only() -> None:
    queue = RobotQueue("r1")
    for i, p in [(1, 9), (2, 5), (3, 5), (4, 1)]:
        queue.push(task(i, p))
    queue.push_front(task(5, 5))
    assert ids(queue) == [1, 5, 2, 3, 4]
    queue.push_front(task(6, 5))  # a later push_front goes in front of the earlier one
    assert ids(queue) == [1, 6, 5, 2, 3, 4]
    queue.push(task(7, 5))
    assert ids(queue) == [1, 6, 5, 2, 3, 7, 4]


def test_remove_and_contains() -> None:
    queue = RobotQueue("r1")
    for i, p in [(1, 5), (2, 6), (3, 5)]:
        queue.push(task(i, p))
    assert 3 in queue and 99 not in queue
    assert queue.remove(3).id == 3
    assert 3 not in queue and ids(queue) == [2, 1]
    with pytest.raises(KeyError):
        queue.remove(3)


def test_reprioritise_moves_to_back_of_new_priority() -> None:
    queue = RobotQueue("r1")
    for i, p in [(1, 5), (2, 7), (3, 7), (4, 5)]:
        queue.push(task(i, p))
    queue.reprioritise(4, 7)
    assert ids(queue) == [2, 3, 4, 1]
    assert queue.peek().priority == 7 and queue.ordered()[2].priority == 7
    queue.reprioritise(2, 7)  # same priority: still to the back of it
    assert ids(queue) == [3, 4, 2, 1]
    queue.reprioritise(1, 9)
    assert ids(queue) == [1, 3, 4, 2]
    with pytest.raises(KeyError):
        queue.reprioritise(99, 1)


def test_sequences_restore_exact_order() -> None:
    queue = RobotQueue("r1")
    for i, p in [(1, 5), (2, 5), (3, 8), (4, 5)]:
        queue.push(task(i, p))
    queue.push_front(task(5, 5))
    queue.reprioritise(1, 8)
    saved = [(t.id, t.priority, queue.sequence_of(t.id)) for t in queue.ordered()]

    restored = RobotQueue("r1")
    for task_id, priority, seq in reversed(saved):  # insertion order must not matter
        restored.insert(task(task_id, priority), seq)
    assert ids(restored) == ids(queue) == [3, 1, 5, 2, 4]
    restored.push(task(6, 5))
    restored.push_front(task(7, 8))
    assert ids(restored) == [7, 3, 1, 5, 2, 4, 6]


def test_next_seq_previews_without_changing() -> None:
    queue = RobotQueue("r1")
    back, front = queue.next_back_seq(), queue.next_front_seq()
    assert queue.next_back_seq() == back and front < back
    assert queue.push(task(1, 5)) == back
    assert queue.push_front(task(2, 5)) == front
    assert queue.push(task(3, 5), seq=100) == 100
    assert queue.next_back_seq() == 101


def test_insert_rejects_duplicates_and_foreign_tasks() -> None:
    queue = RobotQueue("r1")
    queue.insert(task(1, 5), 10)
    with pytest.raises(ValueError, match="already queued"):
        queue.push(task(1, 5))
    with pytest.raises(ValueError, match="already used"):
        queue.insert(task(2, 5), 10)
    with pytest.raises(ValueError, match="belongs to r2"):
        queue.push(task(3, 5, robot="r2"))
