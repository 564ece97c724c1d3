"""How one robot gives way to another, and the record of it while it lasts."""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass

import numpy as np

from sim.traffic.refuge import Keepout


class GiveWayAction(enum.StrEnum):
    """How a robot gives way (the events and the console keep these names)."""

    YIELD = "yield"  # paper Sect. 4.2: step out of a more urgent robot's way and wait
    PASS = "pass"  # paper Sect. 4.2: stop and wait for a more urgent robot to go by
    CLEAR = "clear"  # the other robot has gone by: carry on
    MAKE_WAY = "make_way"  # an idle robot moves out of a busy robot's way (ours)
    QUEUE = "queue"  # a robot waits near its station while another works there (ours)


@dataclass
class GivingWay:
    """A robot out of another's way, or on its way out."""

    for_robot: str
    action: GiveWayAction
    since_s: float
    keepouts: tuple[Keepout, ...]
    precedence: tuple[float, ...]  # the rank it borrows while it moves out
    leave_xy: tuple[float, float]  # where it left its way (paper Sect. 4.2: released once passed)
    station: str | None = None  # QUEUE: the station it waits for
    stuck_since_s: float | None = None  # its way out has been blocked since
    route: np.ndarray | None = None  # the way out it is on (the path it drives), to time its gains on
    best_left_m: float = math.inf  # ... the least of it left so far [m]
    gained_at_s: float = 0.0  # ... when that last fell
    beside: bool = False  # pulled over beside the other's corridor: the other plans round it
    backs_out: bool = False  # a deadlock's more urgent robot, out of the less urgent one's way
