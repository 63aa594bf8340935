"""Shortest distances along the tape between two tape positions, with node distances cached.

At venue scale (tens to hundreds of nodes) all-pairs node distances are computed once at load
(Dijkstra from every node on the undirected tape graph, weight = edge length). A walker may walk
a one-way tape backwards, so map matching uses the undirected graph; one-way edges constrain
routing only.

For positions a on edge (u_a, v_a) at offset o_a and b on edge (u_b, v_b) at offset o_b::

    d(a, b) = min( |o_a - o_b|                       if a and b are on the same edge,
                   min over n in {u_a, v_a}, m in {u_b, v_b} of  d(a, n) + D[n][m] + d(m, b) )

with d(a, u_a) = o_a, d(a, v_a) = L_a - o_a and D the cached node distances.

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

    def nodes(self, a: str, b: str) -> float:
        """Shortest distance between two nodes [m]; inf when not connected."""
        return self._nodes_m.get(a, {}).get(b, math.inf)

    def _to_ends(self, p: TapePosition) -> tuple[tuple[str, float], tuple[str, float]]:
        u, v = self._ends[p.edge_id]
        return (u, p.offset_m), (v, self._length_m[p.edge_id] - p.offset_m)

    def between(self, a: TapePosition, b: TapePosition) -> float:
        """Shortest distance along the tape from ``a`` to ``b`` [m] (inf when not connected)."""
        best = abs(a.offset_m - b.offset_m) if a.edge_id == b.edge_id else math.inf
        for n, da in self._to_ends(a):
            row = self._nodes_m.get(n, {})
            for m, db in self._to_ends(b):
                best = min(best, da + row.get(m, math.inf) + db)
        return best


def project_on_edge(graph: VenueGraph, edge_id: str, x_m: float, y_m: float) -> TapePosition:
    """The nearest point of one given edge to (x_m, y_m), with distance and signed cross-track.

    The cross-track sign is taken against the edge's direction at the foot point (+ left)."""
    return graph.project_on(edge_id, x_m, y_m)
