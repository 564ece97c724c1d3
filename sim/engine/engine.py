"""The simulation loop: a deterministic function of time, `Engine.step(dt) -> Snapshot`.

One engine owns one pybullet client, the fleet (task manager + one state machine per robot), a
navigator per robot and the traffic coordinator. It is Qt-free; the console's worker thread owns
one, the headless CLI runs one flat out. Operator commands may be submitted from any thread: they
are queued and applied at the start of the next physics step, and each returns a Future.

Per physics step (`PHYSICS_DT_S`): apply commands → release scheduled tasks → tick the fleet's
state machines → react to their states (plan, side-step, hold) → lidar scans that are due →
traffic rules → velocity commands → physics step → path lengths, contacts, arrivals, progress.
"""

from __future__ import annotations

import dataclasses
import logging
import math
import queue
import time
from collections import Counter, defaultdict
from concurrent.futures import Future
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from fsm.config.errors import TaskRejected
from fsm.fleet import Fleet
from fsm.fleet_events import FleetEvent
from fsm.task import Task
from fsm.task_store import TaskStore
from fsm.constants import YIELD_TRIGGER_DISTANCE_M
from fsm.traffic_rules import Pose, yield_target
from sim.engine import commands as cmds
from sim.physics.lidar import LidarScanner, angles as lidar_angles
from sim.motion.local_obstacles import HIT_ROBOT, HIT_STANDING_ASIDE, CONTACT_GUARD_M, ObstacleView, assess_scans
from sim.physics.lidar import RayBatch
from sim.motion.navigation import NavMode, RobotNavigator
from sim.motion.path_follower import ARRIVAL_TOLERANCE_M
from sim.motion.path_planner import GridPlanner
from sim.physics.physics_world import PhysicsWorld
from sim.robots.footprint import Drive
from sim.world.scenario import Scenario, ScheduledTask, load_scenario
from sim.engine.run_metrics import RunMetrics
from sim.engine.snapshot import RobotSnapshot, Snapshot
from sim.traffic.coordinator import RobotView, TrafficCoordinator
from sim.maps.wall_rectangles import rectangles_world
from sim.world.world_info import WorldInfo, resolve_world

log = logging.getLogger(__name__)

# One physics and control step: 20 Hz, move_base's default controller frequency. At 1.1 m/s a
# robot moves 5.5 cm a step, well inside any footprint and any wall.
PHYSICS_DT_S = 1.0 / 20.0
# The traffic rules are evaluated every this many physics steps (10 Hz, a typical ROS node rate).
RULES_EVERY_STEPS = 2
# The obstacle check casts only the lidar's rays within this angle of the direction of motion: the
# half-plane the robot moves into, all that its corridor checks and its contact guard look at;
# shown robots cast them all.
OBSTACLE_CONE_RAD = math.radians(90.0)
# ... and only out to this range: nothing farther can require braking yet (stopping from 1.1 m/s
# takes < 1 m); long rays cost more broadphase work in pybullet. Shown robots cast full range.
OBSTACLE_CHECK_RANGE_M = 3.0
# Seeded variation (ours, for repeated experiments): seed 0 is the nominal scenario; any other
# seed moves each start by up to this much and delays each scheduled task by up to this much.
START_JITTER_M = 0.05
RELEASE_JITTER_S = 0.5
# Planning (ours): a round robot keeps its radius plus PLANNING_MARGIN_M off walls; a rectangular
# one its inscribed radius plus RECT_TURNING_ALLOWANCE_M (its circumscribed radius would shut it
# out of the hospital's 1.4 m doors) plus the margin. The margin is wider than the local obstacle
# window (sim.motion.navigation.LOCAL_MARGIN_M), so walls beside a planned path never stop a robot.
PLANNING_MARGIN_M = 0.10
RECT_TURNING_ALLOWANCE_M = 0.10
# YIELD (ours, on top of the paper's 0.7 m): the side-step is lengthened, as far as the room
# allows, when 0.7 m would leave less than this gap between the yielding robot and the passing
# robot's swept footprint (the contact guard's distance plus the arrival tolerance of the move).
YIELD_LATERAL_GAP_M = CONTACT_GUARD_M + ARRIVAL_TOLERANCE_M
YIELD_EXTENSION_STEP_M = 0.05
# An idle robot within a busy robot's remaining path (ours) moves to the nearest free spot this
# far beyond both footprints from that path, searched in rings up to MAKE_WAY_MAX_M away.
MAKE_WAY_CLEARANCE_M = 0.2
MAKE_WAY_STEP_M = 0.25
MAKE_WAY_MAX_M = 3.0
MAKE_WAY_TIMEOUT_S = 20.0
# A robot in the way is planned around with this much room beyond its footprint.
BLOCKED_ROBOT_MARGIN_M = 0.15
TASK_STATES = ("NAVIGATE_TO_GOAL", "YIELD", "PASS", "EXECUTING_GOAL")
HOLD_STATES = ("WAIT_FOR_GOAL", "EXECUTING_GOAL", "PASS", "PAUSED", "EMERGENCY_STOP")


def _distance_to_polyline(x: float, y: float, pts: np.ndarray) -> float:
    """Distance from (x, y) to the polyline `pts` (M, 2) [m]; inf for an empty one."""
    if len(pts) == 0:
        return math.inf
    if len(pts) == 1:
        return math.hypot(x - pts[0][0], y - pts[0][1])
    a, b = pts[:-1], pts[1:]
    ab = b - a
    l2 = np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-18)
    t = np.clip(((x - a[:, 0]) * ab[:, 0] + (y - a[:, 1]) * ab[:, 1]) / l2, 0.0, 1.0)
    return float(np.hypot(a[:, 0] + t * ab[:, 0] - x, a[:, 1] + t * ab[:, 1] - y).min())


def planning_radius_m(model) -> float:
    """The disc the global planner keeps clear of walls (before PLANNING_MARGIN_M) [m]."""
    if model.footprint.is_circle:
        return model.radius_m
    return model.inscribed_radius_m + RECT_TURNING_ALLOWANCE_M


@dataclass
class _RobotRuntime:
    name: str
    nav: RobotNavigator
    index: int  # row in the physics arrays
    seen_state: str = "WAIT_FOR_GOAL"
    seen_task_id: int | None = None
    next_scan_s: float = 0.0
    obstacles: ObstacleView = ObstacleView()  # from the last scan (see sim.motion.local_obstacles)
    scanned_at_odometer_m: float = 0.0
    odometer_m: float = 0.0
    scan_cast: np.ndarray | None = None  # the last scan's rays as cast ...
    scan_mask: np.ndarray | None = None  # ... and which of the lidar's rays they were (None: all)
    yield_blocked: bool = False
    making_way_for: str | None = None  # an idle robot moving off a busy robot's path (ours)
    making_way_since_s: float = 0.0
    last_replan_key: tuple | None = None  # where it was and what blocked it at its last re-plan

    @property
    def ranges(self) -> np.ndarray | None:
        """The last scan's ranges, one per lidar ray (NaN: not cast)."""
        return None if self.scan_cast is None else RayBatch.expand(self.scan_cast, self.scan_mask)


class Engine:
    """A deterministic simulation of one scenario. Construct and step it in one thread."""

    def __init__(self, scenario: Scenario, *, store: TaskStore | None = None, seed: int | None = None,
                 traffic_rules: bool | None = None, max_sim_time_s: float | None = None) -> None:
        overrides = {k: v for k, v in (("seed", seed), ("traffic_rules", traffic_rules),
                                         ("max_sim_time_s", max_sim_time_s)) if v is not None}
        self.scenario = scenario.with_options(**overrides) if overrides else scenario
        opts = self.scenario.options
        self.rng = np.random.default_rng(opts.seed)
        world = resolve_world(self.scenario)
        starts = self._jittered_starts(world)
        self._commands: queue.Queue[tuple[Any, Future]] = queue.Queue()
        self._lidar_robots: frozenset[str] = frozenset()
        self.sim_time_s = 0.0
        self.step_index = 0
        self._events: list[dict[str, Any]] = []
        self._all_events_count = 0
        self._changed_task_ids: set[int] = set()
        self.emergency_stop = False

        self.fleet = Fleet(world.fleet_config(self.scenario.robots), store, preempt=opts.preempt)
        graph = next(iter(self.fleet.robots.values())).graph()
        self.world = WorldInfo(**{**world.__dict__, "start_poses": starts, "physics_dt_s": PHYSICS_DT_S,
                                  "state_graph": graph})
        self._store_was_empty = not self.fleet.manager.tasks()
        self._schedule = self._schedule_tasks() if self._store_was_empty else []

        self.physics = PhysicsWorld(rectangles_world(world.grid), timestep_s=PHYSICS_DT_S)
        self.lidar = LidarScanner(self.physics)
        planners: dict[float, GridPlanner] = {}
        self.robots: dict[str, _RobotRuntime] = {}
        for i, (name, model) in enumerate(world.robot_models.items()):
            radius = round(planning_radius_m(model), 3)
            if radius not in planners:
                planners[radius] = GridPlanner(world.grid, robot_radius_m=radius, margin_m=PLANNING_MARGIN_M)
            x, y, yaw = starts[name]
            self.physics.add_robot(name, model, x, y, yaw)
            self.robots[name] = _RobotRuntime(name, RobotNavigator(name, model, planners[radius]), i)
        # Every station's cost-to-go field is built now, not on a robot's first trip there: a
        # field costs ~25 ms of C code that holds the GIL, which would stall the console's GUI
        # thread mid-run and make planning latency jumpy; afterwards a plan takes ~1-2 ms.
        t0 = time.perf_counter()
        goals = [(st.x_m, st.y_m) for st in world.stations.values()]
        for planner in planners.values():
            planner.warm(goals)
        self.planner_warmup_s = time.perf_counter() - t0
        self._names = list(self.robots)
        self._body_ids = {n: self.physics.body_id(n) for n in self._names}
        self._robot_body_list = list(self._body_ids.values())
        self._ray_units: dict[str, tuple[np.ndarray, np.ndarray]] = {}
        self._forward_cones: dict[str, np.ndarray] = {}
        self._max_body_id = max(self._robot_body_list + self.physics.wall_body_ids + [0])
        self._obstacle_specs = {n: dataclasses.replace(m.lidar, range_m=min(m.lidar.range_m, OBSTACLE_CHECK_RANGE_M))
                                for n, m in world.robot_models.items()}
        self.coordinator = TrafficCoordinator(enabled=opts.traffic_rules)

        self.metrics = RunMetrics(tuple(self._names))
        m = self.metrics  # (aliases until the stages own them)
        self.path_length_m, self.task_path_length_m = m.path_length_m, m.task_path_length_m
        self.state_time_s, self.state_entries, self.yields, self.passes = m.state_time_s, m.state_entries, m.yields, m.passes
        self.events_log: list[dict[str, Any]] = []  # everything, for events.jsonl
        self._wall_t0 = time.perf_counter()
        self._rtf_mark = (self._wall_t0, 0.0)
        self._rtf = 0.0

        for name, machine in self.fleet.robots.items():
            machine.add_listener(lambda change, n=name: self._on_state_change(n, change))
            self.robots[name].seen_state = machine.state
        self.fleet.manager.subscribe(self._on_fleet_event)
        self._open_task_ids: set[int] = set()  # tasks not yet completed, cancelled or failed
        for task in self.fleet.manager.tasks():
            self._changed_task_ids.add(task.id)
            if not task.status.is_final:
                self._open_task_ids.add(task.id)

    @classmethod
    def from_file(cls, scenario_path: str | Path, *, db_path: str | Path | None = None, **overrides) -> Engine:
        scenario = load_scenario(scenario_path)
        store = TaskStore(db_path) if db_path is not None else None
        return cls(scenario, store=store, **overrides)

    # ------------------------------------------------------------------ set-up helpers
    def _jittered_starts(self, world: WorldInfo) -> dict[str, tuple[float, float, float]]:
        starts = dict(world.start_poses)
        if self.scenario.options.seed == 0:
            return starts
        for name, (x, y, yaw) in starts.items():
            radius = world.robot_models[name].inscribed_radius_m
            for _ in range(20):
                dx, dy = self.rng.uniform(-START_JITTER_M, START_JITTER_M, size=2)
                if world.grid.footprint_free(x + dx, y + dy, radius):
                    starts[name] = (float(x + dx), float(y + dy), yaw)
                    break
        return starts

    def _schedule_tasks(self) -> list[tuple[float, int, ScheduledTask]]:
        jitter = self.scenario.options.seed != 0
        out = []
        for i, task in enumerate(self.scenario.tasks):
            at = task.at_s + (float(self.rng.uniform(0.0, RELEASE_JITTER_S)) if jitter else 0.0)
            out.append((at, i, task))
        out.sort(key=lambda item: (item[0], item[1]))
        return out

    # ------------------------------------------------------------------ thread-safe API
    def submit(self, command: cmds.Command) -> Future:
        """Queue an operator command (any thread); applied at the start of the next step."""
        future: Future = Future()
        self._commands.put((command, future))
        return future

    def set_lidar_robots(self, names: set[str] | frozenset[str]) -> None:
        """Robots whose lidar rays go into snapshots (any thread; an atomic reference swap)."""
        self._lidar_robots = frozenset(names)

    # ------------------------------------------------------------------ owner-thread API
    def all_tasks(self) -> list[Task]:
        return self.fleet.manager.tasks()

    @property
    def finished(self) -> bool:
        """Every task reached a final status and no scheduled task is left to release."""
        return not self._schedule and not self._open_task_ids

    @property
    def timed_out(self) -> bool:
        return self.sim_time_s >= self.scenario.options.max_sim_time_s - 1e-9

    def step(self, dt_s: float) -> Snapshot:
        """Advance by `dt_s` sim seconds (whole physics steps, at least one) and return a snapshot.

        `step(0)` applies the queued commands without advancing time (a paused console)."""
        if dt_s <= 0.0:
            self._apply_commands()
            self.fleet.tick(self.sim_time_s)
            return self.snapshot()
        steps = max(1, int(round(dt_s / PHYSICS_DT_S)))
        for _ in range(steps):
            self._physics_step()
        return self.snapshot()

    def run(self, *, progress=None, progress_every_s: float = 10.0) -> None:
        """Run until finished or `max_sim_time`; `progress(engine)` is called every few sim seconds."""
        next_report = progress_every_s
        while not self.finished and not self.timed_out:
            self._physics_step()
            if progress is not None and self.sim_time_s >= next_report:
                progress(self)
                next_report += progress_every_s
        if progress is not None:
            progress(self)

    def close(self) -> None:
        self.physics.close()
        store = getattr(self.fleet.manager, "store", None)
        if store is not None and hasattr(store, "close"):
            store.close()

    # ------------------------------------------------------------------ the step
    def _physics_step(self) -> None:
        now = self.sim_time_s
        self._apply_commands()
        self._release_scheduled(now)
        self.fleet.tick(now)
        poses = self.physics.pose_array()
        for name in self._names:
            self._sync_navigation(name, poses, now)
        self._scan_lidars(poses, now)
        if self.coordinator.enabled and self.step_index % RULES_EVERY_STEPS == 0:
            self._apply_traffic_rules(poses, now)
        commands: list = [None] * len(self._names)
        arrivals = []
        pose_rows = poses.tolist()  # plain floats: the controllers' scalar arithmetic is faster on them
        for name in self._names:
            rt = self.robots[name]
            pose = tuple(pose_rows[rt.index])
            # (a holding robot brakes whatever it sees: no view needed)
            view = rt.obstacles if rt.nav.mode is NavMode.HOLD else \
                rt.obstacles.driven(rt.odometer_m - rt.scanned_at_odometer_m)
            vel, done = rt.nav.command(pose, PHYSICS_DT_S, view)
            commands[rt.index] = (vel.vx_mps, vel.vy_mps, vel.wz_radps)
            if done and rt.nav.mode is NavMode.GOAL:
                arrivals.append(name)
        self.physics.set_velocity_commands(np.array(commands, dtype=float).reshape(-1, 3))
        self.physics.step()
        self.step_index += 1
        self.sim_time_s = self.step_index * PHYSICS_DT_S
        new_poses = self.physics.pose_array()
        moved = np.hypot(new_poses[:, 0] - poses[:, 0], new_poses[:, 1] - poses[:, 1]).tolist()
        for name in self._names:
            rt = self.robots[name]
            d = moved[rt.index]
            rt.odometer_m += d
            self.path_length_m[name] += d
            machine = self.fleet.robots[name]
            self.state_time_s[name][machine.state] += PHYSICS_DT_S
            task_id = machine.current_task_id
            if task_id is not None:
                self.task_path_length_m[task_id] += d
        for contact in self.physics.new_contacts():
            self._record_contact(contact)
        for name in arrivals:
            if self.fleet.robots[name].state == "NAVIGATE_TO_GOAL":
                self.robots[name].nav.clear_goal()
                self.fleet.robots[name].arrived()
        for name in self._names:
            self._watch_progress(name, tuple(new_poses[self.robots[name].index]))

    def _apply_commands(self) -> None:
        while True:
            try:
                command, future = self._commands.get_nowait()
            except queue.Empty:
                return
            if not future.set_running_or_notify_cancel():
                continue
            try:
                future.set_result(self._apply(command))
            except TaskRejected as exc:
                future.set_exception(exc)
            except Exception as exc:  # a bug must not kill the loop; the caller sees it
                log.exception("command %r failed", command)
                future.set_exception(exc)

    def _apply(self, command: cmds.Command) -> Task | None:
        m = self.fleet.manager
        if isinstance(command, cmds.AssignTask):
            return m.assign(command.robot, command.station, command.priority, command.task_type,
                            command.wait_time_s)
        if isinstance(command, cmds.CancelTask):
            return m.cancel(command.task_id)
        if isinstance(command, cmds.Reprioritise):
            return m.reprioritise(command.task_id, command.priority)
        if isinstance(command, cmds.PauseRobot):
            m.pause_robot(command.robot)
        elif isinstance(command, cmds.ResumeRobot):
            m.resume_robot(command.robot)
        elif isinstance(command, cmds.EmergencyStop):
            m.emergency_stop()
        elif isinstance(command, cmds.ReleaseEmergencyStop):
            m.release_emergency_stop()
        else:
            raise TypeError(f"unknown command {command!r}")
        return None

    def _release_scheduled(self, now: float) -> None:
        while self._schedule and self._schedule[0][0] <= now + 1e-9:
            _, _, t = self._schedule.pop(0)
            self.fleet.manager.assign(t.robot, t.goal, t.priority, t.task_type, t.wait_time_s)

    # ------------------------------------------------------------------ navigation per state
    def _sync_navigation(self, name: str, poses: np.ndarray, now: float) -> None:
        rt = self.robots[name]
        machine = self.fleet.robots[name]
        state = machine.state
        task_id = machine.current_task_id
        entered = state != rt.seen_state
        if state == "NAVIGATE_TO_GOAL" and task_id is not None:
            if task_id != rt.nav.task_id or rt.nav.mode is not NavMode.GOAL:
                pose = tuple(poses[rt.index])
                goal_id = machine.current_goal_id
                if task_id != rt.nav.task_id:
                    station = self.world.stations[goal_id]
                    ok = rt.nav.set_goal(task_id, (station.x_m, station.y_m), pose, now)
                else:
                    ok = rt.nav.resume_goal(pose, now)
                if not ok:
                    self._fail(name, f"no path to station {goal_id!r} from ({pose[0]:.2f}, {pose[1]:.2f})")
        elif state == "YIELD":
            if entered:
                self._start_yield(name, tuple(poses[rt.index]))
        elif state == "WAIT_FOR_GOAL" and rt.making_way_for is not None:
            if rt.nav.mode is NavMode.SIDESTEP and now - rt.making_way_since_s > MAKE_WAY_TIMEOUT_S:
                rt.nav.hold()  # could not get there: stay where it is
        else:
            if state == "WAIT_FOR_GOAL" or task_id != rt.nav.task_id:
                rt.nav.clear_goal()
            else:
                rt.nav.hold()
        if state != "WAIT_FOR_GOAL":
            rt.making_way_for = None
        rt.seen_state = machine.state
        rt.seen_task_id = task_id

    def _fail(self, name: str, reason: str) -> None:
        log.info("%s: task failed: %s", name, reason)
        self.robots[name].nav.clear_goal()
        self.coordinator.forget(name)
        self.fleet.robots[name].fail(reason)

    def _start_yield(self, name: str, pose: tuple[float, float, float]) -> None:
        rt = self.robots[name]
        gw = self.coordinator.giving_way(name)
        other = gw.other if gw else self.fleet.robots[name].giving_way_to
        if other is None:
            rt.nav.hold()
            return
        orr = self.robots[other]
        op = tuple(self.physics.pose_array()[orr.index].tolist())
        hpr_pose = Pose(op[0], op[1], orr.nav.motion_yaw(op))
        lpr_pose = Pose(pose[0], pose[1], rt.nav.motion_yaw(pose))
        radius = rt.nav.model.bounding_radius_m
        poses = self.physics.pose_array()

        def is_free(x: float, y: float) -> bool:
            return self.world.grid.footprint_free(x, y, radius) and self._clear_of_robots(name, x, y, radius, poses)

        target = yield_target(lpr_pose, hpr_pose, is_free)
        if target is None:
            rt.yield_blocked = True
            self._emit({"t": self.sim_time_s, "robot": name, "event": "yield_blocked", "other": other})
            rt.nav.hold()
            return
        # Lengthen the side-step if 0.7 m would not clear the passing robot's footprint.
        needed = orr.nav.half_width_m + radius + YIELD_LATERAL_GAP_M
        side = 1.0 if target.side == "left" else -1.0
        lateral_now = side * (-(pose[0] - op[0]) * math.sin(hpr_pose.yaw) + (pose[1] - op[1]) * math.cos(hpr_pose.yaw))
        extra = needed - (lateral_now + math.hypot(target.x - pose[0], target.y - pose[1]))
        tx, ty = target.x, target.y
        while extra > 1e-9:  # the longest extension up to `extra` that still leaves room
            ex, ey = tx + extra * math.cos(target.yaw), ty + extra * math.sin(target.yaw)
            if is_free(ex, ey):
                tx, ty = ex, ey
                break
            extra -= YIELD_EXTENSION_STEP_M
        rt.yield_blocked = False
        rt.nav.start_sidestep(pose, (tx, ty))

    def _clear_of_robots(self, name: str, x: float, y: float, radius: float, poses: np.ndarray) -> bool:
        """Whether a disc of `radius` at (x, y) stays off every other robot's footprint circle."""
        for other, rt in self.robots.items():
            if other == name:
                continue
            ox, oy = poses[rt.index][0], poses[rt.index][1]
            if math.hypot(ox - x, oy - y) < radius + rt.nav.model.bounding_radius_m:
                return False
        return True

    # ------------------------------------------------------------------ sensing
    def _scan_lidars(self, poses: np.ndarray, now: float) -> None:
        shown = self._lidar_robots
        # A robot standing still with nowhere to go needs no obstacle check (PERF-NOTES: rays set
        # the pace); one whose rays the console shows keeps scanning.
        due = [rt for rt in self.robots.values() if now + 1e-9 >= rt.next_scan_s
               and (rt.nav.mode is not NavMode.HOLD or rt.nav.velocity.speed_mps > 0.0 or rt.name in shown)]
        if not due:
            return
        names = [rt.name for rt in due]
        specs = [rt.nav.model.lidar if rt.name in shown else self._obstacle_specs[rt.name] for rt in due]
        rows = poses.tolist()
        directions = [self._motion_direction_robot_frame(rt, tuple(rows[rt.index])) for rt in due]
        # Rays pointing behind the direction of motion cannot change the checks below; they are
        # cast only for a robot on screen.
        masks = [None if rt.name in shown else self._ray_cone(rt.nav.model, d) for rt, d in zip(due, directions)]
        batch = self.lidar.cast(names, specs, poses[[rt.index for rt in due]], masks)
        kinds = np.zeros(self._max_body_id + 2, dtype=np.int8)  # index -1 (no hit) is the last
        kinds[self._robot_body_list] = HIT_ROBOT
        kinds = kinds[batch.bodies]
        bounds = batch.bounds()
        aside = self._standing_aside()
        for i, rt in enumerate(due):
            rt.next_scan_s = now + 1.0 / rt.nav.model.lidar.rate_hz
            a, b = bounds[i], bounds[i + 1]
            rt.scan_cast, rt.scan_mask = batch.ranges[a:b], masks[i]
            rt.scanned_at_odometer_m = rt.odometer_m
            for body in aside.get(rt.name, ()):
                seg = kinds[a:b]
                seg[batch.bodies[a:b] == body] = HIT_STANDING_ASIDE
        views = assess_scans([rt.nav.model for rt in due], directions, batch.ranges, batch.angles, kinds,
                             [spec.range_m for spec in specs], batch.counts.tolist())
        for rt, view in zip(due, views):
            rt.obstacles = view

    def _ray_cone(self, model, direction_rad: float) -> np.ndarray:
        """The rays of `model`'s lidar within OBSTACLE_CONE_RAD of `direction_rad` (robot frame)."""
        if direction_rad == 0.0:  # a differential robot's, every scan: the same cone
            cone = self._forward_cones.get(model.name)
            if cone is None:
                cone = self._forward_cones[model.name] = self._cone(model, 0.0)
                cone.setflags(write=False)
            return cone
        return self._cone(model, direction_rad)

    def _cone(self, model, direction_rad: float) -> np.ndarray:
        unit = self._ray_units.get(model.name)
        if unit is None:
            a = lidar_angles(model.lidar)
            unit = self._ray_units[model.name] = (np.cos(a), np.sin(a))
        return unit[0] * math.cos(direction_rad) + unit[1] * math.sin(direction_rad) >= math.cos(OBSTACLE_CONE_RAD) - 1e-9

    def _standing_aside(self) -> dict[str, list[int]]:
        """robot -> body ids of the robots standing aside for it: in PASS for it, or in YIELD for
        it with the side-step done (while still manoeuvring, a yielding robot is braked for)."""
        out: dict[str, list[int]] = defaultdict(list)
        for other in self._names:
            rt = self.robots[other]
            machine = self.fleet.robots[other]
            aside = rt.nav.sidestep_done and rt.nav.mode is NavMode.HOLD
            target = machine.giving_way_to
            if target is not None and self._gives_way_to(other, target) and (machine.state == "PASS" or aside):
                out[target].append(self._body_ids[other])
            if rt.making_way_for is not None and aside:
                out[rt.making_way_for].append(self._body_ids[other])
        return out

    def _motion_direction_robot_frame(self, rt: _RobotRuntime, pose) -> float:
        if rt.nav.model.drive is Drive.DIFFERENTIAL:
            return 0.0
        return rt.nav.motion_yaw(pose) - pose[2]

    # ------------------------------------------------------------------ traffic rules
    def _views(self, poses: np.ndarray) -> list[RobotView]:
        views = []
        rows = poses.tolist()
        for name in self._names:
            rt = self.robots[name]
            machine = self.fleet.robots[name]
            pose = tuple(rows[rt.index])
            views.append(RobotView(name, pose[0], pose[1], rt.nav.motion_yaw(pose), machine.state,
                                   machine.priority, rt.nav.remaining_m(pose), rt.nav.model.bounding_radius_m))
        return views

    def _apply_traffic_rules(self, poses: np.ndarray, now: float) -> None:
        for d in self.coordinator.update(now, self._views(poses)):
            machine = self.fleet.robots[d.robot]
            if d.action == "yield":
                machine.yield_to(d.other, d.other_priority)
                self.yields[d.robot] += 1
            elif d.action == "pass":
                machine.pass_for(d.other, d.other_priority)
                self.passes[d.robot] += 1
            else:
                machine.clear()
            self._sync_navigation(d.robot, poses, now)
        self._idle_robots_make_way(poses, now)

    def _idle_robots_make_way(self, poses: np.ndarray, now: float) -> None:
        """An idle robot gives way to every busy one (paper Sect. 4.2). It has no task, so its
        state machine stays in WAIT_FOR_GOAL (the paper's YIELD is a TASK sub-state); the engine
        moves it to the nearest free spot clear of the busy robot's remaining path instead, and
        says so in the events (`make_way`)."""
        # Nothing below changes a state or a busy robot's path: the busy robots are found once.
        busy_robots = [(other, self.robots[other]) for other in self._names
                       if self.fleet.robots[other].state == "NAVIGATE_TO_GOAL" and self.robots[other].nav.path is not None]
        if not busy_robots:
            return
        rows = poses.tolist()
        for name in self._names:
            rt = self.robots[name]
            if self.fleet.robots[name].state != "WAIT_FOR_GOAL" or rt.making_way_for is not None and \
                    rt.nav.mode is NavMode.SIDESTEP:
                continue
            pose = tuple(poses[rt.index])
            for other, busy in busy_robots:
                if other == name:
                    continue
                bx, by = rows[busy.index][0], rows[busy.index][1]
                if math.hypot(bx - pose[0], by - pose[1]) > YIELD_TRIGGER_DISTANCE_M:
                    continue
                path = busy.nav.follower.remaining_points(bx, by)
                need = rt.nav.model.bounding_radius_m + busy.nav.half_width_m + MAKE_WAY_CLEARANCE_M
                if _distance_to_polyline(pose[0], pose[1], path) >= need:
                    continue
                spot = self._free_spot_off(name, pose, path, need)
                rt.making_way_for, rt.making_way_since_s = other, now
                self._emit({"t": round(now, 6), "robot": name, "event": "make_way", "other": other,
                            "to": None if spot is None else [round(spot[0], 3), round(spot[1], 3)]})
                if spot is not None:
                    rt.nav.start_sidestep(pose, spot)
                break

    def _free_spot_off(self, name: str, pose, path: np.ndarray, need_m: float) -> tuple[float, float] | None:
        """The nearest free spot (rings of MAKE_WAY_STEP_M up to MAKE_WAY_MAX_M) at least `need_m`
        from `path`, reachable in a straight line."""
        radius = self.robots[name].nav.model.bounding_radius_m
        grid = self.world.grid
        poses = self.physics.pose_array()
        for k in range(1, int(MAKE_WAY_MAX_M / MAKE_WAY_STEP_M) + 1):
            r = k * MAKE_WAY_STEP_M
            for j in range(16):
                a = j * math.pi / 8.0
                x, y = pose[0] + r * math.cos(a), pose[1] + r * math.sin(a)
                if _distance_to_polyline(x, y, path) < need_m:
                    continue
                if not all(grid.footprint_free(pose[0] + f * (x - pose[0]), pose[1] + f * (y - pose[1]), radius)
                           for f in (0.5, 1.0)):
                    continue
                if self._clear_of_robots(name, x, y, radius, poses):
                    return x, y
        return None

    def _watch_progress(self, name: str, pose) -> None:
        rt = self.robots[name]
        verdict = rt.nav.progress(pose, self.sim_time_s)
        if verdict == "replan":
            # Paper Sect. 4.2: a higher-priority robot does not change its plan because of a
            # lower-priority one; robots giving way to this one are left out, unless the one
            # giving way found no room to side-step.
            path = rt.nav.follower.remaining_points(pose[0], pose[1])
            reach = rt.nav.planner.robot_radius_m + PLANNING_MARGIN_M
            blocked = [b for other, b in self._robots_near(name, pose, 3.0)
                       if not self._gives_way_to(other, name)
                       and _distance_to_polyline(b[0], b[1], path) < b[2] + reach]
            # The same robots in the same places around a robot that has not moved would give the
            # same detour again: a blocked search costs ~10-25 ms, so it is not repeated.
            key = (round(pose[0], 1), round(pose[1], 1),
                   tuple(sorted((round(x, 1), round(y, 1)) for x, y, _ in blocked)))
            if key == rt.last_replan_key:
                rt.nav.postpone_replan(self.sim_time_s)
                return
            rt.last_replan_key = key
            rt.nav.replan(pose, self.sim_time_s, blocked or None, reset_progress=False)
        elif verdict == "fail":
            self._fail(name, f"stuck: no progress towards the station for {rt.nav.stalled_s(self.sim_time_s):.0f} s")

    def _gives_way_to(self, robot: str, other: str) -> bool:
        machine = self.fleet.robots[robot]
        return (machine.state in ("YIELD", "PASS") and machine.giving_way_to == other
                and not self.robots[robot].yield_blocked)

    def _robots_near(self, name: str, pose, radius_m: float) -> list[tuple[str, tuple[float, float, float]]]:
        """(name, (x, y, radius)) of the other robots within `radius_m` of `pose`."""
        poses = self.physics.pose_array()
        out = []
        for other, rt in self.robots.items():
            if other == name:
                continue
            ox, oy = float(poses[rt.index][0]), float(poses[rt.index][1])
            if math.hypot(ox - pose[0], oy - pose[1]) <= radius_m:
                out.append((other, (ox, oy, rt.nav.model.bounding_radius_m + BLOCKED_ROBOT_MARGIN_M)))
        return out

    # ------------------------------------------------------------------ events
    def _emit(self, record: dict[str, Any]) -> None:
        self._events.append(record)
        self.events_log.append(record)

    def _on_state_change(self, name: str, change) -> None:
        self.state_entries[name][change.dest] += 1
        machine = self.fleet.robots[name]
        other = machine.giving_way_to if change.dest in ("YIELD", "PASS") else None
        self._emit({"t": round(self.sim_time_s, 6), "robot": name, "event": "state", "from": change.source,
                    "to": change.dest, "other": other, "trigger": change.trigger})

    def _on_fleet_event(self, event: FleetEvent) -> None:
        if event.kind == "emergency_stop":
            self.emergency_stop = True
        elif event.kind == "emergency_released":
            self.emergency_stop = False
        if event.task is None:
            return
        self._changed_task_ids.add(event.task.id)
        if event.task.status.is_final:
            self._open_task_ids.discard(event.task.id)
        else:
            self._open_task_ids.add(event.task.id)
        if event.kind in ("assigned", "started", "completed", "cancelled", "failed", "preempted", "restored",
                          "arrived", "reprioritised"):
            self._emit({"t": round(self.sim_time_s, 6), "robot": event.task.robot_name, "event": "task",
                        "task": event.task.id, "status": event.task.status.value, "kind": event.kind})

    @property
    def robot_robot_collisions(self) -> int:
        return self.metrics.robot_robot_collisions

    @property
    def robot_wall_collisions(self) -> int:
        return self.metrics.robot_wall_collisions

    def _record_contact(self, contact) -> None:
        self.metrics.record_contact(contact[0] == "robot")
        if contact[0] == "robot":
            self._emit({"t": round(self.sim_time_s, 6), "event": "collision", "robots": [contact[1], contact[2]]})
        else:
            self._emit({"t": round(self.sim_time_s, 6), "event": "collision", "robots": [contact[1]], "wall": True})

    # ------------------------------------------------------------------ snapshots
    def snapshot(self) -> Snapshot:
        poses = self.physics.pose_array()
        manager = self.fleet.manager
        lidar_names = self._lidar_robots
        robots = []
        for name in self._names:
            rt = self.robots[name]
            machine = self.fleet.robots[name]
            model = rt.nav.model
            x, y, yaw = (float(v) for v in poses[rt.index])
            task = machine.current_task
            path: tuple = ()
            if rt.nav.path is not None and rt.nav.mode is not NavMode.HOLD:
                path = ((x, y),) + tuple(map(tuple, rt.nav.follower.remaining_points(x, y).tolist()))
            ranges = angles = None
            if name in lidar_names and rt.ranges is not None:
                ranges = tuple(rt.ranges.tolist())
                angles = tuple(lidar_angles(model.lidar).tolist())
            footprint = model.footprint.as_tuple()
            robots.append(RobotSnapshot(
                name=name, model=model.name, x_m=x, y_m=y, yaw_rad=yaw, speed_mps=rt.nav.velocity.speed_mps,
                footprint=footprint, state=machine.state, state_since_s=machine.state_since_s,
                task_id=task.id if task else None, task_priority=task.priority if task else None,
                goal_id=task.goal_id if task else None, path_xy=path,
                giving_way_to=machine.giving_way_to, giving_way_priority=machine.giving_way_priority,
                path_length_m=self.path_length_m[name], queue_ids=tuple(t.id for t in manager.queue(name)),
                lidar_ranges_m=ranges, lidar_angles_rad=angles))
        updates = tuple(manager.task(i) for i in sorted(self._changed_task_ids))
        self._changed_task_ids.clear()
        events = tuple(self._events)
        self._events = []
        wall = time.perf_counter()
        w0, s0 = self._rtf_mark
        if wall - w0 > 0.25:
            self._rtf = (self.sim_time_s - s0) / (wall - w0)
            self._rtf_mark = (wall, self.sim_time_s)
        return Snapshot(sim_time_s=self.sim_time_s, step_index=self.step_index, robots=tuple(robots),
                        task_updates=updates, events=events, emergency_stop=self.emergency_stop,
                        robot_robot_collisions=self.robot_robot_collisions,
                        robot_wall_collisions=self.robot_wall_collisions, finished=self.finished,
                        real_time_factor=self._rtf)
