"""Read the engine's static `WorldInfo` the way every console widget needs it.

One place that knows the attribute names of stations, rooms, robots and task types, so that the
widgets take plain values (ids, names, metres) and a change to those classes touches only this file.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any


@dataclass(frozen=True)
class StationInfo:
    id: str
    name: str
    x_m: float
    y_m: float

    @property
    def label(self) -> str:
        """``id — name`` (just the id when the station has no name of its own)."""
        return self.id if not self.name or self.name == self.id else f"{self.id} — {self.name}"


@dataclass(frozen=True)
class RoomInfo:
    name: str
    x0_m: float
    y0_m: float
    x1_m: float
    y1_m: float


def _first_attr(obj: Any, names: tuple[str, ...], default: Any = None) -> Any:
    for name in names:
        if isinstance(obj, dict) and name in obj:
            return obj[name]
        if hasattr(obj, name):
            return getattr(obj, name)
    return default


def stations(world: Any) -> list[StationInfo]:
    """The world's stations in the order the engine lists them."""
    out = []
    for sid, st in dict(world.stations).items():
        x = _first_attr(st, ("x_m", "x"), 0.0)
        y = _first_attr(st, ("y_m", "y"), 0.0)
        name = _first_attr(st, ("name", "label", "description"), "") or ""
        out.append(StationInfo(str(sid), str(name), float(x), float(y)))
    return out


def rooms(world: Any) -> list[RoomInfo]:
    """The named rooms ``(name, x0, y0, x1, y1)`` of the floor plan (may be empty)."""
    out = []
    for room in getattr(world, "rooms", None) or ():
        if isinstance(room, (tuple, list)):
            name, x0, y0, x1, y1 = room
        else:
            name = _first_attr(room, ("name",), "")
            x0, y0, x1, y1 = (_first_attr(room, (k,), 0.0) for k in ("x0", "y0", "x1", "y1"))
        out.append(RoomInfo(str(name), float(x0), float(y0), float(x1), float(y1)))
    return out


def robot_names(world: Any) -> list[str]:
    """Robot names in the scenario's order (`robot_names`, else the keys of `robot_models`/`robots`)."""
    names = getattr(world, "robot_names", None)
    if names is None:
        models = getattr(world, "robot_models", None)
        names = list(models if models is not None else world.robots)
    return [str(name) for name in names]


def task_types(world: Any) -> list[str]:
    """Task type names (a mapping's keys, or the items' ``name``)."""
    types = getattr(world, "task_types", None) or ()
    if isinstance(types, dict):
        return [str(k) for k in types]
    return [str(_first_attr(t, ("name",), t)) for t in types]


def state_graph(world: Any) -> dict:
    """``{"states": [{name, parent, initial}], "transitions": [{source, dest, trigger}]}``."""
    return dict(getattr(world, "state_graph", None) or {"states": [], "transitions": []})
