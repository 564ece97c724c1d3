"""A vector floor plan (walls, doors, rooms, furniture) in YAML, rasterised to an `OccupancyGrid`.

Format (all lengths in metres, world frame, x east, y north)::

    name: hospital                    # optional, for labels
    size_m: [48.0, 28.0]              # outer size; the plan covers [origin, origin + size]
    origin_m: [0.0, 0.0]              # optional, world coordinates of the lower-left corner
    wall_thickness_m: 0.2             # optional default for walls (0.2)
    outer_wall_thickness_m: 0.3       # optional; > 0 draws a closed border inside the outline
    walls:                            # polylines; each piece is a box with square ends that
      - points: [[12, 7.5], [48, 7.5]]#   reach half a thickness past the vertex (closed corners)
        thickness_m: 0.2              # optional, overrides the default
    doors:                            # gaps cut into the wall piece the centre lies on
      - at: [16.0, 7.5]
        width_m: 1.4
        name: Ward D door             # optional
    rooms:                            # named rectangles: labels, drawing, documentation
      - name: Ward D
        kind: ward                    # optional free text (ward, storage, lab, ...)
        rect: [12, 0, 20, 7.5]        # [x0, y0, x1, y1]
    furniture:                        # solid boxes (beds, desks, shelves)
      - name: bed
        rect: [13, 25.7, 14, 27.8]

Rasterisation marks a cell occupied when its centre lies inside a wall box or furniture box.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from itertools import pairwise
from pathlib import Path
from typing import Any, TypeGuard

import numpy as np

from fsm.config.errors import ConfigError
from sim.maps.occupancy_grid import OccupancyGrid
from sim.maps.ros_map import line_of, read_yaml_file

DEFAULT_WALL_THICKNESS_M = 0.2
DEFAULT_RESOLUTION_M = 0.05
_EPS = 1e-9


@dataclass(frozen=True)
class Wall:
    """A polyline wall: ``points`` [(x, y)] [m], ``thickness_m`` [m]."""

    points: tuple[tuple[float, float], ...]
    thickness_m: float


@dataclass(frozen=True)
class Door:
    """A gap of ``width_m`` [m] centred at (``x_m``, ``y_m``) in the wall piece under it."""

    x_m: float
    y_m: float
    width_m: float
    name: str = ""


@dataclass(frozen=True)
class Room:
    """A named axis-aligned room rectangle [m] (for labels, drawing and documentation)."""

    name: str
    x0_m: float
    y0_m: float
    x1_m: float
    y1_m: float
    kind: str = ""

    @property
    def center(self) -> tuple[float, float]:
        """Centre (x, y) [m], where a label goes."""
        return (0.5 * (self.x0_m + self.x1_m), 0.5 * (self.y0_m + self.y1_m))

    @property
    def polygon(self) -> np.ndarray:
        """Corners, counter-clockwise from the lower-left, shape (4, 2) [m]."""
        return np.array([[self.x0_m, self.y0_m], [self.x1_m, self.y0_m],
                         [self.x1_m, self.y1_m], [self.x0_m, self.y1_m]])

    def contains(self, x: float, y: float) -> bool:
        """True when (x, y) [m] lies inside the rectangle (edges included)."""
        return self.x0_m <= x <= self.x1_m and self.y0_m <= y <= self.y1_m


@dataclass(frozen=True)
class Furniture:
    """A solid axis-aligned box [m]."""

    name: str
    x0_m: float
    y0_m: float
    x1_m: float
    y1_m: float


@dataclass(frozen=True)
class WallPiece:
    """One straight wall segment after the door gaps are cut: centreline (x0, y0)-(x1, y1) [m],
    ``thickness_m``; ``cap_start``/``cap_end`` say whether the box reaches half a thickness past
    that end (a polyline vertex) or stops flush (a door jamb)."""

    x0_m: float
    y0_m: float
    x1_m: float
    y1_m: float
    thickness_m: float
    cap_start: bool = True
    cap_end: bool = True

    def corners(self) -> np.ndarray:
        """The wall box's four corners, shape (4, 2) [m]."""
        p0 = np.array([self.x0_m, self.y0_m])
        p1 = np.array([self.x1_m, self.y1_m])
        d = p1 - p0
        length = float(np.hypot(*d))
        u = d / length if length > 0 else np.array([1.0, 0.0])
        n = np.array([-u[1], u[0]]) * (0.5 * self.thickness_m)
        a = p0 - u * (0.5 * self.thickness_m if self.cap_start else 0.0)
        b = p1 + u * (0.5 * self.thickness_m if self.cap_end else 0.0)
        return np.array([a - n, b - n, b + n, a + n])


@dataclass
class FloorPlan:
    """A parsed floor plan; `rasterise` turns it into an `OccupancyGrid`."""

    width_m: float
    height_m: float
    origin_x_m: float = 0.0
    origin_y_m: float = 0.0
    walls: list[Wall] = field(default_factory=list)
    doors: list[Door] = field(default_factory=list)
    rooms: list[Room] = field(default_factory=list)
    furniture: list[Furniture] = field(default_factory=list)
    outer_wall_thickness_m: float = 0.0
    name: str = ""
    source_path: Path | None = None

    def outer_walls(self) -> list[Wall]:
        """The border walls implied by ``outer_wall_thickness_m`` (inside the outline)."""
        t = self.outer_wall_thickness_m
        if t <= 0:
            return []
        h = 0.5 * t
        x0, y0 = self.origin_x_m + h, self.origin_y_m + h
        x1, y1 = self.origin_x_m + self.width_m - h, self.origin_y_m + self.height_m - h
        return [Wall(((x0, y0), (x1, y0), (x1, y1), (x0, y1), (x0, y0)), t)]

    def wall_pieces(self) -> list[WallPiece]:
        """Every straight wall box, door gaps cut out (for rasterising and drawing)."""
        raw: list[WallPiece] = []
        for wall in self.outer_walls() + self.walls:
            for (ax, ay), (bx, by) in pairwise(wall.points):
                raw.append(WallPiece(ax, ay, bx, by, wall.thickness_m))
        cuts: dict[int, list[tuple[float, float]]] = {}
        for door in self.doors:
            index, t = self._host_piece(raw, door)
            half = 0.5 * door.width_m / _length(raw[index])
            cuts.setdefault(index, []).append((t - half, t + half))
        pieces: list[WallPiece] = []
        for index, piece in enumerate(raw):
            if index not in cuts:
                pieces.append(piece)
                continue
            spans = sorted(cuts[index])
            start, cap_start = 0.0, piece.cap_start
            for lo, hi in spans:
                if lo > start + _EPS:
                    pieces.append(_sub_piece(piece, start, lo, cap_start, False))
                start, cap_start = max(start, hi), False
            if start < 1.0 - _EPS:
                pieces.append(_sub_piece(piece, start, 1.0, cap_start, piece.cap_end))
        return pieces

    def _host_piece(self, pieces: list[WallPiece], door: Door) -> tuple[int, float]:
        """The piece a door sits on and the door centre's parameter t in [0, 1] along it."""
        best: tuple[float, int, float] | None = None
        for index, piece in enumerate(pieces):
            length = _length(piece)
            if length <= 0:
                continue
            ux, uy = (piece.x1_m - piece.x0_m) / length, (piece.y1_m - piece.y0_m) / length
            dx, dy = door.x_m - piece.x0_m, door.y_m - piece.y0_m
            along = dx * ux + dy * uy
            across = abs(-dx * uy + dy * ux)
            if across > 0.5 * piece.thickness_m + 1e-6:
                continue
            half = 0.5 * door.width_m
            if along - half < -1e-6 or along + half > length + 1e-6:
                continue
            if best is None or across < best[0]:
                best = (across, index, along / length)
        if best is None:
            raise ConfigError(f"door at ({door.x_m}, {door.y_m}) width {door.width_m} m does not "
                              "lie within a single straight wall piece",
                              file=str(self.source_path) if self.source_path else None,
                              field=f"doors ({door.name or 'unnamed'})")
        return best[1], best[2]

    def room_at(self, x: float, y: float) -> Room | None:
        """The first room whose rectangle contains (x, y) [m], else None."""
        for room in self.rooms:
            if room.contains(x, y):
                return room
        return None

    def rasterise(self, resolution_m: float = DEFAULT_RESOLUTION_M) -> OccupancyGrid:
        """The plan as an `OccupancyGrid` covering exactly the outline at ``resolution_m`` [m]."""
        if not resolution_m > 0:
            raise ValueError(f"resolution_m must be > 0, got {resolution_m}")
        nx = round(self.width_m / resolution_m)
        ny = round(self.height_m / resolution_m)
        occupied = np.zeros((ny, nx), dtype=bool)
        xs = self.origin_x_m + (np.arange(nx) + 0.5) * resolution_m
        ys = self.origin_y_m + (np.arange(ny) + 0.5) * resolution_m
        for piece in self.wall_pieces():
            _fill_convex(occupied, xs, ys, piece.corners(), resolution_m,
                         self.origin_x_m, self.origin_y_m)
        for box in self.furniture:
            corners = np.array([[box.x0_m, box.y0_m], [box.x1_m, box.y0_m],
                                [box.x1_m, box.y1_m], [box.x0_m, box.y1_m]])
            _fill_convex(occupied, xs, ys, corners, resolution_m, self.origin_x_m, self.origin_y_m)
        return OccupancyGrid(occupied, resolution_m, self.origin_x_m, self.origin_y_m)


def _length(piece: WallPiece) -> float:
    return math.hypot(piece.x1_m - piece.x0_m, piece.y1_m - piece.y0_m)


def _sub_piece(piece: WallPiece, t0: float, t1: float, cap0: bool, cap1: bool) -> WallPiece:
    dx, dy = piece.x1_m - piece.x0_m, piece.y1_m - piece.y0_m
    return WallPiece(piece.x0_m + t0 * dx, piece.y0_m + t0 * dy, piece.x0_m + t1 * dx,
                     piece.y0_m + t1 * dy, piece.thickness_m, cap0, cap1)


def _fill_convex(occupied: np.ndarray, xs: np.ndarray, ys: np.ndarray, corners: np.ndarray,
                 res: float, ox: float, oy: float) -> None:
    """Mark cells whose centre lies inside the convex counter-clockwise polygon ``corners``."""
    lo = corners.min(axis=0)
    hi = corners.max(axis=0)
    ix0 = max(math.floor((lo[0] - ox) / res), 0)
    ix1 = min(math.ceil((hi[0] - ox) / res) + 1, occupied.shape[1])
    iy0 = max(math.floor((lo[1] - oy) / res), 0)
    iy1 = min(math.ceil((hi[1] - oy) / res) + 1, occupied.shape[0])
    if ix0 >= ix1 or iy0 >= iy1:
        return
    px = xs[None, ix0:ix1]
    py = ys[iy0:iy1, None]
    inside = np.ones((iy1 - iy0, ix1 - ix0), dtype=bool)
    n = len(corners)
    for k in range(n):
        ax, ay = corners[k]
        bx, by = corners[(k + 1) % n]
        cross = (bx - ax) * (py - ay) - (by - ay) * (px - ax)
        inside &= cross >= -1e-12
    occupied[iy0:iy1, ix0:ix1] |= inside


# --- parsing ------------------------------------------------------------------------------------
class _Ctx:
    def __init__(self, path: Path) -> None:
        self.file = str(path)

    def fail(self, problem: str, node: Any, key: Any, field_name: str) -> ConfigError:
        return ConfigError(problem, file=self.file, line=line_of(node, key), field=field_name)

    def number(self, node: dict[str, Any], key: str, where: str, *, positive: bool = False,
               default: float | None = None) -> float:
        if key not in node:
            if default is not None:
                return default
            raise self.fail("missing required key", node, None, f"{where}{key}")
        value = node[key]
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise self.fail(f"must be a finite number, got {value!r}", node, key, f"{where}{key}")
        if positive and value <= 0:
            raise self.fail(f"must be > 0, got {value}", node, key, f"{where}{key}")
        return float(value)

    def pair(self, node: dict[str, Any], key: str, where: str) -> tuple[float, float]:
        value = node.get(key)
        if not _is_numbers(value, 2):
            raise self.fail(f"must be [x, y] (two numbers), got {value!r}", node, key,
                            f"{where}{key}")
        return float(value[0]), float(value[1])

    def rect(self, node: dict[str, Any], where: str) -> tuple[float, float, float, float]:
        value = node.get("rect")
        if not _is_numbers(value, 4):
            raise self.fail(f"must be [x0, y0, x1, y1] (four numbers), got {value!r}", node,
                            "rect", f"{where}rect")
        x0, y0, x1, y1 = (float(v) for v in value)
        if not (x1 > x0 and y1 > y0):
            raise self.fail(f"needs x1 > x0 and y1 > y0, got {list(value)}", node, "rect",
                            f"{where}rect")
        return x0, y0, x1, y1

    def items(self, doc: dict[str, Any], key: str) -> list[dict[str, Any]]:
        value = doc.get(key, [])
        if value is None:
            return []
        if not isinstance(value, list):
            raise self.fail("must be a list", doc, key, key)
        for i, item in enumerate(value):
            if not isinstance(item, dict):
                raise self.fail(f"must be a mapping, got {item!r}", value, i, f"{key}[{i}]")
        return value


def _is_numbers(value: Any, n: int) -> TypeGuard[Sequence[float]]:
    return (isinstance(value, (list, tuple)) and len(value) == n
            and all(not isinstance(v, bool) and isinstance(v, (int, float)) and math.isfinite(v)
                    for v in value))


def parse_floor_plan(doc: Any, path: str | Path) -> FloorPlan:
    """Build a `FloorPlan` from loaded YAML data; ``path`` names the file in errors."""
    path = Path(path)
    ctx = _Ctx(path)
    if not isinstance(doc, dict):
        raise ConfigError("a floor plan must be a mapping with size_m, walls, doors, rooms",
                          file=str(path))
    known = {"name", "size_m", "origin_m", "wall_thickness_m", "outer_wall_thickness_m", "walls",
             "doors", "rooms", "furniture", "resolution_m", "description"}
    for key in doc:
        if key not in known:
            raise ctx.fail(f"unknown key (expected one of {', '.join(sorted(known))})", doc, key,
                           str(key))
    if "size_m" not in doc:
        raise ctx.fail("missing required key", doc, None, "size_m")
    width, height = ctx.pair(doc, "size_m", "")
    if width <= 0 or height <= 0:
        raise ctx.fail(f"must be positive, got {[width, height]}", doc, "size_m", "size_m")
    ox, oy = ctx.pair(doc, "origin_m", "") if "origin_m" in doc else (0.0, 0.0)
    default_t = ctx.number(doc, "wall_thickness_m", "", positive=True,
                           default=DEFAULT_WALL_THICKNESS_M)
    outer_t = ctx.number(doc, "outer_wall_thickness_m", "", default=0.0)
    if outer_t < 0:
        raise ctx.fail(f"must be >= 0, got {outer_t}", doc, "outer_wall_thickness_m",
                       "outer_wall_thickness_m")
    walls: list[Wall] = []
    for i, item in enumerate(ctx.items(doc, "walls")):
        where = f"walls[{i}]."
        pts = item.get("points")
        if (not isinstance(pts, list) or len(pts) < 2
                or not all(_is_numbers(p, 2) for p in pts)):
            raise ctx.fail(f"must be a list of at least two [x, y] points, got {pts!r}", item,
                           "points", f"{where}points")
        thickness = ctx.number(item, "thickness_m", where, positive=True, default=default_t)
        points = tuple((float(p[0]), float(p[1])) for p in pts)
        for k in range(len(points) - 1):
            if points[k] == points[k + 1]:
                raise ctx.fail(f"repeated point {list(points[k])}", item, "points",
                               f"{where}points")
        walls.append(Wall(points, thickness))
    doors: list[Door] = []
    for i, item in enumerate(ctx.items(doc, "doors")):
        where = f"doors[{i}]."
        x, y = ctx.pair(item, "at", where)
        width_d = ctx.number(item, "width_m", where, positive=True)
        doors.append(Door(x, y, width_d, str(item.get("name", ""))))
    rooms: list[Room] = []
    seen: set[str] = set()
    for i, item in enumerate(ctx.items(doc, "rooms")):
        where = f"rooms[{i}]."
        name = item.get("name")
        if not isinstance(name, str) or not name.strip():
            raise ctx.fail(f"must be a non-empty string, got {name!r}", item, "name",
                           f"{where}name")
        if name in seen:
            raise ctx.fail(f"duplicate room name {name!r}", item, "name", f"{where}name")
        seen.add(name)
        rooms.append(Room(name, *ctx.rect(item, where), kind=str(item.get("kind", ""))))
    furniture = [Furniture(str(item.get("name", "")), *ctx.rect(item, f"furniture[{i}]."))
                 for i, item in enumerate(ctx.items(doc, "furniture"))]
    plan = FloorPlan(width, height, ox, oy, walls, doors, rooms, furniture, outer_t,
                     str(doc.get("name", "") or path.parent.name), path)
    for i, door in enumerate(doors):  # report a misplaced door with its index and line
        try:
            plan._host_piece([p for w in plan.outer_walls() + walls
                              for p in _pieces_of(w)], door)
        except ConfigError:
            raise ctx.fail(f"door at ({door.x_m}, {door.y_m}) width {door.width_m} m does not lie "
                           "within a single straight wall piece", doc["doors"], i,
                           f"doors[{i}].at") from None
    return plan


def _pieces_of(wall: Wall) -> list[WallPiece]:
    return [WallPiece(a[0], a[1], b[0], b[1], wall.thickness_m)
            for a, b in pairwise(wall.points)]


def load_floor_plan(path: str | Path) -> FloorPlan:
    """Read and validate a floor plan YAML file (see the module docstring for the format)."""
    path = Path(path)
    return parse_floor_plan(read_yaml_file(path), path)
