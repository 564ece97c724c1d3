"""Why a robot waits, in the words the console shows."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

from sim.traffic.giving_way import GiveWayAction, GivingWay


def who(name: str, priority: int | None) -> str:
    """"tiago_2 (p8)", or the bare name for an idle robot."""
    return name if priority is None else f"{name} (p{priority})"


def waiting_reason(name: str, giving: GivingWay | None, chain: Sequence[str],
                   priorities: Mapping[str, int | None]) -> str | None:
    """The reason for `name` (None: it does not wait): the station it queues for, the robot it gives
    way to, or its wait-for `chain` ("waiting for tiago_2 (p8), which waits for station lab ...")."""
    if giving is not None and giving.station is not None:
        return f"waiting for station {giving.station} (occupied by {giving.for_robot})"
    if giving is not None:
        verb = {GiveWayAction.YIELD: "yielding to", GiveWayAction.MAKE_WAY: "making way for"}.get(giving.action,
                                                                                                  "giving way to")
        return f"{verb} {who(giving.for_robot, priorities.get(giving.for_robot))}"
    if len(chain) < 2:
        return None
    return "waiting for " + ", which waits for ".join(who(n, priorities.get(n)) for n in chain[1:])
