"""Build small scenario files for tests: plain dicts in, a YAML file on disk out."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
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


# A 10 x 6 m ROS map (write_narrow_door_map): a hall on the left and a room on the right behind a
# wall at x 6.5-6.7 m with one door, `door_m` wide, round y = 3 m.
NARROW_DOOR_STATIONS = [{"id": "hall", "x": 3.0, "y": 3.0}, {"id": "lobby", "x": 3.0, "y": 1.2},
                        {"id": "room", "x": 8.5, "y": 3.0}]


def write_narrow_door_map(directory: Path, door_m: float = 0.80) -> str:
    """The map file's name (beside the scenario): a TIAGo (0.54 m) fits a 0.80 m door, a
    Ridgeback (0.79 m, 0.89 m with 5 cm a side) does not."""
    res = 0.05
    img = np.full((120, 200), 254, dtype=np.uint8)  # rows top-down
    img[:3, :] = img[-3:, :] = 0
    img[:, :3] = img[:, -3:] = 0
    img[:, 130:134] = 0
    half = round(door_m / res) // 2
    img[60 - half:60 + half, 130:134] = 254
    (directory / "narrow_door.pgm").write_bytes(b"P5\n200 120\n255\n" + img.tobytes())
    (directory / "narrow_door.yaml").write_text(yaml.safe_dump({
        "image": "narrow_door.pgm", "resolution": res, "origin": [0.0, 0.0, 0.0], "negate": 0,
        "occupied_thresh": 0.65, "free_thresh": 0.196}), encoding="utf-8")
    return "narrow_door.yaml"
