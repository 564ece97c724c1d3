"""A robot on its way out of another's way is stuck when it comes no nearer the end of its way out,
whatever it does meanwhile. (That one turning on the spot is not standing: the head-on tests of
tests/sim/test_traffic_in_motion.py, where a TIAGo that brakes before it turns round used to give
up its refuge after GIVE_WAY_STUCK_S and yield twice.)"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from sim.traffic.giving_way import GiveWayAction, GivingWay
from sim.traffic.traffic_stage import GIVE_WAY_NO_GAIN_S, TrafficStage


def robot_on(route: np.ndarray, left_m: float) -> SimpleNamespace:
    return SimpleNamespace(nav=SimpleNamespace(path=route, follower=SimpleNamespace(remaining_along_path_m=left_m)))


def giving() -> GivingWay:
    return GivingWay("urgent", GiveWayAction.MAKE_WAY, 0.0, (), (0.0,), (0.0, 0.0))


def test_a_robot_that_shuttles_to_and_fro_is_stuck_after_the_no_gain_time():
    """The way it has left goes 2.0, 1.7, 2.0, 1.7 ... m (AWS soak 20261223 #46, on a branch: an
    idle Ridgeback shuttled 0.3 m in its sidestep for ever, never standing)."""
    gw, route = giving(), np.zeros((2, 2))
    seen = []
    for k in range(int(2 * GIVE_WAY_NO_GAIN_S / 0.1)):
        left = 2.0 if (k // 12) % 2 == 0 else 1.7
        seen.append(TrafficStage._gaining(gw, robot_on(route, left), 0.1 * k))
    first_false = seen.index(False)
    # it gained once (2.0 -> 1.7, at 1.2 s), then never again
    assert abs(0.1 * first_false - (1.2 + GIVE_WAY_NO_GAIN_S)) < 0.15
    assert not any(seen[first_false:])


def test_a_robot_that_draws_nearer_is_not_stuck():
    gw, route = giving(), np.zeros((2, 2))
    assert all(TrafficStage._gaining(gw, robot_on(route, 3.0 - 0.02 * k), 0.1 * k) for k in range(150))


def test_a_new_way_out_is_timed_afresh():
    gw = giving()
    first, second = np.zeros((2, 2)), np.ones((2, 2))
    for k in range(int(GIVE_WAY_NO_GAIN_S / 0.1) + 5):
        TrafficStage._gaining(gw, robot_on(first, 2.0), 0.1 * k)
    now = 0.1 * (int(GIVE_WAY_NO_GAIN_S / 0.1) + 5)
    assert not TrafficStage._gaining(gw, robot_on(first, 2.0), now)
    assert TrafficStage._gaining(gw, robot_on(second, 2.0), now)
