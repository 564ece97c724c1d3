"""The wait-for graph: which robot waits for which, its chains and its cycles (deadlocks).

A robot waits for another when the other's claim (body, or path) stopped its own. A cycle of such
waits is a deadlock: nobody in it can move until one of them backs out.
"""

from __future__ import annotations

from collections.abc import Mapping


def chain(waits_for: Mapping[str, str], robot: str) -> list[str]:
    """`robot`, whom it waits for, whom that one waits for, ... (stops before repeating a robot)."""
    out = [robot]
    seen = {robot}
    while out[-1] in waits_for:
        nxt = waits_for[out[-1]]
        if nxt in seen:
            break
        out.append(nxt)
        seen.add(nxt)
    return out


def cycles(waits_for: Mapping[str, str]) -> list[list[str]]:
    """Every cycle of the graph (each robot waits for at most one other), in a stable order."""
    found: list[list[str]] = []
    done: set[str] = set()
    for start in sorted(waits_for):
        path: list[str] = []
        index: dict[str, int] = {}
        node: str | None = start
        while node is not None and node not in done and node not in index:
            index[node] = len(path)
            path.append(node)
            node = waits_for.get(node)
        if node is not None and node in index:
            cycle = path[index[node]:]
            k = cycle.index(min(cycle))  # rotate to a canonical start
            found.append(cycle[k:] + cycle[:k])
        done.update(path)
    return found
