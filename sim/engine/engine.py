"""The simulation loop: a deterministic function of time, `Engine.step(dt) -> Snapshot`.

One engine owns one pybullet client, the fleet (task manager + one state machine per robot), each
robot's drive and the stages below. It is Qt-free; the console's worker thread owns one, the
headless CLI runs one flat out. Operator commands may be submitted from any thread: they are queued
and applied at the start of the next physics step, and each returns a Future.

One physics step (`PHYSICS_DT_S`) is a pipeline of stages, each owning its state in its own module:
commands in (`command_inbox`) → scheduled tasks released (`task_schedule`) → recipients at stations
enter their PINs (`recipients`) → state machines ticked →
ETAs and late warnings once a sim second (`eta_stage`) → drives follow their states
(`navigation_stage`) → due lidar scans (`sensing`) → traffic rules every `RULES_EVERY_STEPS`
(`sim.traffic.traffic_stage`) → velocity commands → physics step → metrics (`run_metrics`) and
contacts → arrivals → progress watch. Events are collected as they happen (`event_log`);
`snapshot()` describes the world (`snapshot_builder`), `drain_changes()` hands out
what changed.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable
from concurrent.futures import Future
from pathlib import Path
from typing import Any

import numpy as np

from fsm.fleet import Fleet
from fsm.roles import Roles
from fsm.state_change import StateChange
from fsm.task import Task
from fsm.task_store import TaskStore
from sim.contract import commands as cmds
from sim.contract.engine_api import EngineAPI
from sim.contract.events import EngineEvent, RejectedEvent
from sim.contract.snapshot import Changes, Snapshot
from sim.engine.command_inbox import CommandInbox
from sim.engine.eta_stage import EtaStage
from sim.engine.event_log import EventLog
from sim.engine.navigation_stage import NavigationStage
from sim.engine.recipients import RecipientStage
from sim.engine.run_metrics import RunMetrics
from sim.engine.sensing import ObstacleSensing
from sim.engine.snapshot_builder import build_snapshot, robot_snapshots
from sim.engine.task_schedule import TaskSchedule
from sim.engine.world_setup import PLANNING_MARGIN_M, build_planners, jittered_starts
from sim.maps.wall_rectangles import rectangles_world
from sim.motion.navigation import RobotNavigator
from sim.motion.sim_robot import SimRobot
from sim.physics.lidar import LidarScanner
from sim.physics.physics_world import PhysicsWorld
from sim.traffic.giving_way import GiveWayAction
from sim.traffic.traffic_stage import TrafficStage
from sim.world.scenario import Scenario, load_scenario
from sim.world.world_info import WorldInfo, resolve_world

log = logging.getLogger(__name__)

# One physics and control step: 20 Hz, move_base's default controller frequency. At 1.1 m/s a
# robot moves 5.5 cm a step, well inside any footprint and any wall.
PHYSICS_DT_S = 1.0 / 20.0
# The traffic rules are evaluated every this many physics steps (10 Hz, a typical ROS node rate).
RULES_EVERY_STEPS = 2


class Engine:
    """A deterministic simulation of one scenario. Construct and step it in one thread."""

    def __init__(self, scenario: Scenario, *, store: TaskStore | None = None, seed: int | None = None,
                 traffic_rules: bool | None = None, max_sim_time_s: float | None = None,
                 roles: Roles | None = None) -> None:
        overrides = {k: v for k, v in (("seed", seed), ("traffic_rules", traffic_rules),
                                         ("max_sim_time_s", max_sim_time_s)) if v is not None}
        self.scenario = scenario.with_options(**overrides) if overrides else scenario
        opts = self.scenario.options
        rng = np.random.default_rng(opts.seed)
        world = resolve_world(self.scenario)
        starts = jittered_starts(world, opts.seed, rng)  # the rng's first draws: before the schedule's
        self.sim_time_s = 0.0
        self.step_index = 0

        self.fleet = Fleet(world.fleet_config(self.scenario.robots), store, preempt=opts.preempt,
                           reach_check=lambda robot, station: self._fit_problem(robot, station), roles=roles,
                           max_wait_s=opts.max_wait_s, custody_timeout_s=opts.custody_timeout_s)
        manager = self.fleet.manager
        graph = next(iter(self.fleet.robots.values())).graph()
        self.world = WorldInfo(**{**world.__dict__, "start_poses": starts, "physics_dt_s": PHYSICS_DT_S,
                                  "state_graph": graph})
        restored = manager.tasks()
        self._schedule = TaskSchedule(self.scenario, rng, enabled=not restored)
        self._inbox = CommandInbox(manager, self.travel_time_s)
        self._recipients = RecipientStage(self.scenario.recipients, tuple(world.robot_models),
                                          opts.custody_timeout_s)

        self.physics = PhysicsWorld(rectangles_world(world.grid), timestep_s=PHYSICS_DT_S)
        planners, self.planner_warmup_s = build_planners(world, world.robot_models)
        robots = []
        for i, (name, model) in enumerate(world.robot_models.items()):
            x, y, yaw = starts[name]
            self.physics.add_robot(name, model, x, y, yaw)
            robots.append(SimRobot(name, i, RobotNavigator(name, model, *planners[name]), self.fleet.robots[name]))
        self.robots: dict[str, SimRobot] = {r.name: r for r in robots}
        manager.set_station_locator(self.nearest_station)
        body_ids = {r.name: self.physics.body_id(r.name) for r in robots}

        self.metrics = RunMetrics(tuple(self.robots))
        self._events = EventLog(lambda: self.sim_time_s, manager.task)
        self._events.on_state_entry = self.metrics.record_state_entry
        self.sensing = ObstacleSensing(LidarScanner(self.physics), robots, list(body_ids.values()),
                                       max(list(body_ids.values()) + self.physics.wall_body_ids + [0]))
        stations = {sid: (st.x_m, st.y_m) for sid, st in world.stations.items()}
        self.etas = EtaStage(robots, manager, stations, self.travel_time_s, self._events.emit)
        self.traffic = TrafficStage(robots, world.grid, stations, enabled=opts.traffic_rules,
                                    tick_s=RULES_EVERY_STEPS * PHYSICS_DT_S,
                                    poses=self.physics.pose_array,
                                    emit=self._events.emit, count_decision=self._count_decision)
        self.sensing.robots_by_claims = opts.traffic_rules
        self._navigation = NavigationStage(robots, self.world, self.traffic, self.sensing, PLANNING_MARGIN_M,
                                           self.metrics, homes=self.world.homes if opts.traffic_rules else None)
        self._aside_bodies: Callable[[], dict[str, list[int]]] = lambda: {
            k: [body_ids[n] for n in v] for k, v in self.traffic.standing_aside().items()}

        for r in robots:
            r.machine.add_listener(self._state_listener(r))
        manager.subscribe(self._events.fleet_event)
        self._events.track_tasks(restored)
        self._schedule.add_schedules(manager)  # after subscribing: "schedule added" is in events.jsonl

    @classmethod
    def from_file(cls, scenario_path: str | Path, *, db_path: str | Path | None = None, **overrides: Any) -> Engine:
        scenario = load_scenario(scenario_path)
        store = TaskStore(db_path) if db_path is not None else None
        return cls(scenario, store=store, **overrides)

    # ------------------------------------------------------------------ thread-safe API
    def submit(self, command: cmds.Command) -> Future[Any]:
        """Queue an operator command (any thread); applied at the start of the next step."""
        return self._inbox.submit(command)

    def set_lidar_robots(self, names: set[str] | frozenset[str]) -> None:
        """Robots whose lidar rays go into snapshots (any thread; an atomic reference swap)."""
        self.sensing.shown = frozenset(names)

    # ------------------------------------------------------------------ owner-thread API
    def all_tasks(self) -> list[Task]:
        return self.fleet.manager.tasks()

    @property
    def finished(self) -> bool:
        """Every task reached a final status, no scheduled task is left to release and no
        schedule has a run to come."""
        return (self._schedule.empty and not self._events.open_task_ids
                and not self.fleet.manager.schedules_active)

    @property
    def timed_out(self) -> bool:
        return self.sim_time_s >= self.scenario.options.max_sim_time_s - 1e-9

    @property
    def emergency_stop(self) -> bool:
        return self._events.emergency_stop

    @property
    def events(self) -> list[EngineEvent]:
        """Every event of the run so far, in order (drained or not)."""
        return self._events.events

    @property
    def events_log(self) -> list[dict[str, Any]]:
        """The events as events.jsonl records."""
        return [e.to_record() for e in self._events.events]

    @property
    def robot_robot_collisions(self) -> int:
        return self.metrics.robot_robot_collisions

    def step(self, dt_s: float) -> Snapshot:
        """Advance by `dt_s` sim seconds (whole physics steps, at least one) and return a snapshot.

        `step(0)` applies the queued commands without advancing time (a paused console)."""
        if dt_s <= 0.0:
            self._inbox.apply_all()
            self.fleet.tick(self.sim_time_s)
            return self.snapshot()
        steps = max(1, round(dt_s / PHYSICS_DT_S))
        for _ in range(steps):
            self._physics_step()
        return self.snapshot()

    def run(self, *, progress: Callable[[Engine], None] | None = None, progress_every_s: float = 10.0) -> None:
        """Run until finished or `max_sim_time`; `progress(engine)` is called every few sim seconds."""
        next_report = progress_every_s
        while not self.finished and not self.timed_out:
            self._physics_step()
            if progress is not None and self.sim_time_s >= next_report:
                progress(self)
                next_report += progress_every_s
        if progress is not None:
            progress(self)

    def snapshot(self) -> Snapshot:
        """The world as it is now (pure: changes nothing; no task updates or events in it)."""
        robots = robot_snapshots(list(self.robots.values()), self.physics.pose_array(), self.fleet.manager,
                                 self.sensing, self.metrics,
                                 self.traffic.reason if self.traffic.enabled else lambda _name: None,
                                 self.etas.etas_s, self.traffic.waits_on if self.traffic.enabled else None)
        return build_snapshot(sim_time_s=self.sim_time_s, step_index=self.step_index, robots=robots,
                              emergency_stop=self.emergency_stop, metrics=self.metrics, finished=self.finished,
                              out_of_service=self.fleet.manager.out_of_service_robots,
                              schedules=tuple(self.fleet.manager.schedules()))

    def drain_changes(self) -> Changes:
        """Task updates and events since the previous drain, each handed out once."""
        return self._events.drain()

    def close(self) -> None:
        self.physics.close()
        self.fleet.manager.close()

    # ------------------------------------------------------------------ the step
    def _physics_step(self) -> None:
        now = self.sim_time_s
        self._inbox.apply_all()
        for t, reason in self._schedule.release_due(now, self.fleet.manager, self.travel_time_s):
            self._events.emit(RejectedEvent(now, t.robot or "any", t.goal, t.priority, reason, t.line))
        self._recipients.step(now, self.fleet.manager, lambda name: self.robots[name].machine.current_goal_id)
        self.fleet.tick(now)
        poses = self.physics.pose_array()
        self.etas.update(now, poses)
        self._navigation.sync_all(poses, now)
        self.sensing.scan(poses, now, self._aside_bodies)
        if self.traffic.enabled and self.step_index % RULES_EVERY_STEPS == 0:
            self.traffic.apply(poses, now, lambda name: self._navigation.sync(name, poses, now))
        velocities, arrivals = self._navigation.commands(poses, PHYSICS_DT_S)
        self.physics.set_velocity_commands(velocities)
        self.physics.step()
        self.step_index += 1
        self.sim_time_s = self.step_index * PHYSICS_DT_S
        new_poses = self.physics.pose_array()
        moved = np.hypot(new_poses[:, 0] - poses[:, 0], new_poses[:, 1] - poses[:, 1]).tolist()
        self.sensing.add_odometry(moved)
        self.metrics.record_motion(((r.name, r.index, moved[r.index], r.machine.state, r.machine.current_task_id)
                                    for r in self.robots.values()), PHYSICS_DT_S, poses)
        for contact in self.physics.new_contacts():
            self.metrics.record_contact(contact[0] == "robot")
            self._events.contact(contact)
        self._navigation.arrive(arrivals)
        self._navigation.watch_progress(new_poses, self.sim_time_s)

    def _state_listener(self, r: SimRobot) -> Callable[[StateChange], None]:
        def listener(change: StateChange) -> None:
            self._events.state_changed(r.name, change, r.machine.giving_way_to)
        return listener

    def travel_time_s(self, robot: str, origin: str | None, goal: str) -> float:
        """The planner's trip time for `robot` from station `origin` (None: where it is) to station
        `goal` at its top speed [s]; inf when there is no path (for `fsm.dispatch`)."""
        r = self.robots[robot]
        if origin is None:
            x, y, _ = self.physics.pose_array()[r.index]
            start = (float(x), float(y))
        else:
            start = (self.world.stations[origin].x_m, self.world.stations[origin].y_m)
        station = self.world.stations[goal]
        path = r.nav.planner_for(start, (station.x_m, station.y_m)).plan(start, (station.x_m, station.y_m))
        return math.inf if path is None else path.length_m / r.nav.model.max_speed_mps

    def _fit_problem(self, robot: str, station: str) -> str | None:
        """None if `robot`'s footprint can be planned from where it is to `station`, else why not
        (the task manager refuses such a task at assignment)."""
        r = self.robots[robot]
        x, y, yaw = (float(v) for v in self.physics.pose_array()[r.index])
        goal = self.world.stations[station]
        if r.nav.reachable((x, y), (goal.x_m, goal.y_m)):
            return None
        return self._navigation.fit_reason(r, station, (x, y, yaw))

    def nearest_station(self, robot: str) -> str | None:
        """The station nearest `robot` (straight-line distance from its centre): where a secure
        task is loaded when it starts (`fsm.custody_desk`)."""
        x, y, _ = self.physics.pose_array()[self.robots[robot].index]
        stations = self.world.stations.values()
        return min(stations, key=lambda st: math.hypot(st.x_m - x, st.y_m - y)).id if stations else None

    def _count_decision(self, robot: str, action: GiveWayAction) -> None:
        (self.metrics.yields if action is GiveWayAction.YIELD else self.metrics.passes)[robot] += 1


def _implements_the_contract(engine: Engine) -> EngineAPI:
    return engine  # the type checker proves that Engine satisfies EngineAPI
