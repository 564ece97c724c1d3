"""One robot's pending tasks in execution order (paper Sect. 3: "the queue tasks are reordered
according to their priorities. The robot always executes the highest priority task").

Order: priority high to low (9 is the most urgent), then by a sequence number, so tasks of one
priority run first in, first out. `push` gives a task a sequence number after every other;
`push_front` one before every other, which puts it ahead of the other tasks of its own priority
(a preempted task, or an ongoing task restored after a restart). Sequence numbers are explicit so
the store can persist them and a restart can rebuild the exact order with `insert(task, seq)`.

The queue holds the task objects it is given (it does not copy them); `reprioritise` sets the
task's `priority`.
"""

from __future__ import annotations

import bisect
from collections.abc import Iterator

from fsm.task import Task

__all__ = ["RobotQueue"]


class RobotQueue:
    """Pending tasks of one robot, ordered by (priority descending, sequence ascending)."""

    def __init__(self, robot: str) -> None:
        self.robot = robot
        self._keys: list[tuple[int, int]] = []  # (-priority, seq), sorted
        self._tasks: list[Task] = []  # parallel to _keys
        self._seq: dict[int, int] = {}  # task id -> seq
        self._back = 0  # largest seq handed out or inserted
        self._front = 1  # smallest seq handed out or inserted

    # -- sequence numbers ------------------------------------------------------------------------
    def next_back_seq(self) -> int:
        """The sequence number `push` would use now (behind every task)."""
        return self._back + 1

    def next_front_seq(self) -> int:
        """The sequence number `push_front` would use now (ahead of every task)."""
        return self._front - 1

    def sequence_of(self, task_id: int) -> int:
        """The sequence number of a queued task (KeyError if not queued)."""
        return self._seq[task_id]

    # -- changes ---------------------------------------------------------------------------------
    def push(self, task: Task, seq: int | None = None) -> int:
        """Queue `task` behind the tasks of its priority; returns its sequence number."""
        return self.insert(task, self.next_back_seq() if seq is None else seq)

    def push_front(self, task: Task, seq: int | None = None) -> int:
        """Queue `task` ahead of the other tasks of its priority; returns its sequence number."""
        return self.insert(task, self.next_front_seq() if seq is None else seq)

    def insert(self, task: Task, seq: int) -> int:
        """Queue `task` with an explicit sequence number (restore after a restart)."""
        if task.id in self._seq:
            raise ValueError(f"task {task.id} is already queued for {self.robot}")
        if task.robot_name != self.robot:
            raise ValueError(f"task {task.id} belongs to {task.robot_name}, not {self.robot}")
        if seq in self._seq.values():
            raise ValueError(f"sequence number {seq} is already used in {self.robot}'s queue")
        key = (-task.priority, seq)
        index = bisect.bisect(self._keys, key)
        self._keys.insert(index, key)
        self._tasks.insert(index, task)
        self._seq[task.id] = seq
        self._back = max(self._back, seq)
        self._front = min(self._front, seq)
        return seq

    def remove(self, task_id: int) -> Task:
        """Take a task out of the queue wherever it is (KeyError if not queued)."""
        seq = self._seq.pop(task_id)
        for index, task in enumerate(self._tasks):
            if task.id == task_id:
                del self._keys[index]
                del self._tasks[index]
                return task
        raise AssertionError(f"task {task_id} had a sequence number but was not queued ({seq})")

    def reprioritise(self, task_id: int, new_priority: int, seq: int | None = None) -> int:
        """Give a queued task a new priority; it moves to the back of that priority.

        Returns its new sequence number. Sets `task.priority`.
        """
        if task_id not in self._seq:
            raise KeyError(task_id)
        new_seq = self.next_back_seq() if seq is None else seq
        task = self.remove(task_id)
        task.priority = new_priority
        return self.insert(task, new_seq)

    def pop(self) -> Task | None:
        """Remove and return the task to run next, or None if the queue is empty."""
        if not self._tasks:
            return None
        return self.remove(self._tasks[0].id)

    # -- queries ---------------------------------------------------------------------------------
    def peek(self) -> Task | None:
        """The task to run next (still queued), or None."""
        return self._tasks[0] if self._tasks else None

    def ordered(self) -> list[Task]:
        """All queued tasks in execution order (the queue's own objects)."""
        return list(self._tasks)

    def __len__(self) -> int:
        return len(self._tasks)

    def __contains__(self, task_id: object) -> bool:
        return task_id in self._seq

    def __iter__(self) -> Iterator[Task]:
        return iter(list(self._tasks))

    def __repr__(self) -> str:
        items = ", ".join(f"{t.id}(p{t.priority})" for t in self._tasks)
        return f"RobotQueue({self.robot!r}: [{items}])"
