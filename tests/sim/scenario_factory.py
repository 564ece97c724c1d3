"""Build small scenario files for tests: plain dicts in, a YAML file on disk out."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml

# The bundled hospital's north corridor runs east-west at y 18.0-20.5 (centre line 19.25 m), the
# cross corridor north-south at x 28.0-30.5 (centre 29.25 m).
NORTH_CORRIDOR_Y = 19.25
CROSS_CORRIDOR_X = 29.25

CORRIDOR_STATIONS = [
    {"id": "north_west_end", "x": 13.0, "y": NORTH_CORRIDOR_Y, "name": "North corridor, west end"},
    {"id": "north_east_end", "x": 46.5, "y": NORTH_CORRIDOR_Y, "name": "North corridor, east end"},
    {"id": "north_x20", "x": 20.0, "y": NORTH_CORRIDOR_Y, "name": "North corridor at x = 20"},
    {"id": "north_x40", "x": 40.0, "y": NORTH_CORRIDOR_Y, "name": "North corridor at x = 40"},
    {"id": "cross_south", "x": CROSS_CORRIDOR_X, "y": 11.0, "name": "Cross corridor, south"},
]


def robot(name: str, model: str, x: float, y: float, yaw: float = 0.0) -> dict[str, Any]:
    return {"name": name, "model": model, "start": {"x": x, "y": y, "yaw": yaw}}


def task(robot_name: str, goal: str, priority: int, at: float = 0.0, wait_time: float | None = None,
         task_type: str = "delivery") -> dict[str, Any]:
    out: dict[str, Any] = {"robot": robot_name, "goal": goal, "priority": priority, "task_type": task_type, "at": at}
    if wait_time is not None:
        out["wait_time"] = wait_time
    return out


def write_scenario(directory: Path, name: str, robots: list[dict], tasks: list[dict] | None = None, *,
                   map_name: str = "hospital", stations: list[dict] | None = None, **options: Any) -> Path:
    data: dict[str, Any] = {"name": name, "map": map_name, "robots": robots}
    if stations is None:
        data["stations"] = CORRIDOR_STATIONS
    elif stations:  # an empty list: the map's own stations only
        data["stations"] = stations
    if tasks:
        data["tasks"] = tasks
    opts = {"max_sim_time": 240}
    opts.update(options)
    data["options"] = opts
    path = directory / f"{name}.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    return path
