"""The deadlock watch: which cycles of waiting robots are deadlocks, of which kind, and when."""

from __future__ import annotations

from sim.traffic.deadlock_watch import (
    CYCLE_GONE_S,
    PAIR_DEADLOCK_RETRY_S,
    PAIR_DEADLOCK_S,
    STUCK_YIELD_DEADLOCK_S,
    Deadlock,
    DeadlockKind,
    DeadlockWatch,
    RobotView,
)

STANDS = RobotView(at_rest=True, giving_way=False, yield_blocked=False)
MOVES = RobotView(at_rest=False, giving_way=False, yield_blocked=False)
ON_ITS_WAY_OUT = RobotView(at_rest=True, giving_way=True, yield_blocked=False)
NO_WAY_OUT = RobotView(at_rest=True, giving_way=True, yield_blocked=True)


def tick(watch: DeadlockWatch, graph: dict[str, str], views: dict[str, RobotView], now_s: float,
         waits: dict[str, str] | None = None) -> list[Deadlock]:
    found = watch.in_waits(graph, graph if waits is None else waits, views.__getitem__, now_s)
    watch.end_tick(now_s)
    return found


def run(watch: DeadlockWatch, graph: dict[str, str], views: dict[str, RobotView], t0: float, t1: float,
        waits: dict[str, str] | None = None) -> list[tuple[float, Deadlock]]:
    out = []
    for k in range(round((t1 - t0) / 0.1) + 1):  # rules ticks 0.1 s apart
        t = round(t0 + 0.1 * k, 2)
        out += [(t, d) for d in tick(watch, graph, views, t, waits)]
    return out


PAIR = {"a": "b", "b": "a"}


def test_a_pair_standing_waiting_for_each_other_backs_out_after_a_while_and_not_too_often():
    found = run(DeadlockWatch(), PAIR, {"a": STANDS, "b": STANDS}, 0.0, 2 * PAIR_DEADLOCK_RETRY_S)
    times = [t for t, _ in found]
    assert all(d == Deadlock(DeadlockKind.BACK_OUT, ("a", "b")) for _, d in found)
    assert times[0] == PAIR_DEADLOCK_S
    assert times[1] - times[0] >= PAIR_DEADLOCK_RETRY_S and len(times) == 2


def test_a_pair_where_one_yields_with_no_way_out_gets_longer():
    waits = {"a": "b"}  # b yields with no way out: its edge is the stuck yield's, not a wait
    found = run(DeadlockWatch(), PAIR, {"a": STANDS, "b": NO_WAY_OUT}, 0.0, STUCK_YIELD_DEADLOCK_S + 0.5, waits)
    assert [t for t, _ in found] == [STUCK_YIELD_DEADLOCK_S]


def test_a_moving_pair_is_no_deadlock():
    assert run(DeadlockWatch(), PAIR, {"a": MOVES, "b": STANDS}, 0.0, 20.0) == []


def test_a_pair_on_its_ways_out_is_jammed_even_if_its_give_ways_come_and_go():
    """The give-way of one of them lapses every 2 s for a tick (it gives up a useless spot and is
    told to yield again): the pair is still one jam, and steps apart after PAIR_DEADLOCK_S."""
    watch = DeadlockWatch()
    found = []
    for k in range(round((PAIR_DEADLOCK_S + 1.0) / 0.1)):
        t = round(0.1 * k, 2)
        graph = {"a": "b"} if t in (1.0, 2.0) else PAIR  # for that tick the cycle is gone
        found += [(t, d) for d in tick(watch, graph, {"a": STANDS, "b": ON_ITS_WAY_OUT}, t)]
    assert found == [(PAIR_DEADLOCK_S, Deadlock(DeadlockKind.STEP_APART, ("a", "b")))]


def test_a_cycle_gone_for_longer_is_timed_afresh():
    watch = DeadlockWatch()
    views = {"a": STANDS, "b": STANDS}
    assert run(watch, PAIR, views, 0.0, PAIR_DEADLOCK_S - 0.5) == []
    run(watch, {}, views, PAIR_DEADLOCK_S - 0.4, PAIR_DEADLOCK_S - 0.4 + CYCLE_GONE_S + 0.2)
    later = PAIR_DEADLOCK_S + CYCLE_GONE_S
    assert run(watch, PAIR, views, later, later + PAIR_DEADLOCK_S - 0.5) == []


def test_a_longer_cycle_of_waits_is_a_deadlock_at_once_unless_one_of_it_gives_way():
    ring = {"a": "b", "b": "c", "c": "a"}
    assert tick(DeadlockWatch(), ring, dict.fromkeys("abc", MOVES), 0.0) == [
        Deadlock(DeadlockKind.CYCLE, ("a", "b", "c"))]
    views = {"a": MOVES, "b": ON_ITS_WAY_OUT, "c": MOVES}
    assert tick(DeadlockWatch(), ring, views, 0.0) == []


def test_a_ring_of_waits_and_robots_standing_aside_is_a_deadlock_after_a_while():
    watch = DeadlockWatch()
    waits, holds = {"c": "a"}, {"a": "b", "b": "c"}
    assert watch.in_holds(waits, holds, 0.0) == []
    assert watch.in_holds(waits, holds, PAIR_DEADLOCK_S) == [Deadlock(DeadlockKind.HOLDS, ("a", "b", "c"))]
    assert watch.in_holds({"b": "a"}, {"a": "b"}, 10.0) == []  # a pair is the releases' business


def test_a_ring_through_a_station_queue_is_a_deadlock_after_a_while_and_not_too_often():
    """AWS soak 20261226 #67: tiago_1 waits for tiago_5's body, tiago_5 queues with tiago_1 ahead
    of it at the station; tiago_8 queues behind tiago_1 as well, outside the ring."""
    watch = DeadlockWatch()
    waits, queues = {"tiago_1": "tiago_5"}, {"tiago_5": "tiago_1", "tiago_8": "tiago_1"}
    ring = Deadlock(DeadlockKind.QUEUE, ("tiago_1", "tiago_5"))
    found = []
    for k in range(round(2.5 * PAIR_DEADLOCK_RETRY_S / 0.1) + 1):
        t = round(0.1 * k, 2)
        found += [(t, d) for d in watch.in_queues(waits, queues, t)]
        watch.end_tick(t)
    assert found == [(PAIR_DEADLOCK_S, ring), (PAIR_DEADLOCK_S + PAIR_DEADLOCK_RETRY_S, ring),
                     (PAIR_DEADLOCK_S + 2 * PAIR_DEADLOCK_RETRY_S, ring)]
    # a robot that waits for another's body counts by that wait, not by its queue: no ring here
    assert DeadlockWatch().in_queues({"a": "b", "b": "c"}, {"b": "a"}, 10.0) == []
    # queueing robots without a wait for a body among them: an order, no ring
    assert DeadlockWatch().in_queues({}, {"a": "b", "c": "b"}, 10.0) == []
