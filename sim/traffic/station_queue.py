"""One robot at a station at a time (ours): who the station is for, who queues, who goes next.

Decisions only: the traffic stage sends the queueing robots to a spot off the way and back.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Collection, Mapping, Sequence

from fsm.robot_states import RobotState
from sim.motion.sim_robot import SimRobot
from sim.traffic.geometry import Rows
from sim.traffic.giving_way import GiveWayAction, GivingWay

# Another robot bound for an occupied station that comes this near waits at a spot off the way.
STATION_QUEUE_RADIUS_M = 3.0

Rank = Callable[[str], tuple[float, ...]]  # a robot's precedence by name: the smallest goes first


class StationQueues:
    """The fleet's robots and the stations they work at."""

    def __init__(self, robots: Sequence[SimRobot], stations: Mapping[str, tuple[float, float]]) -> None:
        self._order = list(robots)
        self._stations = stations

    def bound_for(self, station: str) -> list[SimRobot]:
        return [r for r in self._order if r.machine.current_goal_id == station and r.machine.state.in_task]

    def near(self, r: SimRobot, station: str, rows: Rows) -> bool:
        sx, sy = self._stations[station]
        p = rows[r.index]
        return math.hypot(p[0] - sx, p[1] - sy) <= STATION_QUEUE_RADIUS_M

    def holder(self, station: str, rows: Rows, rank: Rank, giving: Mapping[str, GivingWay],
               waiting: Collection[str] = ()) -> SimRobot | None:
        """The robot the station is for now: the one working there, else the most urgent near it
        that is not queueing and does not wait for another robot (one that waits may wait for the
        robot that would queue for it: AWS soaks 5150 #127 and 424243 #75, robots for one station
        each queued or waited for another, none at the station, to the end of the run)."""
        bound = self.bound_for(station)
        working = [r for r in bound if r.machine.state == RobotState.EXECUTING_GOAL]
        if working:
            return working[0]
        near = [r for r in bound if self.near(r, station, rows) and not _queued(giving.get(r.name))
                and r.name not in waiting]
        return min(near, key=lambda r: rank(r.name)) if near else None

    def to_queue(self, rows: Rows, rank: Rank, giving: Mapping[str, GivingWay],
                 waiting: Collection[str] = ()) -> list[tuple[SimRobot, SimRobot, str]]:
        """(robot, holder, station) for each robot that should queue now (`waiting`: the robots
        that wait for another robot)."""
        bound: dict[str, int] = {}
        for r in self._order:
            goal = r.machine.current_goal_id
            if goal is not None and r.machine.state.in_task:
                bound[goal] = bound.get(goal, 0) + 1
        out = []
        for station in (s for s, n in bound.items() if n > 1 and s in self._stations):
            holder = self.holder(station, rows, rank, giving, waiting)
            if holder is None:
                continue
            for r in self.bound_for(station):
                if r is holder or r.name in giving or r.machine.state != RobotState.NAVIGATE_TO_GOAL:
                    continue
                if self.near(r, station, rows):
                    out.append((r, holder, station))
        return out

    def free_for(self, name: str, station: str, rows: Rows, rank: Rank, giving: Mapping[str, GivingWay]) -> bool:
        """Whether `name`, queueing for `station`, may go: nobody works there or heads in, and no
        more urgent robot queues for it."""
        return self.ahead(name, station, rows, rank, giving) is None

    def ahead(self, name: str, station: str, rows: Rows, rank: Rank, giving: Mapping[str, GivingWay]) -> str | None:
        """The robot `name`, queueing for `station`, waits for now (None: it may go): the one
        working there, else one near it heading in, else the most urgent one queueing before it."""
        others = [r for r in self.bound_for(station) if r.name != name]
        for r in others:
            if r.machine.state == RobotState.EXECUTING_GOAL:
                return r.name
        for r in others:
            if not _queued(giving.get(r.name)) and self.near(r, station, rows):
                return r.name
        before = [r for r in others if (gw := giving.get(r.name)) is not None and gw.station == station
                  and rank(r.name) < rank(name)]
        return min(before, key=lambda r: rank(r.name)).name if before else None


def _queued(gw: GivingWay | None) -> bool:
    return gw is not None and gw.action is GiveWayAction.QUEUE
