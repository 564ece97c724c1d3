"""The scheduling stage: a scenario's tasks, released to the task manager at their sim time `at`,
and the fleet's recurring schedules (`fsm.schedules`), whose due runs it makes each step."""

from __future__ import annotations

import logging

import numpy as np

from fsm.config.errors import ConfigError, TaskRejected
from fsm.dispatch import TravelTime
from fsm.roles import Role
from fsm.task_manager import TaskManager
from sim.world.scenario import Scenario, ScheduledTask

log = logging.getLogger(__name__)

# Seeded variation (ours, for repeated experiments): any seed but 0 delays each scheduled task's
# release by up to this much.
RELEASE_JITTER_S = 0.5
SCENARIO_ACTOR = "scenario"
"""Who the audit names for a scenario's own `tasks` and `schedules` (with the supervisor role)."""


class TaskSchedule:
    """The scenario's tasks in release order; empty when the task store already held tasks (a
    reopened console database), so that they are never assigned twice."""

    def __init__(self, scenario: Scenario, rng: np.random.Generator, *, enabled: bool) -> None:
        self._due: list[tuple[float, int, ScheduledTask]] = []
        self._scenario = scenario
        self._enabled = enabled
        if not enabled:
            return
        jitter = scenario.options.seed != 0
        for i, task in enumerate(scenario.tasks):
            at = task.at_s + (float(rng.uniform(0.0, RELEASE_JITTER_S)) if jitter else 0.0)
            self._due.append((at, i, task))
        self._due.sort(key=lambda item: (item[0], item[1]))

    @property
    def empty(self) -> bool:
        return not self._due

    def add_schedules(self, manager: TaskManager) -> None:
        """Give the fleet the scenario's schedules, unless the task store already held tasks or
        schedules (a reopened database keeps its own, so none is added twice). A schedule the
        fleet refuses is a `ConfigError` naming it in the scenario."""
        if not self._enabled or manager.schedules():
            return
        for i, s in enumerate(self._scenario.schedules):
            try:  # the scenario's, like its tasks (a priority-9 schedule is allowed)
                with manager.acting_as(SCENARIO_ACTOR, Role.SUPERVISOR):
                    manager.add_schedule(s.robot, s.goal, s.priority, s.task_type, s.wait_time_s,
                                         every_s=s.every_s, from_s=s.from_s, until_s=s.until_s)
            except TaskRejected as exc:
                raise ConfigError(exc.problem, file=self._scenario.source, line=s.line,
                                  field=f"schedules[{i}].{exc.field}") from None

    def release_due(self, now_s: float, manager: TaskManager,
                    travel_s: TravelTime | None = None) -> list[tuple[ScheduledTask, str]]:
        """Assign every task whose release time has come (`robot: any` through `travel_s`, and so a
        task for a robot out of service); returns the ones refused (no robot can take it, or the
        robot does not fit to its station) and why.
        A refused task is not an invalid scenario: the run goes on. Then every schedule run due at
        `now_s` is made (a run that cannot be assigned is skipped and audited by the manager). A task's `deadline`
        counts from its release."""
        refused = []
        while self._due and self._due[0][0] <= now_s + 1e-9:
            _, _, t = self._due.pop(0)
            deadline = None if t.deadline_s is None else manager.now_s + t.deadline_s
            robot, note = t.robot, None
            if robot is not None and robot in manager.out_of_service_robots and travel_s is not None:
                # the timetable's robot is out of service: the task goes to the robot that would
                # finish it soonest, as that robot's queued tasks did (refused, a ward's order was
                # lost: operator soak 2 #1)
                robot, note = None, f"{t.robot} out of service"
            try:  # the scenario's timetable, not the console's user, makes these (a priority 9 is allowed)
                with manager.acting_as(SCENARIO_ACTOR, Role.SUPERVISOR):
                    manager.assign(robot, t.goal, t.priority, t.task_type, t.wait_time_s, travel_s=travel_s,
                                   deadline_s=deadline, secure=t.secure, pin=t.pin, note=note)
            except TaskRejected as exc:
                log.warning("scheduled task to %s (line %s) rejected: %s", t.goal, t.line, exc.problem)
                refused.append((t, exc.problem))
        if manager.schedules_active:
            manager.run_due_schedules(travel_s, now_s=now_s)
        return refused
