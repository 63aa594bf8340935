"""Shortest distances along the tape between two tape positions, with node distances cached.

At venue scale (tens to hundreds of nodes) all-pairs node distances are computed once at load
(Dijkstra from every node on the undirected tape graph, weight = edge length). A walker may walk
a one-way tape backwards, so map matching uses the undirected graph; one-way edges constrain
routing only.

For positions a on edge (u_a, v_a) at offset o_a and b on edge (u_b, v_b) at offset o_b::

    d(a, b) = min( |o_a - o_b|                       if a and b are on the same edge,
                   min over n in {u_a, v_a}, m in {u_b, v_b} of  d(a, n) + D[n][m] + d(m, b) )

with d(a, u_a) = o_a, d(a, v_a) = L_a - o_a and D the cached node distances.

The four node distances ``D[n][m]`` a pair of edges needs are looked up once per pair and kept
(:meth:`GraphDistances.between` runs for every pair of candidates at every HMM step, 3-4 times a
second, and an edge pair recurs for metres of walk): the sums and the order of the minimum stay as
written above, so the distance is the same float.

Example::

    >>> d = GraphDistances(graph)                    # doctest: +SKIP
    >>> d.between(graph.position("e1", 2.0), graph.position("e2", 1.0))   # doctest: +SKIP
"""

from __future__ import annotations

import math

import networkx as nx

from runtime.venue.graph import TapePosition, VenueGraph

__all__ = ["GraphDistances", "project_on_edge"]


class GraphDistances:
    """Distances along the tape graph; node-to-node distances cached at construction."""

    def __init__(self, graph: VenueGraph) -> None:
        self.graph = graph
        self._ends = {e.id: (e.from_node, e.to_node) for e in graph.venue.edges}
        self._length_m = {e.id: graph.length(e.id) for e in graph.venue.edges}
        self._nodes_m: dict[str, dict[str, float]] = {
            n: dict(d) for n, d in nx.all_pairs_dijkstra_path_length(graph.graph, weight="length_m")
        }
        self._pairs: dict[tuple[str, str], tuple[float, float, float, float]] = {}  # see _pair

    def nodes(self, a: str, b: str) -> float:
        """Shortest distance between two nodes [m]; inf when not connected."""
        return self._nodes_m.get(a, {}).get(b, math.inf)

    def _pair(self, edge_a: str, edge_b: str) -> tuple[float, float, float, float]:
        """``(D[u_a][u_b], D[u_a][v_b], D[v_a][u_b], D[v_a][v_b])`` (inf when not connected), cached."""
        key = (edge_a, edge_b)
        pair = self._pairs.get(key)
        if pair is None:
            (ua, va), (ub, vb) = self._ends[edge_a], self._ends[edge_b]
            row_u, row_v = self._nodes_m.get(ua, {}), self._nodes_m.get(va, {})
            pair = self._pairs[key] = (row_u.get(ub, math.inf), row_u.get(vb, math.inf),
                                       row_v.get(ub, math.inf), row_v.get(vb, math.inf))
        return pair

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


def project_on_edge(graph: VenueGraph, edge_id: str, x_m: float, y_m: float) -> TapePosition:
    """The nearest point of one given edge to (x_m, y_m), with distance and signed cross-track.

    The cross-track sign is taken against the edge's direction at the foot point (+ left)."""
    return graph.project_on(edge_id, x_m, y_m)
