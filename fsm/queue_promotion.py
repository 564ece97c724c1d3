"""Nobody starves (issue 13): the order a robot runs its queued tasks in, with waiting tasks promoted.

The paper's order (`RobotQueue`: priority high to low, first in first out within a priority) lets a
stream of urgent tasks keep a low one waiting for ever. Here a task below `PRIORITY_MAX` that has
waited `max_wait_s` since it was assigned (`assigned_at`) is *promoted*: it runs ahead of every
task below `PRIORITY_MAX`; among promoted tasks the one assigned first runs first. Priority 9
(STAT) always comes first. Promotion never preempts the task under way (it changes no priority).

Promotion is derived from `assigned_at` and the clock, so the persisted queue order (`RobotQueue`'s
sequence numbers) stays the paper's order and a restart yields the same execution order at the same
time. A task whose promotion was announced (its "promoted" audit row) stays promoted after a
restart even when the clock starts again (a simulator's clock restarts at 0 on every run).
`max_wait_s` 0 turns promotion off: the paper's strict order.
"""

from __future__ import annotations

import math
from collections.abc import Collection, Iterable, Sequence

from fsm.constants import PRIORITY_MAX
from fsm.task import Task

__all__ = ["is_promoted", "execution_order", "promotion_due_s", "next_promotion_s", "promotion_note"]


def promotion_due_s(task: Task, max_wait_s: float) -> float:
    """Fleet time [s] at which `task` is promoted (inf: never, e.g. priority 9 or promotion off)."""
    if max_wait_s <= 0.0 or task.priority >= PRIORITY_MAX or task.assigned_at is None:
        return math.inf
    return float(task.assigned_at) + max_wait_s


def is_promoted(task: Task, now_s: float, max_wait_s: float) -> bool:
    """Whether queued `task` has waited `max_wait_s` [s] to start by fleet time `now_s` [s]."""
    return now_s >= promotion_due_s(task, max_wait_s) - 1e-9


def execution_order(strict: Sequence[Task], now_s: float, max_wait_s: float,
                    announced: Collection[int] = frozenset()) -> list[Task]:
    """`strict` (a queue in the paper's order) reordered: priority 9 first (in order), then the
    promoted tasks (waited `max_wait_s` by `now_s`, or already `announced` as promoted), assigned
    first first, then the rest in order."""
    if max_wait_s <= 0.0:
        return list(strict)
    promoted = [(t.assigned_at or 0.0, i, t) for i, t in enumerate(strict)
                if t.priority < PRIORITY_MAX and (t.id in announced or is_promoted(t, now_s, max_wait_s))]
    if not promoted:
        return list(strict)
    ids = {t.id for _, _, t in promoted}
    stat = [t for t in strict if t.priority >= PRIORITY_MAX]
    rest = [t for t in strict if t.priority < PRIORITY_MAX and t.id not in ids]
    return stat + [t for _, _, t in sorted(promoted, key=lambda item: (item[0], item[1]))] + rest


def next_promotion_s(tasks: Iterable[Task], max_wait_s: float) -> float:
    """The earliest fleet time [s] at which one of `tasks` is promoted (inf: none will be)."""
    return min((promotion_due_s(t, max_wait_s) for t in tasks), default=math.inf)


def promotion_note(max_wait_s: float) -> str:
    """The `detail` of a "promoted" event and the console's Reason, e.g. "waited 900 s"."""
    return f"waited {max_wait_s:g} s"
