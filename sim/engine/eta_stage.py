"""The ETA stage (issue 13): when every pending and ongoing task will be done, and late warnings.

At most once per sim second (`ETA_EVERY_S`) it asks `fsm.eta` for each robot's ETAs: the ongoing
task's remaining travel (the planner's cost-to-go from where the robot is, at its top speed) plus
its remaining wait, then each queued task in execution order (trip from the previous station plus
its wait). Station-to-station trips come from the engine's planner estimate (the one "any robot"
uses) and are cached per (robot, from, to): a robot's model and planner never change in a run.
A task whose ETA passes its deadline while the deadline is still ahead gets one `LateWarningEvent`.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable, Mapping, Sequence

import numpy as np

from fsm.eta import TravelTime, robot_etas_s
from fsm.task import Task
from fsm.task_manager import TaskManager
from sim.contract.events import EngineEvent, LateWarningEvent
from sim.motion.sim_robot import SimRobot

log = logging.getLogger(__name__)

ETA_EVERY_S = 1.0
"""ETAs are recomputed at most this often [sim s] (ours: what an operator can read, and cheap)."""


class EtaStage:
    """Owns the current ETAs (`etas_s`: task id -> absolute sim time [s]) and the warnings given."""

    def __init__(self, robots: Sequence[SimRobot], manager: TaskManager, stations_xy: Mapping[str, tuple[float, float]],
                 travel_s: TravelTime, emit: Callable[[EngineEvent], None]) -> None:
        self._robots = robots
        self._manager = manager
        self._stations_xy = stations_xy
        self._travel_s = travel_s
        self._emit = emit
        self._trips: dict[tuple[str, str, str], float] = {}
        self._next_s = -math.inf
        self._warned: set[int] = set()
        self.etas_s: dict[int, float] = {}

    def update(self, now_s: float, poses: np.ndarray) -> None:
        """Recompute the ETAs if a sim second has passed since the last time, and warn."""
        if now_s < self._next_s:
            return
        self._next_s = now_s + ETA_EVERY_S
        etas: dict[int, float] = {}
        for r in self._robots:
            ongoing = self._manager.ongoing(r.name)
            queue = self._manager.queue(r.name)
            if ongoing is None and not queue:
                continue
            x, y = float(poses[r.index][0]), float(poses[r.index][1])
            remaining = self._ongoing_remaining_s(r, ongoing, (x, y)) if ongoing is not None else 0.0
            trip = self._trip_from((x, y))
            robot_etas = robot_etas_s(r.name, now_s, ongoing, remaining, queue, trip)
            etas.update(robot_etas)
            for task in ([ongoing] if ongoing is not None else []) + queue:
                self._maybe_warn(task, robot_etas[task.id], now_s)
        self.etas_s = etas

    def _maybe_warn(self, task: Task, eta_s: float, now_s: float) -> None:
        deadline = task.deadline_s
        if (deadline is None or task.id in self._warned or not math.isfinite(eta_s)
                or eta_s <= deadline or now_s >= deadline):
            return
        self._warned.add(task.id)
        log.warning("task %d of %s will be late: ETA %.1f s, due %.1f s", task.id, task.robot_name, eta_s, deadline)
        self._emit(LateWarningEvent(now_s, task.robot_name, task.id, eta_s, deadline))

    def _ongoing_remaining_s(self, r: SimRobot, task: Task, xy: tuple[float, float]) -> float:
        """Seconds until `r` is done with its ongoing `task`: the wait left at the station, or the
        drive there (cost-to-go at top speed) plus the whole wait."""
        waiting = r.machine.execution_remaining_s
        if waiting is not None:
            return waiting
        goal = r.machine.current_goal_id or task.goal_id  # a secure item going back: its origin
        return self._drive_s(r, xy, goal) + (task.wait_time or 0.0)

    def _drive_s(self, r: SimRobot, xy: tuple[float, float], goal: str) -> float:
        cost = r.nav.planner.cost_to_go(xy, self._stations_xy[goal])
        return math.inf if cost is None else cost / r.nav.model.max_speed_mps

    def _trip_from(self, xy: tuple[float, float]) -> TravelTime:
        """Trips for `fsm.eta`: from a station, the cached planner estimate; from where the robot
        is (origin None), its cost-to-go."""
        def trip(robot: str, origin: str | None, goal: str) -> float:
            if origin is None:
                return self._drive_s(next(r for r in self._robots if r.name == robot), xy, goal)
            key = (robot, origin, goal)
            cached = self._trips.get(key)
            if cached is None:
                cached = self._trips[key] = self._travel_s(robot, origin, goal)
            return cached
        return trip
