"""Fakes that honour the engine contracts (docs/ARCHITECTURE.md "Engine API"), for console tests.

`FakeEngine` is a small, deterministic stand-in for `sim.engine.engine.Engine`: robots drive straight to
their stations, a priority queue per robot (high first, FIFO within a priority), pause/resume,
emergency stop, cancel/re-prioritise, `TaskRejected` for bad commands, `state` and `task` events,
and a `FakeStore` that survives "restarts". It also checks that `step`/`snapshot`/`all_tasks` are
called only from the thread that built it (the worker thread). `ForceGiveWay` scripts a YIELD/PASS.
"""

from __future__ import annotations

import math
import threading
from concurrent.futures import Future
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from fsm.config.errors import TaskRejected
from fsm.task import Task, TaskStatus
from sim.contract.commands import (
    AcknowledgeAlert,
    AssignTask,
    CancelTask,
    EmergencyStop,
    PauseRobot,
    ReassignTask,
    ReleaseEmergencyStop,
    Reprioritise,
    ResumeRobot,
    SetOutOfService,
)
from sim.contract.events import EngineEvent, FleetChangeEvent, StateEvent, TaskEvent
from sim.contract.snapshot import Changes, RobotSnapshot, Snapshot

STATE_GRAPH = {
    "states": [
        {"name": "WAIT_FOR_GOAL", "parent": None, "initial": True},
        {"name": "TASK", "parent": None, "initial": False},
        {"name": "NAVIGATE_TO_GOAL", "parent": "TASK", "initial": True},
        {"name": "YIELD", "parent": "TASK", "initial": False},
        {"name": "PASS", "parent": "TASK", "initial": False},
        {"name": "EXECUTING_GOAL", "parent": "TASK", "initial": False},
        {"name": "PAUSED", "parent": None, "initial": False},
        {"name": "EMERGENCY_STOP", "parent": None, "initial": False},
    ],
    "transitions": [
        {"source": "WAIT_FOR_GOAL", "dest": "NAVIGATE_TO_GOAL", "trigger": "start_task"},
        {"source": "NAVIGATE_TO_GOAL", "dest": "YIELD", "trigger": "yield_to"},
        {"source": "YIELD", "dest": "NAVIGATE_TO_GOAL", "trigger": "clear"},
        {"source": "NAVIGATE_TO_GOAL", "dest": "PASS", "trigger": "pass_for"},
        {"source": "PASS", "dest": "NAVIGATE_TO_GOAL", "trigger": "clear"},
        {"source": "NAVIGATE_TO_GOAL", "dest": "EXECUTING_GOAL", "trigger": "arrived"},
        {"source": "EXECUTING_GOAL", "dest": "WAIT_FOR_GOAL", "trigger": "executed"},
        {"source": "TASK", "dest": "WAIT_FOR_GOAL", "trigger": "fail"},
        {"source": "WAIT_FOR_GOAL", "dest": "PAUSED", "trigger": "pause"},
        {"source": "TASK", "dest": "PAUSED", "trigger": "pause"},
        {"source": "PAUSED", "dest": "WAIT_FOR_GOAL", "trigger": "resume"},
        {"source": "*", "dest": "EMERGENCY_STOP", "trigger": "emergency_stop"},
    ],
}


@dataclass(frozen=True)
class FakeStation:
    id: str
    name: str
    x_m: float
    y_m: float


@dataclass(frozen=True)
class FakeGrid:
    """OccupancyGrid-like: bool ``occupied[iy, ix]``, row 0 at the bottom."""

    occupied: np.ndarray
    resolution_m: float
    origin_x_m: float = 0.0
    origin_y_m: float = 0.0


@dataclass(frozen=True)
class FakeRobotModel:
    name: str
    footprint: tuple[str, float, float]


@dataclass(frozen=True)
class FakeWorld:
    name: str
    grid: FakeGrid
    rooms: list
    stations: dict
    robots: dict
    task_types: list
    state_graph: dict
    physics_dt_s: float


@dataclass(frozen=True)
class ForceGiveWay:
    """Test-only command: `robot` enters `state` (YIELD or PASS) for `other` during `duration_s`."""

    robot: str
    other: str
    state: str = "YIELD"
    duration_s: float = 5.0


@dataclass
class FakeStore:
    """Survives engine "restarts" like a task database."""

    tasks: dict[int, Task] = field(default_factory=dict)
    next_id: int = 1
    out_of_service: set[str] = field(default_factory=set)
    audit: list[tuple] = field(default_factory=list)  # (action, robot, task id, operator, detail)


def make_world(robot_names: tuple[str, ...] = ("tiago_1", "tiago_2", "ridgeback"), *, width_m: float = 40.0,
               height_m: float = 20.0, resolution_m: float = 0.1) -> FakeWorld:
    nx, ny = int(width_m / resolution_m), int(height_m / resolution_m)
    occ = np.zeros((ny, nx), dtype=bool)
    occ[0, :] = occ[-1, :] = occ[:, 0] = occ[:, -1] = True
    mid = nx // 2
    occ[:, mid] = True
    occ[int(ny * 0.4):int(ny * 0.6), mid] = False  # a door
    occ[int(ny * 0.75):, int(nx * 0.25)] = True  # a wall stub, top half only (tests row order)
    grid = FakeGrid(occ, resolution_m)
    stations = {
        "S1": FakeStation("S1", "Reception", 3.0, 3.0),
        "S2": FakeStation("S2", "Pharmacy", width_m - 4.0, 4.0),
        "S3": FakeStation("S3", "Ward A", 5.0, height_m - 4.0),
        "S4": FakeStation("S4", "Lab", width_m - 5.0, height_m - 3.0),
    }
    robots = {}
    for _i, name in enumerate(robot_names):
        fp = ("rect", 0.96, 0.79) if "ridgeback" in name else ("circle", 0.27, 0.27)
        robots[name] = FakeRobotModel(name, fp)
    rooms = [("Ward A", 0.0, 0.0, width_m / 2, height_m), ("Pharmacy", width_m / 2, 0.0, width_m, height_m)]
    return FakeWorld("fake hospital", grid, rooms, stations, robots, ["delivery", "pickup", "sample"],
                     STATE_GRAPH, 0.05)


class _Robot:
    def __init__(self, name: str, footprint: tuple, x: float, y: float) -> None:
        self.name = name
        self.footprint = footprint
        self.x, self.y, self.yaw = x, y, 0.0
        self.speed = 0.0
        self.state = "WAIT_FOR_GOAL"
        self.since = 0.0
        self.task: int | None = None
        self.queue: list[int] = []
        self.exec_until = 0.0
        self.before_pause = "WAIT_FOR_GOAL"
        self.before_estop = "WAIT_FOR_GOAL"
        self.other: str | None = None
        self.other_priority: int | None = None
        self.give_way_until = 0.0
        self.driven = 0.0


class FakeEngine:
    """See the module docstring. `speed_mps` is how fast robots drive (straight lines)."""

    def __init__(self, world: FakeWorld | None = None, *, store: FakeStore | None = None, speed_mps: float = 2.0,
                 lidar_rays: int = 36) -> None:
        self.world = world or make_world()
        self.store = store if store is not None else FakeStore()
        self.speed_mps = speed_mps
        self.lidar_rays = lidar_rays
        self.owner = threading.get_ident()
        self.closed = False
        self.time = 0.0
        self.step_index = 0
        self.step_calls: list[float] = []
        self.lidar_robots: set[str] = set()
        self._lock = threading.Lock()
        self._inbox: list[tuple[Any, Future]] = []
        self._events: list[EngineEvent] = []
        self._updates: dict[int, Task] = {}
        self.emergency_stop = False
        self._robots: dict[str, _Robot] = {}
        for i, (name, model) in enumerate(self.world.robots.items()):
            self._robots[name] = _Robot(name, model.footprint, 2.0 + 3.0 * i, 10.0)
        self._seq = 0
        self._order: dict[int, int] = {}
        for task in sorted(self.store.tasks.values(), key=lambda t: t.id):  # restore queues and ongoing tasks
            if task.status is TaskStatus.PENDING:
                self._enqueue(task)
            elif task.status is TaskStatus.ONGOING:
                task.status = TaskStatus.PENDING
                task.started_at = None
                self._enqueue(task, front=True)

    # --- the Engine API --------------------------------------------------------------------------
    def submit(self, command: Any) -> Future:
        future: Future = Future()
        with self._lock:
            self._inbox.append((command, future))
        return future

    def step(self, dt_s: float) -> Snapshot:
        self._check_thread()
        self.step_calls.append(dt_s)
        self._apply_commands()
        dt = self.world.physics_dt_s
        n = math.floor((dt_s + 1e-9) / dt)
        for _ in range(n):
            self._physics_step(dt)
        self._start_idle_robots()
        return self.snapshot()

    def snapshot(self) -> Snapshot:
        self._check_thread()
        robots = tuple(self._robot_snapshot(r) for r in self._robots.values())
        finished = all(t.status.is_final for t in self.store.tasks.values())
        return Snapshot(sim_time_s=self.time, step_index=self.step_index, robots=robots,
                        emergency_stop=self.emergency_stop, robot_robot_collisions=0,
                        robot_wall_collisions=0, finished=finished,
                        extra={"out_of_service": tuple(sorted(self.store.out_of_service))})

    def drain_changes(self) -> Changes:
        self._check_thread()
        changes = Changes(tuple(t.copy() for t in self._updates.values()), tuple(self._events))
        self._updates.clear()
        self._events.clear()
        return changes

    def all_tasks(self) -> list[Task]:
        self._check_thread()
        return [t.copy() for t in sorted(self.store.tasks.values(), key=lambda t: t.id)]

    def set_lidar_robots(self, names: set[str]) -> None:
        self.lidar_robots = set(names)

    def close(self) -> None:
        self.closed = True

    # --- internals -------------------------------------------------------------------------------
    def _check_thread(self) -> None:
        if threading.get_ident() != self.owner:
            raise AssertionError("FakeEngine used from a thread other than the one that built it")

    def _apply_commands(self) -> None:
        with self._lock:
            inbox, self._inbox = self._inbox, []
        for command, future in inbox:
            try:
                result = self._apply(command)
            except TaskRejected as exc:
                future.set_exception(exc)
            else:
                future.set_result(result)

    def _apply(self, c: Any) -> Any:
        if isinstance(c, AssignTask):
            detail = None
            if c.robot is None:  # any robot: the one with the shortest queue (ties: the first)
                free = [r for r in self._robots.values() if r.name not in self.store.out_of_service]
                if not free:
                    raise TaskRejected("no robot is in service", field="robot")
                chosen = min(free, key=lambda r: len(r.queue) + (r.task is not None))
                detail = f"any robot: {chosen.name} finishes soonest"
                c = AssignTask(chosen.name, c.station, c.priority, c.task_type, c.wait_time_s)
            if c.robot not in self._robots:
                raise TaskRejected(f"unknown robot {c.robot!r}", field="robot")
            if c.robot in self.store.out_of_service:
                raise TaskRejected(f"{c.robot} is out of service", field="robot")
            if c.station not in self.world.stations:
                raise TaskRejected(f"unknown station {c.station!r}", field="station")
            if c.task_type not in self.world.task_types:
                raise TaskRejected(f"unknown task type {c.task_type!r}", field="task_type")
            if not 0 <= c.priority <= 9:
                raise TaskRejected("must be 0..9", field="priority")
            if c.wait_time_s is not None and not c.wait_time_s >= 0:
                raise TaskRejected("must be >= 0", field="wait_time")
            task = Task(id=self.store.next_id, goal_id=c.station, task_type=c.task_type, robot_name=c.robot,
                        priority=c.priority, wait_time=c.wait_time_s, assigned_at=self.time)
            self.store.next_id += 1
            self.store.tasks[task.id] = task
            self._enqueue(task)
            self._touch(task)
            self._task_event(task, "assigned", detail)
            return task.copy()
        if isinstance(c, ReassignTask):
            task = self._known(c.task_id)
            if task.status is not TaskStatus.PENDING:
                raise TaskRejected(f"task {task.id} is {task.status.value}, not pending", field="task_id")
            self._robot(c.robot)
            self._move(task, c.robot, f"from {task.robot_name}")
            return task.copy()
        if isinstance(c, SetOutOfService):
            robot = self._robot(c.robot)
            if c.out_of_service and robot.name not in self.store.out_of_service:
                self.store.out_of_service.add(robot.name)
                self._events.append(FleetChangeEvent(self.time, robot.name, "out_of_service"))
                others = [r for r in self._robots.values() if r.name not in self.store.out_of_service]
                for task_id in list(robot.queue) if others else []:
                    self._move(self.store.tasks[task_id], min(others, key=lambda r: len(r.queue)).name,
                               f"{robot.name} out of service")
            elif not c.out_of_service and robot.name in self.store.out_of_service:
                self.store.out_of_service.discard(robot.name)
                self._events.append(FleetChangeEvent(self.time, robot.name, "back_in_service"))
            return None
        if isinstance(c, AcknowledgeAlert):
            self.store.audit.append(("acknowledged", c.robot, c.task_id, "operator", c.reason))
            return "operator"
        if isinstance(c, CancelTask):
            task = self._known(c.task_id)
            if task.status.is_final:
                raise TaskRejected(f"task {task.id} is already {task.status.value}", field="task_id")
            robot = self._robots[task.robot_name]
            if robot.task == task.id:
                robot.task = None
                self._set_state(robot, "WAIT_FOR_GOAL" if robot.state in ("NAVIGATE_TO_GOAL", "YIELD", "PASS",
                                                                            "EXECUTING_GOAL") else robot.state)
                robot.before_pause = robot.before_estop = "WAIT_FOR_GOAL"
            if task.id in robot.queue:
                robot.queue.remove(task.id)
            self._finish(task, TaskStatus.CANCELLED, "cancelled by the operator")
            return task.copy()
        if isinstance(c, Reprioritise):
            task = self._known(c.task_id)
            if task.status is not TaskStatus.PENDING:
                raise TaskRejected(f"task {task.id} is {task.status.value}, not pending", field="task_id")
            if not 0 <= c.priority <= 9:
                raise TaskRejected("must be 0..9", field="priority")
            before = task.priority
            task.priority = c.priority
            robot = self._robots[task.robot_name]
            self._sort_queue(robot)
            self._touch(task)
            self._task_event(task, "reprioritised", f"{before} -> {c.priority}")
            return task.copy()
        if isinstance(c, PauseRobot):
            robot = self._robot(c.robot)
            self._events.append(FleetChangeEvent(self.time, robot.name, "robot_paused"))
            if robot.state != "PAUSED":
                robot.before_pause = robot.state
                self._set_state(robot, "PAUSED")
            return None
        if isinstance(c, ResumeRobot):
            robot = self._robot(c.robot)
            self._events.append(FleetChangeEvent(self.time, robot.name, "robot_resumed"))
            if robot.state == "PAUSED":
                self._set_state(robot, robot.before_pause if robot.task is not None else "WAIT_FOR_GOAL")
            return None
        if isinstance(c, EmergencyStop):
            if not self.emergency_stop:
                self._events.append(FleetChangeEvent(self.time, None, "emergency_stop"))
            self.emergency_stop = True
            for robot in self._robots.values():
                if robot.state != "EMERGENCY_STOP":
                    robot.before_estop = robot.state
                    self._set_state(robot, "EMERGENCY_STOP")
            return None
        if isinstance(c, ReleaseEmergencyStop):
            if self.emergency_stop:
                self._events.append(FleetChangeEvent(self.time, None, "emergency_released"))
            self.emergency_stop = False
            for robot in self._robots.values():
                if robot.state == "EMERGENCY_STOP":
                    self._set_state(robot, robot.before_estop)
            return None
        if isinstance(c, ForceGiveWay):
            robot, other = self._robot(c.robot), self._robot(c.other)
            robot.other = other.name
            ot = self.store.tasks.get(other.task) if other.task is not None else None
            robot.other_priority = ot.priority if ot else None
            robot.give_way_until = self.time + c.duration_s
            self._set_state(robot, c.state, other=other.name)
            return None
        raise TaskRejected(f"unknown command {type(c).__name__}")

    def _known(self, task_id: int) -> Task:
        task = self.store.tasks.get(task_id)
        if task is None:
            raise TaskRejected(f"no task {task_id}", field="task_id")
        return task

    def _robot(self, name: str) -> _Robot:
        if name not in self._robots:
            raise TaskRejected(f"unknown robot {name!r}", field="robot")
        return self._robots[name]

    def _enqueue(self, task: Task, front: bool = False) -> None:
        robot = self._robots[task.robot_name]
        self._seq += 1
        self._order[task.id] = -self._seq if front else self._seq
        robot.queue.append(task.id)
        self._sort_queue(robot)

    def _sort_queue(self, robot: _Robot) -> None:
        robot.queue.sort(key=lambda i: (-self.store.tasks[i].priority, self._order[i]))

    def _touch(self, task: Task) -> None:
        self._updates.pop(task.id, None)
        self._updates[task.id] = task.copy()

    def _move(self, task: Task, robot: str, detail: str) -> None:
        """A pending task goes to the back of its priority in another robot's queue."""
        self._robots[task.robot_name].queue.remove(task.id)
        task.robot_name = robot
        self._enqueue(task)
        self._touch(task)
        self._task_event(task, "reassigned", detail)

    def _task_event(self, task: Task, kind: str, detail: str | None = None) -> None:
        self._events.append(TaskEvent(self.time, task.robot_name, task.id, task.status.value, kind, detail))

    def _finish(self, task: Task, status: TaskStatus, reason: str | None = None) -> None:
        task.status = status
        task.reason = reason
        task.finished_at = self.time
        self._touch(task)
        # the change is the status (the engine says "completed" etc. the same way)
        self._events.append(TaskEvent(self.time, task.robot_name, task.id, status.value, status.value, reason))

    def _set_state(self, robot: _Robot, state: str, other: str | None = None) -> None:
        if state == robot.state:
            return
        self._events.append(StateEvent(self.time, robot.name, robot.state, state, other, "fake"))
        robot.state = state
        robot.since = self.time
        if state not in ("YIELD", "PASS"):
            robot.other = None
            robot.other_priority = None

    def _start_idle_robots(self) -> None:
        for robot in self._robots.values():
            if robot.name in self.store.out_of_service or self.emergency_stop:
                continue
            if robot.state == "WAIT_FOR_GOAL" and robot.task is None and robot.queue:
                task = self.store.tasks[robot.queue.pop(0)]
                robot.task = task.id
                task.status = TaskStatus.ONGOING
                task.started_at = self.time
                self._touch(task)
                self._task_event(task, "started")
                self._set_state(robot, "NAVIGATE_TO_GOAL")

    def _physics_step(self, dt: float) -> None:
        self.time = round(self.time + dt, 9)
        self.step_index += 1
        self._start_idle_robots()
        for robot in self._robots.values():
            robot.speed = 0.0
            if robot.state in ("YIELD", "PASS") and self.time >= robot.give_way_until:
                self._set_state(robot, "NAVIGATE_TO_GOAL" if robot.task is not None else "WAIT_FOR_GOAL")
            if robot.state == "NAVIGATE_TO_GOAL" and robot.task is not None:
                st = self.world.stations[self.store.tasks[robot.task].goal_id]
                dx, dy = st.x_m - robot.x, st.y_m - robot.y
                dist = math.hypot(dx, dy)
                move = min(dist, self.speed_mps * dt)
                if dist > 1e-9:
                    robot.yaw = math.atan2(dy, dx)
                    robot.x += dx / dist * move
                    robot.y += dy / dist * move
                    robot.driven += move
                    robot.speed = move / dt
                if dist - move <= 1e-6:
                    task = self.store.tasks[robot.task]
                    task.arrived_at = self.time
                    self._touch(task)
                    robot.exec_until = self.time + (task.wait_time or 0.0)
                    self._set_state(robot, "EXECUTING_GOAL")
            if robot.state == "EXECUTING_GOAL" and robot.task is not None and self.time >= robot.exec_until:
                task = self.store.tasks[robot.task]
                robot.task = None
                self._finish(task, TaskStatus.COMPLETED)
                self._set_state(robot, "WAIT_FOR_GOAL")
        self._start_idle_robots()

    def _robot_snapshot(self, r: _Robot) -> RobotSnapshot:
        task = self.store.tasks.get(r.task) if r.task is not None else None
        path: tuple = ()
        if task is not None and r.state in ("NAVIGATE_TO_GOAL", "YIELD", "PASS"):
            st = self.world.stations[task.goal_id]
            path = ((st.x_m, st.y_m),)
        ranges = angles = None
        if r.name in self.lidar_robots:
            angles = tuple(np.linspace(-math.pi, math.pi, self.lidar_rays, endpoint=False).tolist())
            ranges = tuple([3.0] * self.lidar_rays)
        return RobotSnapshot(
            name=r.name, model=r.name.split("_")[0], x_m=r.x, y_m=r.y, yaw_rad=r.yaw, speed_mps=r.speed,
            footprint=r.footprint, state=r.state, state_since_s=r.since, task_id=r.task,
            task_priority=task.priority if task else None, goal_id=task.goal_id if task else None, path_xy=path,
            giving_way_to=r.other, giving_way_priority=r.other_priority, path_length_m=r.driven,
            queue_ids=tuple(r.queue), lidar_ranges_m=ranges, lidar_angles_rad=angles)


def robot_snapshot(name: str = "tiago_1", **overrides: Any) -> RobotSnapshot:
    """A RobotSnapshot with sensible defaults (for widget tests without an engine)."""
    values: dict[str, Any] = dict(
        name=name, model="tiago", x_m=5.0, y_m=5.0, yaw_rad=0.0, speed_mps=0.0, footprint=("circle", 0.27, 0.27),
        state="WAIT_FOR_GOAL", state_since_s=0.0, task_id=None, task_priority=None, goal_id=None, path_xy=(),
        giving_way_to=None, giving_way_priority=None, path_length_m=0.0, queue_ids=())
    values.update(overrides)
    return RobotSnapshot(**values)


def snapshot(robots: tuple = (), *, t: float = 0.0, tasks: tuple = (), events: tuple = (),
             **overrides: Any) -> Snapshot:
    values: dict[str, Any] = dict(sim_time_s=t, step_index=int(t * 20), robots=tuple(robots), task_updates=tuple(tasks),
                                  events=tuple(events), emergency_stop=False, robot_robot_collisions=0,
                                  robot_wall_collisions=0, finished=False)
    values.update(overrides)
    return Snapshot(**values)


def task(task_id: int, robot: str = "tiago_1", status: TaskStatus = TaskStatus.PENDING, priority: int = 5,
         **overrides: Any) -> Task:
    values: dict[str, Any] = dict(id=task_id, goal_id="S1", task_type="delivery", robot_name=robot, priority=priority,
                                  status=status, assigned_at=float(task_id))
    values.update(overrides)
    return Task(**values)
