"""The recipients stage: the scenario's `recipients` (people who come to a station at sim time
`at` and enter a PIN into the robot awaiting a recipient there, `sim.world.scenario`).

Rule: a recipient is at their station from `at` on. In every step each recipient present enters
their PIN, once, into a robot awaiting a recipient at that station (the first such robot in the
scenario's robot order, if several), and then leaves, whether the PIN was right or not. A recipient
for whom no robot is waiting stays until `custody_timeout_s` after `at`, then leaves without
entering anything. Recipients at one station go in the order they came (then file order).
Pure bookkeeping on the task manager: no pybullet.
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Sequence

from fsm.config.errors import TaskRejected
from fsm.task_manager import TaskManager
from sim.world.scenario import Recipient

log = logging.getLogger(__name__)


class RecipientStage:
    """The recipients still to come or waiting; `step(now)` lets those present enter their PIN."""

    def __init__(self, recipients: Sequence[Recipient], robots: Sequence[str], timeout_s: float) -> None:
        self._waiting = sorted(recipients, key=lambda r: r.at_s)  # stable: file order within one time
        self._robots = tuple(robots)
        self._timeout_s = timeout_s

    @property
    def empty(self) -> bool:
        return not self._waiting

    def step(self, now_s: float, manager: TaskManager, goal_of: Callable[[str], str | None]) -> None:
        """Recipients present at `now_s` enter their PIN into a robot awaiting them (`goal_of`:
        the station a robot's task is at); those who waited `timeout_s` in vain leave."""
        if not self._waiting or self._waiting[0].at_s > now_s + 1e-9:
            return
        served: set[str] = set()  # a robot takes one PIN a step: the next recipient sees its answer
        stay = []
        for person in self._waiting:
            if person.at_s > now_s + 1e-9:
                stay.append(person)
                continue
            robot = next((name for name in self._robots if name not in served
                          and goal_of(name) == person.station and manager.awaiting_recipient(name)), None)
            if robot is not None:
                served.add(robot)
                self._enter(manager, robot, person)
            elif now_s < person.at_s + self._timeout_s:
                stay.append(person)
            else:
                log.info("recipient %s left %s at %.1f s: no robot awaited them", person.who, person.station, now_s)
        self._waiting = stay

    @staticmethod
    def _enter(manager: TaskManager, robot: str, person: Recipient) -> None:
        try:
            result = manager.enter_pin(robot, person.pin, person.who)
        except TaskRejected as exc:  # cannot happen for an awaiting robot; a bug must not stop the run
            log.warning("recipient %s at %s: %s", person.who, person.station, exc)
            return
        log.info("recipient %s at %s, %s: %s", person.who, person.station, robot, result.message)
