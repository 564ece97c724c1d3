"""`TaskPlanner`: how each change to a task is planned into a `TaskChange` (the new version, its
event, and the step that applies it to the robots' queues and ongoing tasks). The task manager
validates first and runs the steps only once the store has committed the change.

Preemption: whenever a robot's most urgent pending task has a strictly higher priority than its
ongoing one, the ongoing task goes back to pending at the front of its priority, and a
"preempted" event follows the event that caused it.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

from fsm.task import Task, TaskStatus
from fsm.task_change import TaskChange, copy_fields
from fsm.task_queue import RobotQueue

__all__ = ["TaskPlanner"]


class TaskPlanner:
    """Plans changes against `tasks` (every task by id), `queues` (each robot's pending tasks) and
    `ongoing` (each robot's ongoing task); the steps it plans change those mappings in place."""

    def __init__(self, tasks: dict[int, Task], queues: dict[str, RobotQueue],
                 ongoing: dict[str, Task | None]) -> None:
        self._tasks = tasks
        self._queues = queues
        self._ongoing = ongoing

    def requeue_front(self, task: Task, version: Task, seq: int | None) -> Callable[[], None]:
        """The step that makes `task` `version` and puts it back at queue position `seq`."""
        def step() -> None:
            copy_fields(version, task)
            if self._ongoing.get(task.robot_name) is task:
                self._ongoing[task.robot_name] = None
            if seq is not None:
                self._queues[task.robot_name].insert(task, seq)
        return step

    def preemption(self, change: TaskChange, robot: str, top_pending: int | None,
                   ongoing_version: Task | None, cause: str, preempt: bool) -> None:
        """If the robot's best pending priority outranks its ongoing task, send that back."""
        ongoing = self._ongoing.get(robot)
        if not preempt or ongoing is None or top_pending is None:
            return
        current = ongoing_version if ongoing_version is not None else ongoing
        if top_pending <= current.priority:
            return
        if current.secure and current.origin is not None:
            return  # a loaded secure task is never preempted: its item is in the robot's drawer
        version = dataclasses.replace(current, status=TaskStatus.PENDING, started_at=None,
                                      arrived_at=None)
        seq = self._queues[robot].next_front_seq()
        change.updates[ongoing.id] = (version, seq)
        change.event("preempted", robot, version, cause)
        change.apply.append(self.requeue_front(ongoing, version, seq))

    def assign(self, change: TaskChange, task: Task, detail: str | None, preempt: bool) -> None:
        """The new `task` goes to the back of its priority in its robot's queue."""
        robot = task.robot_name
        queue = self._queues[robot]
        seq = queue.next_back_seq()
        change.inserts[task.id] = (task, seq)
        change.event("assigned", robot, task, detail)

        def step() -> None:
            self._tasks[task.id] = task
            queue.insert(task, seq)
        change.apply.append(step)
        head = queue.peek()
        top = max(task.priority, head.priority) if head is not None else task.priority
        self.preemption(change, robot, top, None, f"preempted by task {task.id}", preempt)

    def reassign(self, change: TaskChange, task: Task, robot: str, detail: str | None,
                 preempt: bool) -> None:
        """The pending `task` moves to the back of its priority in `robot`'s queue."""
        old_queue = self._queues.get(task.robot_name)
        queue = self._queues[robot]
        version = dataclasses.replace(task, robot_name=robot)
        seq = queue.next_back_seq()
        change.updates[task.id] = (version, seq)
        change.event("reassigned", robot, version, detail or f"from {task.robot_name}")

        def step() -> None:
            if old_queue is not None and task.id in old_queue:
                old_queue.remove(task.id)
            copy_fields(version, task)
            queue.insert(task, seq)
        change.apply.append(step)
        head = queue.peek()
        top = max(task.priority, head.priority) if head is not None else task.priority
        self.preemption(change, robot, top, None, f"preempted by task {task.id}", preempt)

    def cancel(self, change: TaskChange, task: Task, reason: str) -> None:
        """The pending or ongoing `task` becomes cancelled, out of its queue."""
        version = dataclasses.replace(task, status=TaskStatus.CANCELLED, reason=reason,
                                      finished_at=change.time_s)
        change.updates[task.id] = (version, None)
        change.event("cancelled", task.robot_name, version, reason)

        def step() -> None:
            queue = self._queues.get(task.robot_name)
            if queue is not None and task.id in queue:
                queue.remove(task.id)
            if self._ongoing.get(task.robot_name) is task:
                self._ongoing[task.robot_name] = None
            copy_fields(version, task)
        change.apply.append(step)

    def reprioritise(self, change: TaskChange, task: Task, priority: int, preempt: bool) -> None:
        """`task` gets `priority` (a pending one moves to the back of it); it may preempt."""
        robot = task.robot_name
        queue = self._queues.get(robot)
        version = dataclasses.replace(task, priority=priority)
        detail = f"{task.priority} -> {priority}"
        if queue is not None and task.id in queue:
            seq = queue.next_back_seq()
            change.updates[task.id] = (version, seq)
            change.event("reprioritised", robot, version, detail)
            change.apply.append(lambda: queue.reprioritise(task.id, priority, seq=seq))
            others = [t.priority for t in queue.ordered() if t.id != task.id]
            self.preemption(change, robot, max([*others, priority]), None,
                            f"preempted by task {task.id}", preempt)
        else:  # ongoing, or pending for a robot no longer configured
            change.updates[task.id] = (version, None)
            change.event("reprioritised", robot, version, detail)
            change.apply.append(lambda: setattr(task, "priority", priority))
            top = queue.peek() if queue is not None and self._ongoing.get(robot) is task else None
            if top is not None:
                self.preemption(change, robot, top.priority, version,
                                f"preempted by task {top.id}", preempt)

    def started(self, change: TaskChange, task: Task, queue: RobotQueue, origin: str | None = None) -> None:
        """The pending `task` leaves `queue` and becomes its robot's ongoing task (a secure one
        loaded at `origin`, if given)."""
        robot = task.robot_name
        version = dataclasses.replace(task, status=TaskStatus.ONGOING, started_at=change.time_s,
                                      arrived_at=None, origin=origin or task.origin)
        change.updates[task.id] = (version, None)
        change.event("started", robot, version)

        def step() -> None:
            queue.remove(task.id)
            copy_fields(version, task)
            self._ongoing[robot] = task
        change.apply.append(step)

    def arrived(self, change: TaskChange, task: Task) -> None:
        """The robot reached the station of its ongoing `task`."""
        version = dataclasses.replace(task, arrived_at=change.time_s)
        self.notified(change, task, version, "arrived")

    def executed(self, change: TaskChange, task: Task) -> None:
        """The robot completed its ongoing `task`."""
        version = dataclasses.replace(task, status=TaskStatus.COMPLETED, finished_at=change.time_s)
        self.notified(change, task, version, "completed")

    def failed(self, change: TaskChange, task: Task, reason: str) -> None:
        """The robot gave up its ongoing `task`."""
        version = dataclasses.replace(task, status=TaskStatus.FAILED, reason=reason,
                                      finished_at=change.time_s)
        self.notified(change, task, version, "failed", reason)

    def notified(self, change: TaskChange, task: Task, version: Task, kind: str,
                 detail: str | None = None) -> None:
        """The robot reported `kind` on its ongoing `task`, which becomes `version`."""
        change.updates[task.id] = (version, None)
        change.event(kind, task.robot_name, version, detail)

        def step() -> None:
            copy_fields(version, task)
            if version.status.is_final and self._ongoing.get(task.robot_name) is task:
                self._ongoing[task.robot_name] = None
        change.apply.append(step)
