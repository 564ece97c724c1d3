"""The traffic stage: claims, waits and giving way, each rules tick (ours, after paper Sect. 4.2).

Every tick each robot claims the floor ahead of it (`sim.traffic.claims`): the more urgent robot
claims first, so it is the one that keeps moving. A robot whose claim is cut short waits for the
owner of the floor that cut it, and may drive only as far as its claim reaches: robots never drive
into the same floor. The waits form a wait-for graph (`sim.traffic.wait_for`):

- waiting for a more urgent robot is the paper's PASS: stop, and go on when the floor is free;
- a less urgent robot standing in a more urgent one's way gives way: with a task it YIELDs (paper
  Sect. 4.2), idle it makes way; either way it goes to a refuge out of the other's corridor
  (`sim.traffic.refuge`), borrowing that robot's precedence for the move, and goes on once the
  other has passed;
- where no refuge is near, it pulls over beside the other's path (`sim.traffic.pull_over`), and
  the other takes a path past it;
- a cycle of waits is a deadlock: its least urgent robot backs out to a refuge off everyone's
  corridor, and the deadlock and its resolution are events;
- a robot that cannot move (working at a station, paused, stopped) is planned around.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable, Sequence

import numpy as np

from fsm.robot_states import RobotState
from sim.contract.events import DeadlockEvent, EngineEvent, MakeWayEvent, YieldBlockedEvent
from sim.maps.occupancy_grid import OccupancyGrid
from sim.motion.navigation import NavMode
from sim.motion.path_follower import AT_REST_MPS
from sim.motion.sim_robot import SimRobot
from sim.traffic.claims import (
    CLAIM_HORIZON_M,
    CLAIM_MARGIN_M,
    ClaimGrid,
    ClaimResult,
    resolve_claims,
)
from sim.traffic.deadlock_watch import PAIR_DEADLOCK_RETRY_S, DeadlockKind, DeadlockWatch, RobotView
from sim.traffic.explain import waiting_reason
from sim.traffic.following import follows
from sim.traffic.geometry import Rows, distance_to_polyline
from sim.traffic.giving_way import GiveWayAction, GivingWay
from sim.traffic.pull_over import (
    PULL_OVER_REACH_M,
    Circle,
    PullOver,
    for_planner,
    may_go_on_beside,
    pass_by_circles,
    pull_over,
)
from sim.traffic.refuge import REFUGE_FAILED_M, Keepout
from sim.traffic.robot_claims import claim_request, speed_cap_mps
from sim.traffic.station_queue import StationQueues
from sim.traffic.step_apart import step_apart_route
from sim.traffic.wait_for import chain
from sim.traffic.way_out import KEEPOUT_QUANTUM_M, corridor_keepout, in_corridor, may_strafe, refuge_route

log = logging.getLogger(__name__)

# how the console names a robot the operator holds, at the end of a wait-for chain
_HELD_BY = {RobotState.PAUSED: "paused by the operator", RobotState.EMERGENCY_STOP: "stopped by the emergency stop"}

Ranks = dict[str, tuple[float, ...]]  # precedence by robot: the smallest claims first


# A jammed pair with no room to step apart twice within this (the deadlock watch retries every
# PAIR_DEADLOCK_RETRY_S): the more urgent robot backs out instead [s]
NO_STEP_ROOM_AGAIN_S = 2.0 * PAIR_DEADLOCK_RETRY_S
WAIT_FREE_M = 0.35  # a robot that may drive less than this along its path is waiting [m]
GIVE_WAY_TIMEOUT_S = 60.0  # a robot gives way at most this long, then tries again
GIVE_WAY_STUCK_S = 2.0  # a robot whose way out is blocked this long looks for another
# A robot on its way out that is slower than this, and turns slower than that, stands (its way out
# may be blocked): one that turns on the spot is not, as a TIAGo that brakes before it turns round
# needs 2-3 s at rest to face its refuge [m/s], [rad/s]
WAY_OUT_STANDING_MPS = 0.02
WAY_OUT_TURNING_RADPS = 0.05
# ... but one that has come no nearer the end of its way out for this long is blocked as well,
# whatever it does meanwhile (a Ridgeback making way that shuttled 0.3 m to and fro for ever) [s]
GIVE_WAY_NO_GAIN_S = 8.0
GIVE_WAY_GAIN_M = 0.05  # ... nearer by at least this [m]
FAILED_REFUGE_MEMORY_S = 30.0  # ... and does not try that one again for this long
YIELD_RETRY_S = 2.0  # a robot that found no refuge looks again this often
HELD_BY_ROBOT_S = 1.0  # a robot held at rest by another beside it this long waits for that one [s]
MAKE_WAY_RETRY_S = 0.5  # an idle robot that found no spot to make way to looks again this often
MAKE_ROOM_RADIUS_M = 2.0  # ... and the waiting robots this near it move away to make it room
MAKE_ROOM_GAP_M = 0.8  # ... this much farther than touching
SEARCH_RETRY_S = 2.0  # a refuge or pull-over search that found nothing: again for the same places after [s]
REPLAN_AROUND_EVERY_S = 5.0  # planning around a robot that cannot move, at most this often
# A robot in the way is planned around with this much room beyond its footprint.
BLOCKED_ROBOT_MARGIN_M = 0.15
BLOCKING_SEARCH_RADIUS_M = 3.0


def _urgency(r: SimRobot) -> float:
    """The priority of the robot's task; an idle robot's is below every task's."""
    prio = r.machine.priority
    return -1.0 if prio is None else float(prio)


def _route_length_m(route: np.ndarray) -> float:
    return float(np.hypot(*np.diff(route, axis=0).T).sum())


class TrafficStage:
    """Owns the claims, the wait-for graph, and who gives way to whom."""

    def __init__(self, robots: Sequence[SimRobot], grid: OccupancyGrid, stations: dict[str, tuple[float, float]], *,
                 enabled: bool, tick_s: float,
                 poses: Callable[[], np.ndarray], emit: Callable[[EngineEvent], None],
                 count_decision: Callable[[str, GiveWayAction], None]) -> None:
        self.robots = {r.name: r for r in robots}
        self._order = list(robots)
        self._grid = grid
        self._stations = stations
        self._queues = StationQueues(robots, stations)
        self._poses = poses
        self._emit = emit
        self._count = count_decision
        self.enabled = enabled
        self._tick_s = tick_s  # rules ticks are this far apart [s]
        x0, y0, x1, y1 = grid.bounds_m
        self._claims = ClaimGrid(x0, y0, x1 - x0, y1 - y0)
        self.giving: dict[str, GivingWay] = {}
        self.waits_for: dict[str, str] = {}
        self.queue_waits: dict[str, str] = {}  # robot queueing for a station -> the robot ahead of it
        self.results: dict[str, ClaimResult] = {}
        self.yield_blocked: set[str] = set()
        self._replanned_around: dict[tuple[str, str], float] = {}
        self._deadlocks = DeadlockWatch()
        # robot stepping apart -> the one it steps away from, and the step (the route it drives)
        self._stepping: dict[str, tuple[str, np.ndarray]] = {}
        # jammed pairs that had no room to step apart, and when (the next time, the other backs out)
        self._no_step_room: dict[tuple[str, ...], float] = {}
        # spots a robot failed at lately: (spot, until when, whether it stood there pulled over)
        self._failed_refuges: dict[str, list[tuple[tuple[float, float], float, bool]]] = {}
        self._now_s = 0.0
        self._retry_yield_s: dict[str, float] = {}
        self._no_spot: dict[tuple[str, str], float] = {}  # (idle robot, busy robot) -> look again at [s]
        # A refuge or pull-over search that found nothing (each up to 16 or 6 planner searches of
        # ~5 ms) is not repeated while the two robots stand where they stood: places, until [s]
        self._found_nothing: dict[tuple[str, str, str, int], tuple[tuple[int, ...], float]] = {}
        widest = max((r.nav.footprint.bounding_radius_m for r in robots), default=0.0)
        # two claims of CLAIM_HORIZON_M ahead, each as wide as the widest footprint (+ margin, cells)
        self._reach_m = 2.0 * (CLAIM_HORIZON_M + widest + CLAIM_MARGIN_M) + 0.5
        self._by_row = by_row = sorted(robots, key=lambda r: r.index)  # list index = physics row
        self._bounding_m = np.array([r.nav.footprint.bounding_radius_m for r in by_row])
        self._rect = np.array([not r.nav.footprint.is_circle for r in by_row], dtype=bool)
        self._on_decided: Callable[[str], None] = lambda _name: None

    def _distances(self, poses: np.ndarray) -> np.ndarray:
        """Centre distances between robots by physics row [m]; inf from a robot to itself."""
        d: np.ndarray = np.hypot(poses[:, None, 0] - poses[None, :, 0], poses[:, None, 1] - poses[None, :, 1])
        np.fill_diagonal(d, np.inf)
        return d

    def _with_neighbours(self, d: np.ndarray) -> set[int]:
        """Physics rows of the robots that have another robot within claim reach (`d`: distances)."""
        return set(np.flatnonzero((d < self._reach_m).any(axis=1)).tolist())

    def _block_turns(self, d: np.ndarray, rows: Rows, ranks: Ranks) -> None:
        """A rectangular robot may not turn on the spot while another robot is inside the circle
        its corners sweep (its bounding circle, plus the claim margin): that robot's body as it
        stands if it is at rest, its own bounding circle if it moves or may itself turn. Robots
        are asked in precedence order, so of two turning circles that overlap only the more
        urgent robot's may sweep; a robot that turns claims its circle (`claim_request`)."""
        near = self._rect[:, None] & (d < self._bounding_m[:, None] + self._bounding_m[None, :] + CLAIM_MARGIN_M)
        crowded = near.any(axis=1).tolist()
        for r in self._order:  # nobody within reach of their circles: free to turn (most robots, most ticks)
            r.nav.turn_blocked = False
        swinging: set[int] = set()
        for r in sorted((r for r in self._order if crowded[r.index]), key=lambda r: ranks[r.name]):
            i = r.index
            x, y = rows[i][0], rows[i][1]
            reach = self._bounding_m[i] + CLAIM_MARGIN_M
            blocked = False
            for j in np.flatnonzero(near[i]).tolist():
                o = self._by_row[j]
                if j in swinging or o.nav.velocity.speed_mps > AT_REST_MPS or \
                        o.nav.footprint.gap_to_m(rows[j][0], rows[j][1], rows[j][2], x, y) < reach:
                    blocked = True
                    break
            r.nav.turn_blocked = blocked
            if not blocked:
                swinging.add(i)

    # ---- the rules tick ------------------------------------------------------------------------
    def apply(self, poses: np.ndarray, now_s: float, on_decided: Callable[[str], None]) -> None:
        self._now_s = now_s
        self._on_decided = on_decided
        for name in sorted(self.yield_blocked):  # robots that found no refuge look again
            r = self.robots[name]
            if now_s >= self._retry_yield_s.get(name, 0.0) and r.machine.state == RobotState.YIELD:
                x, y, yaw = poses[r.index].tolist()
                self.start_yield(name, (x, y, yaw), now_s)
        for name in list(self._failed_refuges):  # forget old failures
            self._failed_refuges[name] = [f for f in self._failed_refuges[name] if f[1] > now_s]
        rows = poses.tolist()
        ranks = self._ranks(rows)
        # Claims can meet only between robots within two horizons of each other: the others are
        # granted everything without building their claims (most of a run in a large hospital).
        near: set[int] = set()
        if len(poses) > 1:
            d = self._distances(poses)
            near = self._with_neighbours(d)
            self._block_turns(d, rows, ranks)
        requests = [claim_request(self._claims, r, rows[r.index], ranks[r.name], self._stepping_from(r.name))
                    for r in self._order if r.index in near]
        self.results = {r.name: ClaimResult(CLAIM_HORIZON_M, None, True) for r in self._order if r.index not in near}
        self.results.update(resolve_claims(self._claims, requests))
        wanting = {q.name for q in requests if len(q.path_xy) > 1}
        blocked = {n: res.blocked_by for n, res in self.results.items()
                   if n in wanting and res.blocked_by is not None}
        for name in sorted(wanting - blocked.keys()):
            holder = self._held_by(self.robots[name], rows)
            if holder is not None:
                blocked[name] = holder
        self.waits_for = {n: b for n, b in blocked.items()
                          if self.results[n].free_m < WAIT_FREE_M or self.robots[n].nav.velocity.speed_mps < 0.05}
        for r in self._order:
            res = self.results[r.name]
            r.nav.traffic_cap_mps = None if res.complete else \
                speed_cap_mps(r.nav.model.max_decel_mps2, res.free_m, self._tick_s)
        self._release(now_s, rows, on_decided)
        ranks = self._ranks(rows)  # releases change ranks
        self._resolve_deadlocks(now_s, rows, ranks, on_decided)
        self._queue_at_stations(now_s, rows, ranks, on_decided)
        for a in sorted(blocked, key=lambda n: ranks[n]):
            b = blocked[a]
            if a in self.giving:
                self._clear_the_way_out(a, b, now_s, rows, ranks, on_decided)
                continue
            if ranks[b] < ranks[a]:
                gb = self.giving.get(b)
                if gb is not None and gb.for_robot == a:
                    continue  # it is moving out of a's way: a just waits
                if self.robots[a].machine.state == RobotState.NAVIGATE_TO_GOAL and self._in_corridor(a, b, rows):
                    # Head-on (paper Sect. 4.2 rule 1): a robot that stands in a more urgent
                    # robot's corridor steps out of it as soon as their claims meet.
                    self._give_way(a, b, now_s, rows, ranks, (self._keepout(b, a, rows),), on_decided)
                elif a in self.waits_for:
                    self._wait_for_more_urgent(a, b, on_decided)
            else:
                self._clear_the_way(a, b, now_s, rows, ranks, on_decided)

    def _clear_the_way_out(self, a: str, b: str, now_s: float, rows: Rows, ranks: Ranks,
                           on_decided: Callable[[str], None]) -> None:
        """`a`, giving way, is blocked by `b`. On its way out of another's way, a robot blocked by a
        less urgent one has it make way in turn (priority inheritance, after PIBT): hospital soak
        1618033 #51, a p3 yielding to a p9 into a store room stood behind a p0 in PASS for it, to
        the end. The robot it gives way to may be asked to make it room too, but no third robot of
        a higher priority than its own: a p9 made to yield to a p5 on its way out of another p9's
        way stood aside for good (1618033 #13). One backing out of a deadlock never asks the robot
        it backs out for: that undid the resolution in the same tick (hospital soak 424243 #42, on
        an earlier version of the rules)."""
        ga = self.giving[a]
        other = self.robots.get(ga.for_robot)
        # ... nor one as urgent as the robot it gives way to: an idle robot making way for a p3
        # may have a p2 in its way out make room (hospital soak 20261228 #111: the p2 waited in
        # PASS for the idle Ridgeback, which could not step apart from it, to the end of the run)
        inherited = _urgency(other) if other is not None else -math.inf
        given_way_to = b == ga.for_robot
        # The robot it gives way to, only once at rest: one still driving, told to give way to the
        # robot that gives way to it, turned onto its own way out at 0.9 m/s while that one was
        # on its way out towards it, and both braked too late (AWS soak 20261240 #12, two TIAGos)
        if self.robots[a].nav.mode is NavMode.SIDESTEP and ranks[b] > ranks[a] and b not in self.giving \
                and (not given_way_to or self.robots[b].nav.velocity.speed_mps <= AT_REST_MPS) \
                and (given_way_to or _urgency(self.robots[b]) <= _urgency(self.robots[a])
                     or _urgency(self.robots[b]) < inherited) \
                and not (ga.backs_out and given_way_to):
            self._clear_the_way(a, b, now_s, rows, ranks, on_decided)

    def _held_by(self, r: SimRobot, rows: Rows) -> str | None:
        """The robot that has held `r` at rest by its side for HELD_BY_ROBOT_S although their
        claims allow `r` to go (claims are discs along the path, and a corner beside it can fall
        outside them): the nearest by their footprints' cover circles (None: not held so)."""
        if r.nav.held_by_robot_s < HELD_BY_ROBOT_S:
            return None
        p = rows[r.index]
        mine = r.nav.footprint.cover_circles(p[0], p[1], p[2])
        best, best_gap = None, math.inf
        for o in self._order:
            q = rows[o.index]
            reach = self._bounding_m[r.index] + self._bounding_m[o.index] + 0.3
            if o is r or math.hypot(q[0] - p[0], q[1] - p[1]) > reach:
                continue
            gap = min(math.hypot(ax - bx, ay - by) - ar - br for ax, ay, ar in mine
                      for bx, by, br in o.nav.footprint.cover_circles(q[0], q[1], q[2]))
            if gap < best_gap:
                best, best_gap = o.name, gap
        return best

    def _ranks(self, rows: Rows) -> Ranks:
        """Every robot's precedence now (it changes as robots start or stop giving way)."""
        return {r.name: self._rank(r, rows[r.index]) for r in self._order}

    def _rank(self, r: SimRobot, pose: Sequence[float]) -> tuple[float, ...]:
        gw = self.giving.get(r.name)
        if gw is not None:  # just before the robot it gives way to while it moves out, just after it once out
            return gw.precedence if r.nav.mode is NavMode.SIDESTEP else (*gw.precedence[:2], 1.0, *gw.precedence[3:])
        return self._own_rank(r, pose)

    def _own_rank_by_name(self, rows: Rows) -> Callable[[str], tuple[float, ...]]:
        """Each robot's precedence by its own task, asked for by name (only the robots a decision
        looks at are ranked). A station goes by these: a robot giving way borrows the precedence
        of the robot it gives way to, and took the station from that very robot (hospital soak
        1618033 #48: a p3 yielding to a p8 held the pharmacy, the p8 queued for it, and the robots
        round them waited for the p8 to the end of the run); robots queueing for the same holder
        all borrowed its precedence, and on that tie each waited for the other (AWS soak 8675309
        #38: two Ridgebacks queued for the elevator lobby from 265 s on)."""
        def rank(name: str) -> tuple[float, ...]:
            r = self.robots[name]
            return self._own_rank(r, rows[r.index])
        return rank

    def _own_rank(self, r: SimRobot, pose: Sequence[float]) -> tuple[float, ...]:
        """The robot's precedence by its own task, not the one it borrows while giving way."""
        urgency = _urgency(r)
        remaining = r.nav.remaining_m((pose[0], pose[1], pose[2])) if r.machine.priority is not None else 0.0
        # more urgent first; on equal priority the robot with more path left (paper Sect. 4.2)
        return (-urgency, -remaining, 0.0, float(r.index))

    # ---- waiting and giving way -------------------------------------------------------------------
    def _wait_for_more_urgent(self, a: str, b: str, on_decided: Callable[[str], None]) -> None:
        machine = self.robots[a].machine
        if machine.state == RobotState.NAVIGATE_TO_GOAL:
            other = self.robots[b].machine
            machine.pass_for(b, other.priority)
            self._count(a, GiveWayAction.PASS)
            on_decided(a)

    def _clear_the_way(self, a: str, b: str, now_s: float, rows: Rows, ranks: Ranks,
                       on_decided: Callable[[str], None]) -> None:
        """`a` waits for the less urgent `b`: `b` gives way if it can move, else `a` goes around."""
        rb = self.robots[b]
        state = rb.machine.state
        gb = self.giving.get(b)
        if gb is not None:
            if rb.nav.mode is NavMode.HOLD and gb.for_robot != a and gb.for_robot in self.giving and \
                    gb.action is not GiveWayAction.QUEUE:
                # it stands aside for a robot that stands aside itself, so for nobody who moves,
                # and blocks `a`: it gives way to `a` instead (hospital soak 20261220 #35: a
                # Ridgeback stood aside for one that yielded to the p9 it blocked, 200 s)
                self._gives_way_instead(b, a, now_s, rows, ranks, (self._keepout(a, b, rows),), on_decided)
                return
            if gb.beside and rb.nav.mode is NavMode.HOLD:
                self._plan_around(a, b, now_s, rows)  # it pulled over for `a` (or another): go round
            return
        if state in (RobotState.WAIT_FOR_GOAL, RobotState.NAVIGATE_TO_GOAL, RobotState.PASS):
            if state != RobotState.WAIT_FOR_GOAL and self.waits_for.get(b) is None and \
                    rb.nav.velocity.speed_mps > 0.1 and rb.nav.mode is not NavMode.HOLD:
                return  # it is moving on: follow it
            if state != RobotState.WAIT_FOR_GOAL and self._waits_behind(a, b, rows):
                return
            self._give_way(b, a, now_s, rows, ranks, (self._keepout(a, b, rows),), on_decided)
            return
        self._plan_around(a, b, now_s, rows)

    def _waits_behind(self, a: str, b: str, rows: Rows) -> bool:
        """Whether `a`, blocked by the less urgent `b` that drives (or waits to), waits behind it
        rather than have it give way:
        - `b` leads the way `a` goes, at the same priority: `a` follows it, and does not have it
          step aside to overtake (hospital soak 424243 #42: a p4 Ridgeback held at the foot of the
          cross corridor yielded to the p4 behind it, in the mouth that a p8 waited to come in by);
        - `b` waits in turn for a robot ahead of `a` by its own task: as priority inheritance has
          it (PIBT), rather than have `b` step aside into the way of the robot it waits for
          (without this, hospital soak 20261220 #35 ran out of time in a jam of seven Ridgebacks
          in the cross corridor). One giving way lends its precedence: not counted (424243 #87:
          that way a p9 waited 300 s behind a p6 for a p8 that was yielding to it)."""
        ra, rb = self.robots[a], self.robots[b]
        if rb.machine.state == RobotState.NAVIGATE_TO_GOAL and _urgency(rb) == _urgency(ra) and follows(ra, rb, rows):
            return True
        c = self.waits_for.get(b)
        if c is None or c == a or c in self.giving:
            return False
        own = self._own_rank_by_name(rows)
        return own(c) < own(a)

    def _give_way(self, b: str, a: str, now_s: float, rows: Rows, ranks: Ranks, keepouts: tuple[Keepout, ...],
                  on_decided: Callable[[str], None], station: str | None = None) -> bool:
        rb = self.robots[b]
        precedence = (*ranks[a][:2], -1.0, ranks[a][3])  # just before `a`
        state = rb.machine.state
        if state == RobotState.WAIT_FOR_GOAL:
            if now_s < self._no_spot.get((b, a), -math.inf):
                self._plan_around(a, b, now_s, rows)
                return False
            route = self._refuge(b, a, rows, keepouts)
            if route is None:
                po = self._pull_over(b, a, rows)
                if po is not None:
                    self.giving[b] = GivingWay(a, GiveWayAction.MAKE_WAY, now_s, keepouts, precedence,
                                               (rows[rb.index][0], rows[rb.index][1]), beside=True)
                    self._take_pull_over(b, a, po, rows)
                    return True
                # one event for the episode, not one per tick (a pair not asked about for a
                # second starts a new one)
                if now_s > self._no_spot.get((b, a), -math.inf) + 1.0:
                    self._emit(MakeWayEvent(now_s, b, a, None))
                self._no_spot[(b, a)] = now_s + MAKE_WAY_RETRY_S
                self._plan_around(a, b, now_s, rows)
                return False
            self._no_spot.pop((b, a), None)
            self._emit(MakeWayEvent(now_s, b, a, (float(route[-1][0]), float(route[-1][1]))))
            self.giving[b] = GivingWay(a, GiveWayAction.MAKE_WAY, now_s, keepouts, precedence,
                                       (rows[rb.index][0], rows[rb.index][1]))
            rb.nav.start_route(route, strafe=may_strafe(self._grid, rb, rows[rb.index], route))
            return True
        action = GiveWayAction.YIELD if station is None else GiveWayAction.QUEUE
        self.giving[b] = GivingWay(a, action, now_s, keepouts, precedence, (rows[rb.index][0], rows[rb.index][1]),
                                   station)
        if state == RobotState.PASS:
            rb.machine.clear()
        rb.machine.yield_to(a, self.robots[a].machine.priority)
        self._count(b, GiveWayAction.YIELD)
        on_decided(b)  # entering YIELD: start_yield() finds the refuge
        return True

    def start_yield(self, name: str, pose: tuple[float, float, float], now_s: float) -> None:
        """The robot just entered YIELD: go to a refuge out of the other's corridor, or hold."""
        r = self.robots[name]
        gw = self.giving.get(name)
        other = gw.for_robot if gw is not None else r.machine.giving_way_to
        if other is None:
            r.nav.hold()
            return
        rows = self._poses().tolist()
        keepouts = gw.keepouts if gw is not None else (self._keepout(other, name, rows),)
        route = self._refuge(name, other, rows, keepouts)
        # a refuge farther than a pull-over reaches sends the robot back a long way: pulling over
        # beside the other's path, where it can pass, is tried first then
        far = route is None or _route_length_m(route) > PULL_OVER_REACH_M
        po = self._pull_over(name, other, rows) if far and gw is not None else None
        if po is not None and gw is not None:
            self.yield_blocked.discard(name)
            gw.beside = True
            self._take_pull_over(name, other, po, rows)
            return
        if route is None:
            if name not in self.yield_blocked:
                self._emit(YieldBlockedEvent(now_s, name, other))
            self.yield_blocked.add(name)
            self._retry_yield_s[name] = now_s + YIELD_RETRY_S
            r.nav.hold()
            self._plan_around(other, name, now_s, rows)
            self._make_room_around(name, other, now_s, rows, on_decided=self._on_decided)
            return
        self.yield_blocked.discard(name)
        r.nav.start_route(route, strafe=may_strafe(self._grid, r, rows[r.index], route))

    def _pull_over(self, b: str, a: str, rows: Rows) -> PullOver | None:
        """Where `b` pulls over for `a` (None: nowhere)."""
        key = ("pull_over", b, a, 0)
        if self._found_nothing_here(key, rows):
            return None
        # Where it stands counts as failed only if it stood there pulled over: standing there in
        # YIELD, not pulled over, the other was not given the path past it (hospital soak 20261220
        # #35: a Ridgeback in the cross corridor that found no refuge marked its own spot failed
        # every 2 s, so never pulled over there, and the p9 it blocked waited for it to the end).
        failed = self._failed_spots(b, here=rows[self.robots[b].index])
        po = pull_over(self._grid, self.robots[b], self.robots[a], self._order, rows, failed,
                       self._aside_circles(a, b, rows))
        if po is None:
            self._remember_nothing_here(key, rows)
        return po

    def _aside_circles(self, a: str, b: str, rows: Rows) -> list[Circle]:
        """The robots other than `b` that stand aside for `a` (or are on their way to), at the spot
        they stand at (or go to), as circles for `a`'s planner."""
        ra = self.robots[a]
        out: list[Circle] = []
        for name, gw in self.giving.items():
            if name == b or gw.for_robot != a:
                continue
            r = self.robots[name]
            x, y, yaw = rows[r.index]
            if r.nav.mode is NavMode.SIDESTEP and r.nav.path is not None:
                x, y = float(r.nav.path[-1][0]), float(r.nav.path[-1][1])
            out += pass_by_circles(ra, r, x, y, yaw)
        return out

    def _failed_spots(self, b: str, here: Sequence[float] | None = None) -> list[tuple[float, float]]:
        """The spots `b` failed at lately; with `here` (where it stands), that spot only if it
        failed there pulled over."""
        return [xy for xy, until, pulled_over in self._failed_refuges.get(b, []) if until > self._now_s
                and (here is None or pulled_over or math.hypot(xy[0] - here[0], xy[1] - here[1]) > REFUGE_FAILED_M)]

    def _places(self, b: str, a: str, rows: Rows) -> tuple[int, ...]:
        """Where the two robots stand, to 0.2 m."""
        pa, pb = rows[self.robots[a].index], rows[self.robots[b].index]
        return tuple(round(v / 0.2) for v in (pa[0], pa[1], pb[0], pb[1]))

    def _found_nothing_here(self, key: tuple[str, str, str, int], rows: Rows) -> bool:
        """Whether the same search (kind, robot, other, keep-outs) found nothing a moment ago with
        the two robots where they are now (to 0.2 m)."""
        memo = self._found_nothing.get(key)
        return memo is not None and memo[0] == self._places(key[1], key[2], rows) and self._now_s < memo[1]

    def _remember_nothing_here(self, key: tuple[str, str, str, int], rows: Rows) -> None:
        self._found_nothing[key] = (self._places(key[1], key[2], rows), self._now_s + SEARCH_RETRY_S)

    def _take_pull_over(self, b: str, a: str, po: PullOver, rows: Rows) -> None:
        """`b` pulls over (or stays) beside `a`'s corridor, and `a` takes the path past it."""
        rb, ra = self.robots[b], self.robots[a]
        if po.route is None:
            rb.nav.hold()
        else:
            rb.nav.start_route(po.route, strafe=may_strafe(self._grid, rb, rows[rb.index], po.route))
        if ra.machine.state == RobotState.NAVIGATE_TO_GOAL and ra.nav.goal_xy is not None:
            ra.nav.follow(po.path_past)
            self._replanned_around[(a, b)] = self._now_s

    def _make_room_around(self, b: str, a: str, now_s: float, rows: Rows, on_decided: Callable[[str], None]) -> None:
        """`b` has nowhere to go out of `a`'s way: the less urgent robots around `b` that wait make
        room for it (priority inheritance, after PIBT: they move for `a`'s sake), so that `b` finds
        a way out on its next try."""
        ranks = self._ranks(rows)
        pb = rows[self.robots[b].index]
        for c in self._order:
            if c.name in (a, b) or c.name in self.giving or ranks[c.name] <= ranks[a]:
                continue
            if c.machine.state not in (RobotState.WAIT_FOR_GOAL, RobotState.NAVIGATE_TO_GOAL, RobotState.PASS):
                continue
            pc = rows[c.index]
            if math.hypot(pc[0] - pb[0], pc[1] - pb[1]) > MAKE_ROOM_RADIUS_M:
                continue
            room = Keepout(np.array([[pb[0], pb[1]]]), self.robots[b].nav.footprint.bounding_radius_m +
                           c.nav.footprint.bounding_radius_m + MAKE_ROOM_GAP_M)
            self._give_way(c.name, a, now_s, rows, ranks, (self._keepout(a, c.name, rows), room), on_decided)

    def _refuge(self, b: str, a: str, rows: Rows, keepouts: tuple[Keepout, ...]) -> np.ndarray | None:
        key = ("refuge", b, a, len(keepouts))
        if self._found_nothing_here(key, rows):
            return None
        failed = self._failed_spots(b)
        route = refuge_route(self._grid, self.robots[b], self.robots[a], self._order, rows, keepouts, failed)
        if route is None:
            self._remember_nothing_here(key, rows)
        return route

    def _keepout(self, a: str, b: str, rows: Rows) -> Keepout:
        return corridor_keepout(self.robots[a], self.robots[b], rows)

    def _in_corridor(self, a: str, b: str, rows: Rows) -> bool:
        return in_corridor(self.robots[a], self.robots[b], rows)

    def _plan_around(self, a: str, b: str, now_s: float, rows: Rows) -> None:
        """`b` cannot move out of `a`'s way: `a` plans around it (not too often)."""
        key = (a, b)
        if now_s - self._replanned_around.get(key, -math.inf) < REPLAN_AROUND_EVERY_S:
            return
        self._replanned_around[key] = now_s
        ra, rb = self.robots[a], self.robots[b]
        if ra.nav.goal_xy is None or ra.machine.state != RobotState.NAVIGATE_TO_GOAL:
            return
        pb = rows[rb.index]
        pa = rows[ra.index]
        # round the others standing aside for `a` as well: round one alone, its path led into another
        circles = [*pass_by_circles(ra, rb, pb[0], pb[1], pb[2]), *self._aside_circles(a, b, rows)]
        blocked = for_planner(circles, (pa[0], pa[1]), ra.nav.planner.robot_radius_m)
        ra.nav.replan((pa[0], pa[1], pa[2]), now_s, blocked, reset_progress=False)

    # ---- deadlocks -------------------------------------------------------------------------------
    def _resolve_deadlocks(self, now_s: float, rows: Rows, ranks: Ranks, on_decided: Callable[[str], None]) -> None:
        """Resolve the deadlocks the watch finds (`sim.traffic.deadlock_watch`): first among the
        waits, then in rings of waits and robots standing aside."""
        watch = self._deadlocks
        for d in watch.in_waits(self._waits_and_stuck_yields(), self.waits_for, self._view, now_s):
            if d.kind is DeadlockKind.STEP_APART:
                self._step_apart(d.robots, now_s, rows, ranks, on_decided)
            elif d.kind is DeadlockKind.BACK_OUT:
                self._back_out_for_the_less_urgent(d.robots, now_s, rows, ranks, on_decided)
            else:
                self._least_urgent_backs_out(d.robots, now_s, rows, ranks, on_decided)
        holds = {n: gw.for_robot for n, gw in self.giving.items()
                 if n not in self.waits_for and gw.action is not GiveWayAction.QUEUE
                 and self.robots[n].nav.mode is NavMode.HOLD}
        for d in watch.in_holds(self.waits_for, holds, now_s):
            self._most_urgent_aside_goes_on(d.robots, holds, now_s, rows, on_decided)
        self.queue_waits = self._queue_waits(rows)
        for d in watch.in_queues(self.waits_for, self.queue_waits, now_s):
            self._queue_spot_backs_out(d.robots, now_s, rows, ranks, on_decided)
        watch.end_tick(now_s)

    def _queue_waits(self, rows: Rows) -> dict[str, str]:
        """robot queueing for a station -> the robot ahead of it there now (the wait-for graph's
        station edges)."""
        own = self._own_rank_by_name(rows)
        out = {}
        for name, gw in self.giving.items():
            if gw.action is GiveWayAction.QUEUE and gw.station is not None:
                ahead = self._queues.ahead(name, gw.station, rows, own, self.giving)
                if ahead is not None:
                    out[name] = ahead
        return out

    def _queue_spot_backs_out(self, cycle: Sequence[str], now_s: float, rows: Rows, ranks: Ranks,
                              on_decided: Callable[[str], None]) -> None:
        """A ring through a station queue: a robot queues where the robot ahead of it (or one in
        between) waits for its body. The least urgent such robot leaves its queue spot and yields
        to the one that waits for it, to a refuge off the ring's ways, and queues again once that
        one has gone by (AWS soak 20261226 #67: tiago_1, heading in to office_e, waited 380 s for
        tiago_5 queueing 1.2 m from the station, which waited for tiago_1)."""
        blocking = [(q, p) for p, q in zip((cycle[-1], *cycle[:-1]), cycle, strict=True)
                    if q in self.queue_waits and q not in self.waits_for and self.waits_for.get(p) == q]
        if not blocking:
            return
        own = self._own_rank_by_name(rows)
        loser, waiter = max(blocking, key=lambda qp: own(qp[0]))
        self._stops_giving_way(loser)  # it leaves its queue spot, and yields from there instead
        self._backs_out_of(cycle, loser, waiter, now_s, rows, ranks, on_decided)
        if loser in self.giving:
            self.giving[loser].backs_out = True  # (it does not have the one it backs out for make it room)

    def _view(self, name: str) -> RobotView:
        """The robot as the deadlock watch sees it."""
        r = self.robots[name]
        return RobotView(at_rest=r.nav.velocity.speed_mps <= AT_REST_MPS, giving_way=name in self.giving,
                         yield_blocked=name in self.yield_blocked)

    def _least_urgent_backs_out(self, cycle: Sequence[str], now_s: float, rows: Rows, ranks: Ranks,
                                on_decided: Callable[[str], None]) -> None:
        loser = max(cycle, key=lambda n: ranks[n])
        self._backs_out_of(cycle, loser, self.waits_for[loser], now_s, rows, ranks, on_decided)

    def _backs_out_of(self, cycle: Sequence[str], loser: str, waited: str, now_s: float, rows: Rows, ranks: Ranks,
                      on_decided: Callable[[str], None]) -> bool:
        """`loser` gives way to `waited`, keeping out of every other ring robot's way; the deadlock
        and its resolution are an event. Whether it gives way."""
        keepouts = tuple(self._keepout(n, loser, rows) for n in cycle if n != loser)
        ok = self._give_way(loser, waited, now_s, rows, ranks, keepouts, on_decided)
        self._emit(DeadlockEvent(now_s, tuple(cycle), loser, "backs out" if ok else "no refuge"))
        return ok

    def _gives_way_instead(self, b: str, a: str, now_s: float, rows: Rows, ranks: Ranks,
                           keepouts: tuple[Keepout, ...], on_decided: Callable[[str], None]) -> bool:
        """`b` stops giving way to whom it gives way now, and gives way to `a` instead."""
        self._stops_giving_way(b)
        return self._give_way(b, a, now_s, rows, ranks, keepouts, on_decided)

    def _stops_giving_way(self, b: str) -> None:
        """`b` gives way no longer (leaving YIELD: the caller has it give way anew at once)."""
        del self.giving[b]
        if self.robots[b].machine.state == RobotState.YIELD:
            self.robots[b].machine.clear()

    def _most_urgent_aside_goes_on(self, cycle: Sequence[str], holds: dict[str, str], now_s: float, rows: Rows,
                                   on_decided: Callable[[str], None]) -> None:
        """A robot standing aside for one that waits, through others, for it stands aside for
        nobody who will come by: the most urgent one standing aside in the ring goes on (hospital
        soak 5150 #6: a p8 stood aside for a p6 that stood aside for a p7 that waited for the p8,
        60 s at a time)."""
        name = min((n for n in cycle if n in holds), key=self._own_rank_by_name(rows))
        del self.giving[name]
        self._emit(DeadlockEvent(now_s, tuple(cycle), name, "goes on"))
        if self.robots[name].machine.state == RobotState.YIELD:
            self.robots[name].machine.clear()
            on_decided(name)

    def _waits_and_stuck_yields(self) -> dict[str, str]:
        """The wait-for graph, where a robot that yields and found no way out also waits for the
        robot it yields to, if that one waits for it: the two stand for each other. It does not
        ask to move, so it has no wait of its own, and nothing found the pair (hospital soaks
        60221 #97 and 20261220 #35: a Ridgeback in the cross corridor yielded, found no way out,
        and the robot it yielded to waited for it to the end of the run)."""
        if not self.yield_blocked:  # (nearly every tick: no copy)
            return self.waits_for
        graph = dict(self.waits_for)
        for name in self.yield_blocked:
            gw = self.giving.get(name)
            if gw is not None and name not in graph and self.waits_for.get(gw.for_robot) == name:
                graph[name] = gw.for_robot
        return graph

    def _stepping_from(self, name: str) -> str | None:
        """The robot `name` steps apart from, while it does (None: it does not)."""
        stepping = self._stepping.get(name)
        if stepping is None:
            return None
        partner, step = stepping
        r = self.robots[name]
        # Only along the step itself: the way out it takes after the step (a new route, in the
        # same mode) is claimed against the other's body like any other (hospital soak 77003 #82,
        # on a branch: a Ridgeback's refuge route after its step ran diagonally past the corner
        # of the one it had stepped from, unclaimed, and touched it at 0.83 m/s)
        if name not in self.giving or r.nav.mode is not NavMode.SIDESTEP or r.nav.path is not step or \
                self.robots[partner].nav.velocity.speed_mps > AT_REST_MPS:
            del self._stepping[name]  # stepped, or given up, or the other moves now
            return None
        return partner

    def _step_apart(self, pair: Sequence[str], now_s: float, rows: Rows, ranks: Ranks,
                    on_decided: Callable[[str], None]) -> None:
        """A jammed pair: the less urgent robot takes one straight step away from the other
        (`sim.traffic.step_apart`), giving way to it, and each can then take its way out."""
        own = self._own_rank_by_name(rows)
        winner, loser = sorted(pair, key=own)
        rl, rw = self.robots[loser], self.robots[winner]
        others = [(rows[o.index][0], rows[o.index][1], o.nav.footprint.bounding_radius_m)
                  for o in self._order if o.name not in pair]
        step = step_apart_route(self._grid, rl, rows[rl.index], rw, rows[rw.index], others)
        if step is None:
            self._emit(DeadlockEvent(now_s, tuple(pair), loser, "has no room to step apart"))
            key = tuple(sorted(pair))
            if now_s - self._no_step_room.get(key, -math.inf) <= NO_STEP_ROOM_AGAIN_S:
                # no room the time before either: the more urgent one backs out, as for a pair
                # whose less urgent robot has nowhere to go (AWS operator soak 3 #27: an idle
                # Ridgeback making way for a p0 in a door's lobby, its way out through the door a
                # p1 TIAGo stood in, waiting for it; 470 s, to the end of the run)
                del self._no_step_room[key]
                self._back_out_for_the_less_urgent(pair, now_s, rows, ranks, on_decided)
            else:
                self._no_step_room[key] = now_s
            return
        if loser not in self.giving:
            self._give_way(loser, winner, now_s, rows, ranks, (self._keepout(winner, loser, rows),), on_decided)
        gl = self.giving.get(loser)
        if gl is None:
            return
        gl.stuck_since_s = None
        self.yield_blocked.discard(loser)
        # strafed: the step was checked at the robot's heading (`may_strafe` asks the full wall
        # margin all along, which a robot that starts inside it does not have)
        rl.nav.start_route(step, strafe=True)
        if rl.nav.path is not None:
            self._stepping[loser] = (winner, rl.nav.path)
        self._emit(DeadlockEvent(now_s, tuple(pair), loser, "steps apart"))

    def _back_out_for_the_less_urgent(self, pair: Sequence[str], now_s: float, rows: Rows, ranks: Ranks,
                                      on_decided: Callable[[str], None]) -> None:
        """A head-on pair whose less urgent robot has nowhere to go (a doorway, a corridor's end):
        the more urgent one backs out of the other's way instead, and the other drives on. Priority
        gives way to liveness only here, where waiting would hold both for ever."""
        own = self._own_rank_by_name(rows)  # (the one yielding borrows the other's precedence)
        winner, loser = sorted(pair, key=own)
        if winner in self.giving:
            gw = self.giving[winner]
            if winner in self.yield_blocked and gw.for_robot == loser and loser not in self.giving:
                self._swap_who_backs_out(winner, loser, pair, now_s, rows, ranks, on_decided)
            return
        ok = self._give_way(winner, loser, now_s, rows, ranks, (self._keepout(loser, winner, rows),), on_decided)
        self._emit(DeadlockEvent(now_s, tuple(pair), winner, "backs out" if ok else "no refuge"))
        if winner in self.giving:
            self.giving[winner].backs_out = True
        if ok and loser in self.giving and self.giving[loser].action is not GiveWayAction.MAKE_WAY:
            self._goes_on(loser, on_decided)  # it yielded with no refuge: it goes on now, the other makes it room

    def _swap_who_backs_out(self, winner: str, loser: str, pair: Sequence[str], now_s: float, rows: Rows,
                            ranks: Ranks, on_decided: Callable[[str], None]) -> None:
        """The more urgent robot of a standing pair backs out of the other's way already, and has
        found no way out either: the less urgent one tries again, and if it finds one, the more
        urgent one goes on (a p2 Ridgeback and an idle one at the cross corridor's mouth, each
        with the other's body across its way: the p2 stood in YIELD for 60 s)."""
        ok = self._give_way(loser, winner, now_s, rows, ranks, (self._keepout(winner, loser, rows),), on_decided)
        self._emit(DeadlockEvent(now_s, tuple(pair), loser, "backs out" if ok else "no refuge"))
        if ok:
            self._goes_on(winner, on_decided)

    def _goes_on(self, name: str, on_decided: Callable[[str], None]) -> None:
        """`name` gives way no longer: it leaves YIELD and drives on."""
        del self.giving[name]
        self.yield_blocked.discard(name)
        machine = self.robots[name].machine
        if machine.state == RobotState.YIELD:
            machine.clear()
            on_decided(name)

    # ---- stations ---------------------------------------------------------------------------------
    def _queue_at_stations(self, now_s: float, rows: Rows, ranks: Ranks, on_decided: Callable[[str], None]) -> None:
        for r, holder, station in self._queues.to_queue(rows, self._own_rank_by_name(rows), self.giving,
                                                        self.waits_for.keys()):
            sx, sy = self._stations[station]
            own = self._keepout(r.name, holder.name, rows)  # its own way in: the holder's way out
            at_station = Keepout(np.array([[sx, sy]]), holder.nav.footprint.bounding_radius_m +
                                 r.nav.footprint.bounding_radius_m + 2.0 * CLAIM_MARGIN_M + KEEPOUT_QUANTUM_M)
            self._give_way(r.name, holder.name, now_s, rows, ranks, (own, at_station), on_decided, station)

    def _station_free_for(self, name: str, station: str, rows: Rows) -> bool:
        return self._queues.free_for(name, station, rows, self._own_rank_by_name(rows), self.giving)

    def reason(self, name: str) -> str | None:
        """Why the robot waits, in words (None: it does not)."""
        queues = {n: gw for n, gw in self.giving.items() if gw.station is not None}
        held = {n: _HELD_BY[r.machine.state] for n, r in self.robots.items() if r.machine.state in _HELD_BY}
        return waiting_reason(name, self.giving.get(name), self.waiting_chain(name) if name in self.waits_for else [],
                              {n: r.machine.priority for n, r in self.robots.items()}, queues, self.queue_waits,
                              held)

    # ---- releases --------------------------------------------------------------------------------
    def _release(self, now_s: float, rows: Rows, on_decided: Callable[[str], None]) -> None:
        for name, gw in list(self.giving.items()):
            r = self.robots[name]
            state = r.machine.state
            if gw.action in (GiveWayAction.YIELD, GiveWayAction.QUEUE) and state != RobotState.YIELD:
                if r.machine.resume_state == RobotState.YIELD:
                    # paused or stopped while giving way: its machine returns to YIELD, and the
                    # record goes on with it (dropped, the robot came back to a YIELD nothing
                    # released: operator soak 1 #0, a TIAGo stood in YIELD 470 s, three robots
                    # waiting behind it); its way out is timed afresh then
                    gw.stuck_since_s = None
                    continue
                del self.giving[name]  # left YIELD some other way (task ended, cancelled, ...)
                continue
            if gw.action is GiveWayAction.MAKE_WAY and state != RobotState.WAIT_FOR_GOAL:
                del self.giving[name]
                continue
            v = r.nav.velocity
            standing = v.speed_mps < WAY_OUT_STANDING_MPS and abs(v.wz_radps) < WAY_OUT_TURNING_RADPS
            on_the_way = r.nav.mode is NavMode.SIDESTEP and \
                (not self._gaining(gw, r, now_s) or name in self.waits_for or standing)
            # pulled over, or in its refuge, yet the other still cannot get past (its path has
            # changed since, or it goes round a third robot): that spot does not work either
            useless = (gw.beside or r.nav.sidestep_done) and r.nav.mode is NavMode.HOLD and \
                self.waits_for.get(gw.for_robot) == name
            if on_the_way or useless:
                if gw.stuck_since_s is None:
                    gw.stuck_since_s = now_s
                elif now_s - gw.stuck_since_s >= GIVE_WAY_STUCK_S:
                    # its way out is blocked: stop here; the next tick looks for another way out,
                    # not that one again; after a few, the robot it gives way to goes round it
                    if useless:
                        here = (rows[r.index][0], rows[r.index][1])
                        self._failed_refuges.setdefault(name, []).append(
                            (here, now_s + FAILED_REFUGE_MEMORY_S, gw.beside))
                    elif r.nav.path is not None and len(r.nav.path):
                        end = (float(r.nav.path[-1][0]), float(r.nav.path[-1][1]))
                        self._failed_refuges.setdefault(name, []).append((end, now_s + FAILED_REFUGE_MEMORY_S, False))
                    if len(self._failed_refuges.get(name, [])) >= 2:
                        self._plan_around(gw.for_robot, name, now_s, rows)
                    del self.giving[name]
                    r.nav.hold()
                    if state == RobotState.YIELD:
                        r.machine.clear()
                        on_decided(name)
                    continue
            else:
                gw.stuck_since_s = None
            if not self._may_go_on(name, gw, now_s, rows):
                continue
            del self.giving[name]
            self.yield_blocked.discard(name)
            if state == RobotState.YIELD:
                r.machine.clear()
                on_decided(name)
            elif r.nav.mode is NavMode.SIDESTEP:
                r.nav.hold()
        for r in self._order:
            if r.machine.state == RobotState.YIELD and r.name not in self.giving and r.name not in self.yield_blocked:
                # a YIELD with no record here has nothing to release it: it ends now (the rules
                # give way again next tick where it is still in the way)
                log.warning("%s: in YIELD with no give-way record; cleared", r.name)
                r.machine.clear()
                on_decided(r.name)
                continue
            if r.machine.state != RobotState.PASS:
                continue
            other = r.machine.giving_way_to
            if self.waits_for.get(r.name) != other or other is None:
                r.machine.clear()
                on_decided(r.name)

    @staticmethod
    def _gaining(gw: GivingWay, r: SimRobot, now_s: float) -> bool:
        """Whether the robot, on its way out, has come nearer the end of it within GIVE_WAY_NO_GAIN_S."""
        route, left_m = r.nav.path, r.nav.follower.remaining_along_path_m
        if gw.route is not route or left_m < gw.best_left_m - GIVE_WAY_GAIN_M:
            gw.route, gw.best_left_m, gw.gained_at_s = route, left_m, now_s
        return now_s - gw.gained_at_s < GIVE_WAY_NO_GAIN_S

    def _may_go_on(self, name: str, gw: GivingWay, now_s: float, rows: Rows) -> bool:
        if gw.station is not None:
            return self._station_free_for(name, gw.station, rows)
        if now_s - gw.since_s >= GIVE_WAY_TIMEOUT_S:
            return True
        other = self.robots.get(gw.for_robot)
        if other is None or self._done_with_its_way(gw, other):
            return True
        back = self.giving.get(gw.for_robot)
        if back is not None and back.for_robot == name:  # the other gives way to this one in turn
            if back.action is GiveWayAction.QUEUE:
                # it queues for the station this robot holds: the station's order, not this yield,
                # says who goes first (AWS soak 20261222 #23: two p9s for reception, the one 1.3 m
                # from it yielding to the other, the other queueing for it, for the 60 s a yield lasts)
                return True
            if back.since_s <= gw.since_s and other.nav.mode is not NavMode.SIDESTEP:
                return True  # it made room for the other's way out of its own way, which is over
        r = self.robots[name]
        if r.nav.mode is NavMode.SIDESTEP:
            return False  # still on its way out
        if self.waits_for.get(gw.for_robot) == name:
            # the other waits for this one yet: it has not gone by, whatever the keep-out says (its
            # claims reach farther); the watch for a useless spot sends this one farther off
            # (AWS soak 20261223 #59, braking before turning: a TIAGo released so went on, yielded
            # again to a spot 0.3 m off, and back, every 3.9 s, and the p8 it yielded to stood 550 s)
            return False
        ko = self._keepout(gw.for_robot, name, rows)
        if gw.beside:  # pulled over beside the other's path, which passes it closer than the keep-out
            p = rows[r.index]
            return may_go_on_beside(p[0], p[1], ko)
        # the other has gone by the point where this one left its way (paper Sect. 4.2, rule 1)
        return distance_to_polyline(gw.leave_xy[0], gw.leave_xy[1], ko.path_xy) >= ko.clearance_m

    def _done_with_its_way(self, gw: GivingWay, other: SimRobot) -> bool:
        """Whether the robot given way to stands with nowhere to go: not under way to a station
        (nor paused on the way), not giving way itself (an idle robot making way still moves, and
        so does one going home), holding. An idle one a robot backed out for is not: it stands only
        while it is told where to go next (released then, the robot drove back into the door it had
        backed out of, and the idle Ridgeback could never leave: AWS operator soak 3 #27)."""
        state = other.machine.state
        return (state not in (RobotState.NAVIGATE_TO_GOAL, RobotState.PASS, RobotState.YIELD, RobotState.PAUSED)
                and other.name not in self.giving and other.nav.mode is NavMode.HOLD
                and not (gw.backs_out and state == RobotState.WAIT_FOR_GOAL))

    # ---- questions from the other stages ---------------------------------------------------------
    def forget(self, name: str) -> None:
        """The robot's task ended: it gives way to nobody any more."""
        gw = self.giving.get(name)
        if gw is not None and gw.action is not GiveWayAction.MAKE_WAY:
            del self.giving[name]

    def waits_on(self, name: str) -> str | None:
        """The robot `name` waits for now, the first link of its `reason` (None: it does not wait):
        the one it gives way to, the one ahead of it at its station, or its wait-for edge."""
        gw = self.giving.get(name)
        if gw is not None:
            return self.queue_waits.get(name, gw.for_robot) if gw.station is not None else gw.for_robot
        return self.waits_for.get(name)

    def making_way_for(self, name: str) -> str | None:
        gw = self.giving.get(name)
        return gw.for_robot if gw is not None and gw.action is GiveWayAction.MAKE_WAY else None

    def gives_way_to(self, robot: str, other: str) -> bool:
        """Whether `robot` stands aside (YIELD with room, PASS, or making way) for `other`."""
        machine = self.robots[robot].machine
        if machine.state.gives_way and machine.giving_way_to == other and robot not in self.yield_blocked:
            return True
        return self.making_way_for(robot) == other

    def standing_aside(self) -> dict[str, list[str]]:
        """robot -> the robots standing aside for it (PASS, or a finished move out of its way)."""
        out: dict[str, list[str]] = {}
        for r in self._order:
            aside = r.nav.sidestep_done and r.nav.mode is NavMode.HOLD
            gw = self.giving.get(r.name)
            target = gw.for_robot if gw is not None else r.machine.giving_way_to
            if target is None:
                continue
            if r.machine.state == RobotState.PASS or (aside and self.gives_way_to(r.name, target)):
                out.setdefault(target, []).append(r.name)
        return out

    def is_waiting(self, name: str) -> bool:
        """Whether the robot waits for another robot, or gives way to one (a named reason)."""
        return self.enabled and (name in self.waits_for or name in self.giving
                                 or self.robots[name].machine.state.gives_way)

    def waiting_chain(self, name: str) -> list[str]:
        """`name`, whom it waits for, whom that one waits for, ..."""
        return chain(self.waits_for, name)

    def robots_in_the_way(self, name: str, pose: tuple[float, ...], path: np.ndarray,
                          reach_m: float) -> list[tuple[float, float, float]]:
        """(x, y, radius) of the robots near `name` whose discs touch its remaining `path` within
        `reach_m`, leaving out those giving way to it, unless one found no room."""
        poses = self._poses()
        out = []
        for o in self._order:
            if o.name == name:
                continue
            ox, oy = float(poses[o.index][0]), float(poses[o.index][1])
            if math.hypot(ox - pose[0], oy - pose[1]) > BLOCKING_SEARCH_RADIUS_M:
                continue
            radius = o.nav.footprint.bounding_radius_m + BLOCKED_ROBOT_MARGIN_M
            gw = self.giving.get(o.name)
            if gw is not None and gw.beside and gw.for_robot == name:
                if o.nav.mode is NavMode.HOLD:  # pulled over beside its path: go round it
                    me = self.robots[name]
                    circles = pass_by_circles(me, o, ox, oy, float(poses[o.index][2]))
                    out.extend(for_planner(circles, (pose[0], pose[1]), me.nav.planner.robot_radius_m) or [])
                continue
            if self.gives_way_to(o.name, name):
                continue
            if distance_to_polyline(ox, oy, path) < radius + reach_m:
                out.append((ox, oy, radius))
        return out
