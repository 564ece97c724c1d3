"""Restart: what a `TaskStore` holds becomes the task manager's tasks, queues and holds again.

Final tasks stay final; ongoing ones become pending at the front of their priority ("restored");
queues come back in their exact order; an unfinished task whose station is not in the
configuration (the map changed) is kept and failed with that reason ("failed"). The operator's
holds (paused robots, emergency stop, robots out of service) are stored state under the keys
below; a damaged value is a `ConfigError` naming the store and the key.
"""

from __future__ import annotations

import dataclasses
import logging
from collections.abc import Callable, Collection, Iterable, Mapping

from fsm.command_checks import known
from fsm.config.errors import ConfigError
from fsm.task import Task, TaskStatus
from fsm.task_change import TaskChange, copy_fields
from fsm.task_queue import RobotQueue
from fsm.task_store import TaskStore

__all__ = ["STATE_PAUSED", "STATE_ESTOP", "STATE_OUT", "plan_restore", "load_holds"]

logger = logging.getLogger(__name__)

STATE_PAUSED = "paused_robots"
STATE_ESTOP = "emergency_stopped"
STATE_OUT = "out_of_service_robots"

RequeueFront = Callable[[Task, Task, "int | None"], Callable[[], None]]


def plan_restore(stored: Iterable[tuple[Task, int | None]], stations: Collection[str],
                 queues: Mapping[str, RobotQueue], tasks: dict[int, Task], change: TaskChange,
                 requeue_front: RequeueFront, next_id: int) -> int:
    """Put the `stored` tasks into `tasks` and their pending ones into `queues`, and plan into
    `change` the "failed" (station gone) and "restored" (was ongoing) versions, each put back by
    `requeue_front(task, version, seq)`. Returns the next free task id (at least `next_id`)."""
    orphans: dict[str, int] = {}
    was_ongoing: list[Task] = []
    pending: list[tuple[int, Task]] = []
    for task, seq in stored:
        tasks[task.id] = task
        next_id = max(next_id, task.id + 1)
        if not task.status.is_final and task.goal_id not in stations:
            _plan_fail_unknown_station(change, task)
            continue
        if task.robot_name not in queues:
            orphans[task.robot_name] = orphans.get(task.robot_name, 0) + 1
        if task.status is TaskStatus.ONGOING:
            was_ongoing.append(task)
        elif task.status is TaskStatus.PENDING and task.robot_name in queues:
            pending.append((task.id if seq is None else seq, task))
    lost_stations = sorted({tasks[task_id].goal_id for task_id in change.updates})
    if lost_stations:
        logger.warning("%d unfinished task(s) for station(s) not on this map (%s) are kept as "
                       "failed", len(change.updates), known(lost_stations))
    for robot, count in sorted(orphans.items()):
        logger.warning("task store holds %d task(s) for robot %r, which is not in the fleet "
                       "configuration; they are kept but not queued", count, robot)
    for seq, task in sorted(pending, key=lambda item: item[0]):
        queue = queues[task.robot_name]
        queue.insert(task, seq if seq not in _seqs(queue) else queue.next_back_seq())
    failed = len(change.events)
    fronts = {name: queue.next_front_seq() for name, queue in queues.items()}
    for task in sorted(was_ongoing, key=lambda t: t.id, reverse=True):
        version = dataclasses.replace(task, status=TaskStatus.PENDING, started_at=None,
                                      arrived_at=None)
        seq = fronts.get(task.robot_name)
        if seq is not None:  # normally one ongoing task per robot; more get earlier seqs
            fronts[task.robot_name] = seq - 1
        change.updates[task.id] = (version, seq)
        change.event("restored", task.robot_name, version,
                     "was ongoing when the manager stopped", operator=None)
        change.apply.append(requeue_front(task, version, seq))
    change.events[failed:] = reversed(change.events[failed:])  # report in id order
    change.operators[failed:] = reversed(change.operators[failed:])
    return next_id


def load_holds(store: TaskStore, robots: Collection[str]) -> tuple[set[str], bool, set[str]]:
    """The stored paused robots, emergency stop and robots out of service (robots no longer
    configured dropped)."""
    paused = store.state(STATE_PAUSED, [])
    if not isinstance(paused, list) or not all(isinstance(n, str) for n in paused):
        raise _damaged(store, STATE_PAUSED, "must be a list of robot names")
    estop = store.state(STATE_ESTOP, False)
    if not isinstance(estop, bool):
        raise _damaged(store, STATE_ESTOP, "must be true or false")
    out = store.state(STATE_OUT, [])
    if not isinstance(out, list) or not all(isinstance(n, str) for n in out):
        raise _damaged(store, STATE_OUT, "must be a list of robot names")
    return set(paused) & set(robots), estop, set(out) & set(robots)


def _damaged(store: TaskStore, key: str, problem: str) -> ConfigError:
    return ConfigError(f"damaged task store: {problem}", file=store.path,
                       field=f"meta.state.{key}")


def _plan_fail_unknown_station(change: TaskChange, task: Task) -> None:
    """A stored task for a station the configuration (the map) lacks: keep it, as failed."""
    reason = f"station {task.goal_id!r} is not on this map"
    version = dataclasses.replace(task, status=TaskStatus.FAILED, reason=reason,
                                  finished_at=change.time_s)
    change.updates[task.id] = (version, None)
    change.event("failed", task.robot_name, version, reason, operator=None)
    change.apply.append(lambda: copy_fields(version, task))


def _seqs(queue: RobotQueue) -> set[int]:
    return {queue.sequence_of(t.id) for t in queue.ordered()}
