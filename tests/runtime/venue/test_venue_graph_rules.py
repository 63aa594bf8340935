"""The graph rules on plain dicts give exactly the warnings networkx's graphs gave (the reference
below is the implementation of old), on seeded random venues with parts, isolated nodes, one-way
tapes, repeated node ids and connector hops."""

from __future__ import annotations

import networkx as nx
import numpy as np
import pytest

from runtime.venue import checks_geometry as G
from runtime.venue.model import Edge, Node, Venue
from runtime.venue.validate import Checker


def _graph_networkx(c, lines, extra=()):
    g = nx.MultiGraph()
    dg = nx.DiGraph()
    g.add_nodes_from(n.id for n in c.venue.nodes)
    for e, _ in lines.values():
        g.add_edge(e.from_node, e.to_node, key=e.id)
        dg.add_edge(e.from_node, e.to_node)
        if e.bidirectional:
            dg.add_edge(e.to_node, e.from_node)
    for a, b in extra:
        g.add_edge(a, b)
        dg.add_edge(a, b)
    nodes = {}
    for n in c.venue.nodes:
        nodes.setdefault(n.id, n)
    attached = {e.from_node for e in c.venue.edges} | {e.to_node for e in c.venue.edges}
    for nid, n in nodes.items():
        if g.degree(nid) == 0 and nid not in attached:
            c.warn("nodes", n, "", f"node {nid!r} has no tape; connect it with an edge or remove it", "isolated-node")
    parts = sorted((p for p in nx.connected_components(g) if len(p) > 1 or g.degree(next(iter(p))) > 0),
                   key=lambda p: (-len(p), sorted(p)[0]))
    for part in parts[1:]:
        first = nodes[sorted(part)[0]]
        c.warn("nodes", first, "", f"nodes {', '.join(sorted(part)[:6])}{' ...' if len(part) > 6 else ''} are "
               f"not connected to the main tape network (from {sorted(parts[0])[0]!r}); routes cannot "
               "reach them: join them with a tape if walkers should", "disconnected")
    for part in parts:
        G._one_way(c, dg.subgraph(part), nodes)


def _random_venue(seed: int) -> tuple[Venue, list[tuple[str, str]]]:
    rng = np.random.default_rng(seed)
    n = int(rng.integers(2, 40))
    ids = [f"n{int(k)}" for k in rng.integers(0, n + 3, size=n)]  # some ids repeat
    nodes = tuple(Node(i, float(k), 0.0) for k, i in enumerate(ids))
    known = sorted(set(ids))
    edges = []
    for k in range(int(rng.integers(0, 2 * n))):
        a, b = rng.choice(known, size=2)
        edges.append(Edge(f"e{k}", str(a), str(b), bidirectional=bool(rng.random() > 0.3)))
    extra = [(str(a), str(b)) for a, b in rng.choice(known, size=(int(rng.integers(0, 4)), 2))]
    return Venue("v", "V", nodes=nodes, edges=tuple(edges)), extra


@pytest.mark.parametrize("seed", range(60))
def test_the_same_warnings_as_networkx(seed):
    venue, extra = _random_venue(seed)
    lines = {e.id: (e, None) for e in venue.edges if e.from_node != e.to_node}
    for hops in ((), extra):
        new, old = Checker(venue), Checker(venue)
        G._graph(new, lines, hops)
        _graph_networkx(old, lines, hops)
        assert new.problems == old.problems


def test_the_one_way_warning_names_the_same_nodes_whatever_the_node_order():
    """Two one-way dead ends (c and e) beside the loop a-b: the warning names the sink and the other
    component by their members' ids, not by the order the graph holds its nodes in (a set's order,
    which changed with PYTHONHASHSEED)."""
    ids = ["a", "b", "c", "d", "e"]
    venue = Venue("v", "V", nodes=tuple(Node(i, float(k), 0.0) for k, i in enumerate(ids)))
    nodes = {n.id: n for n in venue.nodes}
    arcs = [("a", "b"), ("b", "a"), ("b", "c"), ("a", "d"), ("d", "e")]
    said = set()
    for order in (ids, ids[::-1], ["d", "e", "c", "b", "a"], ["c", "a", "e", "b", "d"]):
        dg = nx.DiGraph()
        dg.add_nodes_from(order)
        dg.add_edges_from(arcs if order is ids else arcs[::-1])
        c = Checker(venue)
        G._one_way(c, dg, nodes)
        said.add(tuple(p.message for p in c.problems))
    assert said == {("one-way tapes leave walkers stuck: from node 'c' there is no way to node 'a'; make a tape "
                     "bidirectional or add a way back",)}
