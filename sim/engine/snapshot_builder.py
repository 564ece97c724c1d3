"""The snapshot stage: one immutable `Snapshot` of the world as it is (reads, never changes, state)."""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence

import numpy as np

from fsm.schedules import Schedule
from fsm.task_manager import TaskManager
from sim.contract.snapshot import RobotSnapshot, Snapshot
from sim.engine.run_metrics import RunMetrics
from sim.engine.sensing import ObstacleSensing
from sim.motion.navigation import NavMode
from sim.motion.sim_robot import SimRobot
from sim.physics.lidar import angles as lidar_angles


def robot_snapshots(robots: Sequence[SimRobot], poses: np.ndarray, manager: TaskManager,
                    sensing: ObstacleSensing, metrics: RunMetrics,
                    reason: Callable[[str], str | None],
                    etas_s: Mapping[int, float] | None = None,
                    waits_on: Callable[[str], str | None] | None = None) -> tuple[RobotSnapshot, ...]:
    """Every robot as the snapshot shows it; `reason` and `waits_on` (the traffic layer's: why it
    waits, and for which robot) by name."""
    etas = etas_s or {}
    lidar_names = sensing.shown
    out = []
    for r in robots:
        machine, nav = r.machine, r.nav
        model = nav.model
        x, y, yaw = (float(v) for v in poses[r.index])
        task = machine.current_task
        path: tuple[tuple[float, float], ...] = ()
        if nav.path is not None and nav.mode is not NavMode.HOLD:
            path = ((x, y), *tuple(map(tuple, nav.remaining_path(x, y).tolist())))
        ranges = angles = None
        queue_ids = tuple(t.id for t in manager.queue(r.name))
        scan = sensing.state[r.name]
        if r.name in lidar_names and scan.ranges is not None:
            ranges = tuple(scan.ranges.tolist())
            angles = tuple(lidar_angles(model.lidar).tolist())
        out.append(RobotSnapshot(
            name=r.name, model=model.name, x_m=x, y_m=y, yaw_rad=yaw, speed_mps=nav.velocity.speed_mps,
            footprint=model.footprint.as_tuple(), state=machine.state, state_since_s=machine.state_since_s,
            task_id=task.id if task else None, task_priority=task.priority if task else None,
            goal_id=task.goal_id if task else None, path_xy=path,
            giving_way_to=machine.giving_way_to, giving_way_priority=machine.giving_way_priority,
            path_length_m=metrics.path_length_m[r.name], queue_ids=queue_ids,
            lidar_ranges_m=ranges, lidar_angles_rad=angles, waiting_reason=machine.custody_status or reason(r.name),
            awaiting_recipient=machine.awaiting_recipient,
            waiting_for=None if waits_on is None or machine.custody_status else waits_on(r.name),
            task_eta_s=etas.get(task.id) if task else None,
            queue_etas_s=tuple(etas.get(i, math.nan) for i in queue_ids)))
    return tuple(out)


def build_snapshot(*, sim_time_s: float, step_index: int, robots: tuple[RobotSnapshot, ...], emergency_stop: bool,
                   metrics: RunMetrics, finished: bool, out_of_service: frozenset[str] = frozenset(),
                   schedules: tuple[Schedule, ...] = ()) -> Snapshot:
    return Snapshot(sim_time_s=sim_time_s, step_index=step_index, robots=robots, emergency_stop=emergency_stop,
                    robot_robot_collisions=metrics.robot_robot_collisions,
                    robot_wall_collisions=metrics.robot_wall_collisions, finished=finished,
                    extra={"out_of_service": tuple(sorted(out_of_service)), "schedules": schedules})
