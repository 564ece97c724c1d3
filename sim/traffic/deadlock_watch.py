"""When a cycle of waiting robots is a deadlock, and of which kind (ours; the issue's wait-for graph).

The traffic stage says what each robot is doing (`RobotView`); the watch finds the cycles, times
how long each has stood, and says which are deadlocks now and of which kind (`Deadlock`). It
decides nothing about the floor: the stage resolves each deadlock (`sim.traffic.traffic_stage`).

- **A pair on its ways out** (`STEP_APART`): two robots waiting for each other, both standing,
  at least one on its way out of the other's way: neither way out is free (two Ridgebacks abreast,
  each inside the other's turning circle). After PAIR_DEADLOCK_S, whatever their give-ways do
  meanwhile (they come and go).
- **A pair that stands** (`BACK_OUT`): two robots waiting for each other, both standing, neither on
  its way out (one found no refuge). After PAIR_DEADLOCK_S when both wait, STUCK_YIELD_DEADLOCK_S
  when one yields with no way out (it retries meanwhile), at most every PAIR_DEADLOCK_RETRY_S.
- **A cycle of three or more waits** (`CYCLE`), none of them giving way: at once.
- **A ring of waits and holds** (`HOLDS`): robots standing aside for robots that wait, through
  the ring, for them. After PAIR_DEADLOCK_S.
- **A ring through a station queue** (`QUEUE`): a robot queueing for a station waits for the robot
  ahead of it there, which waits, through the ring, for the queueing one's body (its queue spot is
  in the way in). After PAIR_DEADLOCK_S.
"""

from __future__ import annotations

import enum
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass

from sim.traffic.wait_for import cycles

# Two robots waiting for each other this long, the less urgent one not on its way out, are a deadlock [s]
PAIR_DEADLOCK_S = 3.0
PAIR_DEADLOCK_RETRY_S = 10.0  # ... resolved by the more urgent one backing out, at most this often
# ... and this long where the less urgent one yields to the other and found no way out (it retries
# every YIELD_RETRY_S, and the robots round it make it room first) [s]
STUCK_YIELD_DEADLOCK_S = 10.0
# A cycle not seen this long is gone. It may break for a tick and form again: a robot that yields
# with no way out gives up its useless spot every GIVE_WAY_STUCK_S and is told to yield again at
# once, and so its pair was timed afresh every 2 s and never resolved (hospital soak 5150 #50) [s]
CYCLE_GONE_S = 0.5


class DeadlockKind(enum.Enum):
    STEP_APART = "step apart"
    BACK_OUT = "back out"
    CYCLE = "cycle"
    HOLDS = "holds"
    QUEUE = "queue"


@dataclass(frozen=True)
class RobotView:
    """What the watch needs to know of one robot this tick."""

    at_rest: bool
    giving_way: bool  # on its way out of another's way, or standing aside for it
    yield_blocked: bool  # it yields and found no way out


@dataclass(frozen=True)
class Deadlock:
    kind: DeadlockKind
    robots: tuple[str, ...]  # the cycle, each waiting for the next


class DeadlockWatch:
    """The cycles seen standing, since when, and when each was last resolved."""

    def __init__(self) -> None:
        self._since: dict[tuple[str, ...], float] = {}
        self._resolved: dict[tuple[str, ...], float] = {}
        self._seen_s: dict[tuple[str, ...], float] = {}

    def end_tick(self, now_s: float) -> None:
        """Forget the cycles not seen for CYCLE_GONE_S: one that forms again is timed afresh."""
        for key in [k for k, t in self._seen_s.items() if now_s - t > CYCLE_GONE_S]:
            del self._seen_s[key]
            self._since.pop(key, None)

    def _lasted(self, key: tuple[str, ...], now_s: float) -> float:
        self._seen_s[key] = now_s
        return now_s - self._since.setdefault(key, now_s)

    def _may_resolve(self, key: tuple[str, ...], now_s: float) -> bool:
        if now_s - self._resolved.get(key, -math.inf) < PAIR_DEADLOCK_RETRY_S:
            return False
        self._resolved[key] = now_s
        return True

    def in_waits(self, graph: Mapping[str, str], waits_for: Mapping[str, str], view: Callable[[str], RobotView],
                 now_s: float) -> list[Deadlock]:
        """The deadlocks among the waits (`graph`: the wait-for graph with the stuck yields'
        edges; `waits_for`: the waits alone)."""
        found: list[Deadlock] = []
        for cycle in cycles(graph):
            if len(cycle) < 2:
                continue
            key = tuple(cycle)
            robots = [view(n) for n in cycle]
            if len(cycle) > 2:
                if not any(v.giving_way for v in robots):
                    found.append(Deadlock(DeadlockKind.CYCLE, key))
                continue
            if not all(v.at_rest for v in robots):
                continue
            jam = ("jam", *cycle)
            lasted = self._lasted(jam, now_s)  # (timed while both stand: their give-ways come and go)
            if any(v.giving_way and not v.yield_blocked for v in robots):
                if lasted >= PAIR_DEADLOCK_S and self._may_resolve(jam, now_s):
                    found.append(Deadlock(DeadlockKind.STEP_APART, key))
                continue
            patience = PAIR_DEADLOCK_S if all(n in waits_for for n in cycle) else STUCK_YIELD_DEADLOCK_S
            if self._lasted(key, now_s) >= patience and self._may_resolve(key, now_s):
                found.append(Deadlock(DeadlockKind.BACK_OUT, key))
        return found

    def in_holds(self, waits_for: Mapping[str, str], holds: Mapping[str, str], now_s: float) -> list[Deadlock]:
        """The rings of three or more robots through waits and holds (`holds`: robot -> the robot it
        stands aside for) that have stood PAIR_DEADLOCK_S."""
        found: list[Deadlock] = []
        if not holds:
            return found
        for cycle in cycles({**waits_for, **holds}):
            if len(cycle) < 3 or not any(n in holds for n in cycle):
                continue
            key = ("holds", *cycle)
            if self._lasted(key, now_s) >= PAIR_DEADLOCK_S:
                self._since.pop(key)
                self._seen_s.pop(key)
                found.append(Deadlock(DeadlockKind.HOLDS, tuple(cycle)))
        return found

    def in_queues(self, waits_for: Mapping[str, str], queues: Mapping[str, str], now_s: float) -> list[Deadlock]:
        """The rings through station queues (`queues`: queueing robot -> the robot ahead of it
        there) that have stood PAIR_DEADLOCK_S; a robot that waits for another's body as well
        counts by that wait."""
        found: list[Deadlock] = []
        if not queues:
            return found
        for cycle in cycles({**queues, **waits_for}):
            if len(cycle) < 2 or not any(n in queues and n not in waits_for for n in cycle):
                continue
            key = ("queue", *cycle)
            if self._lasted(key, now_s) >= PAIR_DEADLOCK_S and self._may_resolve(key, now_s):
                found.append(Deadlock(DeadlockKind.QUEUE, tuple(cycle)))
        return found
