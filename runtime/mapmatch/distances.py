"""Shortest distances along the tape between two tape positions, node distances found lazily.

A walker may walk a one-way tape backwards, so map matching uses the undirected graph (weight =
edge length, the shortest of parallel tapes); one-way edges constrain routing only.

For positions a on edge (u_a, v_a) at offset o_a and b on edge (u_b, v_b) at offset o_b::

    d(a, b) = min( |o_a - o_b|                       if a and b are on the same edge,
                   min over n in {u_a, v_a}, m in {u_b, v_b} of  d(a, n) + D[n][m] + d(m, b) )

with d(a, u_a) = o_a, d(a, v_a) = L_a - o_a and D the node distances.

Node distances ``D[n][...]`` come from a Dijkstra from ``n`` stopped at ``reach_m``, kept in a bounded least-recently-used cache of rows (at most ``max_entries``
distances in all). A node farther than the reach is found by searching again from ``n`` with a
reach four times larger, until it is found or the search covered every node it can reach; nodes
of different connected parts are apart without any search. The reach a step needs: two
candidates within ``radius_m`` of poses a step apart are at most ``2 radius_m + step`` apart, and
the node distances between their edges' ends add at most both edges' lengths; so by default
``reach_m = 2 L90 + 2 radius_m + STEP_ROOM_M`` with L90 the 90th percentile of the venue's edge
lengths (at least ``MIN_REACH_M``): 54 m in the demo museum (edges of 14-28 m), 23 m on an 8 m
campus grid, where a 50 m reach cost each first search of a node about four times the nodes (the
p99 of an update at 50 000 tapes 0.9 -> 0.5 ms). A longer edge costs a second, wider search. A Dijkstra's distance to a node does
not depend on where it stops (a node's distance is the minimum over its neighbours nearer than
it), so every D is the float the all-pairs table of old gave; nothing is O(n^2): a venue of 50 000
tapes costs the nodes near the walk.

The four node distances a pair of edges needs are looked up once per pair and kept (bounded too:
:meth:`GraphDistances.between` runs for every pair of candidates at every HMM step, 3-4 times a
second, and an edge pair recurs for metres of walk): the sums and the order of the minimum stay as
written above, so the distance is the same float. The map matcher asks for every pair of two
candidate lists at once (:meth:`GraphDistances.between_many`): the same sums in one loop, without
a call and a position object per pair (numpy on these few pairs, 4 x m x n arrays, was slower:
its per-call cost is several pairs' worth of plain floats).

Example::

    >>> d = GraphDistances(graph)                    # doctest: +SKIP
    >>> d.between(graph.position("e1", 2.0), graph.position("e2", 1.0))   # doctest: +SKIP
"""

from __future__ import annotations

import heapq
import math
from collections import OrderedDict

import networkx as nx

from runtime.venue.graph import TapePosition, VenueGraph

__all__ = ["GraphDistances", "default_reach_m", "project_on_edge"]


STEP_ROOM_M = 1.0  # [m] walk between two HMM steps allowed for in the reach (steps are 0.2 m)
MIN_REACH_M = 10.0  # [m]
MAX_ENTRIES = 500_000  # node distances kept in all (~50 MB at most)
MAX_PAIRS = 200_000  # edge pairs kept


class GraphDistances:
    """Distances along the tape graph; node-to-node distances searched lazily and cached (bounded)."""

    def __init__(self, graph: VenueGraph, reach_m: float | None = None, max_entries: int = MAX_ENTRIES,
                 radius_m: float = 3.0) -> None:
        self.graph = graph
        self.reach_m = float(reach_m) if reach_m is not None else default_reach_m(graph, radius_m)
        self.max_entries = int(max_entries)
        self._ends = {e.id: (e.from_node, e.to_node) for e in graph.venue.edges}
        self._length_m = {e.id: graph.length(e.id) for e in graph.venue.edges}
        self._adj = _adjacency(graph.graph)
        self._part = _parts(graph.graph)
        # node -> (reach searched [m] (inf: complete), distances); least recently used first
        self._rows: OrderedDict[str, tuple[float, dict[str, float]]] = OrderedDict()
        self._entries = 0
        self._pairs: dict[tuple[str, str], tuple[float, float, float, float]] = {}  # see _pair

    def nodes(self, a: str, b: str) -> float:
        """Shortest distance between two nodes [m]; inf when not connected (or not nodes)."""
        part_a = self._part.get(a)
        if part_a is None or part_a != self._part.get(b):
            return math.inf
        reach, row = self._row(a)
        while b not in row and reach < math.inf:
            reach, row = self._search(a, reach * 4.0)
        return row.get(b, math.inf)

    def _row(self, a: str) -> tuple[float, dict[str, float]]:
        got = self._rows.get(a)
        if got is None:
            return self._search(a, self.reach_m)
        self._rows.move_to_end(a)
        return got

    def _search(self, a: str, reach_m: float) -> tuple[float, dict[str, float]]:
        """Dijkstra from ``a`` up to ``reach_m`` (inf when nothing was left beyond it), cached."""
        row, complete = _dijkstra(self._adj, a, reach_m)
        old = self._rows.pop(a, None)
        if old is not None:
            self._entries -= len(old[1])
        got = self._rows[a] = (math.inf if complete else reach_m, row)
        self._entries += len(row)
        while self._entries > self.max_entries and len(self._rows) > 1:
            _, (_, dropped) = self._rows.popitem(last=False)
            self._entries -= len(dropped)
        return got

    def _pair(self, edge_a: str, edge_b: str) -> tuple[float, float, float, float]:
        """``(D[u_a][u_b], D[u_a][v_b], D[v_a][u_b], D[v_a][v_b])`` (inf when not connected), cached."""
        key = (edge_a, edge_b)
        pair = self._pairs.get(key)
        if pair is None:
            (ua, va), (ub, vb) = self._ends[edge_a], self._ends[edge_b]
            if len(self._pairs) >= MAX_PAIRS:
                self._pairs.clear()
            pair = self._pairs[key] = (*self._from(ua, ub, vb), *self._from(va, ub, vb))
        return pair

    def _from(self, a: str, b: str, c: str) -> tuple[float, float]:
        """``(nodes(a, b), nodes(a, c))`` with one look-up of ``a``'s row (the same distances)."""
        part_a, part = self._part.get(a), self._part
        if part_a is None:
            return math.inf, math.inf
        reach, row = math.nan, None
        out = []
        for t in (b, c):
            if part.get(t) != part_a:
                out.append(math.inf)
                continue
            if row is None:
                reach, row = self._row(a)
            while t not in row and reach < math.inf:
                reach, row = self._search(a, reach * 4.0)
            out.append(row.get(t, math.inf))
        return out[0], out[1]

    def between_many(self, a: list[tuple[str, float]], b: list[tuple[str, float]]) -> list[list[float]]:
        """``[[between(p, q) for q in b] for p in a]`` for positions given as (edge id, offset)."""
        pairs, pair, length = self._pairs, self._pair, self._length_m
        inf = math.inf
        ends_b = [(eb, ob, length[eb] - ob) for eb, ob in b]
        rows = []
        for ea, oa in a:
            to_va = length[ea] - oa
            row = []
            for eb, ob, to_vb in ends_b:
                d_uu, d_uv, d_vu, d_vv = pairs.get((ea, eb)) or pair(ea, eb)
                best = abs(oa - ob) if ea == eb else inf
                # via (u_a, u_b), (u_a, v_b), (v_a, u_b), (v_a, v_b), in this order, as between()
                d = oa + d_uu + ob
                if d < best:
                    best = d
                d = oa + d_uv + to_vb
                if d < best:
                    best = d
                d = to_va + d_vu + ob
                if d < best:
                    best = d
                d = to_va + d_vv + to_vb
                if d < best:
                    best = d
                row.append(best)
            rows.append(row)
        return rows

    def between(self, a: TapePosition, b: TapePosition) -> float:
        """Shortest distance along the tape from ``a`` to ``b`` [m] (inf when not connected)."""
        ea, eb, oa, ob = a.edge_id, b.edge_id, a.offset_m, b.offset_m
        best = abs(oa - ob) if ea == eb else math.inf
        d_uu, d_uv, d_vu, d_vv = self._pair(ea, eb)
        to_va, to_vb = self._length_m[ea] - oa, self._length_m[eb] - ob
        # via (u_a, u_b), (u_a, v_b), (v_a, u_b), (v_a, v_b), in this order (as min(best, d) would)
        for d in (oa + d_uu + ob, oa + d_uv + to_vb, to_va + d_vu + ob, to_va + d_vv + to_vb):
            if d < best:
                best = d
        return best


def default_reach_m(graph: VenueGraph, radius_m: float = 3.0) -> float:
    """The first search radius of a node's distances for candidates within ``radius_m`` (module doc)."""
    lengths = sorted(graph.length(e.id) for e in graph.venue.edges)
    if not lengths:
        return MIN_REACH_M
    l90 = lengths[min(len(lengths) - 1, int(0.9 * len(lengths)))]
    return max(MIN_REACH_M, 2.0 * l90 + 2.0 * radius_m + STEP_ROOM_M)


def _adjacency(g: nx.MultiGraph) -> dict[str, list[tuple[str, float]]]:
    """node -> [(neighbour, length of the shortest tape between them)] in the graph's order."""
    return {v: [(u, min(d["length_m"] for d in keyed.values())) for u, keyed in nbrs.items()]
            for v, nbrs in g.adjacency()}


def _parts(g: nx.MultiGraph) -> dict[str, int]:
    """node -> number of its connected part."""
    out: dict[str, int] = {}
    for k, part in enumerate(nx.connected_components(g)):
        for n in part:
            out[n] = k
    return out


def _dijkstra(adj: dict[str, list[tuple[str, float]]], source: str, reach_m: float) -> tuple[dict[str, float], bool]:
    """(distances of the nodes within ``reach_m`` of ``source``, True when no node was left out)."""
    dist: dict[str, float] = {}
    seen = {source: 0.0}
    fringe = [(0.0, source)]
    pop, push = heapq.heappop, heapq.heappush
    complete = True
    while fringe:
        d, v = pop(fringe)
        if v in dist:
            continue
        dist[v] = d
        for u, w in adj.get(v, ()):
            vu = d + w
            if vu > reach_m:
                complete = False
                continue
            if u not in dist and (u not in seen or vu < seen[u]):
                seen[u] = vu
                push(fringe, (vu, u))
    return dist, complete


def project_on_edge(graph: VenueGraph, edge_id: str, x_m: float, y_m: float) -> TapePosition:
    """The nearest point of one given edge to (x_m, y_m), with distance and signed cross-track.

    The cross-track sign is taken against the edge's direction at the foot point (+ left)."""
    return graph.project_on(edge_id, x_m, y_m)
