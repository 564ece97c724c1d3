"""The driving stage: each robot's drive follows its state machine, gets its velocity command,
reports arrival, and is watched for progress towards its station.

Per state: NAVIGATE_TO_GOAL plans (a new task) or re-plans (back from YIELD/PASS/pause) to the
station; entering YIELD starts the side-step; an idle robot making way keeps moving aside; every
other state holds (EXECUTING_GOAL, PASS, PAUSED, EMERGENCY_STOP) or drops the goal (idle).
"""

from __future__ import annotations

import logging
import math
from collections.abc import Sequence

import numpy as np

from fsm.robot_states import RobotState
from sim.engine.run_metrics import RunMetrics
from sim.engine.sensing import ObstacleSensing
from sim.motion.clearance import ClearanceMap, robot_width_m
from sim.motion.navigation import NavMode
from sim.motion.sim_robot import SimRobot
from sim.traffic.traffic_stage import TrafficStage
from sim.world.world_info import WorldInfo

log = logging.getLogger(__name__)

HOME_TOLERANCE_M = 0.5  # an idle robot this near its home stays where it is
HOME_RETRY_S = 10.0  # an idle robot that found no way home tries again after this long
HOME_AFTER_IDLE_S = 10.0  # a robot whose task ended goes home once it has been idle this long


def _pose(poses: np.ndarray, row: int) -> tuple[float, float, float]:
    x, y, yaw = poses[row].tolist()
    return x, y, yaw


class NavigationStage:
    """Owns what each robot's drive last saw of its machine (state and task)."""

    def __init__(self, robots: Sequence[SimRobot], world: WorldInfo, traffic: TrafficStage,
                 sensing: ObstacleSensing, planning_margin_m: float, metrics: RunMetrics,
                 homes: dict[str, tuple[float, float]] | None = None) -> None:
        self._robots = list(robots)
        self._by_name = {r.name: r for r in robots}
        self._world = world
        self._traffic = traffic
        self._sensing = sensing
        self._margin_m = planning_margin_m
        self._metrics = metrics
        self._seen_state = {r.name: r.machine.state for r in robots}
        # ... and how many changes its machine had made then: a robot can leave YIELD and enter it
        # again, for another robot, between two syncs (hospital soak 90210 #135)
        self._seen_changes = {r.name: len(r.machine.history) for r in robots}
        # where each robot was, and what blocked it, at its last re-plan
        self._last_replan_key: dict[str, tuple[object, ...]] = {}
        self._homes = dict(homes or {})
        self._homing: set[str] = set()
        self._home_retry_s: dict[str, float] = {}
        self._idle_since: dict[str, float | None] = {}
        self._goal_of: dict[str, str] = {}  # the station each robot's drive was last sent to
        self._clearance: ClearanceMap | None = None  # robots that had a task: idle since (None: busy)

    # ---- react to states -------------------------------------------------------------------------
    def sync_all(self, poses: np.ndarray, now_s: float) -> None:
        for r in self._robots:
            self.sync(r.name, poses, now_s)

    def sync(self, name: str, poses: np.ndarray, now_s: float) -> None:
        """Bring robot `name`'s drive in line with its state machine."""
        r = self._by_name[name]
        machine, nav = r.machine, r.nav
        state = machine.state
        task_id = machine.current_task_id
        entered = state != self._seen_state[name] or len(machine.history) != self._seen_changes[name]
        making_way = self._traffic.making_way_for(name)
        if state == RobotState.NAVIGATE_TO_GOAL and task_id is not None:
            goal_id = machine.current_goal_id
            assert goal_id is not None  # a task always has a station
            # a new task, or the same task with a new station (a secure item going back to its origin)
            new_goal = task_id != nav.task_id or goal_id != self._goal_of.get(name)
            if new_goal or nav.mode is not NavMode.GOAL:
                pose = _pose(poses, r.index)
                if new_goal:
                    station = self._world.stations[goal_id]
                    ok = nav.set_goal(task_id, (station.x_m, station.y_m), pose, now_s)
                    self._goal_of[name] = goal_id
                else:
                    ok = nav.resume_goal(pose, now_s)
                if not ok:
                    self.fail(name, self._no_path_reason(r, goal_id, pose))
        elif state == RobotState.YIELD:
            if entered:
                self._traffic.start_yield(name, _pose(poses, r.index), now_s)
        elif state == RobotState.WAIT_FOR_GOAL:
            if making_way is None and name not in self._homing:
                if nav.goal_xy is not None or nav.mode is not NavMode.HOLD:
                    nav.clear_goal()
                self._go_home(r, poses, now_s)
            elif name in self._homing and nav.mode is NavMode.HOLD:
                self._homing.discard(name)  # home (or as near as it got)
        else:
            if task_id != nav.task_id:
                nav.clear_goal()
            else:
                nav.hold()
        if state != RobotState.WAIT_FOR_GOAL:
            self._homing.discard(name)
            self._idle_since[name] = None
        elif self._seen_state[name] != RobotState.WAIT_FOR_GOAL and name in self._idle_since:
            self._idle_since[name] = now_s
        self._seen_state[name] = machine.state
        self._seen_changes[name] = len(machine.history)

    def _go_home(self, r: SimRobot, poses: np.ndarray, now_s: float) -> None:
        """An idle robot away from its home (parking spot) drives there."""
        home = self._homes.get(r.name)
        if home is None or now_s < self._home_retry_s.get(r.name, 0.0) or r.machine.holds_returned_item:
            return  # a robot back at the origin with a returned, locked item waits there
        # Only a robot whose task has ended goes home, and not between tasks that follow each
        # other: one that starts idle (a scenario's start at a station) stays until it has work.
        idle_since = self._idle_since.get(r.name)
        if idle_since is None or now_s - idle_since < HOME_AFTER_IDLE_S:
            return
        x, y = float(poses[r.index][0]), float(poses[r.index][1])
        if math.hypot(home[0] - x, home[1] - y) <= HOME_TOLERANCE_M:
            return
        path = r.nav.choose_planner((x, y), home).plan((x, y), home)
        if path is None:
            self._home_retry_s[r.name] = now_s + HOME_RETRY_S
            return
        r.nav.start_route(path.points)
        self._homing.add(r.name)

    def _no_path_reason(self, r: SimRobot, goal_id: str, pose: tuple[float, float, float]) -> str:
        """One line: no path, the robot's width, and the narrowest passage on the widest way there."""
        return f"no path to station {goal_id!r} from ({pose[0]:.2f}, {pose[1]:.2f}): " + \
            self.fit_reason(r, goal_id, pose)

    def fit_reason(self, r: SimRobot, goal_id: str, pose: tuple[float, float, float]) -> str:
        """Why `r` at `pose` does not fit to station `goal_id`: its width, as planned, against the
        narrowest passage on the widest way there (or that there is no free way at all)."""
        station = self._world.stations[goal_id]
        if self._clearance is None:  # one distance transform per run, and only when a plan fails
            self._clearance = ClearanceMap(self._world.grid)
        found = self._clearance.bottleneck((pose[0], pose[1]), (station.x_m, station.y_m))
        if found is None:
            return "no free way there at all"
        width, (x, y) = found
        return (f"the robot is {robot_width_m(r.nav.model):.2f} m wide and is planned "
                f"{2.0 * r.nav.narrowest_planner.robot_radius_m:.2f} m wide; the narrowest passage on the way is "
                f"{width:.2f} m wide at ({x:.2f}, {y:.2f})")

    def fail(self, name: str, reason: str) -> None:
        log.info("%s: task failed: %s", name, reason)
        r = self._by_name[name]
        r.nav.clear_goal()
        self._traffic.forget(name)
        r.machine.fail(reason)

    # ---- drive -----------------------------------------------------------------------------------
    def commands(self, poses: np.ndarray, dt_s: float) -> tuple[np.ndarray, list[str]]:
        """Velocity commands (rows of vx, vy, wz by physics row) and the robots that arrived."""
        commands: list[tuple[float, float, float]] = [(0.0, 0.0, 0.0)] * len(self._robots)
        arrivals = []
        pose_rows = poses.tolist()  # plain floats: the controllers' scalar arithmetic is faster on them
        for r in self._robots:
            pose = tuple(pose_rows[r.index])
            view = self._sensing.state[r.name].view(holding=r.nav.mode is NavMode.HOLD)
            vel, done = r.nav.command(pose, dt_s, view)
            commands[r.index] = (vel.vx_mps, vel.vy_mps, vel.wz_radps)
            if done and r.nav.mode is NavMode.GOAL:
                arrivals.append(r.name)
        return np.array(commands, dtype=float).reshape(-1, 3), arrivals

    def arrive(self, names: list[str]) -> None:
        """The robots reached their station this step: tell their machines."""
        for name in names:
            r = self._by_name[name]
            if r.machine.state == RobotState.NAVIGATE_TO_GOAL:
                r.nav.clear_goal()
                r.machine.arrived()

    # ---- progress watch --------------------------------------------------------------------------
    def watch_progress(self, poses: np.ndarray, now_s: float) -> None:
        for r in self._robots:
            self._watch(r, _pose(poses, r.index), now_s)

    def _watch(self, r: SimRobot, pose: tuple[float, float, float], now_s: float) -> None:
        task_id, state = r.machine.current_task_id, r.machine.state
        goal_m = None
        under_way = state == RobotState.NAVIGATE_TO_GOAL or state.gives_way  # to its station, waits too
        if task_id is not None and r.nav.goal_xy is not None and under_way:
            goal_m = r.nav.goal_distance_m(pose)
            self._metrics.record_goal_distance(task_id, goal_m, now_s)
        verdict = r.nav.progress(pose, now_s, waiting=self._traffic.is_waiting(r.name), goal_m=goal_m)
        if verdict == "replan":
            path = r.nav.remaining_path(pose[0], pose[1])
            reach = r.nav.planner.robot_radius_m + self._margin_m
            blocked = self._traffic.robots_in_the_way(r.name, pose, path, reach)
            # The same robots in the same places around a robot that has not moved would give the
            # same detour again: a blocked search costs ~10-25 ms, so it is not repeated.
            key = (round(pose[0], 1), round(pose[1], 1),
                   tuple(sorted((round(x, 1), round(y, 1)) for x, y, _ in blocked)))
            if key == self._last_replan_key.get(r.name):
                r.nav.postpone_replan(now_s)
                return
            self._last_replan_key[r.name] = key
            r.nav.replan(pose, now_s, blocked or None, reset_progress=False)
        elif verdict == "fail":
            self.fail(r.name, f"stuck: no progress towards the station for {r.nav.stalled_s(now_s):.0f} s")
