"""Path following controllers: pure pursuit (differential drive) and holonomic (omnidirectional).

Both produce world-frame velocity commands for ``PhysicsWorld.set_velocity_command`` and honour the
model's max speed, accel/decel, yaw-rate and yaw-accel limits *relative to the current velocity
passed in* (pass the measured velocity, e.g. ``PhysicsWorld.velocity``; when the robot moves as
commanded the command series itself respects the limits).

* ``PurePursuitFollower`` (differential): v along the heading and a yaw rate ``v * curvature``
  towards a lookahead point ``LOOKAHEAD_MIN_M + LOOKAHEAD_GAIN_S * |v|`` ahead along the path
  (capped at ``LOOKAHEAD_MAX_M``). It turns in place when the heading error exceeds
  ``TURN_IN_PLACE_ENTER_RAD`` (until it falls below ``TURN_IN_PLACE_EXIT_RAD``), braking straight
  below ``TURN_ON_THE_SPOT_MPS`` before it turns, slows for curvature
  (yaw-rate and lateral-acceleration caps) and approaching the goal (a stopping profile at 80 % of
  the decel limit). Never drives backwards.
* ``HolonomicFollower`` (omnidirectional): a velocity vector towards the lookahead point, slowed for
  direction changes and approaching the goal, steering back onto the path in proportion to its
  offset (``CROSS_TRACK_GAIN``); a rectangular footprint fits a door only in line with it, so
  such a robot keeps its yaw to the path's heading at the lookahead point, stops and turns into
  line first when its yaw is more than ``ALIGN_ENTER_RAD`` off it (until within
  ``ALIGN_EXIT_RAD``), and drives slower the more it is off; if it cannot turn (nothing happens
  for ``ALIGN_GIVE_UP_S``, e.g. a wall at a corner) it drives on misaligned rather than stand for
  ever; the yaw turns gradually to the direction of motion
  (``align_yaw_to_motion=True``, the default for paths) or to ``final_yaw`` / the current yaw while
  strafing (``align_yaw_to_motion=False``, what ``goto_pose`` uses).

Arrival: the position is reached once within ``ARRIVAL_TOLERANCE_M`` (0.10 m, about a third of a
TIAGo Base radius and within a 0.05 m map cell or two) of the last path point (latched); then the
robot brakes (decel limit), turns to ``final_yaw`` if one was given (within
``ARRIVAL_YAW_TOLERANCE_RAD``) and ``done`` becomes true once the command is zero.

Short manoeuvres (the YIELD side-step: turn 90 degrees to the HPR's direction of motion and move
0.7 m): ``goto_pose(x0, y0, x, y, yaw)`` = ``reset([[x0, y0], [x, y]], final_yaw=yaw, ...)``. The
differential robot turns in place to face the target, drives there, then turns to ``yaw``; the
omnidirectional robot strafes straight there while turning to ``yaw`` (or keeping its heading).
"""

from __future__ import annotations

import bisect
import math
from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np

from fsm.config.errors import ConfigError
from fsm.traffic_rules import wrap_angle
from sim.robots.footprint import Drive
from sim.robots.robot_model import RobotModel

ARRIVAL_TOLERANCE_M = 0.10
ARRIVAL_YAW_TOLERANCE_RAD = 0.10
LOOKAHEAD_MIN_M = 0.35
LOOKAHEAD_GAIN_S = 0.8
LOOKAHEAD_MAX_M = 1.5
TURN_IN_PLACE_ENTER_RAD = 0.9
TURN_IN_PLACE_EXIT_RAD = 0.3
#: A differential robot turns in place only once it has braked below this: turning while still fast
#: sweeps an arc, not a spot (hospital soak 20261222 #46: a TIAGo sent back at 1 m/s turned at
#: up to 1.2 rad/s as it braked, and its arc met a door jamb) [m/s].
TURN_ON_THE_SPOT_MPS = 0.1
#: Lateral acceleration cap when curving (comfort / stability; an assumption) [m/s^2].
MAX_LATERAL_ACCEL_MPS2 = 0.6
#: Fraction of the decel/yaw-accel limit used by the stopping profiles (margin for discretisation).
PROFILE_MARGIN = 0.8
#: Minimum speed target while not yet within tolerance, so the stopping profile cannot stall [m/s].
CREEP_SPEED_MPS = 0.05
#: Proportional yaw gain used near a yaw target (below the sqrt stopping profile) [1/s].
YAW_GAIN = 2.5
#: How far ahead of the current progress the nearest-point search looks [m].
_PROJECTION_WINDOW_M = 3.0
_STOPPED = 1e-9
#: Speed fraction kept through a corner of 90 degrees or more (cos(turn) above that) [-].
CORNER_MIN_FRACTION = 0.35
#: A rectangular omnidirectional robot's speed fraction while its yaw is 90 degrees or more off
#: its direction of motion (cos(yaw error) above that) [-].
MISALIGNED_SPEED_FRACTION = 0.15
#: ... it stops to turn into line when more than this off [rad], until within ALIGN_EXIT_RAD ...
ALIGN_ENTER_RAD = 0.3
ALIGN_EXIT_RAD = 0.08
#: ... unless turning gets nowhere (yaw rate below ALIGN_STALL_RADPS) for this long [s].
ALIGN_GIVE_UP_S = 1.0
ALIGN_STALL_RADPS = 0.05
#: A rectangle with no room to turn round drives backwards along its path no faster than this
#: (ours: its lidar looks the other way; the traffic layer's claims and the map's wall sweep
#: still guard it) [m/s].
BACKING_SPEED_MPS = 0.3
#: The omnidirectional follower steers at the lookahead point plus this times its offset from the
#: path, so it is back on the path within a few tens of centimetres (a door it fits with 5 cm to
#: spare on each side needs it there) [-].
CROSS_TRACK_GAIN = 2.0
#: With `set_off_along_path` (the navigator's recovery for a robot held at rest by a wall ahead
#: that is not in its way), the omnidirectional follower sets off from rest (below AT_REST_MPS)
#: towards the point this far along its path, without the cross-track pull: a robot standing off
#: its path beside a wall or a door jamb (after giving way) would otherwise head diagonally at the
#: wall the path runs along, and its obstacle check, looking the same way, holds it there [m].
REST_LOOKAHEAD_M = 1.0
AT_REST_MPS = 0.05
#: With `hug_path` (the navigator's recovery for a differential robot that a wall holds at rest
#: while it faces the point it steers at: pure pursuit cut a corner towards the wall the next leg
#: runs along), pure pursuit steers at the point this far along the path instead, so the robot
#: drives into the corner before it turns (the navigator lets it creep there) ...
HUG_LOOKAHEAD_M = 0.15
#: ... but not past the path's next corner until within this of it [m] ...
HUG_CORNER_REACHED_M = 0.05
#: ... until it drives faster than this again [m/s].
HUG_DONE_MPS = 0.2


@dataclass(frozen=True)
class VelocityCommand:
    vx_world: float
    vy_world: float
    yaw_rate: float
    done: bool


def _clamp(v: float, lo: float, hi: float) -> float:
    return lo if v < lo else hi if v > hi else v


class PathFollower(ABC):
    """Common path bookkeeping: projection, progress, lookahead, limits."""

    def __init__(self, model: RobotModel, arrival_tolerance_m: float = ARRIVAL_TOLERANCE_M,
                 arrival_yaw_tolerance_rad: float = ARRIVAL_YAW_TOLERANCE_RAD) -> None:
        self.model = model
        self.arrival_tolerance_m = float(arrival_tolerance_m)
        self.arrival_yaw_tolerance_rad = float(arrival_yaw_tolerance_rad)
        self._pts = np.zeros((1, 2))
        self._cum = np.zeros(1)
        self._cum_list = [0.0]
        self._pts_list: list[tuple[float, float]] = [(0.0, 0.0)]
        self.final_yaw: float | None = None
        self.align_yaw_to_motion = True
        self.set_off_along_path = False
        self.aligning = False  # turning on the spot into line with the path (rectangular footprints)
        # set by the navigator each step: the footprint has no room to turn round, so the yaw keeps
        # the path's heading under the robot (the holonomic follower's `_track`; pure pursuit ignores it)
        self.hold_axis = False
        self.progress_m = 0.0
        self._reached = True
        self._active = False

    def start_hugging_path(self) -> None:
        """Steer into the corner of the path ahead (`hug_path`, above); a follower that can move
        sideways has no need to, and ignores it."""
        return

    # ---------------------------------------------------------------- path
    def reset(self, path_points: np.ndarray, final_yaw: float | None = None,
              align_yaw_to_motion: bool = True) -> None:
        """Follow ``path_points`` (N, 2) [m] from its start; optionally end facing ``final_yaw`` [rad]."""
        pts = np.asarray(path_points, dtype=float)
        if pts.ndim != 2 or pts.shape[1] != 2 or len(pts) == 0:
            raise ConfigError(f"must be an (N, 2) array with N >= 1, got shape {pts.shape}", field="path_points")
        if not np.isfinite(pts).all():
            raise ConfigError("must be finite", field="path_points")
        if final_yaw is not None and not math.isfinite(final_yaw):
            raise ConfigError(f"must be finite, got {final_yaw!r}", field="final_yaw")
        keep = np.ones(len(pts), dtype=bool)
        keep[1:] = np.hypot(*np.diff(pts, axis=0).T) > 1e-9
        pts = pts[keep]
        self._pts = pts
        seg = np.hypot(*np.diff(pts, axis=0).T) if len(pts) > 1 else np.zeros(0)
        self._cum = np.concatenate([[0.0], np.cumsum(seg)])
        # plain-list copies: _point_at runs several times a control step on short paths, where
        # bisect on a list is ~10x cheaper than numpy calls on tiny arrays
        self._cum_list = self._cum.tolist()
        self._pts_list = [(px, py) for px, py in pts.tolist()]  # tuples: callers get them, never a way to change them
        self.final_yaw = None if final_yaw is None else float(final_yaw)
        self.align_yaw_to_motion = bool(align_yaw_to_motion)
        self.progress_m = 0.0
        self._reached = False
        self._active = True
        self._reset_state()

    def goto_pose(self, x0: float, y0: float, x: float, y: float, yaw: float | None = None) -> None:
        """A short straight manoeuvre from (x0, y0) to (x, y), ending at ``yaw`` if given."""
        self.reset(np.array([[x0, y0], [x, y]], dtype=float), final_yaw=yaw, align_yaw_to_motion=False)

    def _reset_state(self) -> None:  # noqa: B027 - an optional hook: a follower with state of its own overrides it
        """Clear the follower's own state when a new path starts (none here)."""

    @property
    def path_length_m(self) -> float:
        return self._cum_list[-1]

    @property
    def goal(self) -> tuple[float, float]:
        end = self._pts_list[-1]
        return end[0], end[1]

    def _project(self, x: float, y: float) -> tuple[float, float]:
        """(arc length of the nearest path point within the search window, distance to it)."""
        pts, cum = self._pts_list, self._cum_list
        if len(pts) == 1:
            return 0.0, math.hypot(x - pts[0][0], y - pts[0][1])
        # The window holds a handful of segments: plain Python beats numpy's per-call overhead.
        # The last segment at the latest: progress at the very end must still project onto it.
        i0 = min(max(0, bisect.bisect_right(cum, self.progress_m) - 1), len(pts) - 2)
        i1 = bisect.bisect_right(cum, self.progress_m + _PROJECTION_WINDOW_M)
        i1 = min(max(i1, i0 + 1), len(pts) - 1)
        best_d, best_s = math.inf, 0.0
        for i in range(i0, i1):
            (ax, ay), (bx, by) = pts[i], pts[i + 1]
            abx, aby = bx - ax, by - ay
            l2 = abx * abx + aby * aby
            t = ((x - ax) * abx + (y - ay) * aby) / l2 if l2 > 1e-18 else 0.0
            t = 0.0 if t < 0.0 else 1.0 if t > 1.0 else t
            d = math.hypot(ax + abx * t - x, ay + aby * t - y)
            if d < best_d:
                best_d, best_s = d, cum[i] + t * math.sqrt(l2)
        return max(best_s, self.progress_m), best_d

    def _point_at(self, s: float) -> tuple[float, float]:
        cum, pts = self._cum_list, self._pts_list
        if s >= cum[-1]:
            return pts[-1][0], pts[-1][1]
        i = max(0, bisect.bisect_right(cum, s) - 1)
        seg = cum[i + 1] - cum[i]
        t = (s - cum[i]) / seg if seg > 0 else 0.0
        (ax, ay), (bx, by) = pts[i], pts[i + 1]
        return ax + t * (bx - ax), ay + t * (by - ay)

    @property
    def align_given_up(self) -> bool:
        """Whether it gave up turning into line with the path (it drives on misaligned)."""
        return False

    def retry_align(self) -> None:  # noqa: B027 - an optional hook: only a follower that aligns overrides it
        """Try turning into line again (the robot has moved to where it may have room)."""

    def _segment_at(self, s: float) -> tuple[tuple[float, float], tuple[float, float]]:
        """The end points of the path segment at arc length `s` (the later one at a vertex; the
        last one past the end); the path has at least two points."""
        cum, pts = self._cum_list, self._pts_list
        i = min(max(0, bisect.bisect_right(cum, s) - 1), len(pts) - 2)
        return pts[i], pts[i + 1]

    def remaining_length_m(self, x: float, y: float) -> float:
        """Path length still to drive from (x, y): to the path, then along it to the goal [m]."""
        if not self._active:
            return 0.0
        s, d = self._project(x, y)
        return float(self._cum_list[-1] - s + d)

    @property
    def remaining_along_path_m(self) -> float:
        """Path length from the last progress point to the goal (no projection: cheap) [m]."""
        return float(self._cum_list[-1] - self.progress_m) if self._active else 0.0

    def lookahead_point(self, x: float, y: float) -> tuple[float, float] | None:
        """The point the controller steers at from (x, y) at rest; None when no path is active."""
        if not self._active:
            return None
        s, _ = self._project(x, y)
        return self._point_at(s + self._rest_lookahead_m())

    def line_ahead(self, x: float, y: float) -> tuple[tuple[float, float], tuple[float, float]] | None:
        """The point the controller steers at from (x, y) at rest and the path's unit direction
        there; None when no path is active or it has no direction there."""
        if not self._active or len(self._pts_list) < 2:
            return None
        s, _ = self._project(x, y)
        s += self._rest_lookahead_m()
        (ax, ay), (bx, by) = self._segment_at(s)
        n = math.hypot(bx - ax, by - ay)
        if n < 1e-9:
            return None
        return self._point_at(s), ((bx - ax) / n, (by - ay) / n)

    def remaining_points(self, x: float, y: float) -> np.ndarray:
        """The path still ahead of (x, y): its projection followed by the later vertices (M, 2) [m]."""
        ahead = self.remaining_point_list(x, y)
        return np.array(ahead) if ahead else np.zeros((0, 2))

    @property
    def path_state(self) -> tuple[np.ndarray, float, bool]:
        """What, with the position, fixes `remaining_points`: the path's vertices (a new array for
        every path: compare it with `is`), the progress along it [m], and whether it is followed."""
        return self._pts, self.progress_m, self._active

    def remaining_point_list(self, x: float, y: float) -> list[tuple[float, float]]:
        """`remaining_points` as plain (x, y) pairs: the traffic claims prepend the robot to them
        every tick, and one array made from a list costs less than joining small arrays."""
        if not self._active:
            return []
        s, _ = self._project(x, y)
        # the vertices with arc length beyond s (_cum_list never decreases)
        return [self._point_at(s), *self._pts_list[bisect.bisect_right(self._cum_list, s):]]

    def _update_progress(self, x: float, y: float) -> float:
        s, d = self._project(x, y)
        self.progress_m = s
        return float(self._cum_list[-1] - s + d)

    # ---------------------------------------------------------------- limits
    def _limit_speed(self, target: float, current: float, dt: float) -> float:
        m = self.model
        if target >= current:
            return min(target, current + m.max_accel_mps2 * dt)
        return max(target, current - m.max_decel_mps2 * dt)

    def _limit_yaw_rate(self, target: float, current: float, dt: float) -> float:
        m = self.model
        step = m.max_yaw_accel_radps2 * dt
        w = _clamp(target, current - step, current + step)
        return _clamp(w, -m.max_yaw_rate_radps, m.max_yaw_rate_radps)

    def _yaw_rate_towards(self, err: float) -> float:
        m = self.model
        mag = min(m.max_yaw_rate_radps, math.sqrt(2.0 * PROFILE_MARGIN * m.max_yaw_accel_radps2 * abs(err)),
                  YAW_GAIN * abs(err))
        return math.copysign(mag, err)

    def _stop_speed(self, remaining_m: float) -> float:
        return math.sqrt(2.0 * PROFILE_MARGIN * self.model.max_decel_mps2 * max(remaining_m, 0.0))

    def _lookahead(self, speed: float) -> float:
        return _clamp(LOOKAHEAD_MIN_M + LOOKAHEAD_GAIN_S * abs(speed), LOOKAHEAD_MIN_M, LOOKAHEAD_MAX_M)

    def _rest_lookahead_m(self) -> float:
        """How far along the path the controller steers from rest (and the obstacle check looks)."""
        return self._lookahead(0.0)

    def _corner_speed(self, cap: float, lookahead_m: float) -> float:
        """Speed cap for the path's heading change between here and the lookahead point."""
        s = self.progress_m
        if s + lookahead_m >= self._cum_list[-1] + lookahead_m * 0.5 or len(self._pts_list) < 3:
            return cap
        point_at = self._point_at
        ax, ay = point_at(s)
        bx, by = point_at(s + 0.1)
        cx, cy = point_at(s + lookahead_m - 0.1)
        dx, dy = point_at(s + lookahead_m)
        h0 = math.atan2(by - ay, bx - ax)
        h1 = math.atan2(dy - cy, dx - cx)
        turn = abs(wrap_angle(h1 - h0))
        return cap * max(CORNER_MIN_FRACTION, math.cos(min(turn, math.pi / 2)))

    def _speed_cap(self, speed_limit_mps: float | None) -> float:
        cap = self.model.max_speed_mps
        if speed_limit_mps is not None:
            cap = min(cap, max(0.0, float(speed_limit_mps)))
        return cap

    # ---------------------------------------------------------------- control
    def command(self, x: float, y: float, yaw: float, current_vx: float, current_vy: float, current_wz: float,
                dt: float, speed_limit_mps: float | None = None) -> VelocityCommand:
        """The next velocity command (world frame) for a robot at (x, y, yaw) moving at the given velocity."""
        if not dt > 0:
            raise ConfigError(f"must be > 0, got {dt!r}", field="dt")
        if not self._active:
            return self._brake(yaw, current_vx, current_vy, current_wz, dt, final=True)
        remaining = self._update_progress(x, y)
        gx, gy = self.goal
        if not self._reached and math.hypot(gx - x, gy - y) <= self.arrival_tolerance_m:
            self._reached = True
        if self._reached:
            return self._brake(yaw, current_vx, current_vy, current_wz, dt, final=True)
        return self._track(x, y, yaw, current_vx, current_vy, current_wz, dt, remaining,
                           self._speed_cap(speed_limit_mps))

    def _brake(self, yaw: float, vx: float, vy: float, wz: float, dt: float, final: bool) -> VelocityCommand:
        vx_c, vy_c = self._brake_linear(yaw, vx, vy, dt)
        w_t = 0.0
        yaw_ok = True
        if final and self.final_yaw is not None and self._active:
            err = wrap_angle(self.final_yaw - yaw)
            yaw_ok = abs(err) <= self.arrival_yaw_tolerance_rad
            if not yaw_ok:
                w_t = self._yaw_rate_towards(err)
        w = self._limit_yaw_rate(w_t, wz, dt)
        done = yaw_ok and math.hypot(vx_c, vy_c) <= _STOPPED and abs(w) <= _STOPPED
        return VelocityCommand(vx_c, vy_c, w, done)

    @abstractmethod
    def _brake_linear(self, yaw: float, vx: float, vy: float, dt: float) -> tuple[float, float]:
        ...

    @abstractmethod
    def _track(self, x: float, y: float, yaw: float, vx: float, vy: float, wz: float, dt: float,
               remaining: float, cap: float) -> VelocityCommand:
        ...


class PurePursuitFollower(PathFollower):
    """Differential drive: forward speed along the heading plus yaw rate (see the module docstring)."""

    def _reset_state(self) -> None:
        self.turning_in_place = False
        self.hug_path = False

    def start_hugging_path(self) -> None:
        self.hug_path = True

    def lookahead_point(self, x: float, y: float) -> tuple[float, float] | None:
        if not self._active or not self.hug_path:
            return super().lookahead_point(x, y)
        s, _ = self._project(x, y)
        return self._point_at(self._hug_target_s(s))

    def _hug_target_s(self, s: float) -> float:
        """Where along the path a robot hugging it steers from arc length `s`: HUG_LOOKAHEAD_M on,
        but not past the next corner unless it is nearly there."""
        cum = self._cum_list
        i = bisect.bisect_right(cum, s + 1e-9)
        corner = cum[min(i, len(cum) - 1)]
        return s + HUG_LOOKAHEAD_M if corner - s < HUG_CORNER_REACHED_M else min(s + HUG_LOOKAHEAD_M, corner)

    def _brake_linear(self, yaw: float, vx: float, vy: float, dt: float) -> tuple[float, float]:
        v = max(0.0, vx * math.cos(yaw) + vy * math.sin(yaw))
        v = self._limit_speed(0.0, v, dt)
        return v * math.cos(yaw), v * math.sin(yaw)

    def _track(self, x: float, y: float, yaw: float, vx: float, vy: float, wz: float, dt: float,
               remaining: float, cap: float) -> VelocityCommand:
        m = self.model
        v_cur = vx * math.cos(yaw) + vy * math.sin(yaw)
        if self.hug_path and v_cur > HUG_DONE_MPS:
            self.hug_path = False
        lookahead = self._lookahead(v_cur)
        lx, ly = self._point_at(self._hug_target_s(self.progress_m) if self.hug_path else self.progress_m + lookahead)
        dx, dy = lx - x, ly - y
        ld = math.hypot(dx, dy)
        alpha = wrap_angle(math.atan2(dy, dx) - yaw) if ld > 1e-9 else 0.0
        if self.turning_in_place:
            if abs(alpha) < TURN_IN_PLACE_EXIT_RAD:
                self.turning_in_place = False
        elif abs(alpha) > TURN_IN_PLACE_ENTER_RAD:
            self.turning_in_place = True
        if self.turning_in_place:
            v = self._limit_speed(0.0, max(v_cur, 0.0), dt)
            w_t = self._yaw_rate_towards(alpha) if v_cur <= TURN_ON_THE_SPOT_MPS else 0.0  # brake straight first
            w = self._limit_yaw_rate(w_t, wz, dt)
            return VelocityCommand(v * math.cos(yaw), v * math.sin(yaw), w, False)
        curvature = 2.0 * math.sin(alpha) / max(ld, 1e-6)
        v_t = min(self._corner_speed(cap, lookahead), self._stop_speed(remaining))
        if abs(curvature) > 1e-9:
            v_t = min(v_t, m.max_yaw_rate_radps / abs(curvature),
                      math.sqrt(MAX_LATERAL_ACCEL_MPS2 / abs(curvature)))
        if cap > 0:
            v_t = max(v_t, min(CREEP_SPEED_MPS, cap))
        v = max(0.0, self._limit_speed(v_t, v_cur, dt))
        w = self._limit_yaw_rate(v * curvature, wz, dt)
        return VelocityCommand(v * math.cos(yaw), v * math.sin(yaw), w, False)


class HolonomicFollower(PathFollower):
    """Omnidirectional drive: a world-frame velocity vector plus an independent yaw rate."""

    def _limit_vector(self, tx: float, ty: float, vx: float, vy: float, dt: float) -> tuple[float, float]:
        m = self.model
        limit = (m.max_accel_mps2 if math.hypot(tx, ty) >= math.hypot(vx, vy) else m.max_decel_mps2) * dt
        dx, dy = tx - vx, ty - vy
        n = math.hypot(dx, dy)
        if n > limit:
            dx, dy = dx * limit / n, dy * limit / n
        nx, ny = vx + dx, vy + dy
        sp = math.hypot(nx, ny)
        if sp > m.max_speed_mps:
            nx, ny = nx * m.max_speed_mps / sp, ny * m.max_speed_mps / sp
        return nx, ny

    def _reset_state(self) -> None:
        self.aligning = False
        self.hold_axis = False
        self._align_stalled_s = 0.0
        self._align_given_up = False

    def _rest_lookahead_m(self) -> float:
        return REST_LOOKAHEAD_M if self.set_off_along_path else self._lookahead(0.0)

    @property
    def align_given_up(self) -> bool:
        return self._align_given_up

    def retry_align(self) -> None:
        self._align_given_up, self._align_stalled_s = False, 0.0

    def _brake_linear(self, yaw: float, vx: float, vy: float, dt: float) -> tuple[float, float]:
        return self._limit_vector(0.0, 0.0, vx, vy, dt)

    def _path_heading(self, s: float, default: float) -> float:
        """Heading [rad] of the path segment at arc length `s` (the later one at a vertex; the
        last one past the end; `default` for a single point)."""
        if len(self._pts_list) < 2:
            return default
        (ax, ay), (bx, by) = self._segment_at(s)
        return math.atan2(by - ay, bx - ax) if math.hypot(bx - ax, by - ay) > 1e-9 else default

    def _alignment_fraction(self, yaw_error: float, wz: float, dt: float) -> float:
        """Speed fraction for a rectangular footprint `yaw_error` [rad] off its direction of motion."""
        off = abs(yaw_error)
        if not self._align_given_up:
            if self.aligning and off < ALIGN_EXIT_RAD:
                self.aligning = False
            elif not self.aligning and off > ALIGN_ENTER_RAD:
                self.aligning, self._align_stalled_s = True, 0.0
            if self.aligning:
                self._align_stalled_s = self._align_stalled_s + dt if abs(wz) < ALIGN_STALL_RADPS else 0.0
                if self._align_stalled_s < ALIGN_GIVE_UP_S:
                    return 0.0
                self._align_given_up, self.aligning = True, False
        return max(MISALIGNED_SPEED_FRACTION, math.cos(min(off, math.pi / 2)))

    def _track(self, x: float, y: float, yaw: float, vx: float, vy: float, wz: float, dt: float,
               remaining: float, cap: float) -> VelocityCommand:
        speed = math.hypot(vx, vy)
        along = self.set_off_along_path and speed < AT_REST_MPS
        lookahead = self._rest_lookahead_m() if along else self._lookahead(speed)
        lx, ly = self._point_at(self.progress_m + lookahead)
        dx, dy = lx - x, ly - y
        if self.align_yaw_to_motion and not along:  # steer back onto the path harder than the carrot alone does
            px, py = self._point_at(self.progress_m)
            dx, dy = dx + CROSS_TRACK_GAIN * (px - x), dy + CROSS_TRACK_GAIN * (py - y)
        d = math.hypot(dx, dy)
        ux, uy = (dx / d, dy / d) if d > 1e-9 else (0.0, 0.0)
        s_t = min(self._corner_speed(cap, lookahead), self._stop_speed(remaining))
        if speed > 1e-6:
            turn = math.acos(_clamp((vx * ux + vy * uy) / speed, -1.0, 1.0))
            s_t = min(s_t, cap * max(0.3, math.cos(turn)))
        if self.align_yaw_to_motion:
            yaw_t = math.atan2(uy, ux) if d > 1e-9 else None
            if yaw_t is not None and not self.model.footprint.is_circle:
                if self.hold_axis:
                    # No room to turn round (in a door, beside a jamb): the heading of the path
                    # under the robot, forwards or backwards, whichever is nearer. Turning early to
                    # the next leg swung a Ridgeback's rear into the 0.90 m door it was still in,
                    # and turning round to face a way out back through it wedged one there (AWS
                    # soak 20261226 #12, #25); the map's wall sweep guards a drive backwards.
                    yaw_t = self._path_heading(self.progress_m, yaw_t)
                    if abs(wrap_angle(yaw_t - yaw)) > 0.5 * math.pi:
                        yaw_t = wrap_angle(yaw_t + math.pi)
                        s_t = min(s_t, BACKING_SPEED_MPS)
                else:
                    yaw_t = self._path_heading(self.progress_m + lookahead, yaw_t)
                fraction = self._alignment_fraction(wrap_angle(yaw_t - yaw), wz, dt)
                if fraction == 0.0:  # turn into line on the spot first
                    nvx, nvy = self._limit_vector(0.0, 0.0, vx, vy, dt)
                    w = self._limit_yaw_rate(self._yaw_rate_towards(wrap_angle(yaw_t - yaw)), wz, dt)
                    return VelocityCommand(nvx, nvy, w, False)
                s_t = min(s_t, cap * fraction)
        else:
            yaw_t = self.final_yaw
        if cap > 0:
            s_t = max(s_t, min(CREEP_SPEED_MPS, cap))
        nvx, nvy = self._limit_vector(ux * s_t, uy * s_t, vx, vy, dt)
        w_t = self._yaw_rate_towards(wrap_angle(yaw_t - yaw)) if yaw_t is not None else 0.0
        w = self._limit_yaw_rate(w_t, wz, dt)
        return VelocityCommand(nvx, nvy, w, False)


def make_follower(model: RobotModel, arrival_tolerance_m: float = ARRIVAL_TOLERANCE_M,
                  arrival_yaw_tolerance_rad: float = ARRIVAL_YAW_TOLERANCE_RAD) -> PathFollower:
    """The follower for ``model.drive``: pure pursuit (differential) or holonomic (omnidirectional)."""
    if model.drive is Drive.DIFFERENTIAL:
        return PurePursuitFollower(model, arrival_tolerance_m, arrival_yaw_tolerance_rad)
    if model.drive is Drive.OMNIDIRECTIONAL:
        return HolonomicFollower(model, arrival_tolerance_m, arrival_yaw_tolerance_rad)
    raise ConfigError(f"unknown drive {model.drive!r}", field="drive")
