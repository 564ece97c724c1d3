"""A fake engine for console tests: the real fleet core with only the motion faked.

`FakeEngine` satisfies `sim.contract.engine_api.EngineAPI` (`_check` at the end: mypy proves it). It
runs a real `fsm.fleet.Fleet` (the real TaskManager and one real `RobotStateMachine` per robot) on a
`fsm.task_store.TaskStore` (in memory, or a file that survives "restarts"), drives it with
`fleet.tick(t)`, applies commands through the engine's own `apply_command`, and collects events with
the engine's own `EventLog`; so queues, states and events are the real ones. Only the motion is
faked: a robot in NAVIGATE_TO_GOAL drives straight to its station at `speed_mps` and the machine's
`arrived()` fires there. `ForceGiveWay` (test only) sends a robot into YIELD or PASS through the
machine's own triggers, as soon as it is driving to a station. Its `world` is a real `WorldInfo` on
a small `OccupancyGrid`. It checks that `step`/`snapshot`/`all_tasks`/`drain_changes` are called
only from the thread that built it.
"""

from __future__ import annotations

import math
import threading
from collections.abc import Callable
from concurrent.futures import Future
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from fsm.config.fleet_config import RobotSpec, StartPose, Station
from fsm.fleet import Fleet
from fsm.robot_states import RobotState
from fsm.roles import Roles
from fsm.state_change import StateChange
from fsm.task import Task, TaskStatus
from fsm.task_store import TaskStore
from sim.contract.commands import Command
from sim.contract.engine_api import EngineAPI
from sim.contract.events import EngineEvent
from sim.contract.snapshot import Changes, RobotSnapshot, Snapshot
from sim.engine.command_inbox import CommandInbox
from sim.engine.event_log import EventLog
from sim.maps.occupancy_grid import OccupancyGrid
from sim.robots.robot_model import load_robot_model
from sim.world.world_info import WorldInfo

PHYSICS_DT_S = 0.05
TASK_TYPES = ("delivery", "pickup", "sample")


@dataclass(frozen=True)
class ForceGiveWay:
    """Test-only command: `robot` enters `state` (YIELD or PASS) for `other` during `duration_s`."""

    robot: str
    other: str
    state: RobotState = RobotState.YIELD
    duration_s: float = 5.0


def make_world(robot_names: tuple[str, ...] = ("tiago_1", "tiago_2", "ridgeback"), *, width_m: float = 40.0,
               height_m: float = 20.0, resolution_m: float = 0.1) -> WorldInfo:
    """Two rooms joined by a door, four stations, the bundled TIAGo and Ridgeback models."""
    nx, ny = int(width_m / resolution_m), int(height_m / resolution_m)
    occ = np.zeros((ny, nx), dtype=bool)
    occ[0, :] = occ[-1, :] = occ[:, 0] = occ[:, -1] = True
    mid = nx // 2
    occ[:, mid] = True
    occ[int(ny * 0.4):int(ny * 0.6), mid] = False  # a door
    occ[int(ny * 0.75):, int(nx * 0.25)] = True  # a wall stub, top half only (tests row order)
    stations = {s.id: s for s in (
        Station("S1", 3.0, 3.0, None, "Reception"),
        Station("S2", width_m - 4.0, 4.0, None, "Pharmacy"),
        Station("S3", 5.0, height_m - 4.0, None, "Ward A"),
        Station("S4", width_m - 5.0, height_m - 3.0, None, "Lab"))}
    models = {name: load_robot_model("ridgeback" if "ridgeback" in name else "tiago_base") for name in robot_names}
    starts = {name: (2.0 + 3.0 * i, 10.0, 0.0) for i, name in enumerate(robot_names)}
    rooms = (("Ward A", 0.0, 0.0, width_m / 2, height_m), ("Pharmacy", width_m / 2, 0.0, width_m, height_m))
    world = WorldInfo(name="fake hospital", grid=OccupancyGrid(occ, resolution_m), rooms=rooms, stations=stations,
                      robot_models=models, start_poses=starts, task_types=TASK_TYPES, physics_dt_s=PHYSICS_DT_S)
    with _fleet(world, None) as fleet:  # the real machine's graph
        return replace(world, state_graph=fleet.robots[robot_names[0]].graph())


def _fleet(world: WorldInfo, store: TaskStore | None, roles: Roles | None = None) -> Fleet:
    specs = tuple(RobotSpec(name, world.robot_models[name].name, StartPose(*pose))
                  for name, pose in world.start_poses.items())
    return Fleet(world.fleet_config(specs), store, roles=roles)


STATE_GRAPH: dict[str, Any] = make_world(("tiago_1",)).state_graph  # the real machine's, for widget tests


class _Pose:
    def __init__(self, x_m: float, y_m: float, yaw_rad: float) -> None:
        self.x_m, self.y_m, self.yaw_rad = x_m, y_m, yaw_rad
        self.speed_mps = 0.0
        self.driven_m = 0.0
        self.give_way_until_s: float | None = None


class FakeEngine:
    """See the module docstring. `store_path`: the task database (None: in memory)."""

    def __init__(self, world: WorldInfo | None = None, *, store_path: Path | None = None, speed_mps: float = 2.0,
                 lidar_rays: int = 36, roles: Roles | None = None) -> None:
        self.world = world or make_world()
        self.fleet = _fleet(self.world, TaskStore(store_path) if store_path is not None else None, roles)
        self.speed_mps = speed_mps
        self.lidar_rays = lidar_rays
        self.owner = threading.get_ident()
        self.closed = False
        self.sim_time_s = 0.0
        self.step_index = 0
        self.step_calls: list[float] = []
        self.lidar_robots: frozenset[str] = frozenset()
        self._poses = {name: _Pose(*pose) for name, pose in self.world.start_poses.items()}
        manager = self.fleet.manager
        manager.set_station_locator(self._nearest_station)
        self._inbox = CommandInbox(manager, self._travel_s)
        self._forced: list[ForceGiveWay] = []
        self._lock = threading.Lock()
        self._events = EventLog(lambda: self.sim_time_s, manager.task)
        for name, machine in self.fleet.robots.items():
            machine.add_listener(self._state_listener(name))
        manager.subscribe(self._events.fleet_event)
        self._events.track_tasks(manager.tasks())

    # --- the Engine API --------------------------------------------------------------------------
    def submit(self, command: Command | ForceGiveWay) -> Future[Any]:
        if isinstance(command, ForceGiveWay):
            with self._lock:
                self._forced.append(command)
            future: Future[Any] = Future()
            future.set_result(None)
            return future
        return self._inbox.submit(command)

    def step(self, dt_s: float) -> Snapshot:
        self._check_thread()
        self.step_calls.append(dt_s)
        self._inbox.apply_all()
        self.fleet.tick(self.sim_time_s)
        for _ in range(math.floor((dt_s + 1e-9) / PHYSICS_DT_S)):
            self._physics_step()
        return self.snapshot()

    def snapshot(self) -> Snapshot:
        self._check_thread()
        robots = tuple(self._robot_snapshot(name) for name in self.fleet.robots)
        return Snapshot(sim_time_s=self.sim_time_s, step_index=self.step_index, robots=robots,
                        emergency_stop=self._events.emergency_stop, robot_robot_collisions=0,
                        robot_wall_collisions=0, finished=not self._events.open_task_ids,
                        extra={"out_of_service": tuple(sorted(self.fleet.manager.out_of_service_robots)),
                               "schedules": tuple(self.fleet.manager.schedules())})

    def drain_changes(self) -> Changes:
        self._check_thread()
        return self._events.drain()

    def all_tasks(self) -> list[Task]:
        self._check_thread()
        return self.fleet.manager.tasks()

    def set_lidar_robots(self, names: set[str] | frozenset[str]) -> None:
        self.lidar_robots = frozenset(names)

    def close(self) -> None:
        self.fleet.close()
        self.closed = True

    @property
    def events(self) -> list[EngineEvent]:
        """Every event so far (drained or not)."""
        return self._events.events

    # --- the faked motion ------------------------------------------------------------------------
    def _check_thread(self) -> None:
        if threading.get_ident() != self.owner:
            raise AssertionError("FakeEngine used from a thread other than the one that built it")

    def _state_listener(self, name: str) -> Callable[[StateChange], None]:
        machine = self.fleet.robots[name]

        def listener(change: StateChange) -> None:
            self._events.state_changed(name, change, machine.giving_way_to)
        return listener

    def _travel_s(self, robot: str, origin: str | None, goal: str) -> float:
        """Straight-line trip time, for "any robot"."""
        start = self._poses[robot] if origin is None else self.world.stations[origin]
        station = self.world.stations[goal]
        return math.hypot(station.x_m - start.x_m, station.y_m - start.y_m) / self.speed_mps

    def _nearest_station(self, robot: str) -> str | None:
        pose = self._poses[robot]
        return min(self.world.stations.values(), key=lambda st: math.hypot(st.x_m - pose.x_m, st.y_m - pose.y_m)).id

    def _force_give_ways(self) -> None:
        """Carry out the forced give-ways of robots that drive; the others wait until they do."""
        with self._lock:
            forced, self._forced = self._forced, []
        waiting = []
        for c in forced:
            machine, other = self.fleet.robots[c.robot], self.fleet.robots[c.other]
            if machine.state is not RobotState.NAVIGATE_TO_GOAL:
                waiting.append(c)
                continue
            (machine.yield_to if c.state == RobotState.YIELD else machine.pass_for)(c.other, other.priority)
            self._poses[c.robot].give_way_until_s = self.sim_time_s + c.duration_s
        with self._lock:
            self._forced[:0] = waiting

    def _physics_step(self) -> None:
        self._force_give_ways()
        self.step_index += 1
        self.sim_time_s = round(self.step_index * PHYSICS_DT_S, 9)
        self.fleet.tick(self.sim_time_s)
        self.fleet.manager.run_due_schedules(self._travel_s)
        for name, machine in self.fleet.robots.items():
            pose = self._poses[name]
            pose.speed_mps = 0.0
            if pose.give_way_until_s is not None and self.sim_time_s >= pose.give_way_until_s:
                pose.give_way_until_s = None
                machine.clear()
            goal = machine.current_goal_id
            if machine.state is not RobotState.NAVIGATE_TO_GOAL or goal is None:
                continue
            st = self.world.stations[goal]
            dx, dy = st.x_m - pose.x_m, st.y_m - pose.y_m
            dist = math.hypot(dx, dy)
            move = min(dist, self.speed_mps * PHYSICS_DT_S)
            if dist > 1e-9:
                pose.yaw_rad = math.atan2(dy, dx)
                pose.x_m += dx / dist * move
                pose.y_m += dy / dist * move
                pose.driven_m += move
                pose.speed_mps = move / PHYSICS_DT_S
            if dist - move <= 1e-6:
                machine.arrived()

    def _robot_snapshot(self, name: str) -> RobotSnapshot:
        machine, pose, model = self.fleet.robots[name], self._poses[name], self.world.robot_models[name]
        task = machine.current_task
        path: tuple[tuple[float, float], ...] = ()
        if task is not None and machine.state in (RobotState.NAVIGATE_TO_GOAL, RobotState.YIELD, RobotState.PASS):
            st = self.world.stations[task.goal_id]
            path = ((st.x_m, st.y_m),)
        ranges = angles = None
        if name in self.lidar_robots:
            angles = tuple(np.linspace(-math.pi, math.pi, self.lidar_rays, endpoint=False).tolist())
            ranges = (3.0,) * self.lidar_rays
        return RobotSnapshot(
            name=name, model=model.name, x_m=pose.x_m, y_m=pose.y_m, yaw_rad=pose.yaw_rad, speed_mps=pose.speed_mps,
            footprint=model.footprint.as_tuple(), state=machine.state, state_since_s=machine.state_since_s,
            task_id=task.id if task else None, task_priority=task.priority if task else None,
            goal_id=task.goal_id if task else None, path_xy=path, giving_way_to=machine.giving_way_to,
            giving_way_priority=machine.giving_way_priority, path_length_m=pose.driven_m,
            queue_ids=tuple(t.id for t in self.fleet.manager.queue(name)), lidar_ranges_m=ranges,
            lidar_angles_rad=angles, waiting_reason=machine.custody_status,
            awaiting_recipient=machine.awaiting_recipient)


def _check(e: FakeEngine) -> EngineAPI:
    return e  # the type checker proves that FakeEngine satisfies EngineAPI


def robot_snapshot(name: str = "tiago_1", **overrides: Any) -> RobotSnapshot:
    """A RobotSnapshot with sensible defaults (for widget tests without an engine)."""
    values: dict[str, Any] = dict(
        name=name, model="tiago", x_m=5.0, y_m=5.0, yaw_rad=0.0, speed_mps=0.0, footprint=("circle", 0.27, 0.27),
        state=RobotState.WAIT_FOR_GOAL, state_since_s=0.0, task_id=None, task_priority=None, goal_id=None,
        path_xy=(), giving_way_to=None, giving_way_priority=None, path_length_m=0.0, queue_ids=())
    values.update(overrides)
    values["state"] = RobotState(values["state"])  # tests may name a state by its paper name
    return RobotSnapshot(**values)


def snapshot(robots: tuple[RobotSnapshot, ...] = (), *, t: float = 0.0, tasks: tuple[Task, ...] = (),
             events: tuple[EngineEvent, ...] = (), **overrides: Any) -> Snapshot:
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
