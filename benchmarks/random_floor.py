"""Random, plausible hospital floors, written as map directories to soak the traffic layer on.

    python benchmarks/random_floor.py --seed 1 --out /tmp/floor_1
    python benchmarks/soak.py --map /tmp/floor_1 --scenarios 20

Why: the traffic layer was tuned on two maps (our `resources/maps/hospital` and the paper's
`aws_hospital`). A rule that only works on their corridor widths, door widths and junctions is
over-fitted; soaking on floors nobody tuned it for finds that out. Each seed gives a different
floor of the same kind of building:

* a rectangular outline (34-60 m x 22-36 m) with one long east-west corridor or two (1.8-3.0 m
  clear), two joined by cross corridors through the rooms between them (some a 1.1-1.4 m service
  passage) and/or by a lobby at one end; rows of rooms (4-9 m wide) on the corridors' sides, each
  with a door onto its corridor at a random place along its wall (0.90-1.6 m: every door fits a
  Ridgeback, 0.79 m wide, with 5 cm a side, the narrow ones only with its tight planner); some
  rooms with a second door, a connecting door to a neighbour or a door onto a cross corridor,
  stub or the lobby; optionally a dead-end corridor stub and fire doors across a corridor;
* furniture along walls (beds against a ward's far wall, shelves, benches, a desk, a table), never
  in front of a door (`DOOR_KEEP_OUT_DEPTH_M`) and never on a station;
* a station per room (corridors have none) >= `STATION_CLEARANCE_M` from walls and furniture, and
  up to `PARKING_SPOTS` parking spots by the rules the bundled maps follow
  (tests/sim/test_parking.py).

A draw is checked before anything is written: every station and spot reachable by both robot
models with the planners the engine builds (`sim.engine.world_setup`: a TIAGo with its planning
radius, a Ridgeback with its roomy one or, where that does not get there, its tight one), the soak's
anchor station (the first by id: `benchmarks/soak.py` takes a start only where it plans a path from
there to that station) reachable by a Ridgeback's roomy planner from most stations, at least `MIN_STATIONS`
stations and `MIN_PARKING` spots. A draw that fails is redrawn from the next attempt's generator
(``numpy.random.default_rng([seed, attempt])``), so a seed always gives the same floor.

Writes DIR/floor_plan.yaml (`sim.maps.floor_plan` format; `load_map(DIR)` rasterises it, nothing
else is needed), DIR/stations.yaml and DIR/README.md, and prints one JSON line (size, rooms, doors
and their widths, stations, parking, the validation). soak.py takes the directory as it is
(it writes the map's absolute path into its scenarios, which resolve a map against their own
directory, and names them after the map's own name).
"""

from __future__ import annotations

import argparse
import itertools
import json
import logging
import math
import sys
from collections import Counter
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, NoReturn

import numpy as np
import yaml
from scipy import ndimage

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from fsm.config.errors import ConfigError, FleetInputError  # noqa: E402
from sim.engine.world_setup import model_planners  # noqa: E402
from sim.maps.floor_plan import FloorPlan, parse_floor_plan  # noqa: E402
from sim.maps.map_loader import FLOOR_PLAN_FILE, RASTER_RESOLUTION_M, STATIONS_FILE  # noqa: E402
from sim.maps.occupancy_grid import OccupancyGrid  # noqa: E402
from sim.motion.path_planner import GridPlanner  # noqa: E402
from sim.robots.robot_model import RobotModel, load_robot_model  # noqa: E402
from sim.traffic.geometry import distance_to_polyline  # noqa: E402

log = logging.getLogger("random_floor")

# --- the building (ours: the bundled hospital is 48 x 28 m, the AWS world about 26 x 57 m) -----
BUILDING_WIDTH_M = (34.0, 60.0)
BUILDING_DEPTH_M = (22.0, 36.0)
WALL_T_M = 0.2  # interior walls (the floor plan's default)
OUTER_WALL_T_M = 0.3  # the border, drawn inside the outline
CORRIDOR_CLEAR_M = (1.8, 3.0)  # wall face to wall face
PASSAGE_CLEAR_M = (1.1, 1.4)  # a narrow service passage between the corridors
STUB_CLEAR_M = (1.8, 2.6)  # a dead-end corridor stub
ROOM_WIDTH_M = (4.0, 9.0)  # along the corridor, wall centre to wall centre
OUTER_BAND_DEPTH_M = (5.0, 10.0)  # rooms between a corridor and the outer wall (two corridors)
SINGLE_BAND_DEPTH_M = (5.0, 13.0)  # the same with one corridor (deeper rooms)
CENTRAL_BAND_DEPTH_M = (6.0, 12.0)  # rooms between two corridors
LOBBY_WIDTH_M = (8.0, 13.0)
LOBBY_SIDE_ROOM_DEPTH_M = (4.0, 6.0)
LOBBY_MIN_DEPTH_M = 10.0  # what the side rooms leave of the lobby
SPLIT_SIDE_ROOM_M = 9.0  # a lobby wider than this gets two side rooms at an end
# --- doors -------------------------------------------------------------------------------------
MIN_DOOR_M = 0.90  # a Ridgeback (0.79 m) with 5 cm a side (sim.motion.clearance)
WIDE_DOORS_M = {1.1: 1, 1.2: 2, 1.4: 4, 1.6: 3}  # wards, imaging, elevators: beds go through
NARROW_DOORS_M = {0.9: 2, 1.0: 3, 1.1: 2, 1.2: 2, 1.4: 1}  # storage, offices, labs
CONNECTING_DOORS_M = {0.9: 1, 1.0: 2, 1.1: 1, 1.2: 1}
FIRE_DOORS_M = (1.1, 1.2, 1.4, 1.6)  # the gap left by a pair of fire doors across a corridor
FIRE_DOOR_JAMB_M = 0.3  # at least this much wall beside a fire-door gap
JAMB_M = 0.3  # a door's edge stays this far from the face of a wall meeting its own
DOOR_KEEP_OUT_DEPTH_M = 1.8  # no furniture this deep in front of a door ...
DOOR_KEEP_OUT_SIDE_M = 0.5  # ... nor this far beside it
DOOR_CLEAR_OF_DOOR_M = 1.0  # two doors on one wall: gap between them
FIRE_DOOR_CLEAR_M = 1.5  # fire doors keep this far from room doors and openings on their corridor
MIN_WALL_RUN_M = 4.0  # wall between two openings (or an opening and an end): none, or a room's width
# --- chances (per floor or per room) -------------------------------------------------------------
P_LOBBY = 0.6
P_TWO_CORRIDORS = 0.5  # when both layouts fit the depth
P_CROSS = (0.35, 0.45, 0.20)  # 0, 1, 2 cross corridors (with a lobby; without one at least 1)
P_CROSS_AT_END = 0.25
P_PASSAGE = 0.3  # a cross corridor is a narrow service passage
P_STUB = 0.4
P_FIRE_DOORS = 0.35
P_SECOND_DOOR = 0.12  # a second door onto the same corridor
P_THROUGH_DOOR = 0.15  # a room between the corridors opens onto both
P_CONNECTING_DOOR = 0.15
P_DOOR_ONTO_CROSS = 0.3
P_DOOR_ONTO_STUB = 0.5
P_DOOR_ONTO_LOBBY = 0.4
P_SIDE_ROOMS = 0.7  # at each end of a lobby
# --- furniture -----------------------------------------------------------------------------------
WALL_GAP_M = 0.05  # furniture against a wall stands this far off it
FURNITURE_GAP_M = 0.9  # between two pieces of furniture
FREE_STANDING_WALL_M = 1.2  # a free-standing piece keeps this far from walls
BED_M = (1.0, 2.1)
BED_PITCH_M = 2.6
BED_SHIFTS_M = (0.0, -0.4, 0.4, -0.8, 0.8, -1.2, 1.2)  # a bed's moves aside from a door's keep-out
PLACE_TRIES = 40
# --- stations and parking (tests/sim/test_parking.py; half a cell more for the raster) -----------
STATION_CLEARANCE_M = 1.0
PARKING_WALL_M = 1.0
PARKING_STATION_M = 2.5
PARKING_PATH_M = 1.4
PARKING_APART_M = 2.0
PARKING_SPOTS = 8  # one per robot of the largest soak fleet
PARKING_TEST_RADIUS_M = 0.27  # the parking test plans station-to-station paths with this radius
RASTER_MARGIN_M = 0.05
PATH_SAMPLE_M = 0.025
MIN_STATIONS = 8
MIN_PARKING = 4
ANCHOR_ROOMY_SHARE = 0.5  # of the stations from which a Ridgeback's roomy planner reaches the anchor
MAX_ATTEMPTS = 30
MODELS = ("tiago_base", "ridgeback")

Point = tuple[float, float]


class DrawFailed(Exception):
    """A draw that cannot be completed (it is redrawn, as one that fails the checks)."""


class GenerationError(RuntimeError):
    """No draw of a seed passed the checks."""


# --- geometry --------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Box:
    """An axis-aligned rectangle [m]."""

    x0: float
    y0: float
    x1: float
    y1: float

    @property
    def width(self) -> float:
        return self.x1 - self.x0

    @property
    def height(self) -> float:
        return self.y1 - self.y0

    @property
    def center(self) -> Point:
        return 0.5 * (self.x0 + self.x1), 0.5 * (self.y0 + self.y1)

    def overlaps(self, other: Box, gap: float = 0.0) -> bool:
        """True when the boxes come closer than ``gap`` [m] (touching counts with a gap > 0)."""
        return not (self.x1 + gap <= other.x0 or other.x1 + gap <= self.x0
                    or self.y1 + gap <= other.y0 or other.y1 + gap <= self.y0)

    def inside(self, other: Box) -> bool:
        return (other.x0 - 1e-9 <= self.x0 and self.x1 <= other.x1 + 1e-9
                and other.y0 - 1e-9 <= self.y0 and self.y1 <= other.y1 + 1e-9)

    def mirrored(self, width_m: float) -> Box:
        """The box mirrored about x = width / 2 (a lobby at the east end instead of the west)."""
        return Box(width_m - self.x1, self.y0, width_m - self.x0, self.y1)


@dataclass
class Room:
    """A rectangle of the floor: a room, the lobby or a corridor, with what is placed in it."""

    kind: str
    rect: Box
    """wall centre lines [m]."""
    inner: Box
    """wall faces [m]: where furniture and stations may go."""
    far: str = "S"
    """the side ("N", "S", "E", "W") opposite its main door: beds and shelves go against it."""
    name: str = ""
    ident: str = ""
    keep_out: list[Box] = field(default_factory=list)
    """in front of its doors: no furniture."""
    furniture: list[tuple[str, Box]] = field(default_factory=list)

    @property
    def is_corridor(self) -> bool:
        return self.kind == "corridor"


@dataclass
class Door:
    """A gap of ``width`` [m] centred at (x, y) in a wall; ``rooms`` it opens (for names)."""

    x: float
    y: float
    width: float
    rooms: list[Room]
    role: str = "door"


@dataclass
class Band:
    """A row of rooms between y0 and y1 [m]; ``north``/``south``: a corridor on that side."""

    y0: float
    y1: float
    north: bool
    south: bool
    specials: list[tuple[float, float, Room]] = field(default_factory=list)
    """openings through the band (cross corridors, stubs): x0, x1 [m] of their walls, the room."""
    rooms: list[Room] = field(default_factory=list)


@dataclass
class Floor:
    """One drawn floor in canonical orientation (a lobby, if any, at the west end)."""

    width: float
    height: float
    walls: list[list[Point]] = field(default_factory=list)
    doors: list[Door] = field(default_factory=list)
    rooms: list[Room] = field(default_factory=list)
    features: list[str] = field(default_factory=list)
    """the layout in words, for the description and the JSON."""


def _r(value: float, step: float = 0.05) -> float:
    """``value`` on a multiple of ``step`` [m]: walls and doors on raster cell edges, no float noise."""
    return round(round(value / step) * step, 3)


def _uniform(rng: np.random.Generator, lo: float, hi: float, step: float = 0.1) -> float:
    return _r(float(rng.uniform(lo, hi)), step)


def _weighted(rng: np.random.Generator, weights: dict[float, int]) -> float:
    keys = sorted(weights)
    p = np.array([weights[k] for k in keys], dtype=float)
    return keys[int(rng.choice(len(keys), p=p / p.sum()))]


def _face(coordinate: float, inward: float, outline: Sequence[float]) -> float:
    """The wall face on the room side of a wall centred at ``coordinate`` (the border is drawn
    inside the outline, a full thickness deep)."""
    if any(abs(coordinate - o) < 1e-6 for o in outline):
        return coordinate + inward * OUTER_WALL_T_M
    return coordinate + inward * 0.5 * WALL_T_M


def _make_room(floor: Floor, kind: str, rect: Box, far: str = "S") -> Room:
    xs, ys = (0.0, floor.width), (0.0, floor.height)
    inner = Box(_face(rect.x0, 1, xs), _face(rect.y0, 1, ys), _face(rect.x1, -1, xs), _face(rect.y1, -1, ys))
    room = Room(kind, rect, inner, far)
    floor.rooms.append(room)
    return room


# --- layout ------------------------------------------------------------------------------------------
@dataclass
class Layout:
    """Where the corridors and rows of rooms are, before the rooms are cut."""

    bx0: float
    """the west end of the corridors and bands (the lobby's inner wall, or 0)."""
    lobby_width: float
    corridors: list[tuple[float, float]]
    """(y0, y1) wall centre lines [m], south first."""
    bands: list[Band]


def _split_depth(rng: np.random.Generator, rest: float, n: int, limits: tuple[float, float],
                 central: tuple[float, float] | None) -> list[float] | None:
    """Depths of ``n`` bands filling ``rest`` [m] (the middle one within ``central``); None when
    they cannot."""
    if n == 2:
        lo, hi = max(limits[0], rest - limits[1]), min(limits[1], rest - limits[0])
        if lo > hi:
            return None
        south = _uniform(rng, lo, hi)
        return [south, _r(rest - south)]
    assert central is not None
    c_lo, c_hi = max(central[0], rest - 2 * limits[1]), min(central[1], rest - 2 * limits[0])
    if c_lo > c_hi:
        return None
    middle = _uniform(rng, c_lo, c_hi)
    outer = _split_depth(rng, _r(rest - middle), 2, limits, None)
    return None if outer is None else [outer[0], middle, outer[1]]


def _draw_layout(rng: np.random.Generator, floor: Floor) -> Layout:
    """One or two corridors with rows of rooms beside them, and a lobby at the west end or none."""
    clears = [_uniform(rng, *CORRIDOR_CLEAR_M) for _ in range(2)]
    spans = [_r(c + WALL_T_M) for c in clears]
    single = _split_depth(rng, _r(floor.height - spans[0]), 2, SINGLE_BAND_DEPTH_M, None)
    double = _split_depth(rng, _r(floor.height - spans[0] - spans[1]), 3, OUTER_BAND_DEPTH_M, CENTRAL_BAND_DEPTH_M)
    if double is not None and (single is None or rng.random() < P_TWO_CORRIDORS):
        depths, n_corridors = double, 2
    elif single is not None:
        depths, n_corridors = single, 1
    else:
        raise DrawFailed(f"no layout fits a depth of {floor.height} m")
    lobby = _uniform(rng, *LOBBY_WIDTH_M) if rng.random() < P_LOBBY else 0.0
    corridors: list[tuple[float, float]] = []
    bands: list[Band] = []
    y = 0.0
    for k, depth in enumerate(depths):
        top = floor.height if k == len(depths) - 1 else _r(y + depth)
        bands.append(Band(y, top, north=k < len(depths) - 1, south=k > 0))
        if k < n_corridors:
            corridors.append((top, _r(top + spans[k])))
            y = _r(top + spans[k])
    widths = ", ".join(f"{c:.1f}" for c in clears[:n_corridors])
    floor.features.append(f"{'two corridors' if n_corridors == 2 else 'one corridor'} ({widths} m clear)")
    if lobby:
        floor.features.append(f"a {lobby:.1f} m lobby at the west end")
    return Layout(lobby, lobby, corridors, bands)


def _place_openings(rng: np.random.Generator, bx0: float, bx1: float, spans: list[float],
                    at_ends: tuple[bool, bool]) -> list[tuple[float, float]]:
    """x0, x1 of ``spans``-wide openings through a band [m], each leaving >= a room's width of wall
    to the next opening or end (or none, at an end in ``at_ends``: west, east)."""
    placed: list[tuple[float, float]] = []
    for span in spans:
        for _ in range(PLACE_TRIES):
            ends = [e for e, ok in zip(("west", "east"), at_ends, strict=True) if ok]
            if ends and rng.random() < P_CROSS_AT_END:  # at the outer wall: its extra thickness added
                end_span = _r(span + OUTER_WALL_T_M - 0.5 * WALL_T_M)
                west = ends[int(rng.integers(len(ends)))] == "west"
                x0, x1 = (bx0, _r(bx0 + end_span)) if west else (_r(bx1 - end_span), bx1)
            else:
                lo, hi = bx0 + MIN_WALL_RUN_M, bx1 - MIN_WALL_RUN_M - span
                if lo > hi:
                    break
                x0 = _uniform(rng, lo, hi)
                x1 = _r(x0 + span)
            trial = sorted([*placed, (x0, x1)])
            edges = [bx0, *itertools.chain.from_iterable(trial), bx1]
            gaps = [b - a for a, b in zip(edges[::2], edges[1::2], strict=True)]
            if all(g > -1e-9 and (g < 1e-9 or g >= MIN_WALL_RUN_M) for g in gaps):
                placed = trial
                break
    return placed


def _add_specials(rng: np.random.Generator, floor: Floor, layout: Layout) -> None:
    """Cross corridors through the band between two corridors; a dead-end stub off one corridor."""
    bx1 = floor.width
    if len(layout.corridors) == 2:
        band = layout.bands[1]
        p = np.array(P_CROSS) if layout.lobby_width else np.array([0.0, *P_CROSS[1:]])
        count = int(rng.choice(3, p=p / p.sum()))
        clears = []
        for k in range(count):
            narrow = rng.random() < P_PASSAGE and (layout.lobby_width or k > 0)
            clears.append(_uniform(rng, *(PASSAGE_CLEAR_M if narrow else CORRIDOR_CLEAR_M)))
        at_ends = (not layout.lobby_width, True)
        spans = [_r(c + WALL_T_M) for c in clears]
        for x0, x1 in _place_openings(rng, layout.bx0, bx1, spans, at_ends):
            room = _make_room(floor, "corridor", Box(x0, band.y0, x1, band.y1))
            clear = room.inner.width
            room.name = "passage" if clear < CORRIDOR_CLEAR_M[0] - 1e-9 else "cross"
            band.specials.append((x0, x1, room))
            where = " at the east end" if x1 >= bx1 - 1e-9 else " at the west end" if x0 <= 1e-9 else ""
            floor.features.append(f"a {'service passage' if room.name == 'passage' else 'cross corridor'}{where} "
                                  f"({clear:.1f} m clear)")
    if rng.random() < P_STUB:
        band = layout.bands[0] if rng.random() < 0.5 else layout.bands[-1]
        span = _r(_uniform(rng, *STUB_CLEAR_M) + WALL_T_M)
        for x0, x1 in _place_openings(rng, layout.bx0, bx1, [span], (False, False)):
            room = _make_room(floor, "corridor", Box(x0, band.y0, x1, band.y1))
            room.name = "stub"
            band.specials.append((x0, x1, room))
            floor.features.append(f"a dead-end corridor stub ({room.inner.width:.1f} m clear, "
                                  f"{room.inner.height:.1f} m long)")
    for band in layout.bands:
        band.specials.sort(key=lambda s: s[0])


def _room_widths(rng: np.random.Generator, length: float) -> list[float]:
    """Room widths [m] filling ``length`` (>= the narrowest room), each within ROOM_WIDTH_M."""
    widths: list[float] = []
    rest = length
    while rest > ROOM_WIDTH_M[1] + 1e-9:
        w = _uniform(rng, ROOM_WIDTH_M[0], min(ROOM_WIDTH_M[1], rest - ROOM_WIDTH_M[0]))
        widths.append(w)
        rest = _r(rest - w)
    widths.append(rest)
    return widths


def _fill_band(rng: np.random.Generator, floor: Floor, layout: Layout, band: Band) -> None:
    """Cut the band's wall between its openings into rooms; draw the partitions and corridor walls."""
    edges = [layout.bx0, *itertools.chain.from_iterable((s[0], s[1]) for s in band.specials), floor.width]
    cuts: set[float] = set()
    for a, b in zip(edges[::2], edges[1::2], strict=True):
        x = a
        for w in ([] if b - a < 1e-9 else _room_widths(rng, _r(b - a))):
            band.rooms.append(_make_room(floor, "", Box(x, band.y0, _r(x + w), band.y1)))
            cuts.add(x)
            x = _r(x + w)
        cuts.add(b)
    cuts.update(x for s in band.specials for x in s[:2])
    for x in sorted(cuts):
        if layout.bx0 + 1e-9 < x < floor.width - 1e-9:
            floor.walls.append([(x, band.y0), (x, band.y1)])
    for side, y in (("south", band.y0), ("north", band.y1)):
        if not getattr(band, side):
            continue
        for a, b in zip(edges[::2], edges[1::2], strict=True):
            if b - a > 1e-9:
                floor.walls.append([(a, y), (b, y)])


def _add_lobby(rng: np.random.Generator, floor: Floor, layout: Layout) -> Room | None:
    """The lobby at the west end: its inner wall with the corridors' mouths, side rooms at its ends."""
    width = layout.lobby_width
    if not width:
        return None
    y = 0.0
    for y0, y1 in layout.corridors:
        floor.walls.append([(width, y), (width, y0)])
        y = y1
    floor.walls.append([(width, y), (width, floor.height)])
    first, last = layout.corridors[0][0], layout.corridors[-1][1]
    south = _uniform(rng, LOBBY_SIDE_ROOM_DEPTH_M[0], min(LOBBY_SIDE_ROOM_DEPTH_M[1], first)) \
        if rng.random() < P_SIDE_ROOMS and first >= LOBBY_SIDE_ROOM_DEPTH_M[0] else 0.0
    north = _uniform(rng, LOBBY_SIDE_ROOM_DEPTH_M[0], min(LOBBY_SIDE_ROOM_DEPTH_M[1], floor.height - last)) \
        if rng.random() < P_SIDE_ROOMS and floor.height - last >= LOBBY_SIDE_ROOM_DEPTH_M[0] else 0.0
    if floor.height - south - north < LOBBY_MIN_DEPTH_M:
        north = 0.0
    lobby = _make_room(floor, "lobby", Box(0.0, south, width, _r(floor.height - north)), far="W")
    for depth, wall_y, rect_y in ((south, south, (0.0, south)), (north, _r(floor.height - north),
                                                                  (_r(floor.height - north), floor.height))):
        if not depth:
            continue
        floor.walls.append([(0.0, wall_y), (width, wall_y)])
        xs = [0.0, width]
        if width > SPLIT_SIDE_ROOM_M:
            split = _uniform(rng, ROOM_WIDTH_M[0], width - ROOM_WIDTH_M[0])
            xs = [0.0, split, width]
            floor.walls.append([(split, rect_y[0]), (split, rect_y[1])])
        kinds = ["admissions", "storage", "elevator", "office"]
        for a, b in itertools.pairwise(xs):
            kind = kinds.pop(int(rng.integers(len(kinds))))
            room = _make_room(floor, kind, Box(a, rect_y[0], b, rect_y[1]), far="S" if wall_y == south else "N")
            widths = WIDE_DOORS_M if kind == "elevator" else NARROW_DOORS_M
            _door_on_wall(rng, floor, room, "N" if room.far == "S" else "S", _weighted(rng, widths), [lobby])
    return lobby


# --- rooms' kinds and doors ---------------------------------------------------------------------------
KIND_CAPS = {"ward": 99, "storage": 4, "office": 3, "lab": 3, "utility": 2, "pharmacy": 1, "break_room": 1,
             "imaging": 1, "sterile_supply": 1, "elevator": 2, "nurses_station": 1}
KIND_NAMES = {"ward": "Ward", "storage": "Storage", "office": "Office", "lab": "Laboratory", "utility": "Utility",
              "pharmacy": "Pharmacy", "break_room": "Staff break room", "imaging": "Imaging",
              "sterile_supply": "Sterile supply", "elevator": "Elevator lobby", "nurses_station": "Nurses' station",
              "admissions": "Admissions", "lobby": "Lobby"}


def _kind_weights(room: Room) -> dict[str, float]:
    """How likely each kind is for a room of this size (wards need depth for beds, imaging space)."""
    w, d = room.inner.width, room.inner.height
    small = min(w, d) < 4.5
    return {"ward": 0.5 if small else 5.0, "storage": 2.0 if small else 1.0, "office": 1.5,
            "lab": 0.5 if small else 1.2, "utility": 1.5 if small else 0.5, "pharmacy": 0.8, "break_room": 0.8,
            "imaging": 1.0 if min(w, d) >= 6.0 else 0.0, "sterile_supply": 0.8,
            "elevator": 1.0 if min(w, d) < 5.5 else 0.2, "nurses_station": 1.0}


def _assign_kinds(rng: np.random.Generator, rooms: list[Room]) -> None:
    counts: Counter[str] = Counter()
    for index in rng.permutation(len(rooms)):
        room = rooms[int(index)]
        weights = {k: v for k, v in _kind_weights(room).items() if counts[k] < KIND_CAPS[k] and v > 0}
        kinds = sorted(weights)
        p = np.array([weights[k] for k in kinds])
        room.kind = kinds[int(rng.choice(len(kinds), p=p / p.sum()))]
        counts[room.kind] += 1


def _door_widths_for(room: Room) -> dict[float, int]:
    return WIDE_DOORS_M if room.kind in ("ward", "imaging", "elevator", "lobby") else NARROW_DOORS_M


def _side_span(room: Room, side: str) -> tuple[float, float, float]:
    """(lo, hi) of the wall faces along ``side`` of the room, and the wall's centre line [m]."""
    r, i = room.rect, room.inner
    if side in ("N", "S"):
        return i.x0, i.x1, r.y1 if side == "N" else r.y0
    return i.y0, i.y1, r.x1 if side == "E" else r.x0


def _keep_out(room: Room, side: str, centre: float, width: float) -> Box:
    """The box in front of a door on ``side`` of ``room`` where no furniture goes."""
    i = room.inner
    lo, hi = centre - 0.5 * width - DOOR_KEEP_OUT_SIDE_M, centre + 0.5 * width + DOOR_KEEP_OUT_SIDE_M
    depth = DOOR_KEEP_OUT_DEPTH_M
    return {"S": Box(lo, i.y0, hi, i.y0 + depth), "N": Box(lo, i.y1 - depth, hi, i.y1),
            "W": Box(i.x0, lo, i.x0 + depth, hi), "E": Box(i.x1 - depth, lo, i.x1, hi)}[side]


OPPOSITE = {"N": "S", "S": "N", "E": "W", "W": "E"}


def _door_on_wall(rng: np.random.Generator, floor: Floor, room: Room, side: str, width: float,
                  others: Iterable[Room] = (), role: str = "door", avoid: Sequence[Door] = ()) -> Door | None:
    """A door ``width`` wide at a random place on ``side`` of ``room`` (clear of the walls meeting
    that one and of the doors in ``avoid``), opening also into ``others``; None when none fits."""
    lo, hi, line = _side_span(room, side)
    others = list(others)
    for other in others:  # the wall may be shorter on the other side
        o_lo, o_hi, _ = _side_span(other, OPPOSITE[side])
        lo, hi = max(lo, o_lo), min(hi, o_hi)
    lo, hi = lo + JAMB_M + 0.5 * width, hi - JAMB_M - 0.5 * width
    for _ in range(PLACE_TRIES):
        if lo > hi:
            return None
        centre = _r(float(rng.uniform(lo, hi)))
        if centre < lo - 1e-9 or centre > hi + 1e-9:
            continue
        x, y = (centre, line) if side in ("N", "S") else (line, centre)
        if any(math.hypot(d.x - x, d.y - y) < 0.5 * (d.width + width) + DOOR_CLEAR_OF_DOOR_M for d in avoid):
            continue
        door = Door(x, y, width, [room, *others], role)
        floor.doors.append(door)
        room.keep_out.append(_keep_out(room, side, centre, width))
        for other in others:
            other.keep_out.append(_keep_out(other, OPPOSITE[side], centre, width))
        return door
    return None


def _corridor_sides(band: Band) -> list[str]:
    return [s for s, ok in (("N", band.north), ("S", band.south)) if ok]


def _add_room_doors(rng: np.random.Generator, floor: Floor, layout: Layout, lobby: Room | None) -> None:
    """Each room's door onto its corridor; now and then a second one, a connecting door, a door onto
    a cross corridor, stub or the lobby."""
    for band in layout.bands:
        for room in band.rooms:
            sides = _corridor_sides(band)
            side = sides[int(rng.integers(len(sides)))]
            room.far = OPPOSITE[side]
            main = _door_on_wall(rng, floor, room, side, _weighted(rng, _door_widths_for(room)))
            if main is not None and rng.random() < P_SECOND_DOOR:
                _door_on_wall(rng, floor, room, side, _weighted(rng, _door_widths_for(room)), role="door 2",
                              avoid=[main])
            if len(sides) == 2 and rng.random() < P_THROUGH_DOOR:
                _door_on_wall(rng, floor, room, OPPOSITE[side], _weighted(rng, _door_widths_for(room)),
                              role="door 2")
        _add_side_doors(rng, floor, layout, band, lobby)


def _add_side_doors(rng: np.random.Generator, floor: Floor, layout: Layout, band: Band, lobby: Room | None) -> None:
    """Doors in the walls across a band: to a neighbour, onto a cross corridor or stub, the lobby."""
    by_x0 = {r.rect.x0: r for r in band.rooms}
    for room in band.rooms:
        east = by_x0.get(room.rect.x1)
        if east is not None and rng.random() < P_CONNECTING_DOOR:
            _door_on_wall(rng, floor, room, "E", _weighted(rng, CONNECTING_DOORS_M), [east], role="connecting")
    for x0, x1, special in band.specials:
        chance = P_DOOR_ONTO_STUB if special.name == "stub" else P_DOOR_ONTO_CROSS
        for room, side in ((next((r for r in band.rooms if abs(r.rect.x1 - x0) < 1e-9), None), "E"),
                           (by_x0.get(x1), "W")):
            if room is not None and rng.random() < chance:
                _door_on_wall(rng, floor, room, side, _weighted(rng, CONNECTING_DOORS_M), role="door 2")
    first = by_x0.get(layout.bx0)
    if lobby is not None and first is not None and band.north and band.south and rng.random() < P_DOOR_ONTO_LOBBY:
        _door_on_wall(rng, floor, first, "W", _weighted(rng, _door_widths_for(first)), [lobby], role="door 2")


def _add_fire_doors(rng: np.random.Generator, floor: Floor, layout: Layout) -> None:
    """Now and then a wall across a corridor with a pair of fire doors in it: a narrow passage."""
    if rng.random() >= P_FIRE_DOORS:
        return
    k = int(rng.integers(len(layout.corridors)))
    y0, y1 = layout.corridors[k]
    clear = y1 - y0 - WALL_T_M
    widths = [w for w in FIRE_DOORS_M if w <= clear - 2 * FIRE_DOOR_JAMB_M + 1e-9]
    if not widths:
        return
    width = widths[int(rng.integers(len(widths)))]
    blocked = [(s[0], s[1]) for b in layout.bands for s in b.specials
               if math.isclose(b.y1, y0) or math.isclose(b.y0, y1)]
    on_corridor = [d for d in floor.doors if abs(d.y - y0) < 1e-9 or abs(d.y - y1) < 1e-9]
    for _ in range(PLACE_TRIES):
        x = _uniform(rng, layout.bx0 + 3.0, floor.width - 3.0)
        if any(a - FIRE_DOOR_CLEAR_M < x < b + FIRE_DOOR_CLEAR_M for a, b in blocked):
            continue
        if any(abs(d.x - x) < 0.5 * d.width + FIRE_DOOR_CLEAR_M for d in on_corridor):
            continue
        slack = 0.5 * (clear - width) - FIRE_DOOR_JAMB_M
        offset = 0.0 if rng.random() < 0.5 else _uniform(rng, -slack, slack, 0.05)
        floor.walls.append([(x, y0), (x, y1)])
        floor.doors.append(Door(x, _r(0.5 * (y0 + y1) + offset), width, [], role="fire doors"))
        floor.features.append(f"fire doors ({width:.1f} m) across a corridor at x {x:.1f}")
        return


# --- furniture -------------------------------------------------------------------------------------------
def _against(room: Room, side: str, u0: float, u1: float, depth: float, off: float = WALL_GAP_M) -> Box:
    """A box against ``side`` of the room, from ``u0`` to ``u1`` [m] along that wall (from its
    west or south end), ``depth`` deep, ``off`` from it."""
    i = room.inner
    if side == "S":
        return Box(i.x0 + u0, i.y0 + off, i.x0 + u1, i.y0 + off + depth)
    if side == "N":
        return Box(i.x0 + u0, i.y1 - off - depth, i.x0 + u1, i.y1 - off)
    if side == "W":
        return Box(i.x0 + off, i.y0 + u0, i.x0 + off + depth, i.y0 + u1)
    return Box(i.x1 - off - depth, i.y0 + u0, i.x1 - off, i.y0 + u1)


def _wall_length(room: Room, side: str) -> float:
    return room.inner.width if side in ("N", "S") else room.inner.height


def _snap(box: Box) -> Box:
    return Box(_r(box.x0), _r(box.y0), _r(box.x1), _r(box.y1))


def _try_add(room: Room, name: str, box: Box) -> bool:
    """Put ``box`` in the room unless it leaves the room, stands in front of a door or crowds
    another piece: furniture never blocks a door (the station comes after, clear of it)."""
    box = _snap(box)
    if box.width <= 0 or box.height <= 0 or not box.inside(room.inner):
        return False
    if any(box.overlaps(k) for k in room.keep_out):
        return False
    if any(box.overlaps(other, FURNITURE_GAP_M) for _, other in room.furniture):
        return False
    room.furniture.append((name, box))
    return True


def _along_wall(rng: np.random.Generator, room: Room, side: str, name: str, depth: float,
                share: tuple[float, float] = (0.5, 0.9)) -> None:
    """A run of shelving or bench against a wall, as long as fits between the doors' keep-outs."""
    length = _wall_length(room, side)
    run = _uniform(rng, share[0] * length, share[1] * length)
    for _ in range(PLACE_TRIES // 4):
        u0 = _uniform(rng, 0.1, max(0.1, length - run - 0.1))
        if _try_add(room, name, _against(room, side, u0, u0 + run, depth)):
            return
        run = _r(run * 0.8)


def _beds(room: Room) -> None:
    """Beds head-on against the far wall, evenly spaced; one in front of a door moves aside along
    the wall if it can, else is left out."""
    length = _wall_length(room, room.far)
    n = max(1, min(4, int((length - 0.6) // BED_PITCH_M)))
    for k in range(n):
        centre = 0.3 + (length - 0.6) * (k + 0.5) / n
        for shift in BED_SHIFTS_M:
            u = centre + shift
            if _try_add(room, "bed", _against(room, room.far, u - 0.5 * BED_M[0], u + 0.5 * BED_M[0], BED_M[1])):
                break


def _free_standing(rng: np.random.Generator, room: Room, name: str, size: Point) -> None:
    """A desk, table, counter or scanner somewhere in the room, off the walls."""
    i = room.inner
    for _ in range(PLACE_TRIES):
        w, h = size if rng.random() < 0.5 else size[::-1]
        lo_x, hi_x = i.x0 + FREE_STANDING_WALL_M, i.x1 - FREE_STANDING_WALL_M - w
        lo_y, hi_y = i.y0 + FREE_STANDING_WALL_M, i.y1 - FREE_STANDING_WALL_M - h
        if lo_x > hi_x or lo_y > hi_y:
            return
        x, y = float(rng.uniform(lo_x, hi_x)), float(rng.uniform(lo_y, hi_y))
        if _try_add(room, name, Box(x, y, x + w, y + h)):
            return


def _side_walls(room: Room) -> list[str]:
    return ["E", "W"] if room.far in ("N", "S") else ["N", "S"]


def _furnish(rng: np.random.Generator, room: Room) -> None:
    """A little furniture by the room's kind, against its far and side walls."""
    side = _side_walls(room)[int(rng.integers(2))]
    kind = room.kind
    if kind == "ward":
        _beds(room)
    elif kind in ("storage", "sterile_supply"):
        _along_wall(rng, room, room.far, "shelf", 0.6)
        if rng.random() < 0.6:
            _along_wall(rng, room, side, "shelf", 0.6, (0.3, 0.5))
    elif kind == "utility":
        _along_wall(rng, room, side, "shelf", 0.6, (0.3, 0.6))
    elif kind == "lab":
        _along_wall(rng, room, room.far, "lab bench", 0.8)
        if rng.random() < 0.5:
            _free_standing(rng, room, "lab bench", (3.0, 0.9))
    elif kind == "pharmacy":
        _along_wall(rng, room, room.far, "pharmacy shelf", 0.8)
        _free_standing(rng, room, "pharmacy counter", (2.5, 0.8))
    elif kind in ("office", "admissions", "nurses_station"):
        _free_standing(rng, room, "desk", (1.8, 0.9))
        if rng.random() < 0.5:
            _along_wall(rng, room, room.far, "shelf", 0.5, (0.3, 0.5))
    elif kind == "break_room":
        _along_wall(rng, room, room.far, "kitchen counter", 0.6, (0.3, 0.5))
        _free_standing(rng, room, "table", (2.0, 1.2))
    elif kind == "imaging":
        _free_standing(rng, room, "scanner", (2.4, 2.0))
        _along_wall(rng, room, room.far, "cabinet", 0.6, (0.2, 0.4))


def _furnish_lobby(rng: np.random.Generator, lobby: Room) -> None:
    """A reception desk and rows of waiting chairs in the lobby's outer half: the strip along its
    inner wall, where the corridors open, stays clear for traffic between them."""
    i = lobby.inner
    lobby.keep_out.append(Box(i.x1 - 3.5, i.y0, i.x1, i.y1))
    for _ in range(PLACE_TRIES):
        x = float(rng.uniform(i.x0 + 2.4, i.x0 + 3.6))
        length = _uniform(rng, 3.0, 4.0)
        y = float(rng.uniform(i.y0 + 2.0, i.y1 - 2.0 - length))
        if _try_add(lobby, "reception desk", Box(x, y, x + 0.9, y + length)):
            break
    for _ in range(int(rng.integers(1, 4))):
        for _ in range(PLACE_TRIES):
            length = _uniform(rng, 3.0, 4.0)
            x = i.x0 + 0.6
            y = float(rng.uniform(i.y0 + 0.6, i.y1 - 1.1))
            if _try_add(lobby, "waiting chairs", Box(x, y, x + length, y + 0.5)):
                break


# --- the whole floor ---------------------------------------------------------------------------------------
def draw_floor(rng: np.random.Generator) -> Floor:
    """One random floor (names, ids and orientation not yet given: `finish_floor`)."""
    floor = Floor(_uniform(rng, *BUILDING_WIDTH_M), _uniform(rng, *BUILDING_DEPTH_M))
    layout = _draw_layout(rng, floor)
    for k, (y0, y1) in enumerate(layout.corridors):
        _make_room(floor, "corridor", Box(layout.bx0, y0, floor.width, y1)).name = f"corridor {k}"
    _add_specials(rng, floor, layout)
    for band in layout.bands:
        _fill_band(rng, floor, layout, band)
    _assign_kinds(rng, [r for b in layout.bands for r in b.rooms])
    lobby = _add_lobby(rng, floor, layout)
    _add_room_doors(rng, floor, layout, lobby)
    _add_fire_doors(rng, floor, layout)
    for room in floor.rooms:
        if room.kind == "lobby":
            _furnish_lobby(rng, room)
        elif not room.is_corridor:
            _furnish(rng, room)
    if rng.random() < 0.5:
        _mirror(floor)
    _name(floor, len(layout.corridors))
    return floor


def _mirror(floor: Floor) -> None:
    """The lobby at the east end instead: every x mirrored about the middle."""
    w = floor.width
    swap = {"E": "W", "W": "E", "N": "N", "S": "S"}
    floor.walls = [[(_r(w - x), y) for x, y in wall] for wall in floor.walls]
    for door in floor.doors:
        door.x = _r(w - door.x)
    for room in floor.rooms:
        room.rect, room.inner = room.rect.mirrored(w), room.inner.mirrored(w)
        room.far = swap[room.far]
        room.keep_out = [b.mirrored(w) for b in room.keep_out]
        room.furniture = [(n, _snap(b.mirrored(w))) for n, b in room.furniture]
    floor.features = [f.replace("west end", "\0").replace("east end", "west end").replace("\0", "east end")
                      for f in floor.features]


def _name(floor: Floor, n_corridors: int) -> None:
    """Names and station ids by kind, numbered west to east, south to north."""
    counts: Counter[str] = Counter()
    corridor_names = ["South corridor", "North corridor"] if n_corridors == 2 else ["Main corridor"]
    crosses = sorted((r for r in floor.rooms if r.name in ("cross", "passage")), key=lambda r: r.rect.x0)
    for room in sorted(floor.rooms, key=lambda r: (round(r.rect.y0, 1), r.rect.x0)):
        if room.name.startswith("corridor "):
            room.name = corridor_names[int(room.name.split()[1])]
        elif room.name in ("cross", "passage"):
            label = "Service passage" if room.name == "passage" else "Cross corridor"
            same = [r for r in crosses if r.name == room.name]
            room.name = label if len(same) == 1 else f"{label} {same.index(room) + 1}"
        elif room.name == "stub":
            room.name = "Corridor stub (dead end)"
        else:
            counts[room.kind] += 1
            room.ident = f"{room.kind}_{counts[room.kind]}"
            room.name = f"{KIND_NAMES[room.kind]} {counts[room.kind]}"
    for room in floor.rooms:
        if room.ident and counts[room.kind] == 1 and room.kind in ("lobby", "pharmacy", "break_room", "imaging",
                                                                     "sterile_supply", "admissions",
                                                                     "nurses_station"):
            room.name = KIND_NAMES[room.kind]


def _door_name(door: Door) -> str:
    if door.role == "fire doors":
        return "fire doors"
    names = [r.name for r in door.rooms if not r.is_corridor and r.kind != "lobby"] or [door.rooms[0].name]
    if door.role == "connecting":
        return " / ".join(names) + " connecting door"
    return f"{names[0]} {door.role}"


# --- writing ---------------------------------------------------------------------------------------------------
def _flow(item: dict[str, Any]) -> str:
    return yaml.safe_dump(item, default_flow_style=True, sort_keys=False, width=1000).strip()


def _top(items: dict[str, Any]) -> str:
    """Top-level keys in block style, their lists inline."""
    return yaml.safe_dump(items, default_flow_style=None, sort_keys=False, width=100).strip()


def _n(value: float) -> float:
    return round(float(value), 3)


def floor_plan_text(floor: Floor, seed: int, attempt: int, description: str) -> str:
    """The floor_plan.yaml text: flow-style items one a line, as the bundled plan is written."""
    lines = [f"# Generated by benchmarks/random_floor.py --seed {seed} (draw {attempt}); do not edit, regenerate.",
             "# A random hospital floor for soaking the traffic layer on geometry nobody tuned it for.",
             "# Metres, x east, y north, origin at the lower-left outer corner; see README.md.",
             _top({"name": f"random_floor_{seed}", "description": description,
                   "size_m": [_n(floor.width), _n(floor.height)], "wall_thickness_m": WALL_T_M,
                   "outer_wall_thickness_m": OUTER_WALL_T_M}), "", "walls:"]
    lines += [f"  - {_flow({'points': [[_n(x), _n(y)] for x, y in wall]})}" for wall in floor.walls]
    lines += ["", "doors:"]
    lines += [f"  - {_flow({'name': _door_name(d), 'at': [_n(d.x), _n(d.y)], 'width_m': _n(d.width)})}"
              for d in floor.doors]
    lines += ["", "rooms:"]
    lines += [f"  - {_flow({'name': r.name, 'kind': r.kind, 'rect': [_n(v) for v in _corners(r.rect)]})}"
              for r in floor.rooms]
    lines += ["", "furniture:"]
    lines += [f"  - {_flow({'name': n, 'rect': [_n(v) for v in _corners(b)]})}"
              for r in floor.rooms for n, b in r.furniture]
    return "\n".join(lines) + "\n"


def _corners(box: Box) -> tuple[float, float, float, float]:
    """[x0, y0, x1, y1], a floor plan's rect."""
    return box.x0, box.y0, box.x1, box.y1


@dataclass(frozen=True)
class Place:
    """A station or parking spot: id, cell-centre position [m], name."""

    ident: str
    x: float
    y: float
    name: str


def stations_text(stations: list[Place], parking: list[Place], seed: int) -> str:
    lines = [f"# Generated by benchmarks/random_floor.py --seed {seed}; do not edit, regenerate.",
             f"# One station per room (corridors have none), >= {STATION_CLEARANCE_M} m from walls and furniture;",
             f"# parking: >= {PARKING_WALL_M} m from walls, >= {PARKING_STATION_M} m from every station, >= "
             f"{PARKING_PATH_M} m from every station-to-station path (tests/sim/test_parking.py).", "stations:"]
    lines += [f"  - {_flow({'id': p.ident, 'x': p.x, 'y': p.y, 'name': p.name})}" for p in stations]
    lines += ["parking:"]
    lines += [f"  - {_flow({'id': p.ident, 'x': p.x, 'y': p.y, 'name': p.name})}" for p in parking]
    return "\n".join(lines) + "\n"


# --- stations, parking, validation -------------------------------------------------------------------------
def _cell_xy(grid: OccupancyGrid, iy: int, ix: int) -> Point:
    x, y = grid.cell_center(ix, iy)
    return round(float(x), 3), round(float(y), 3)


def _room_cells(grid: OccupancyGrid, box: Box) -> tuple[slice, slice]:
    res = grid.resolution_m
    ix0, iy0 = math.ceil((box.x0 - grid.origin_x_m) / res - 0.5), math.ceil((box.y0 - grid.origin_y_m) / res - 0.5)
    ix1, iy1 = math.floor((box.x1 - grid.origin_x_m) / res - 0.5), math.floor((box.y1 - grid.origin_y_m) / res - 0.5)
    return slice(max(iy0, 0), min(iy1 + 1, grid.ny)), slice(max(ix0, 0), min(ix1 + 1, grid.nx))


def _mask_boxes(grid: OccupancyGrid, boxes: Iterable[Box]) -> np.ndarray:
    mask = np.zeros(grid.shape, dtype=bool)
    for box in boxes:
        mask[_room_cells(grid, box)] = True
    return mask


def _nearest_cell(grid: OccupancyGrid, ok: np.ndarray, target: Point) -> tuple[int, int] | None:
    """The cell of ``ok`` nearest ``target`` (the first in row order on a tie), or None."""
    iys, ixs = np.nonzero(ok)
    if len(iys) == 0:
        return None
    xs, ys = grid.cell_center_many(ixs, iys)
    k = int(np.argmin(np.hypot(xs - target[0], ys - target[1])))
    return int(iys[k]), int(ixs[k])


def place_stations(rng: np.random.Generator, floor: Floor, grid: OccupancyGrid) -> tuple[list[Place], list[str]]:
    """A station per room: the cell nearest a point about the room's middle (not in front of a
    door where another cell will do) that is >= STATION_CLEARANCE_M from walls and furniture."""
    clearance = grid.distance_to_obstacle_m()
    places, problems = [], []
    for room in sorted((r for r in floor.rooms if r.ident), key=lambda r: r.ident):
        ok = np.zeros(grid.shape, dtype=bool)
        ok[_room_cells(grid, room.inner)] = True
        ok &= clearance >= STATION_CLEARANCE_M + RASTER_MARGIN_M
        clear_of_doors = ok & ~_mask_boxes(grid, room.keep_out)
        cx, cy = room.inner.center
        target = (cx + float(rng.uniform(-0.15, 0.15)) * room.inner.width,
                  cy + float(rng.uniform(-0.15, 0.15)) * room.inner.height)
        cell = _nearest_cell(grid, clear_of_doors if clear_of_doors.any() else ok, target)
        if cell is None:
            problems.append(f"no spot {STATION_CLEARANCE_M} m clear for a station in {room.name}")
            continue
        x, y = _cell_xy(grid, *cell)
        places.append(Place(room.ident, x, y, room.name))
    return places, problems


@dataclass
class Planners:
    """The engine's planners for both models (`sim.engine.world_setup`), and the parking test's."""

    tiago: GridPlanner
    ridgeback: GridPlanner
    ridgeback_tight: GridPlanner | None
    parking_test: GridPlanner


def build_planners(grid: OccupancyGrid, models: dict[str, RobotModel]) -> Planners:
    by_model = model_planners(grid, models)  # the engine's own, one per planning radius
    (tiago, _), (ridgeback, ridgeback_tight) = by_model["tiago_base"], by_model["ridgeback"]
    return Planners(tiago, ridgeback, ridgeback_tight, GridPlanner(grid, PARKING_TEST_RADIUS_M, 0.1))


def _ridgeback_reaches(planners: Planners, a: Point, b: Point) -> bool:
    """As the engine plans a Ridgeback: its roomy planner, else its tight one (`planner_for`)."""
    if planners.ridgeback.reachable(a, b):
        return True
    return planners.ridgeback_tight is not None and planners.ridgeback_tight.reachable(a, b)


def unreachable(planners: Planners, places: Sequence[Place], anchor: Place) -> list[str]:
    """Places a model cannot reach the anchor from. The planning graph is undirected (its edge
    weights are symmetric, its components undirected), so every place reaching one anchor means
    every pair reaches each other, both ways: one cost-to-go field per planner, not one per place."""
    problems = []
    goal = (anchor.x, anchor.y)
    for p in places:
        if not planners.tiago.reachable((p.x, p.y), goal):
            problems.append(f"{p.ident} unreachable for a tiago_base")
        if not _ridgeback_reaches(planners, (p.x, p.y), goal):
            problems.append(f"{p.ident} unreachable for a ridgeback")
    return problems


def station_paths(planners: Planners, stations: Sequence[Place]) -> list[np.ndarray] | None:
    """Every station pair's path as the parking test plans it (None: one has none)."""
    paths = []
    planners.parking_test.warm([(s.x, s.y) for s in stations])  # the same paths, each field searched once
    for a, b in itertools.combinations(stations, 2):
        path = planners.parking_test.plan((a.x, a.y), (b.x, b.y))
        if path is None:
            return None
        paths.append(np.asarray(path.points, dtype=float))
    return paths


def _path_distance_field(grid: OccupancyGrid, paths: Sequence[np.ndarray]) -> np.ndarray:
    """Distance [m] from each cell to the nearest path (sampled every PATH_SAMPLE_M; a prefilter,
    the chosen spots are measured exactly)."""
    on_path = np.zeros(grid.shape, dtype=bool)
    for pts in paths:
        for a, b in itertools.pairwise(pts):
            n = max(2, math.ceil(math.hypot(*(b - a)) / PATH_SAMPLE_M) + 1)
            xs, ys = np.linspace(a[0], b[0], n), np.linspace(a[1], b[1], n)
            ix, iy = grid.world_to_cell_many(xs, ys)
            ok = grid.in_bounds_many(ix, iy)
            on_path[iy[ok], ix[ok]] = True
    if not on_path.any():
        return np.full(grid.shape, np.inf)
    return ndimage.distance_transform_edt(~on_path) * grid.resolution_m


def _corner_name(room: Room, x: float, y: float) -> str:
    cx, cy = room.inner.center
    ns = "north" if y > cy else "south"
    ew = "east" if x > cx else "west"
    return f"{ns}-{ew} corner" if not room.is_corridor else f"{ew} end" if room.rect.width > room.rect.height \
        else f"{ns} end"


def place_parking(rng: np.random.Generator, floor: Floor, grid: OccupancyGrid, stations: Sequence[Place],
                  paths: Sequence[np.ndarray], planners: Planners, anchor: Place) -> list[Place]:
    """Up to PARKING_SPOTS spots by the parking rules, one per room (or corridor end) at the
    candidate nearest one of its corners, spread over the floor (farthest first)."""
    clearance = grid.distance_to_obstacle_m()
    ok = clearance >= PARKING_WALL_M + RASTER_MARGIN_M
    ok &= _path_distance_field(grid, paths) >= PARKING_PATH_M + 2 * RASTER_MARGIN_M
    yy, xx = np.mgrid[0:grid.ny, 0:grid.nx]
    cx, cy = grid.cell_center_many(xx, yy)
    for s in stations:
        ok &= np.hypot(cx - s.x, cy - s.y) >= PARKING_STATION_M + RASTER_MARGIN_M
    candidates: list[Place] = []
    for room in floor.rooms:
        mine = np.zeros(grid.shape, dtype=bool)
        mine[_room_cells(grid, room.inner)] = True
        mine &= ok & ~_mask_boxes(grid, room.keep_out)
        i = room.inner
        corners = [(i.x0, i.y0), (i.x1, i.y0), (i.x0, i.y1), (i.x1, i.y1)]
        spots = [c for c in (_nearest_cell(grid, mine, corner) for corner in corners) if c is not None]
        if not spots:
            continue
        best = min(spots, key=lambda c: min(math.hypot(cx[c] - a, cy[c] - b) for a, b in corners))
        x, y = _cell_xy(grid, *best)
        if min(distance_to_polyline(x, y, p) for p in paths) < PARKING_PATH_M + RASTER_MARGIN_M:
            continue
        ident = f"park_{room.ident or _slug(room.name)}"
        spot = Place(ident, x, y, f"Parking {room.name} ({_corner_name(room, x, y)})")
        if not unreachable(planners, [spot], anchor):
            candidates.append(spot)
    return _spread(rng, candidates)


def _slug(name: str) -> str:
    return "".join(ch if ch.isalnum() else "_" for ch in name.lower()).strip("_").replace("__", "_")


def _spread(rng: np.random.Generator, spots: list[Place]) -> list[Place]:
    """Farthest-point choice of up to PARKING_SPOTS spots >= PARKING_APART_M apart (seeded start)."""
    if not spots:
        return []
    chosen = [spots[int(rng.integers(len(spots)))]]
    while len(chosen) < PARKING_SPOTS:
        far = [(min(math.hypot(s.x - c.x, s.y - c.y) for c in chosen), k) for k, s in enumerate(spots)]
        d, k = max(far)
        if d < PARKING_APART_M:
            break
        chosen.append(spots[k])
    return sorted(chosen, key=lambda p: p.ident)


# --- one attempt ------------------------------------------------------------------------------------------------
@dataclass
class Draw:
    """One drawn and checked floor: its texts, what it holds, what was wrong with it."""

    floor: Floor
    plan: FloorPlan
    plan_text: str
    stations: list[Place]
    parking: list[Place]
    problems: list[str]
    description: str = ""
    tight_only: list[str] = field(default_factory=list)
    """stations a Ridgeback reaches (from the anchor) only with its tight planner."""
    anchor: str = ""


def describe(floor: Floor) -> str:
    rooms = [r for r in floor.rooms if r.ident]
    return (f"A random {floor.width:.1f} m x {floor.height:.1f} m hospital floor: "
            + "; ".join(floor.features) + f"; {len(rooms)} rooms off them.")


def attempt_floor(seed: int, attempt: int, models: dict[str, RobotModel]) -> Draw:
    """Draw the floor of (seed, attempt), place its stations and parking, and check it: the plan
    checked is the one parsed back from the text that will be written."""
    rng = np.random.default_rng([seed, attempt])
    floor = draw_floor(rng)
    description = describe(floor)
    text = floor_plan_text(floor, seed, attempt, description)
    try:
        plan = parse_floor_plan(yaml.safe_load(text), FLOOR_PLAN_FILE)
    except ConfigError as exc:  # a bug here, not bad luck: it shows in the JSON's rejected draws
        raise DrawFailed(f"the plan does not parse: {exc}") from None
    grid = plan.rasterise(RASTER_RESOLUTION_M)
    stations, problems = place_stations(rng, floor, grid)
    draw = Draw(floor, plan, text, stations, [], problems, description)
    problems += [f"door {d.name!r} {d.width_m} m < {MIN_DOOR_M} m" for d in plan.doors if d.width_m < MIN_DOOR_M - 1e-9]
    if len(stations) < MIN_STATIONS:
        problems.append(f"{len(stations)} stations < {MIN_STATIONS}")
    if problems:
        return draw
    planners = build_planners(grid, models)
    anchor = min(stations, key=lambda p: p.ident)  # the soak's anchor: sorted(stations)[0]
    draw.anchor = anchor.ident
    draw.tight_only = [s.ident for s in stations if not planners.ridgeback.reachable((s.x, s.y), (anchor.x, anchor.y))]
    if len(stations) - len(draw.tight_only) < ANCHOR_ROOMY_SHARE * len(stations):
        problems.append(f"a ridgeback's roomy planner reaches the soak's anchor {anchor.ident} from only "
                        f"{len(stations) - len(draw.tight_only)} of {len(stations)} stations")
        return draw
    problems += unreachable(planners, stations, anchor)
    if problems:
        return draw
    paths = station_paths(planners, stations)
    if paths is None:
        problems.append("a station pair has no path for the parking test's planner")
        return draw
    draw.parking = place_parking(rng, floor, grid, stations, paths, planners, anchor)
    if len(draw.parking) < MIN_PARKING:
        problems.append(f"{len(draw.parking)} parking spots < {MIN_PARKING}")
    return draw


def generate(seed: int, max_attempts: int = MAX_ATTEMPTS) -> tuple[Draw, list[str]]:
    """The first draw of ``seed`` that passes, and why the ones before it failed."""
    models = {m: load_robot_model(m) for m in MODELS}
    rejected: list[str] = []
    for attempt in range(max_attempts):
        try:
            draw = attempt_floor(seed, attempt, models)
        except DrawFailed as exc:
            rejected.append(f"draw {attempt}: {exc}")
            log.info("seed %d: %s", seed, rejected[-1])
            continue
        if not draw.problems:
            log.info("seed %d: draw %d passes", seed, attempt)
            return draw, rejected
        reason = f"draw {attempt}: " + "; ".join(draw.problems[:3]) + (" ..." if len(draw.problems) > 3 else "")
        log.info("seed %d: %s", seed, reason)
        rejected.append(reason)
    raise GenerationError(f"no valid floor for seed {seed} in {max_attempts} draws (last: {rejected[-1]})")




# --- output -----------------------------------------------------------------------------------------------------
def summary(draw: Draw, seed: int, rejected: list[str], out: Path | None) -> dict[str, Any]:
    """What the JSON line (and the README) says about a floor."""
    plan = draw.plan
    rooms = [r for r in draw.floor.rooms if r.ident]
    widths = Counter(f"{d.width_m:.1f}" for d in plan.doors)
    return {"seed": seed, "draw": len(rejected), "out": None if out is None else str(out),
            "size_m": [plan.width_m, plan.height_m], "layout": draw.floor.features,
            "rooms": len(rooms), "room_kinds": dict(sorted(Counter(r.kind for r in rooms).items())),
            "corridors": sum(r.is_corridor for r in draw.floor.rooms),
            "doors": len(plan.doors), "door_widths_m": dict(sorted(widths.items())),
            "furniture": len(plan.furniture), "stations": len(draw.stations), "parking": len(draw.parking),
            "validation": {"ok": not draw.problems, "rejected_draws": rejected, "soak_anchor": draw.anchor,
                           "ridgeback_tight_planner_only": draw.tight_only}}


def readme_text(draw: Draw, info: dict[str, Any], seed: int, out: str) -> str:
    v = info["validation"]
    tight_only = ", ".join(v["ridgeback_tight_planner_only"]) or "none"
    widths = ", ".join(f"{w} m x {n}" for w, n in info["door_widths_m"].items())
    return "\n".join([
        f"# Random hospital floor, seed {seed}", "",
        "Generated by `benchmarks/random_floor.py` (do not edit: regenerate) with",
        "", "```", f"python benchmarks/random_floor.py --seed {seed} --out {out}", "```", "",
        f"(draw {info['draw']} of the seed; earlier draws that failed the checks: {len(v['rejected_draws'])}).",
        "A floor nobody tuned the traffic layer for: soak on it with",
        "", "```", f"python benchmarks/soak.py --map {out} --scenarios 20", "```", "",
        f"- {draw.description}",
        f"- {info['rooms']} rooms ({', '.join(f'{k} {n}' for k, n in info['room_kinds'].items())}), "
        f"{info['corridors']} corridors, {info['doors']} doors ({widths}), {info['furniture']} pieces of furniture.",
        f"- {info['stations']} stations (one per room), {info['parking']} parking spots.",
        f"- Checked: every station and spot reachable by a tiago_base and a ridgeback with the engine's planners; "
        f"stations a ridgeback reaches only with its tight planner: {tight_only}.",
        ""])


def write_floor(draw: Draw, seed: int, out: Path, info: dict[str, Any], out_label: str) -> None:
    out.mkdir(parents=True, exist_ok=True)
    (out / FLOOR_PLAN_FILE).write_text(draw.plan_text, encoding="utf-8")
    (out / STATIONS_FILE).write_text(stations_text(draw.stations, draw.parking, seed), encoding="utf-8")
    (out / "README.md").write_text(readme_text(draw, info, seed, out_label), encoding="utf-8")


def make_floor(seed: int, out: Path, max_attempts: int = MAX_ATTEMPTS, out_label: str | None = None) -> dict[str, Any]:
    """Generate seed's floor into ``out``; the summary (the JSON line)."""
    draw, rejected = generate(seed, max_attempts)
    info = summary(draw, seed, rejected, out)
    write_floor(draw, seed, out, info, out_label or str(out))
    if len(draw.parking) < PARKING_SPOTS:
        log.warning("seed %d: only %d parking spots (of %d wanted)", seed, len(draw.parking), PARKING_SPOTS)
    return info


# --- command line -----------------------------------------------------------------------------------------------
class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:
        """One line, no usage block."""
        self.exit(2, f"random_floor: error: {message} (see --help)\n")


def _nonnegative(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be >= 0, got {value}")
    return value


def _positive(text: str) -> int:
    value = _nonnegative(text)
    if value < 1:
        raise argparse.ArgumentTypeError("must be >= 1")
    return value


def main(argv: list[str] | None = None) -> int:
    parser = _Parser(prog="random_floor", description=__doc__.split("\n\n")[0])
    parser.add_argument("--seed", type=_nonnegative, required=True, help="the floor's seed (>= 0)")
    parser.add_argument("--out", type=Path, required=True, help="directory to write the map into")
    parser.add_argument("--max-attempts", type=_positive, default=MAX_ATTEMPTS,
                        help=f"draws to try before giving up (default {MAX_ATTEMPTS})")
    parser.add_argument("--quiet", "-q", action="store_true", help="warnings only on stderr")
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.WARNING if args.quiet else logging.INFO,
                        format="random_floor: %(levelname)s: %(message)s")
    if args.out.exists() and not args.out.is_dir():
        parser.error(f"--out {args.out} exists and is not a directory")
    try:
        info = make_floor(args.seed, args.out, args.max_attempts, out_label=str(args.out))
    except (GenerationError, FleetInputError, OSError) as exc:
        print(f"random_floor: error: {exc}", file=sys.stderr)
        return 1
    print(json.dumps(info))
    return 0


if __name__ == "__main__":
    sys.exit(main())
