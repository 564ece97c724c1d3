"""The paper's traffic rules in motion (Sect. 4.2): who gives way to whom, each control tick.

Only robots near enough to matter are paired: robots are bucketed into a grid of cells as large as
the farthest a rule can reach (`YIELD_TRIGGER_DISTANCE_M`; the PASS rule's two 2 m look-ahead
segments can only meet within 4 m too), and each robot is compared with the robots of its own and
the eight neighbouring cells, so the cost grows with the number of close pairs, not with all pairs.

The coordinator decides; the engine carries the decisions out (FSM triggers and manoeuvres).
"""

from __future__ import annotations

import enum
import math
from collections import defaultdict
from dataclasses import dataclass

from fsm.constants import YIELD_TRIGGER_DISTANCE_M
from fsm.robot_fsm import RobotState
from fsm.traffic_rules import Pose, crossing, gives_way, head_on, pass_released, yield_released

# Ours: a YIELD or PASS is released at the latest after this long, so that a higher-priority
# robot that stopped for good (its own task, an operator pause) cannot hold others forever.
GIVE_WAY_TIMEOUT_S = 60.0
# Ours: after a release, the same pair is not re-triggered for this long (hysteresis).
RETRIGGER_COOLDOWN_S = 3.0
NEIGHBOUR_CELL_M = YIELD_TRIGGER_DISTANCE_M

NAVIGATING = RobotState.NAVIGATE_TO_GOAL


class GiveWayAction(enum.StrEnum):
    """What a rules decision tells a robot to do (the events and the console keep these names)."""

    YIELD = "yield"  # paper Sect. 4.2, head-on: step aside and wait
    PASS = "pass"  # paper Sect. 4.2, crossing: stop and wait
    CLEAR = "clear"  # the other robot is gone: carry on


_SUSPENDED_OR_NAVIGATING = frozenset({RobotState.PAUSED, RobotState.EMERGENCY_STOP, NAVIGATING})


@dataclass(frozen=True)
class RobotView:
    """What the rules need of one robot this tick."""

    name: str
    x_m: float
    y_m: float
    motion_yaw_rad: float
    state: RobotState  # leaf state
    priority: int | None  # ongoing task's priority; None when idle
    remaining_m: float  # remaining path length to the station
    radius_m: float  # bounding radius of the footprint

    @property
    def pose(self) -> Pose:
        return Pose(self.x_m, self.y_m, self.motion_yaw_rad)


@dataclass(frozen=True)
class Decision:
    robot: str
    action: GiveWayAction
    other: str
    other_priority: int | None
    reason: str = ""


@dataclass
class _GiveWay:
    kind: GiveWayAction  # YIELD or PASS
    other: str
    since_s: float
    leave_point: tuple[float, float]
    lpr_pose: Pose  # the LPR's pose of motion when it started giving way


class TrafficCoordinator:
    """Evaluates head_on / crossing / gives_way for nearby pairs and tracks releases."""

    def __init__(self, enabled: bool = True) -> None:
        self.enabled = enabled
        self._giving_way: dict[str, _GiveWay] = {}
        self._cooldown: dict[tuple[str, str], float] = {}
        self.pairs_checked = 0

    def giving_way(self, robot: str) -> _GiveWay | None:
        return self._giving_way.get(robot)

    def forget(self, robot: str) -> None:
        """The robot left YIELD/PASS by other means (task cancelled, failed, ...)."""
        self._giving_way.pop(robot, None)

    def update(self, now_s: float, robots: list[RobotView]) -> list[Decision]:
        if not self.enabled:
            return []
        by_name = {r.name: r for r in robots}
        decisions = self._releases(now_s, by_name)
        released = {d.robot for d in decisions}
        for a, b in self._nearby_pairs(robots):
            for lpr, hpr in ((a, b), (b, a)):
                if lpr.name in released or lpr.name in self._giving_way:
                    continue
                decision = self._rule(now_s, lpr, hpr)
                if decision is not None:
                    decisions.append(decision)
                    self._giving_way[lpr.name] = _GiveWay(decision.action, hpr.name, now_s,
                                                          (lpr.x_m, lpr.y_m), lpr.pose)
        return decisions

    def _rule(self, now_s: float, lpr: RobotView, hpr: RobotView) -> Decision | None:
        if lpr.state != NAVIGATING or hpr.state != NAVIGATING:
            return None
        if self._cooldown.get((lpr.name, hpr.name), -math.inf) > now_s:
            return None
        if not gives_way(lpr.priority, lpr.remaining_m, hpr.priority, hpr.remaining_m,
                         a_id=lpr.name, b_id=hpr.name):
            return None
        if head_on(lpr.pose, hpr.pose):
            return Decision(lpr.name, GiveWayAction.YIELD, hpr.name, hpr.priority, "head-on")
        if crossing(lpr.pose, hpr.pose):
            return Decision(lpr.name, GiveWayAction.PASS, hpr.name, hpr.priority, "crossing")
        return None

    def _releases(self, now_s: float, by_name: dict[str, RobotView]) -> list[Decision]:
        out = []
        for name, gw in list(self._giving_way.items()):
            lpr = by_name.get(name)
            if lpr is None or not lpr.state.gives_way:
                # Left YIELD/PASS some other way, or not yet entered (the FSM may be paused).
                if lpr is None or lpr.state not in _SUSPENDED_OR_NAVIGATING:
                    del self._giving_way[name]
                continue
            hpr = by_name.get(gw.other)
            reason = self._release_reason(now_s, gw, lpr, hpr)
            if reason:
                del self._giving_way[name]
                self._cooldown[(name, gw.other)] = now_s + RETRIGGER_COOLDOWN_S
                out.append(Decision(name, GiveWayAction.CLEAR, gw.other, hpr.priority if hpr else None, reason))
        return out

    @staticmethod
    def _release_reason(now_s: float, gw: _GiveWay, lpr: RobotView, hpr: RobotView | None) -> str:
        if hpr is None:
            return "higher-priority robot gone"
        if hpr.state not in _SUSPENDED_OR_NAVIGATING and not hpr.state.gives_way:
            return f"{hpr.name} is no longer navigating ({hpr.state})"
        if now_s - gw.since_s >= GIVE_WAY_TIMEOUT_S:
            return f"timed out after {GIVE_WAY_TIMEOUT_S:g} s"
        if gw.kind is GiveWayAction.YIELD:
            if yield_released(gw.leave_point, hpr.pose, clearance_m=lpr.radius_m + hpr.radius_m):
                return f"{hpr.name} has passed"
            return ""
        if pass_released(gw.lpr_pose, hpr.pose):
            return "paths no longer cross"
        return ""

    def _nearby_pairs(self, robots: list[RobotView]):
        cells: dict[tuple[int, int], list[RobotView]] = defaultdict(list)
        for r in robots:
            cells[(math.floor(r.x_m / NEIGHBOUR_CELL_M), math.floor(r.y_m / NEIGHBOUR_CELL_M))].append(r)
        limit2 = YIELD_TRIGGER_DISTANCE_M ** 2
        for (cx, cy), members in cells.items():
            for dx, dy in ((0, 0), (1, -1), (1, 0), (1, 1), (0, 1)):
                others = members if (dx, dy) == (0, 0) else cells.get((cx + dx, cy + dy))
                if not others:
                    continue
                for i, a in enumerate(members):
                    start = i + 1 if (dx, dy) == (0, 0) else 0
                    for b in others[start:]:
                        self.pairs_checked += 1
                        if (a.x_m - b.x_m) ** 2 + (a.y_m - b.y_m) ** 2 <= limit2:
                            yield (a, b) if a.name < b.name else (b, a)
