"""Immutable pictures of the world that `Engine.step` returns (safe to hand to another thread).

`Engine.snapshot()` is pure: it describes the world now, with empty `task_updates` and `events`.
What changed since the last look comes from `Engine.drain_changes()` as `Changes`; a consumer that
wants both in one object (the console's worker) attaches them with `Snapshot.with_changes`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any

from fsm.robot_states import RobotState
from fsm.task import Task
from sim.contract.events import EngineEvent


@dataclass(frozen=True)
class RobotSnapshot:
    name: str
    model: str
    x_m: float
    y_m: float
    yaw_rad: float  # body heading, map frame
    speed_mps: float
    footprint: tuple[str, float, float]  # ("circle", radius_m, radius_m) or ("rect", length_m, width_m)
    state: RobotState  # leaf state by its paper name, e.g. "YIELD"
    state_since_s: float
    task_id: int | None
    task_priority: int | None
    goal_id: str | None
    path_xy: tuple[tuple[float, float], ...]  # the remaining planned path, map frame [m]
    giving_way_to: str | None  # the robot this one yields/passes for
    giving_way_priority: int | None
    path_length_m: float  # total distance driven
    queue_ids: tuple[int, ...]  # pending task ids in execution order
    lidar_ranges_m: tuple[float, ...] | None = None  # only when asked for
    lidar_angles_rad: tuple[float, ...] | None = None  # robot frame, same length as ranges
    waiting_reason: str | None = None  # why it waits, e.g. "waiting for tiago_2 (p8), which waits for ..."
    waiting_for: str | None = None  # the robot it waits for now, the first link of that chain (the map's arrow)
    awaiting_recipient: bool = False  # at the station of a secure task, waiting for the PIN (fsm.custody)
    task_eta_s: float | None = None  # when its ongoing task will be done, absolute sim time [s] (inf: cannot)
    queue_etas_s: tuple[float, ...] = ()  # the same for each of `queue_ids` (nan: not estimated yet)

    def etas_s(self) -> dict[int, float]:
        """Task id -> ETA [s] of its ongoing and queued tasks (those estimated)."""
        out = {i: eta for i, eta in zip(self.queue_ids, self.queue_etas_s, strict=False) if not math.isnan(eta)}
        if self.task_id is not None and self.task_eta_s is not None:
            out[self.task_id] = self.task_eta_s
        return out


@dataclass(frozen=True)
class Snapshot:
    sim_time_s: float
    step_index: int
    robots: tuple[RobotSnapshot, ...]
    emergency_stop: bool
    robot_robot_collisions: int
    robot_wall_collisions: int
    finished: bool  # every task known to the engine reached a final status, none scheduled
    real_time_factor: float = 0.0  # sim seconds per wall second, as measured by whoever paces the engine
    task_updates: tuple[Task, ...] = ()  # copies of tasks whose record changed (see `with_changes`)
    events: tuple[EngineEvent, ...] = ()  # events since the previous drain (see `with_changes`)
    extra: dict[str, Any] = field(default_factory=dict)

    def with_changes(self, changes: Changes, real_time_factor: float | None = None) -> Snapshot:
        """This snapshot carrying `changes` (and a measured real-time factor)."""
        rtf = self.real_time_factor if real_time_factor is None else real_time_factor
        return replace(self, task_updates=changes.task_updates, events=changes.events, real_time_factor=rtf)

    def etas_s(self) -> dict[int, float]:
        """Task id -> ETA [s] of every robot's ongoing and queued tasks (those estimated)."""
        return {task_id: eta for r in self.robots for task_id, eta in r.etas_s().items()}

    def robot(self, name: str) -> RobotSnapshot:
        for r in self.robots:
            if r.name == name:
                return r
        raise KeyError(name)


@dataclass(frozen=True)
class Changes:
    """What changed since the previous drain: task copies (latest per task) and the events."""

    task_updates: tuple[Task, ...] = ()
    events: tuple[EngineEvent, ...] = ()
