"""Per-robot navigation: the move_base stand-in.

A `RobotNavigator` owns one robot's global path (from `GridPlanner`), its path follower (pure
pursuit or holonomic), applies the local obstacle rules (`sim.motion.local_obstacles`: slow down and
stop before anything the lidar sees inside the footprint plus a margin) and the progress watch (no
progress: re-plan around the robots in the way; still none after `STUCK_FAIL_S`: the task fails with
a reason).

Localisation is the simulator's true pose: there is no amcl stand-in, the robot knows where it is.
"""

from __future__ import annotations

import enum
import math
import struct
from dataclasses import dataclass

import numpy as np

from fsm.traffic_rules import wrap_angle
from sim.motion.local_obstacles import (
    CONTACT_GUARD_M,
    STOP_GAP_M,
    TIGHT_GAP_M,
    WALL_CONTACT_GUARD_M,
    WALL_MARGIN_M,
    ObstacleView,
    may_turn,
    speed_limit_mps,
)
from sim.motion.path_follower import AT_REST_MPS, TURN_ON_THE_SPOT_MPS, make_follower
from sim.motion.path_planner import GridPlanner, Path
from sim.motion.wall_escape import ESCAPE_SPEED_MPS, escape_route, has_turning_room
from sim.motion.wall_sweep import DiscWallSweep, WallSweep
from sim.robots.footprint import Drive, Footprint
from sim.robots.robot_model import RobotModel

# Progress watch (ours): re-plan after this long without progress, fail after this long.
PROGRESS_STEP_M = 0.25
STUCK_REPLAN_S = 6.0
STUCK_FAIL_S = 60.0


HELD_AT_REST_S = 0.5  # held at rest by a wall ahead this long, with room around: set off along the path
SET_OFF_DONE_MPS = 0.2  # ... until moving this fast
WALL_HOLD_SLACK_M = 0.05  # a wall this much beyond the stop gap still counts as what holds it
# A round differential robot that a wall ahead holds at rest creeps at most this fast [m/s] the
# straight way to the point its path follower steers at (the next corner, or a little way along a
# path that runs close beside a wall) when that is at most WALL_CREEP_MAX_M [m] away, within
# WALL_CREEP_BEARING_RAD [rad] of its heading, and no robot is nearer than that way plus
# WALL_CREEP_ROBOT_GAP_M [m] (ours)
WALL_CREEP_SPEED_MPS = 0.1
WALL_CREEP_MAX_M = 0.5
WALL_CREEP_BEARING_RAD = 0.35
WALL_CREEP_ROBOT_GAP_M = 0.3


class NavMode(enum.Enum):
    HOLD = "hold"  # stand still (idle, executing, PASS, paused, e-stop, yield done)
    GOAL = "goal"  # follow the global path to the task's station
    SIDESTEP = "sidestep"  # the YIELD manoeuvre: a short move aside


@dataclass
class Velocity:
    vx_mps: float = 0.0  # world frame
    vy_mps: float = 0.0
    wz_radps: float = 0.0

    @property
    def speed_mps(self) -> float:
        return math.hypot(self.vx_mps, self.vy_mps)


class RobotNavigator:
    """Drives one robot: plans, follows, brakes for obstacles, watches progress."""

    def __init__(self, name: str, model: RobotModel, planner: GridPlanner,
                 tight_planner: GridPlanner | None = None) -> None:
        self.name = name
        self.model = model
        # `planner` is the one in use (`choose_planner`): the roomy one, or the tight one (the
        # doorway rule's radius) where only that gets the robot there
        self.roomy_planner = planner
        self.tight_planner = tight_planner
        self.planner = planner
        self.follower = make_follower(model)
        self.mode = NavMode.HOLD
        self.task_id: int | None = None
        self.goal_xy: tuple[float, float] | None = None
        self.path: np.ndarray | None = None  # (N, 2) the global path being followed [m]
        self.velocity = Velocity()
        self.replans = 0
        self._best_remaining_m = math.inf
        self._last_progress_s = 0.0
        self._last_replan_s = -math.inf
        self._last_plan: tuple[GridPlanner, bytes, Path | None] | None = None  # (planner, request, answer)
        self.sidestep_done = False
        self._held_at_rest_s = 0.0  # how long a wall ahead has held it at rest with room around [s]
        # how long a robot close by has held it at rest while the traffic layer let it go [s]: its
        # claims, of discs along the path, can miss a corner beside it (the traffic stage asks why)
        self.held_by_robot_s = 0.0
        self.traffic_cap_mps: float | None = None  # the traffic layer's speed limit (None: none)
        self.turn_blocked = False  # the traffic layer: another robot is within its turning circle
        self.front_m = model.footprint.front_m
        # the map's walls round a rectangle's corners (the lidar does not see behind it)
        self.wall_sweep = None if model.footprint.is_circle else WallSweep(planner.grid, model.footprint)
        # ... and round a round robot's side, between the coarse scan's rays
        self.disc_sweep = DiscWallSweep(planner.grid, model.footprint.radius_m) if model.footprint.is_circle else None
        self._escape: tuple[float, float] | None = None  # (world direction [rad], distance left [m]) off a wall
        self._escape_mode = NavMode.GOAL  # ... driven while the robot still follows what it followed then
        self._align_after_escape = False  # ... to where it can turn: it tries to turn into line again there
        self.half_width_m = model.footprint.half_width_m

    # ------------------------------------------------------------------ goals and modes
    def set_goal(self, task_id: int, goal_xy: tuple[float, float], pose: tuple[float, float, float],
                 now_s: float, blocked: list[tuple[float, float, float]] | None = None) -> bool:
        """Plan to `goal_xy` for `task_id`; False when no path exists."""
        self.task_id = task_id
        self.goal_xy = goal_xy
        self._best_remaining_m = math.inf  # progress towards this goal starts now
        self.choose_planner((pose[0], pose[1]), goal_xy)
        return self.replan(pose, now_s, blocked)

    def planner_for(self, start_xy: tuple[float, float], goal_xy: tuple[float, float]) -> GridPlanner:
        """The roomy planner, unless only the tight one gets from `start_xy` to `goal_xy` (a room
        behind a door the robot fits with the rule's 5 cm a side only) or the robot stands where
        only the tight one admits it (in such a door)."""
        roomy, tight = self.roomy_planner, self.tight_planner
        if tight is None:
            return roomy
        if roomy.fine.at(*start_xy) >= roomy.fine.hard_m and roomy.reachable(start_xy, goal_xy):
            return roomy
        return tight if tight.reachable(start_xy, goal_xy) else roomy

    def choose_planner(self, start_xy: tuple[float, float], goal_xy: tuple[float, float]) -> GridPlanner:
        """`planner_for` the trip, made the one in use (its re-plans and its progress watch)."""
        self.planner = self.planner_for(start_xy, goal_xy)
        return self.planner

    def reachable(self, start_xy: tuple[float, float], goal_xy: tuple[float, float]) -> bool:
        """Whether either planner gets the robot from `start_xy` to `goal_xy`."""
        return self.narrowest_planner.reachable(start_xy, goal_xy)

    @property
    def narrowest_planner(self) -> GridPlanner:
        """The planner that admits the most: the tight one where there is one."""
        return self.tight_planner if self.tight_planner is not None else self.roomy_planner

    def replan(self, pose: tuple[float, float, float], now_s: float,
               blocked: list[tuple[float, float, float]] | None = None, *,
               reset_progress: bool = True) -> bool:
        """Plan from `pose` to the goal; a re-plan because of no progress keeps the stall clock."""
        assert self.goal_xy is not None
        self._last_replan_s = now_s
        path = self._plan((pose[0], pose[1]), blocked)
        if path is None:
            return False
        self.follow(path.points)
        if reset_progress:
            self._last_progress_s = now_s
        return True

    def _plan(self, start_xy: tuple[float, float], blocked: list[tuple[float, float, float]] | None) -> Path | None:
        """The planner's path from `start_xy` to the goal. A robot that resumes where it stood
        (back from PASS or YIELD without having moved: over a third of the re-plans of the
        30-robot fleet) asks the same unblocked question again. `GridPlanner.plan` is a function
        of its request (its field cache changes only its speed), so the last answer to exactly
        that request, bit for bit, is given again: as a new array, since callers tell paths
        apart by identity."""
        assert self.goal_xy is not None
        if blocked:
            return self.planner.plan(start_xy, self.goal_xy, blocked=blocked)
        key = struct.pack("4d", start_xy[0], start_xy[1], self.goal_xy[0], self.goal_xy[1])
        last = self._last_plan
        if last is not None and last[0] is self.planner and last[1] == key:
            return None if last[2] is None else last[2].copy()
        path = self.planner.plan(start_xy, self.goal_xy)
        self._last_plan = (self.planner, key, path)
        return path

    def follow(self, points: np.ndarray) -> None:
        """Drive to the goal along `points` (N, 2) [m], a path planned for it elsewhere."""
        self.replans += 1
        self.path = points
        self.follower.reset(points)
        self.mode = NavMode.GOAL
        self._escape = None

    def resume_goal(self, pose: tuple[float, float, float], now_s: float) -> bool:
        """Back to the goal after YIELD/PASS/pause: re-plan from where the robot now is."""
        if self.goal_xy is None:
            self.hold()
            return True
        return self.replan(pose, now_s)

    def start_sidestep(self, pose: tuple[float, float, float], target_xy: tuple[float, float]) -> None:
        self.start_route(np.array([[pose[0], pose[1]], [target_xy[0], target_xy[1]]]))

    def start_route(self, points: np.ndarray, *, strafe: bool = False) -> None:
        """A manoeuvre along `points` (N, 2) [m] that is not the task's path: out of another
        robot's way, or home. It ends in HOLD with `sidestep_done`.

        `strafe` (an omnidirectional robot): drive it without turning. Turning a rectangle on the
        spot needs room it may not have, and costs seconds when it must get out of the way now;
        the caller knows whether its corners stay off the walls (`sim.traffic.way_out.may_strafe`)."""
        self.mode = NavMode.SIDESTEP
        self.sidestep_done = False
        self._escape = None  # a new manoeuvre: not the last one's drive off a wall
        self.path = np.asarray(points, dtype=float)
        strafe = strafe and self.model.drive is Drive.OMNIDIRECTIONAL
        self.follower.reset(self.path, align_yaw_to_motion=not strafe)

    def hold(self) -> None:
        self.mode = NavMode.HOLD

    def clear_goal(self) -> None:
        self.task_id = None
        self.goal_xy = None
        self.path = None
        self.mode = NavMode.HOLD

    # ------------------------------------------------------------------ what others may read
    @property
    def footprint(self) -> Footprint:
        return self.model.footprint

    def remaining_path(self, x: float, y: float) -> np.ndarray:
        """The path still ahead of a robot at (x, y), from its nearest point on (M, 2) [m]."""
        return self.follower.remaining_points(x, y)

    # ------------------------------------------------------------------ control
    def remaining_m(self, pose: tuple[float, float, float]) -> float:
        """Remaining path length to the station [m]: along the path from the last progress point
        (cheap; what the equal-priority rule compares), or straight-line when off the path."""
        if self.mode is not NavMode.GOAL or self.path is None:
            if self.goal_xy is None:
                return 0.0
            return math.hypot(self.goal_xy[0] - pose[0], self.goal_xy[1] - pose[1])
        return self.follower.remaining_along_path_m

    def motion_yaw(self, pose: tuple[float, float, float]) -> float:
        """Direction of motion for the traffic rules: where the path leads, else the heading."""
        if self.velocity.speed_mps > 0.05:
            return math.atan2(self.velocity.vy_mps, self.velocity.vx_mps)
        if self.mode is not NavMode.HOLD and self.path is not None:  # a sidestep too: it sets off that way
            target = self.follower.lookahead_point(pose[0], pose[1])
            if target is not None and math.hypot(target[0] - pose[0], target[1] - pose[1]) > 1e-3:
                return math.atan2(target[1] - pose[1], target[0] - pose[0])
        return pose[2]

    def command(self, pose: tuple[float, float, float], dt_s: float,
                obstacles: ObstacleView | None = None) -> tuple[Velocity, bool]:
        """The velocity to apply this step and whether the current goal/sidestep is reached."""
        if self.mode is NavMode.HOLD:
            self.held_by_robot_s = 0.0
            v = self._braked(dt_s)
            if v.wz_radps != 0.0 and self._turn_meets_wall(pose, v.vx_mps, v.vy_mps, v.wz_radps):
                # a robot held mid-turn stops turning where its corner would meet a wall, as a
                # moving one does (hospital soak 20261228 #8: a Ridgeback put in PASS while turning
                # on the spot at 1.5 rad/s braked the turn for 0.56 rad into the wall)
                v = Velocity(v.vx_mps, v.vy_mps, 0.0)
            self.velocity = v
            return self.velocity, False
        obstacles = obstacles or ObstacleView()
        if self._escape is not None:
            if self._escape_mode is self.mode:
                return self._drive_escape(obstacles, dt_s), False
            self._escape = None  # told to do something else
        limit = speed_limit_mps(obstacles, self.model)
        if limit == 0.0:
            limit = self._creep_along_path_mps(pose, obstacles)
        self._watch_held_at_rest(pose, obstacles, limit, dt_s)
        if limit == 0.0 and obstacles.robot_closer_than(TIGHT_GAP_M) and self.traffic_cap_mps != 0.0 and \
                self.velocity.speed_mps < AT_REST_MPS:
            self.held_by_robot_s += dt_s
        else:
            self.held_by_robot_s = 0.0
        if self.traffic_cap_mps is not None:
            limit = min(limit, self.traffic_cap_mps)
        if self.model.drive is Drive.OMNIDIRECTIONAL and not self.model.footprint.is_circle:
            self.follower.hold_axis = self._no_room_to_turn(pose)
        cmd = self.follower.command(pose[0], pose[1], pose[2], self.velocity.vx_mps, self.velocity.vy_mps,
                                    self.velocity.wz_radps, dt_s, speed_limit_mps=limit)
        wz = cmd.yaw_rate
        if limit == 0.0 and self.model.drive is Drive.DIFFERENTIAL and not cmd.done and \
                self.velocity.speed_mps <= TURN_ON_THE_SPOT_MPS:
            # Blocked ahead: pure pursuit's yaw rate is speed times curvature, i.e. none. Turning
            # in place towards the path (a round robot sweeps nothing) is what lets it find a
            # free direction on a re-planned path, as move_base's rotate recovery does. Only once
            # braked: turning while still fast sweeps an arc.
            wz = self._turn_towards_path(pose, dt_s)
            if wz == 0.0 and not obstacles.robot_closer_than(TIGHT_GAP_M):
                # it faces the point it steers at, and a wall holds it: into the corner first
                self.follower.start_hugging_path()
        if self.turn_blocked or not may_turn(obstacles, self.model) or \
                (wz != 0.0 and self._turn_meets_wall(pose, cmd.vx_world, cmd.vy_world, wz)):
            wz = 0.0  # turning would swing a corner into what is beside the robot
        self.velocity = Velocity(cmd.vx_world, cmd.vy_world, wz)
        if cmd.done and self.mode is NavMode.SIDESTEP:
            self.sidestep_done = True
            self.mode = NavMode.HOLD
        return self.velocity, bool(cmd.done)

    def _no_room_to_turn(self, pose: tuple[float, float, float]) -> bool:
        """Whether a wall of the map is within the footprint's turning circle (its bounding radius)."""
        fine = self.planner.fine
        return fine.at(pose[0], pose[1]) - 0.5 * fine.grid.resolution_m < self.model.footprint.bounding_radius_m

    def _creep_along_path_mps(self, pose: tuple[float, float, float], obstacles: ObstacleView) -> float:
        """The speed at which a round differential robot that a wall ahead holds at rest may still
        drive the straight way to the point its follower steers at: a path that turns beside a wall
        (into a gap it fits with a few centimetres to spare) ends its leg closer to the wall ahead
        than the stop gap, and a path past a robot standing aside can run that close beside a wall
        all along. Only where the planner's own clearance holds all along that way, no wall is within
        WALL_CONTACT_GUARD_M of the footprint, and no robot is within reach of it; else 0."""
        m = self.model
        # the lidar's contact guard holds whatever the map says
        if m.drive is not Drive.DIFFERENTIAL or not m.footprint.is_circle or obstacles.near_m is not None or \
                obstacles.robot_swept_m is not None or obstacles.wall_closer_than(WALL_CONTACT_GUARD_M):
            return 0.0
        target = self.follower.lookahead_point(pose[0], pose[1])
        if target is None:
            return 0.0
        dx, dy = target[0] - pose[0], target[1] - pose[1]
        left_m = math.hypot(dx, dy)
        if not 0.0 < left_m <= WALL_CREEP_MAX_M or \
                abs(wrap_angle(math.atan2(dy, dx) - pose[2])) > WALL_CREEP_BEARING_RAD:
            return 0.0
        # A robot beyond the creep's reach does not stop it: a fixed metre held TIAGos passing one
        # that stood aside for them 0.85-0.88 m away, by a wall, until their tasks failed "stuck"
        # (soak 918273: hospital #58, #167, AWS #0)
        if obstacles.robot_clearance_m is not None and obstacles.robot_clearance_m < left_m + WALL_CREEP_ROBOT_GAP_M:
            return 0.0
        # Where the planner itself lets the centre go (its path past a robot standing aside may
        # run at exactly that clearance: asking for a guard more held a TIAGo on its own path)
        fine = self.planner.fine
        if fine.segment(np.array(pose[:2]), np.array(target)) < fine.hard_m:
            return 0.0
        return min(WALL_CREEP_SPEED_MPS, math.sqrt(m.max_decel_mps2 * left_m))

    def _turn_meets_wall(self, pose: tuple[float, float, float], vx_mps: float, vy_mps: float,
                         wz_radps: float) -> bool:
        """Whether this motion swings a corner closer than the wall guard to a wall of the map
        (and closer than it is now: turning away from a wall is always allowed)."""
        if self.wall_sweep is None:
            return False
        gaps = self.wall_sweep.gaps_m(pose, vx_mps, vy_mps, wz_radps)
        return gaps is not None and gaps[1] < WALL_CONTACT_GUARD_M and gaps[1] < gaps[0] - 1e-4

    def _watch_held_at_rest(self, pose: tuple[float, float, float], obstacles: ObstacleView,
                            obstacle_limit_mps: float, dt_s: float) -> None:
        """Recovery for an omnidirectional robot that a wall 'ahead' holds at rest. With room
        around it (it stands off its path, and the way back onto it points at the wall the path
        runs along, or at a door jamb), after HELD_AT_REST_S it sets off along its path (its
        obstacle check then looks that way too), and steers as usual once it is moving. Close
        beside a wall (a rectangle whose path leads off into that side), or when setting off did
        not free it, it drives a short way off the wall (`sim.motion.wall_escape`)."""
        follower = self.follower
        if self.model.drive is not Drive.OMNIDIRECTIONAL or self.mode is NavMode.HOLD or \
                self.velocity.speed_mps > SET_OFF_DONE_MPS:
            follower.set_off_along_path = False
            self._held_at_rest_s = 0.0
            return
        robot_room = obstacles.robot_clearance_m is None or obstacles.robot_clearance_m >= TIGHT_GAP_M
        wall_room = not obstacles.wall_closer_than(TIGHT_GAP_M)
        if obstacle_limit_mps == 0.0 and robot_room and obstacles.ahead_m is not None:
            self._held_at_rest_s += dt_s
            if self._held_at_rest_s < HELD_AT_REST_S:
                return
            if wall_room and not follower.set_off_along_path:
                follower.set_off_along_path = True
            elif self.wall_sweep is not None and \
                    (not wall_room or self._held_at_rest_s >= 2.0 * HELD_AT_REST_S):  # setting off did not free it
                yaw = self.motion_yaw(pose)
                # only a wall's hold: a robot ahead is the traffic layer's (or, without it, the
                # re-plan's) business, and driving off towards it helps nobody
                if self.wall_sweep.swept_m(pose, yaw, WALL_MARGIN_M, STOP_GAP_M + WALL_HOLD_SLACK_M) is not None:
                    # a rectangle that gave up turning into line, with a wall within its turning
                    # circle (not a robot: the traffic layer's turn_blocked), first drives to where
                    # it can turn, and tries again there
                    fine, room_m = self.planner.fine, self.model.footprint.bounding_radius_m + CONTACT_GUARD_M
                    must_turn = follower.align_given_up and not self.turn_blocked and \
                        not has_turning_room(fine, pose[0], pose[1], room_m)
                    turn_room = (fine, room_m) if must_turn else None
                    self._escape = escape_route(self.wall_sweep, pose, yaw,
                                                follower.line_ahead(pose[0], pose[1]), turn_room)
                    self._escape_mode = self.mode
                    self._align_after_escape = must_turn and self._escape is not None
                self._held_at_rest_s = 0.0
        else:
            self._held_at_rest_s = 0.0

    def _drive_escape(self, obstacles: ObstacleView, dt_s: float) -> Velocity:
        """One step of the drive off a wall, within the traffic layer's speed cap; it ends after
        its distance, or when it may not move (a robot close, or the cap at 0)."""
        assert self._escape is not None
        yaw, left_m = self._escape
        m = self.model
        speed = min(ESCAPE_SPEED_MPS, self.velocity.speed_mps + m.max_accel_mps2 * dt_s, left_m / dt_s)
        if self.traffic_cap_mps is not None:
            speed = min(speed, self.traffic_cap_mps)
        if obstacles.robot_closer_than(TIGHT_GAP_M):
            speed = 0.0  # the traffic layer's business: it will plan round it
        left_m -= speed * dt_s
        self._escape = (yaw, left_m) if speed > 0.0 and left_m > 1e-3 else None
        if self._escape is None and self._align_after_escape:
            self.follower.retry_align()  # where it can turn now (or, cut short, where it is)
            self._align_after_escape = False
        self.velocity = Velocity(speed * math.cos(yaw), speed * math.sin(yaw), 0.0)
        return self.velocity

    def _turn_towards_path(self, pose: tuple[float, float, float], dt_s: float) -> float:
        target = self.follower.lookahead_point(pose[0], pose[1])
        if target is None:
            return 0.0
        error = wrap_angle(math.atan2(target[1] - pose[1], target[0] - pose[0]) - pose[2])
        m = self.model
        wanted = math.copysign(min(m.max_yaw_rate_radps, 2.0 * abs(error)), error) if abs(error) > 0.05 else 0.0
        step = m.max_yaw_accel_radps2 * dt_s
        return max(self.velocity.wz_radps - step, min(self.velocity.wz_radps + step, wanted))

    def _braked(self, dt_s: float) -> Velocity:
        v = self.velocity
        speed = v.speed_mps
        new_speed = max(0.0, speed - self.model.max_decel_mps2 * dt_s)
        scale = new_speed / speed if speed > 1e-9 else 0.0
        wz = v.wz_radps
        dw = self.model.max_yaw_accel_radps2 * dt_s
        wz = 0.0 if abs(wz) <= dw else wz - math.copysign(dw, wz)
        return Velocity(v.vx_mps * scale, v.vy_mps * scale, wz)

    # ------------------------------------------------------------------ progress watch
    def progress(self, pose: tuple[float, float, float], now_s: float, *, waiting: bool = False,
                 goal_m: float | None = None) -> str | None:
        """'replan' or 'fail' when the robot has made no progress for too long, else None.

        Progress is measured against the goal's cost-to-go, not along the current path, so a
        detour that leads nowhere never counts. A robot `waiting` for a reason the traffic layer
        can name (another robot, a station) is not stalled. `goal_m`: `goal_distance_m(pose)`,
        where the caller has it already."""
        if self.mode is not NavMode.GOAL or waiting:
            self._last_progress_s = now_s
            return None
        remaining = self.goal_distance_m(pose) if goal_m is None else goal_m
        if remaining < self._best_remaining_m - PROGRESS_STEP_M:
            self._best_remaining_m = remaining
            self._last_progress_s = now_s
            return None
        stalled = now_s - self._last_progress_s
        if stalled >= STUCK_FAIL_S:
            return "fail"
        if stalled >= STUCK_REPLAN_S and now_s - self._last_replan_s >= STUCK_REPLAN_S:
            return "replan"
        return None

    def goal_distance_m(self, pose: tuple[float, float, float]) -> float:
        """How far the goal is from `pose` by the cost-to-go field (by the path where it has none) [m]."""
        assert self.goal_xy is not None
        cost = self.planner.cost_to_go((pose[0], pose[1]), self.goal_xy)
        return self.remaining_m(pose) if cost is None else cost

    def postpone_replan(self, now_s: float) -> None:
        """Skip this re-plan (nothing changed since the last); ask again after STUCK_REPLAN_S."""
        self._last_replan_s = now_s

    def stalled_s(self, now_s: float) -> float:
        return now_s - self._last_progress_s if self.mode is NavMode.GOAL else 0.0
