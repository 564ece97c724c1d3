"""pybullet world: static walls, robot bodies driven by velocity commands, contact episodes.

Design (measured, see ``benchmarks/physics_cost.py``):

* Each ``PhysicsWorld`` owns its own ``pybullet.connect(pybullet.DIRECT)`` client and passes
  ``physicsClientId`` everywhere, so several worlds can live in one process (never the GUI).
* Timestep: ``DEFAULT_TIMESTEP_S = 1/60`` for this class on its own; the engine runs it at 1/20 s
  (``sim.engine.engine.PHYSICS_DT_S``, move_base's controller rate). At 1.1 m/s a robot moves 5.5 cm a
  step at 20 Hz, well below any footprint (no tunnelling through 10 cm walls).
* Walls: axis-aligned boxes ``(cx, cy, half_x, half_y)`` [m], from z = 0 to ``wall_height_m``.
  pybullet caps a compound collision shape at 16 children, so boxes are sorted into spatial tiles
  and packed 16 per static body (``createCollisionShapeArray``): 3000 boxes load in ~40 ms and
  cost little per step; one body per box costs ~10x more to load and to step.
* Robots: a cylinder (circle footprint) or box (rect footprint) of the model's true size and
  height, a maximal-coordinates rigid body with gravity off, zero damping, zero friction,
  zero restitution and *zero roll/pitch inertia* (``localInertiaDiagonal=[0, 0, Izz]``: Bullet
  reads 0 as infinite inertia, so contacts cannot tip the body over). Before every step each
  robot's velocity is reset to its command (``resetBaseVelocity``); the solver then resolves
  contacts, so a robot driven into a wall stops at the wall and the contact is reported.
  z is clamped back after the step if a contact pushed it (it never has in tests).
* The body does not enforce the drive kinematics: a differential robot should be commanded
  along its heading (``sim.motion.path_follower`` does that).
* Determinism: the same sequence of calls gives bit-identical poses (fixed step, deterministic
  overlapping pairs, no wall-clock input).
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

from fsm.config.errors import ConfigError
from fsm.traffic_rules import wrap_angle
from sim.physics.pybullet_client import pybullet
from sim.robots.robot_model import RobotModel

DEFAULT_TIMESTEP_S = 1.0 / 60.0
#: Bodies closer than this (pybullet contact distance, negative = penetration) are touching [m].
CONTACT_DISTANCE_M = 1e-3
#: A pair that separates for less than this and touches again is the same contact episode [s].
CONTACT_RELEASE_S = 0.25
#: Boxes per static wall body (pybullet's compound-shape limit).
_WALL_SHAPES_PER_BODY = 16
#: Side of the square tiles wall boxes are grouped by before packing [m].
_WALL_TILE_M = 4.0
#: z drift (from contacts) beyond which a robot is put back on the floor plane [m].
_Z_TOLERANCE_M = 1e-6


class Contact(NamedTuple):
    """A contact episode that started: ``("robot", a, b)`` with ``a < b``, or ``("wall", a, None)``."""

    kind: str
    a: str
    b: str | None = None


def _validate_boxes(wall_boxes: Sequence[Sequence[float]]) -> np.ndarray:
    try:
        arr = np.asarray(wall_boxes, dtype=float)
    except (TypeError, ValueError):
        raise ConfigError("must be a list of (cx, cy, half_x, half_y) numbers", field="wall_boxes") from None
    if arr.size == 0:
        return np.zeros((0, 4))
    if arr.ndim != 2 or arr.shape[1] != 4:
        raise ConfigError(f"must have shape (N, 4) (cx, cy, half_x, half_y), got {arr.shape}",
                          field="wall_boxes")
    bad = ~np.isfinite(arr).all(axis=1) | (arr[:, 2] <= 0) | (arr[:, 3] <= 0)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise ConfigError(f"needs finite centre and positive half sizes, got {tuple(arr[i])}",
                          field=f"wall_boxes[{i}]")
    return arr


class PhysicsWorld:
    """A planar pybullet world of static walls and velocity-driven robots. Use as a context manager."""

    def __init__(self, wall_boxes: Sequence[Sequence[float]] = (), timestep_s: float = DEFAULT_TIMESTEP_S,
                 wall_height_m: float = 1.0) -> None:
        if not (isinstance(timestep_s, (int, float)) and math.isfinite(timestep_s) and 0 < timestep_s <= 0.1):
            raise ConfigError(f"must be in (0, 0.1] s, got {timestep_s!r}", field="timestep_s")
        if not (isinstance(wall_height_m, (int, float)) and math.isfinite(wall_height_m) and wall_height_m > 0):
            raise ConfigError(f"must be > 0 m, got {wall_height_m!r}", field="wall_height_m")
        boxes = _validate_boxes(wall_boxes)
        self.timestep_s = float(timestep_s)
        self.wall_height_m = float(wall_height_m)
        self._client: int | None = pybullet.connect(pybullet.DIRECT)
        c = self._client
        pybullet.setGravity(0, 0, 0, physicsClientId=c)
        pybullet.setTimeStep(self.timestep_s, physicsClientId=c)
        pybullet.setPhysicsEngineParameter(deterministicOverlappingPairs=1, numSolverIterations=10,
                                           physicsClientId=c)
        self.wall_body_ids: list[int] = self._create_walls(boxes)
        self._wall_ids = set(self.wall_body_ids)
        self.wall_box_count = len(boxes)

        self._names: list[str] = []
        self._index: dict[str, int] = {}
        self._body_ids: list[int] = []
        self._body_to_name: dict[int, str] = {}
        self.models: dict[str, RobotModel] = {}
        self._z: list[float] = []
        self._z_arr = np.zeros(0)
        self._pose = np.zeros((0, 3))
        self._prev_pose = np.zeros((0, 3))
        self._cmd = np.zeros((0, 3))

        self.step_count = 0
        self.robot_robot_contacts = 0
        self.robot_wall_contacts = 0
        self._release_steps = max(1, math.ceil(CONTACT_RELEASE_S / self.timestep_s))
        self._active: dict[tuple[str, str, str | None], int] = {}
        self._pending: list[Contact] = []

    # ------------------------------------------------------------------ construction
    def _create_walls(self, boxes: np.ndarray) -> list[int]:
        if len(boxes) == 0:
            return []
        c = self._client
        tiles = np.floor(boxes[:, :2] / _WALL_TILE_M).astype(np.int64)
        order = np.lexsort((boxes[:, 1], boxes[:, 0], tiles[:, 1], tiles[:, 0]))
        boxes = boxes[order]
        hz = 0.5 * self.wall_height_m
        ids = []
        for start in range(0, len(boxes), _WALL_SHAPES_PER_BODY):
            chunk = boxes[start:start + _WALL_SHAPES_PER_BODY]
            n = len(chunk)
            half = np.column_stack([chunk[:, 2], chunk[:, 3], np.full(n, hz)])
            pos = np.column_stack([chunk[:, 0], chunk[:, 1], np.full(n, hz)])
            shape = pybullet.createCollisionShapeArray(
                [pybullet.GEOM_BOX] * n, halfExtents=half.tolist(), collisionFramePositions=pos.tolist(),
                physicsClientId=c)
            ids.append(pybullet.createMultiBody(0, shape, physicsClientId=c))
        return ids

    def add_robot(self, name: str, model: RobotModel, x: float, y: float, yaw: float) -> None:
        """Add a robot body of ``model``'s true footprint, centred at (x, y) [m], heading ``yaw`` [rad]."""
        c = self._require_open()
        if not isinstance(name, str) or not name:
            raise ConfigError(f"must be a non-empty string, got {name!r}", field="robot name")
        if name in self._index:
            raise ConfigError(f"robot {name!r} already exists", field="robot name")
        if not all(isinstance(v, (int, float)) and math.isfinite(v) for v in (x, y, yaw)):
            raise ConfigError(f"pose must be finite numbers, got {(x, y, yaw)!r}", field=f"{name}.pose")
        h = model.height_m
        m = model.mass_kg
        if model.footprint.is_circle:
            shape = pybullet.createCollisionShape(pybullet.GEOM_CYLINDER, radius=model.radius_m, height=h,
                                                  physicsClientId=c)
            izz = 0.5 * m * model.radius_m ** 2
        else:
            shape = pybullet.createCollisionShape(
                pybullet.GEOM_BOX, halfExtents=[0.5 * model.length_m, 0.5 * model.width_m, 0.5 * h],
                physicsClientId=c)
            izz = m * (model.length_m ** 2 + model.width_m ** 2) / 12.0
        z = 0.5 * h
        body = pybullet.createMultiBody(
            m, shape, basePosition=[x, y, z],
            baseOrientation=pybullet.getQuaternionFromEuler([0, 0, yaw]),
            useMaximalCoordinates=True, physicsClientId=c)
        pybullet.changeDynamics(body, -1, mass=m, localInertiaDiagonal=[0.0, 0.0, izz], linearDamping=0.0,
                                angularDamping=0.0, lateralFriction=0.0, spinningFriction=0.0,
                                rollingFriction=0.0, restitution=0.0, physicsClientId=c)
        self._index[name] = len(self._names)
        self._names.append(name)
        self._body_ids.append(body)
        self._body_to_name[body] = name
        self.models[name] = model
        self._z.append(z)
        self._z_arr = np.array(self._z)
        pose = np.array([[x, y, wrap_angle(yaw)]], dtype=float)
        self._pose = np.vstack([self._pose, pose])
        self._prev_pose = np.vstack([self._prev_pose, pose])
        self._cmd = np.vstack([self._cmd, np.zeros((1, 3))])

    # ------------------------------------------------------------------ driving
    def set_velocity_command(self, name: str, vx_world: float, vy_world: float, yaw_rate: float) -> None:
        """Velocity held from the next step on: world-frame [m/s] and yaw rate [rad/s]."""
        i = self._robot_index(name)
        if not all(math.isfinite(v) for v in (vx_world, vy_world, yaw_rate)):
            raise ConfigError(f"velocity must be finite, got {(vx_world, vy_world, yaw_rate)!r}",
                              field=f"{name}.velocity")
        self._cmd[i] = (vx_world, vy_world, yaw_rate)

    def set_velocity_commands(self, commands: np.ndarray) -> None:
        """All commands at once: an (N, 3) array (vx_world, vy_world, yaw_rate) in ``robot_names`` order."""
        cmd = np.asarray(commands, dtype=float)
        if cmd.shape != self._cmd.shape or not np.isfinite(cmd).all():
            raise ConfigError(f"must be a finite array of shape {self._cmd.shape}, got {cmd.shape}",
                              field="velocity commands")
        self._cmd[:] = cmd

    def set_pose(self, name: str, x: float, y: float, yaw: float) -> None:
        """Teleport a robot (no contact resolution on the way) and zero its command."""
        c = self._require_open()
        i = self._robot_index(name)
        pybullet.resetBasePositionAndOrientation(self._body_ids[i], [x, y, self._z[i]],
                                                 pybullet.getQuaternionFromEuler([0, 0, yaw]), physicsClientId=c)
        pybullet.resetBaseVelocity(self._body_ids[i], [0, 0, 0], [0, 0, 0], physicsClientId=c)
        self._cmd[i] = 0.0
        self._pose[i] = self._prev_pose[i] = (x, y, wrap_angle(yaw))

    def step(self) -> None:
        """Advance one fixed timestep: apply the commands, resolve contacts, update poses and episodes."""
        c = self._require_open()
        reset_vel = pybullet.resetBaseVelocity
        get_pose = pybullet.getBasePositionAndOrientation
        cmd = self._cmd.tolist()
        bodies = self._body_ids
        for body, (vx, vy, wz) in zip(bodies, cmd, strict=True):
            reset_vel(body, (vx, vy, 0.0), (0.0, 0.0, wz), physicsClientId=c)
        pybullet.stepSimulation(physicsClientId=c)
        self._prev_pose = self._pose
        if bodies:
            raw = np.array([pos + q for pos, q in [get_pose(b, physicsClientId=c) for b in bodies]])
            qx, qy, qz, qw = raw[:, 3], raw[:, 4], raw[:, 5], raw[:, 6]
            yaw = np.arctan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))
            self._pose = np.column_stack([raw[:, 0], raw[:, 1], yaw])
            drift = (np.abs(raw[:, 2] - self._z_arr) > _Z_TOLERANCE_M) | (np.abs(qx) > 1e-9) | (np.abs(qy) > 1e-9)
            for i in np.flatnonzero(drift).tolist():  # contacts pushed it off the plane (rare)
                x, y, a = self._pose[i].tolist()
                pybullet.resetBasePositionAndOrientation(
                    bodies[i], (x, y, self._z[i]), (0.0, 0.0, math.sin(0.5 * a), math.cos(0.5 * a)),
                    physicsClientId=c)
        self.step_count += 1
        self._update_contacts()

    def _update_contacts(self) -> None:
        step = self.step_count
        active = self._active
        names = self._body_to_name
        walls = self._wall_ids
        key: tuple[str, str, str | None]  # (kind, robot, other robot or None for a wall)
        for cp in pybullet.getContactPoints(physicsClientId=self._client):
            if cp[8] > CONTACT_DISTANCE_M:
                continue
            a, b = cp[1], cp[2]
            na, nb = names.get(a), names.get(b)
            if na is not None and nb is not None:
                key = ("robot", na, nb) if na < nb else ("robot", nb, na)
            elif na is not None and b in walls:
                key = ("wall", na, None)
            elif nb is not None and a in walls:
                key = ("wall", nb, None)
            else:
                continue
            if key not in active:
                self._pending.append(Contact(*key))
                if key[0] == "robot":
                    self.robot_robot_contacts += 1
                else:
                    self.robot_wall_contacts += 1
            active[key] = step
        horizon = step - self._release_steps
        for key in [k for k, last in active.items() if last <= horizon]:
            del active[key]

    # ------------------------------------------------------------------ reading
    @property
    def robot_names(self) -> list[str]:
        """Robot names in insertion order: the row order of ``pose_array`` and ``velocity_array``."""
        return list(self._names)

    @property
    def time_s(self) -> float:
        return self.step_count * self.timestep_s

    def body_id(self, name: str) -> int:
        return self._body_ids[self._robot_index(name)]

    def pose_array(self) -> np.ndarray:
        """(N, 3) copy of (x, y, yaw) [m, m, rad] in ``robot_names`` order, yaw in (-pi, pi]."""
        return self._pose.copy()

    def poses(self) -> dict[str, tuple[float, float, float]]:
        """{name: (x, y, yaw)} after the last step."""
        return {n: (float(p[0]), float(p[1]), float(p[2]))
                for n, p in zip(self._names, self._pose.tolist(), strict=True)}

    def pose(self, name: str) -> tuple[float, float, float]:
        x, y, yaw = self._pose[self._robot_index(name)].tolist()
        return x, y, yaw

    def velocity_array(self) -> np.ndarray:
        """(N, 3) world-frame (vx, vy, wz) actually moved over the last step (pose difference / dt)."""
        d = self._pose - self._prev_pose
        d[:, 2] = (d[:, 2] + math.pi) % (2 * math.pi) - math.pi
        return d / self.timestep_s

    def velocity(self, name: str) -> tuple[float, float, float]:
        vx, vy, wz = self.velocity_array()[self._robot_index(name)].tolist()
        return vx, vy, wz

    def command_array(self) -> np.ndarray:
        return self._cmd.copy()

    def new_contacts(self) -> list[Contact]:
        """Contact episodes that started since the last call (each episode is reported once)."""
        out, self._pending = self._pending, []
        return out

    def active_contacts(self) -> list[Contact]:
        """Episodes still in progress (touching now or within ``CONTACT_RELEASE_S``)."""
        return [Contact(*k) for k in self._active]

    # ------------------------------------------------------------------ plumbing
    @property
    def client_id(self) -> int:
        return self._require_open()

    def _require_open(self) -> int:
        if self._client is None:
            raise RuntimeError("PhysicsWorld is closed")
        return self._client

    def _robot_index(self, name: str) -> int:
        try:
            return self._index[name]
        except KeyError:
            raise ConfigError(f"unknown robot {name!r}", field="robot name") from None

    def close(self) -> None:
        if self._client is not None:
            try:
                pybullet.disconnect(physicsClientId=self._client)
            finally:
                self._client = None

    def __enter__(self) -> PhysicsWorld:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __del__(self) -> None:  # best effort; close() is the contract
        with contextlib.suppress(Exception):
            self.close()
