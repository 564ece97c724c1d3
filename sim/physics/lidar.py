"""Planar lidar scans for many robots in one ``rayTestBatch`` (numpy-built rays, no per-ray Python).

Conventions:
* ``angles(spec)`` are in the robot frame, counter-clockwise from +x, evenly spread over the field of
  view and centred on 0 (``-fov/2 .. +fov/2``; a full 360-degree sensor does not repeat its end ray).
* A range is measured from the sensor (``model.lidar_offset_x_m`` ahead of the robot centre) [m];
  a ray that hits nothing reports ``spec.range_m``.
* Own body: every ray starts just outside the robot's own footprint (``START_MARGIN_M`` beyond the
  point where it leaves the cylinder/box), so it cannot hit its own body, and the distance skipped
  is added back. Consequence: an obstacle closer than that to the sensor (i.e. touching the robot)
  reads as the start distance at best.
* Rays run horizontally at half the height of the lowest robot (or wall), so they hit every robot
  body and wall in the world.
* pybullet accepts at most ``MAX_BATCH`` (16383, one less than its declared limit) rays per call; larger
  scans are split into chunks of that size, in order (results are independent of chunking).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from functools import lru_cache
from itertools import pairwise

import numpy as np

from fsm.config.errors import ConfigError
from sim.physics.physics_world import PhysicsWorld
from sim.physics.pybullet_client import pybullet
from sim.robots.robot_model import LidarSpec, RobotModel

#: Rays start this far outside the robot's own footprint [m].
START_MARGIN_M = 0.01
#: Rays per ``rayTestBatch`` call. pybullet 3.2.7 declares MAX_RAY_INTERSECTION_BATCH_SIZE = 16384 but
#: (measured) returns an EMPTY result for exactly 16384 numpy rays and truncates a 16384-item list to
#: 16383 results; 16383 works. Each call's result length is checked.
#: Batches smaller than this are cast on one thread (thread start-up costs more than it saves).
#: Measured (2 cores, 3 m obstacle-check rays among 30 robots): ~230-ray batches 1.27 -> 0.93 ms with
#: threads, ~420-ray batches 2.58 -> 1.83 ms; at 32-128 rays no consistent gain.
SMALL_BATCH_RAYS = 128
MAX_BATCH = int(getattr(pybullet, "MAX_RAY_INTERSECTION_BATCH_SIZE", 16384)) - 1


@lru_cache(maxsize=64)
def _angles_cached(fov_rad: float, rays: int) -> np.ndarray:
    if rays == 1:
        a = np.zeros(1)
    elif fov_rad >= 2 * math.pi - 1e-9:
        a = np.linspace(-math.pi, math.pi, rays, endpoint=False)
    else:
        a = np.linspace(-0.5 * fov_rad, 0.5 * fov_rad, rays)
    a.setflags(write=False)
    return a


def angles(spec: LidarSpec) -> np.ndarray:
    """Ray angles of ``spec`` in the robot frame [rad] (read-only array of ``spec.rays``)."""
    return _angles_cached(float(spec.fov_rad), int(spec.rays))


@lru_cache(maxsize=64)
def _start_offsets(kind: str, radius_m: float, length_m: float, width_m: float, offset_x_m: float,
                   fov_rad: float, rays: int, range_m: float) -> np.ndarray:
    """Distance from the sensor to just outside the own footprint, per ray [m]."""
    a = _angles_cached(fov_rad, rays)
    dx, dy = np.cos(a), np.sin(a)
    t: np.ndarray
    if kind == "circle":
        b = offset_x_m * dx
        c = offset_x_m ** 2 - radius_m ** 2  # < 0: the sensor is inside
        t = -b + np.sqrt(np.maximum(b * b - c, 0.0))
    else:
        hx, hy = 0.5 * length_m, 0.5 * width_m
        with np.errstate(divide="ignore", invalid="ignore"):
            tx = np.where(np.abs(dx) > 1e-12, (np.sign(dx) * hx - offset_x_m) / dx, np.inf)
            ty = np.where(np.abs(dy) > 1e-12, (np.sign(dy) * hy) / dy, np.inf)
        t = np.minimum(tx, ty)
    t = np.asarray(np.clip(t + START_MARGIN_M, 0.0, range_m))
    t.setflags(write=False)
    return t


def start_offsets(model: RobotModel, spec: LidarSpec | None = None) -> np.ndarray:
    spec = spec or model.lidar
    return _start_offsets(model.footprint.kind.value, model.radius_m, model.length_m, model.width_m,
                          model.lidar_offset_x_m, float(spec.fov_rad), int(spec.rays), float(spec.range_m))


class RayBatch:
    """The rays one `LidarScanner.cast` cast, concatenated in robot order: ``ranges`` [m] from the
    sensor, hit ``bodies`` (-1: nothing), ray ``angles`` [rad] in the robot frame, ``range_m`` (the
    sensor's range) per ray, and ``counts`` rays per robot."""

    __slots__ = ("ranges", "bodies", "angles", "counts", "range_m")

    def __init__(self, ranges: np.ndarray, bodies: np.ndarray, angles_rad: np.ndarray, counts: np.ndarray,
                 range_m: np.ndarray) -> None:
        self.ranges, self.bodies, self.angles, self.counts, self.range_m = ranges, bodies, angles_rad, counts, range_m

    def bounds(self) -> list[int]:
        bounds: list[int] = np.concatenate([[0], np.cumsum(self.counts)]).tolist()
        return bounds

    def split(self, ray_masks: Sequence[np.ndarray | None] | None = None
              ) -> tuple[list[np.ndarray], list[np.ndarray]]:
        """Ranges and hit bodies per robot, full sensor length: rays not cast (masked out) report NaN
        and body -1."""
        bounds = self.bounds()
        out = [self.ranges[a:b] for a, b in pairwise(bounds)]
        bodies = [self.bodies[a:b] for a, b in pairwise(bounds)]
        if ray_masks is not None:
            for i, mask in enumerate(ray_masks):
                if mask is not None:
                    out[i] = self.expand(out[i], mask)
                    ids = np.full(len(mask), -1, dtype=np.int64)
                    ids[mask] = bodies[i]
                    bodies[i] = ids
        return out, bodies

    @staticmethod
    def expand(ranges: np.ndarray, mask: np.ndarray | None) -> np.ndarray:
        """A robot's cast ``ranges`` at full sensor length (NaN where ``mask`` did not cast)."""
        if mask is None:
            return ranges
        full = np.full(len(mask), np.nan)
        full[mask] = ranges
        return full


class LidarScanner:
    """Casts the lidars of any subset of the robots in ``physics`` in one batch."""

    def __init__(self, physics: PhysicsWorld, num_threads: int = 0) -> None:
        """``num_threads``: pybullet ray threads, 0 = all cores (measured 1.4-1.8x faster than 1)."""
        self.physics = physics
        self.num_threads = int(num_threads)
        self.rays_cast = 0
        # (robot, id(spec), id(mask)) -> (spec, mask, model, angles, start offsets)
        self._ray_cache: dict[tuple[str, int, int],
                              tuple[LidarSpec, np.ndarray | None, RobotModel, np.ndarray, np.ndarray]] = {}

    def _rays_of(self, name: str, model: RobotModel, spec: LidarSpec, mask: np.ndarray | None
                 ) -> tuple[np.ndarray, np.ndarray]:
        """(angles, start offsets) of the rays ``mask`` selects of ``spec`` on robot ``name``.
        Cached for the same spec and model objects and the same read-only mask (a caller that
        scans the same cone every time, e.g. a differential robot's obstacle check)."""
        key = (name, id(spec), id(mask))
        hit = self._ray_cache.get(key)
        if hit is not None and hit[0] is spec and hit[1] is mask and hit[2] is model:
            return hit[3], hit[4]
        a = angles(spec)
        t0 = start_offsets(model, spec)
        if mask is not None:
            a, t0 = a[mask], t0[mask]
        if mask is None or not mask.flags.writeable:
            if len(self._ray_cache) > 256:
                self._ray_cache.clear()
            self._ray_cache[key] = (spec, mask, model, a, t0)
        return a, t0

    def ray_height_m(self) -> float:
        heights = [m.height_m for m in self.physics.models.values()]
        return 0.5 * min([*heights, self.physics.wall_height_m])

    @staticmethod
    def angles(spec: LidarSpec) -> np.ndarray:
        return angles(spec)

    def scan(self, names: Sequence[str], specs: Sequence[LidarSpec], poses: np.ndarray,
             ray_masks: Sequence[np.ndarray | None] | None = None) -> list[np.ndarray]:
        """Ranges [m] per robot: ``names[i]`` with ``specs[i]`` at ``poses[i]`` = (x, y, yaw).

        ``ray_masks[i]`` (bool, one per ray of ``specs[i]``) casts only those rays of the sensor
        (e.g. the cone the obstacle check needs); the rays not cast report NaN.
        """
        return self.scan_with_hits(names, specs, poses, ray_masks)[0]

    def scan_with_hits(self, names: Sequence[str], specs: Sequence[LidarSpec], poses: np.ndarray,
                       ray_masks: Sequence[np.ndarray | None] | None = None
                       ) -> tuple[list[np.ndarray], list[np.ndarray]]:
        """Like `scan`, plus the pybullet body id each ray hit per robot (-1: nothing, not cast)."""
        batch = self.cast(names, specs, poses, ray_masks)
        if batch is None:
            return [], []
        return batch.split(ray_masks)

    def cast(self, names: Sequence[str], specs: Sequence[LidarSpec], poses: np.ndarray,
             ray_masks: Sequence[np.ndarray | None] | None = None) -> RayBatch | None:
        """The rays actually cast for all robots, concatenated in robot order (see `RayBatch`);
        None for no robots. Arguments as for `scan`."""
        poses = np.asarray(poses, dtype=float).reshape(-1, 3)
        if not (len(names) == len(specs) == len(poses)):
            raise ConfigError(f"names, specs and poses differ in length ({len(names)}, {len(specs)}, "
                              f"{len(poses)})", field="lidar scan")
        if len(names) == 0:
            return None
        z = self.ray_height_m()
        # Gather every robot's rays first, then build all start/end points with one set of numpy
        # operations (docs/PERFORMANCE.md: per-ray or per-robot array building dominates otherwise).
        angle_parts, t0_parts, counts = [], [], []
        sensor = np.empty((len(names), 4))  # sensor x, y, yaw, range per robot
        masks = list(ray_masks) if ray_masks is not None else [None] * len(names)
        models = self.physics.models
        for i, (name, spec, (x, y, yaw), mask) in enumerate(zip(names, specs, poses.tolist(), masks, strict=True)):
            model = models.get(name)
            if model is None:
                raise ConfigError(f"unknown robot {name!r}", field="lidar scan")
            a, t0 = self._rays_of(name, model, spec, mask)
            ox = model.lidar_offset_x_m
            sensor[i] = (x + ox * math.cos(yaw), y + ox * math.sin(yaw), yaw, spec.range_m)
            angle_parts.append(a)
            t0_parts.append(t0)
            counts.append(len(a))
        per_ray = np.repeat(sensor, counts, axis=0)
        local = np.concatenate(angle_parts)
        wa = local + per_ray[:, 2]
        t0 = np.concatenate(t0_parts)
        rmax = per_ray[:, 3]
        dx, dy = np.cos(wa), np.sin(wa)
        n = len(wa)
        fr = np.empty((n, 3))
        to = np.empty((n, 3))
        fr[:, 0] = per_ray[:, 0] + dx * t0
        fr[:, 1] = per_ray[:, 1] + dy * t0
        to[:, 0] = per_ray[:, 0] + dx * rmax
        to[:, 1] = per_ray[:, 1] + dy * rmax
        fr[:, 2] = to[:, 2] = z
        frac = np.empty(len(fr))
        body = np.empty(len(fr), dtype=np.int64)
        c = self.physics.client_id
        # Worker threads only pay off for large batches (measured: no gain below ~128 rays).
        threads = self.num_threads if len(fr) >= SMALL_BATCH_RAYS else 1
        for k in range(0, len(fr), MAX_BATCH):
            res = pybullet.rayTestBatch(fr[k:k + MAX_BATCH], to[k:k + MAX_BATCH], numThreads=threads,
                                        physicsClientId=c)
            if len(res) != min(MAX_BATCH, len(fr) - k):
                raise RuntimeError(f"rayTestBatch returned {len(res)} results for {min(MAX_BATCH, len(fr) - k)} rays")
            frac[k:k + len(res)] = [r[2] for r in res]
            body[k:k + len(res)] = [r[0] for r in res]
        self.rays_cast += len(fr)
        ranges = np.where(body >= 0, t0 + frac * (rmax - t0), rmax)
        return RayBatch(ranges, body, local, np.asarray(counts, dtype=np.int64), rmax)

    def scan_robots(self, names: Sequence[str] | None = None, rays: int | None = None) -> list[np.ndarray]:
        """Scan ``names`` (default: all) at their current poses with their models' lidars.

        ``rays`` overrides the ray count (same field of view), e.g. a coarse scan for the obstacle check.
        """
        phys = self.physics
        names = list(phys.robot_names if names is None else names)
        specs = [phys.models[n].lidar if rays is None else phys.models[n].with_lidar_rays(rays).lidar
                 for n in names]
        all_poses = phys.pose_array()
        index = {n: i for i, n in enumerate(phys.robot_names)}
        poses = all_poses[[index[n] for n in names]] if names else np.zeros((0, 3))
        return self.scan(names, specs, poses)


def nearest_ahead(ranges: np.ndarray, angles: np.ndarray, half_width_m: float, direction_rad: float = 0.0,
                  sensor_offset_x_m: float = 0.0, max_range_m: float | None = None) -> float:
    """Nearest obstacle ahead inside a corridor, as distance from the robot centre along the corridor [m].

    The corridor starts at the robot centre, points along ``direction_rad`` (robot frame; 0 = straight
    ahead, pi/2 = left, e.g. the direction of motion of a strafing robot) and is ``2 * half_width_m``
    wide. Lidar points are ``ranges`` at ``angles`` from the sensor, ``sensor_offset_x_m`` ahead of the
    centre. Rays at or beyond ``max_range_m`` (no return) are ignored. Returns ``inf`` if the corridor
    is clear. Subtract the footprint's extent in that direction for the free gap.
    """
    r = np.asarray(ranges, dtype=float)
    a = np.asarray(angles, dtype=float)
    valid = np.isfinite(r)
    if max_range_m is not None:
        valid &= r < max_range_m - 1e-6
    if not valid.any():
        return math.inf
    r, a = r[valid], a[valid]
    px = sensor_offset_x_m + r * np.cos(a)
    py = r * np.sin(a)
    c, s = math.cos(direction_rad), math.sin(direction_rad)
    along = px * c + py * s
    lateral = -px * s + py * c
    inside = (along > 0.0) & (np.abs(lateral) <= half_width_m)
    if not inside.any():
        return math.inf
    return float(along[inside].min())

