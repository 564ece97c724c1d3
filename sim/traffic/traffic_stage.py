"""The traffic stage: the paper's rules each rules tick, carried out on the robots.

The coordinator (pure) decides who yields or passes for whom; this stage fires the state-machine
triggers, places the YIELD side-step, moves idle robots out of the way, and answers the other
stages' questions about who stands aside for whom.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np

from fsm.robot_fsm import RobotState
from fsm.traffic_rules import Pose
from sim.contract.events import EngineEvent, YieldBlockedEvent
from sim.maps.occupancy_grid import OccupancyGrid
from sim.motion.navigation import NavMode
from sim.motion.sim_robot import SimRobot
from sim.traffic.coordinator import GiveWayAction, RobotView, TrafficCoordinator
from sim.traffic.geometry import disc_clear_of, distance_to_polyline
from sim.traffic.give_way import yield_spot
from sim.traffic.make_way import MakeWay

# A robot in the way is planned around with this much room beyond its footprint.
BLOCKED_ROBOT_MARGIN_M = 0.15
# Robots this close to a robot without progress are candidates to plan around [m].
BLOCKING_SEARCH_RADIUS_M = 3.0


class TrafficStage:
    """Owns the coordinator, which robots found no room to yield, and the idle robots making way."""

    def __init__(self, robots: Sequence[SimRobot], grid: OccupancyGrid, *, enabled: bool,
                 poses: Callable[[], np.ndarray], emit: Callable[[EngineEvent], None],
                 count_decision: Callable[[str, GiveWayAction], None]) -> None:
        self.robots = {r.name: r for r in robots}
        self._order = list(robots)
        self._grid = grid
        self._poses = poses
        self._emit = emit
        self._count = count_decision
        self.coordinator = TrafficCoordinator(enabled=enabled)
        self.make_way = MakeWay(grid, robots, emit)
        self.yield_blocked: set[str] = set()

    @property
    def enabled(self) -> bool:
        return self.coordinator.enabled

    # ---- the rules tick ------------------------------------------------------------------------
    def apply(self, poses: np.ndarray, now_s: float, on_decided: Callable[[str], None]) -> None:
        """Evaluate the rules and carry out the decisions; `on_decided(robot)` after each."""
        for d in self.coordinator.update(now_s, self._views(poses)):
            machine = self.robots[d.robot].machine
            if d.action is GiveWayAction.YIELD:
                machine.yield_to(d.other, d.other_priority)
            elif d.action is GiveWayAction.PASS:
                machine.pass_for(d.other, d.other_priority)
            else:
                machine.clear()
            if d.action is not GiveWayAction.CLEAR:
                self._count(d.robot, d.action)
            on_decided(d.robot)
        self.make_way.update(poses, now_s, self._poses)

    def _views(self, poses: np.ndarray) -> list[RobotView]:
        views = []
        rows = poses.tolist()
        for r in self._order:
            pose = tuple(rows[r.index])
            views.append(RobotView(r.name, pose[0], pose[1], r.nav.motion_yaw(pose), r.machine.state,
                                   r.machine.priority, r.nav.remaining_m(pose), r.nav.footprint.bounding_radius_m))
        return views

    # ---- YIELD ---------------------------------------------------------------------------------
    def start_yield(self, name: str, pose: tuple[float, float, float], now_s: float) -> None:
        """The robot just entered YIELD: step aside for the robot it yields to, or hold if no room."""
        r = self.robots[name]
        gw = self.coordinator.giving_way(name)
        other = gw.other if gw else r.machine.giving_way_to
        if other is None:
            r.nav.hold()
            return
        o = self.robots[other]
        poses = self._poses()
        op = tuple(poses[o.index].tolist())
        hpr_pose = Pose(op[0], op[1], o.nav.motion_yaw(op))
        lpr_pose = Pose(pose[0], pose[1], r.nav.motion_yaw(pose))
        radius = r.nav.footprint.bounding_radius_m
        others = [(float(poses[q.index][0]), float(poses[q.index][1]), q.nav.footprint.bounding_radius_m)
                  for q in self._order if q.name != name]

        def is_free(x: float, y: float) -> bool:
            return self._grid.footprint_free(x, y, radius) and disc_clear_of(x, y, radius, others)

        spot = yield_spot(lpr_pose, hpr_pose, radius, o.nav.half_width_m, is_free)
        if spot is None:
            self.yield_blocked.add(name)
            self._emit(YieldBlockedEvent(now_s, name, other))
            r.nav.hold()
            return
        self.yield_blocked.discard(name)
        r.nav.start_sidestep(pose, spot)

    def forget(self, name: str) -> None:
        """The robot's task ended: it gives way to nobody any more."""
        self.coordinator.forget(name)

    # ---- questions from the other stages ---------------------------------------------------------
    def gives_way_to(self, robot: str, other: str) -> bool:
        """Whether `robot` stands aside (YIELD with room, or PASS) for `other`."""
        machine = self.robots[robot].machine
        return (machine.state.gives_way and machine.giving_way_to == other and robot not in self.yield_blocked)

    def standing_aside(self) -> dict[str, list[str]]:
        """robot -> the robots standing aside for it: in PASS for it, in YIELD for it with the
        side-step done (while still manoeuvring, a yielding robot is braked for), or done making
        way for it. Its lidar does not brake for them."""
        out: dict[str, list[str]] = {}
        for r in self._order:
            aside = r.nav.sidestep_done and r.nav.mode is NavMode.HOLD
            target = r.machine.giving_way_to
            if target is not None and self.gives_way_to(r.name, target) and \
                    (r.machine.state == RobotState.PASS or aside):
                out.setdefault(target, []).append(r.name)
            making_way_for = self.make_way.for_whom(r.name)
            if making_way_for is not None and aside:
                out.setdefault(making_way_for, []).append(r.name)
        return out

    def robots_in_the_way(self, name: str, pose: tuple[float, ...], path: np.ndarray,
                          reach_m: float) -> list[tuple[float, float, float]]:
        """(x, y, radius) of the robots near `name` whose discs touch its remaining `path` within
        `reach_m`, leaving out those giving way to it (paper Sect. 4.2: a higher-priority robot
        does not change its plan because of a lower-priority one), unless one found no room."""
        poses = self._poses()
        out = []
        for o in self._order:
            if o.name == name:
                continue
            ox, oy = float(poses[o.index][0]), float(poses[o.index][1])
            if math.hypot(ox - pose[0], oy - pose[1]) > BLOCKING_SEARCH_RADIUS_M:
                continue
            radius = o.nav.footprint.bounding_radius_m + BLOCKED_ROBOT_MARGIN_M
            if self.gives_way_to(o.name, name):
                continue
            if distance_to_polyline(ox, oy, path) < radius + reach_m:
                out.append((ox, oy, radius))
        return out
