"""A one-off goal's cost-to-go search bounded to the start's neighbourhood, used only where it
provably gives the very path the complete field gives.

`GridPlanner` builds a complete cost-to-go field for every goal without one (stations: many
robots, from everywhere). A one-off goal (a refuge spot the traffic layer tries) costs a complete
field too, ~22 ms on the bundled hospital, for one request. Dijkstra's search bounded by a cost
`limit` (as a blocked request's first search is) covers only the nodes within it.

Why the bounded search's path is the complete one's, when `path_is_forced` says so: Dijkstra
scans nodes in order of their distance, and a node's distance is the smallest of d(u) + w(u, v)
over the nodes u scanned before it (the weights are positive: those nearer than it). So every
node within the limit gets the same floating-point distance in both searches, whatever order
ties are scanned in (induction on the distance). A node's predecessor is the u whose d(u) + w(u, v)
gave that distance; when exactly one in-neighbour gives it, no search order and no tie rule can
choose another. If that holds for every node of the path from the start, both searches walk the
same nodes. In-neighbours beyond the limit cannot give it: d(u) + w > d(u) > limit >= d(v).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.sparse import csc_matrix, csr_matrix
from scipy.sparse.csgraph import dijkstra


def bounded_field(edges: csr_matrix, in_edges: csc_matrix, goal: int, start: int, limit: float
                  ) -> tuple[np.ndarray, np.ndarray] | None:
    """(dist, predecessors) of a search from `goal` bounded by `limit`, if it reaches `start` and
    the path from `start` is forced (`path_is_forced`); else None. `in_edges`: `edges` as CSC."""
    dist, pred = dijkstra(edges, directed=True, indices=goal, return_predecessors=True, limit=limit)
    if not math.isfinite(dist[start]) or not path_is_forced(in_edges, dist, pred, start, goal):
        return None
    return dist, pred


def path_is_forced(in_edges: csc_matrix, dist: np.ndarray, pred: np.ndarray, start: int, goal: int) -> bool:
    """Whether every node of the predecessor chain from `start` to `goal` has exactly one
    in-neighbour u with dist[u] + w(u, v) == dist[v] (the one any Dijkstra search picks)."""
    chain = []
    node = start
    for _ in range(len(dist)):
        if node == goal:
            break
        chain.append(node)
        node = int(pred[node])
        if node < 0:
            return False
    else:
        return False
    nodes = np.asarray(chain, dtype=np.int64)
    lo, hi = in_edges.indptr[nodes], in_edges.indptr[nodes + 1]
    lengths = hi - lo  # >= 1: each node has its predecessor
    offsets = np.cumsum(lengths) - lengths
    entries = np.repeat(lo - offsets, lengths) + np.arange(int(lengths.sum()))
    # the same double addition as the search's relaxation
    gives = (dist[in_edges.indices[entries]] + in_edges.data[entries]) == np.repeat(dist[nodes], lengths)
    return bool((np.add.reduceat(gives.astype(np.int64), offsets) == 1).all())
