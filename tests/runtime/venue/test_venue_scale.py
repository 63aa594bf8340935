"""Big venues (issue 23, F7): lookups by dict, the spatial grid, the index-backed point queries and
routes equal the scans they replace, validation's fast pair check equals the full one."""

from __future__ import annotations

import math

import networkx as nx
import numpy as np
import pytest

from runtime.evaluation.campus import campus_venue
from runtime.venue import checks_geometry
from runtime.venue.graph import _GOAL, _START, TapePosition, VenueGraph, _tape_position
from runtime.venue.model import Edge, Node, Venue
from runtime.venue.spatial import Grid
from runtime.venue.validate import validate_venue


@pytest.fixture(scope="module")
def campus() -> VenueGraph:
    return VenueGraph(campus_venue(1200, seed=4))


def test_lookups_find_the_first_of_a_repeated_id():
    v = Venue(id="v", name="V", nodes=(Node("a", 0, 0), Node("b", 1, 0), Node("a", 5, 5)),
              edges=(Edge("e", "a", "b"), Edge("e", "b", "a")))
    assert v.node("a").x_m == 0 and v.edge("e").from_node == "a"
    with pytest.raises(KeyError):
        v.edge("nope")


def test_grid_gives_every_item_in_a_box():
    rng = np.random.default_rng(1)
    pts = [tuple(p) for p in rng.uniform(-50, 50, (300, 2)).tolist()]
    segs = [tuple(s) for s in np.hstack([rng.uniform(-50, 50, (300, 2)), rng.uniform(-50, 50, (300, 2))]).tolist()]
    pg, sg = Grid.of_points(pts, 3.0), Grid.of_segments(segs, 3.0)
    a, b, t = np.array(segs)[:, :2], np.array(segs)[:, 2:], np.linspace(0.0, 1.0, 400)
    sx, sy = (a[:, 0, None] + (b - a)[:, 0, None] * t), (a[:, 1, None] + (b - a)[:, 1, None] * t)
    for x, y, r in rng.uniform([-60, -60, 0.1], [60, 60, 8], (200, 3)).tolist():
        got = pg.near(x, y, r)
        assert got == sorted(got)
        assert {i for i, (px, py) in enumerate(pts) if abs(px - x) <= r and abs(py - y) <= r} <= set(got)
        # a segment through the box: sampled finely, some sample falls in it
        inside = np.any((np.abs(sx - x) <= r) & (np.abs(sy - y) <= r), axis=1)
        assert set(np.flatnonzero(inside).tolist()) <= set(sg.near(x, y, r))


def test_point_queries_equal_the_scan_of_every_segment(campus):
    rng = np.random.default_rng(2)
    xs = rng.uniform(-20, 300, 400).tolist()
    ys = rng.uniform(-20, 300, 400).tolist()
    for x, y in zip(xs, ys):
        proj = campus._project(x, y)
        assert campus.nearest(x, y) == campus._foot(int(np.argmin(proj[2])), *proj)
        assert campus.candidates(x, y, 3.0) == [c for c in campus._candidates_all(x, y, 3.0)]
    far = campus.nearest(5000.0, -4000.0)  # beyond every grid radius: the full scan
    assert far.distance_m > 4000.0


def test_point_queries_near_the_tape_equal_the_scan_at_every_radius(campus):
    """Where the walker is (on and beside the tapes, at junctions): the grid's rows kept by span,
    one hypot call per query and the nearest's squared-distance shortlist give the scan's answer,
    field for field (hits as tuples of the same floats)."""
    rng = np.random.default_rng(6)
    nodes = campus.venue.nodes
    picks = rng.choice(len(nodes), 150)
    pts = [(nodes[i].x_m + dx, nodes[i].y_m + dy) for i, (dx, dy) in zip(picks.tolist(), rng.normal(0.0, 2.5, (150, 2)).tolist())]
    pts += [(nodes[i].x_m, nodes[i].y_m) for i in picks[:20].tolist()]  # on a node: equal distances on its tapes
    for x, y in pts:
        proj = campus._project(x, y)
        assert campus.nearest(x, y) == campus._foot(int(np.argmin(proj[2])), *proj)
        for r in (0.3, 3.0, 4.0, 9.0):
            want = campus._candidates_all(x, y, r)
            assert campus.candidates(x, y, r) == want
            assert campus.hits(x, y, r) == [(c.distance_m, c.edge_id, c.offset_m, c.x_m, c.y_m, c.bearing_rad,
                                             c.cross_track_m) for c in want]


def test_a_tape_position_made_by_its_slots_is_the_dataclass_one():
    want = TapePosition("e1", 1.5, 2.0, -3.0, 0.25, 0.5, -0.125)
    got = _tape_position("e1", 1.5, 2.0, -3.0, 0.25, 0.5, -0.125)
    assert type(got) is TapePosition and got == want and hash(got) == hash(want) and repr(got) == repr(want)
    assert _tape_position("e2", 1.0, 0.0, 0.0, 0.0) == TapePosition("e2", 1.0, 0.0, 0.0, 0.0)
    with pytest.raises(AttributeError):
        got.offset_m = 2.0  # still frozen


def _route_by_copy(graph: VenueGraph, s, g):
    """The route as found before: a copy of the digraph with START and GOAL added, networkx's Dijkstra."""
    start, to_goal = graph._virtual(s, g)
    dg = graph._digraph.copy()
    dg.add_nodes_from((_START, _GOAL))
    for v, w, piece in start:
        dg.add_edge(_START, v, key=piece + (_START, v), length_m=w, piece=piece)
    for u, (v, w, piece) in to_goal.items():
        dg.add_edge(u, v, key=piece + (u, v), length_m=w, piece=piece)
    path = nx.dijkstra_path(dg, _START, _GOAL, weight="length_m")
    hops = [min(dg[u][v].values(), key=lambda d: d["length_m"])["piece"] for u, v in zip(path, path[1:])]
    return graph._assemble(s, g, path, hops)


def test_routes_equal_networkx_on_a_copy(campus):
    rng = np.random.default_rng(3)
    edges = [e.id for e in campus.venue.edges]
    for _ in range(40):
        a, b = rng.choice(len(edges), 2).tolist()
        s = campus.position(edges[a], float(rng.uniform(0, campus.length(edges[a]))))
        g = campus.position(edges[b], float(rng.uniform(0, campus.length(edges[b]))))
        assert campus.route(s, g) == _route_by_copy(campus, s, g)


def test_one_way_routes_equal_networkx_on_a_copy():
    v = campus_venue(300, seed=1)
    v = Venue(id=v.id, name=v.name, nodes=v.nodes, landmarks=v.landmarks, pois=v.pois,
              edges=tuple(Edge(e.id, e.from_node, e.to_node, e.points, bidirectional=k % 3 != 0)
                          for k, e in enumerate(v.edges)))
    graph = VenueGraph(v)
    rng = np.random.default_rng(5)
    edges = [e.id for e in v.edges]
    routed = 0
    for _ in range(60):
        a, b = rng.choice(len(edges), 2).tolist()
        s = graph.position(edges[a], float(rng.uniform(0, graph.length(edges[a]))))
        g = graph.position(edges[b], float(rng.uniform(0, graph.length(edges[b]))))
        try:
            want = _route_by_copy(graph, s, g)
        except nx.NetworkXNoPath:
            with pytest.raises(Exception, match="no route"):
                graph.route(s, g)
            continue
        assert graph.route(s, g) == want
        routed += 1
    assert routed > 20


def _star_venue(seed: int) -> Venue:
    """Hubs with straight spokes at random angles (some narrow: tapes too close) and bent ones."""
    rng = np.random.default_rng(seed)
    nodes, edges = [], []
    for h in range(12):
        hx, hy = 20.0 * h, 0.0
        nodes.append(Node(f"h{h}", hx, hy))
        angle = 0.0
        for k in range(int(rng.integers(2, 6))):
            angle += float(rng.uniform(0.15, 1.6))
            length = float(rng.uniform(0.4, 3.0))
            nodes.append(Node(f"h{h}s{k}", hx + length * math.cos(angle), hy + length * math.sin(angle)))
            pts = ((hx + 0.2, hy + 1.0),) if k == 2 else ()
            edges.append(Edge(f"e{h}_{k}", f"h{h}s{k}", f"h{h}", points=pts) if k % 2 else
                         Edge(f"e{h}_{k}", f"h{h}", f"h{h}s{k}", points=pts))
    return Venue(id="stars", name="Stars", nodes=tuple(nodes), edges=tuple(edges))


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_fast_pair_check_equals_the_full_one(seed, monkeypatch):
    venue = _star_venue(seed)
    original, skipped = checks_geometry._Zones.clearly_apart, []

    def counting(self, i, j):
        out = original(self, i, j)
        skipped.append(int(out.sum()))
        return out

    monkeypatch.setattr(checks_geometry._Zones, "clearly_apart", counting)
    fast = validate_venue(venue)
    assert sum(skipped) > 5  # the fast check decided some pairs
    monkeypatch.setattr(checks_geometry._Zones, "clearly_apart",
                        lambda self, i, j: np.zeros(len(i), dtype=bool))
    full = validate_venue(venue)
    assert fast == full
    assert any(p.code in ("tapes-close", "tapes-cross") for p in full)  # the narrow spokes are found


def test_campus_validates_without_errors():
    problems = validate_venue(campus_venue(1000))
    assert not [p for p in problems if p.severity == "error"]


class _ScanCounting(tuple):
    """A venue section that counts how often it is walked through from the start (a scan)."""

    def __iter__(self):
        self.scans = getattr(self, "scans", 0) + 1
        return super().__iter__()


def test_f7_a_route_along_thousands_of_tapes_scans_the_edges_a_bounded_number_of_times():
    """F7: `arianna route` on big venues (10k nodes 20 s, 30k 98 s, 60k > 600 s): Venue.edge() scanned
    every edge at each lookup, once per piece of the route and more (17.7 of 33 s). Here a corridor
    of 2 000 tapes, all on the route: the route and its instructions, as the command computes them,
    may walk through the edges a few times, not once per tape (the scan did 2 000+)."""
    from runtime.guidance.wording import route_instructions

    n = 2000
    nodes = tuple(Node(f"n{i}", float(i % 100 if i // 100 % 2 == 0 else 99 - i % 100), 3.0 * (i // 100))
                  for i in range(n))
    edges = _ScanCounting(Edge(f"e{i}", f"n{i}", f"n{i + 1}") for i in range(n - 1))
    venue = Venue(id="corridor", name="Corridor", nodes=nodes, edges=edges)
    graph = VenueGraph(venue)
    before = getattr(edges, "scans", 0)
    route = graph.route("n0", f"n{n - 1}")
    steps = route_instructions(graph, route, venue, goal_ref=f"n{n - 1}")
    assert len(route.pieces) == n - 1 and steps
    assert edges.scans - before <= 3, edges.scans - before
