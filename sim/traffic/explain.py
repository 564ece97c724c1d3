"""Why a robot waits, in the words the console shows."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

from sim.traffic.giving_way import GiveWayAction, GivingWay


def who(name: str, priority: int | None) -> str:
    """"tiago_2 (p8)", or the bare name for an idle robot."""
    return name if priority is None else f"{name} (p{priority})"


def waiting_reason(name: str, giving: GivingWay | None, chain: Sequence[str],
                   priorities: Mapping[str, int | None], queues: Mapping[str, GivingWay],
                   ahead: Mapping[str, str], held: Mapping[str, str] | None = None) -> str | None:
    """The reason for `name` (None: it does not wait): the station it queues for, the robot it gives
    way to, or its wait-for `chain` ("waiting for tiago_2 (p8), which waits for station lab ...").
    `queues`: the robots queueing for a station (their give-ways); `ahead`: the robot each of them
    waits for there now; `held`: robots the operator holds, and how ("paused", "stopped by the
    emergency stop"): a chain that ends at one, or a give-way for one, says so, for only the operator
    can end that wait."""
    if giving is not None and giving.station is not None:
        return _station_wait(name, giving.station, giving.for_robot, queues, ahead)
    if giving is not None:
        verb = {GiveWayAction.YIELD: "yielding to", GiveWayAction.MAKE_WAY: "making way for"}.get(giving.action,
                                                                                                  "giving way to")
        text = f"{verb} {who(giving.for_robot, priorities.get(giving.for_robot))}"
        return text + (f", which is {held[giving.for_robot]}" if held and giving.for_robot in held else "")
    if len(chain) < 2:
        return None
    text = "waiting for " + ", which waits for ".join(who(n, priorities.get(n)) for n in chain[1:])
    last = queues.get(chain[-1])
    if last is not None and last.station is not None:
        text += f", which waits for station {last.station}"
    elif held and chain[-1] in held:
        text += f", which is {held[chain[-1]]}"
    return text


def _station_wait(name: str, station: str, holder: str, queues: Mapping[str, GivingWay],
                  ahead: Mapping[str, str]) -> str:
    """"waiting for station lab (occupied by tiago_2)", or "(after tiago_3)" where the robot ahead
    queues for it too."""
    first = ahead.get(name, holder)
    if first in queues:
        return f"waiting for station {station} (after {first})"
    return f"waiting for station {station} (occupied by {first})"
