"""Exact routes, turns, nearest-tape queries and named places on tiny hand-built graphs."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from runtime.errors import UsageError, VenueError
from runtime.venue.graph import TapePosition, VenueGraph
from runtime.venue.model import Edge, Landmark, Node, Poi, Venue

DEG = math.pi / 180.0


def _square(one_way: str = "") -> VenueGraph:
    """a(0,0) -ab-> b(4,0) -bc-> c(4,3) -cd-> d(0,3) -da-> a; ``one_way`` names a from->to only edge."""
    nodes = (Node("a", 0, 0), Node("b", 4, 0), Node("c", 4, 3), Node("d", 0, 3))
    edges = tuple(Edge(i, f, t, bidirectional=(i != one_way))
                  for i, f, t in (("ab", "a", "b"), ("bc", "b", "c"), ("cd", "c", "d"), ("da", "d", "a")))
    pois = (Poi("desk", "Front Desk", 2.0, -0.4, side="right", edge=""),
            Poi("lamp", "Lamp", 0.0, 0.0, edge="bc", offset_m=1.0))
    marks = (Landmark("m7", "aruco", 3.9, 3.0, dictionary="DICT_4X4_50", marker_id=7),)
    return VenueGraph(Venue("sq", "Square", nodes=nodes, edges=edges, landmarks=marks, pois=pois))


def _pieces(route):
    return [(p.edge_id, p.forward, round(p.start_offset_m, 9), round(p.end_offset_m, 9)) for p in route.pieces]


def test_graph_carries_lines_and_lengths():
    g = _square()
    assert g.graph.number_of_edges() == 4
    data = g.graph.get_edge_data("b", "c", key="bc")
    assert data["length_m"] == 3.0 and data["from_node"] == "b" and data["line"].length == 3.0
    assert g.total_length_m == 14.0 and g.length("cd") == 4.0
    assert g.graph.nodes["c"] == {"x_m": 4.0, "y_m": 3.0}


def test_node_to_node_route_and_left_turn():
    r = _square().route("a", "c")
    assert r.length_m == 7.0
    assert r.nodes == ("a", "b", "c")
    assert _pieces(r) == [("ab", True, 0.0, 4.0), ("bc", True, 0.0, 3.0)]
    (t,) = r.turns
    assert (t.node_id, t.at_m, t.from_edge, t.to_edge, t.branches) == ("b", 4.0, "ab", "bc", 2)
    assert t.angle_rad == pytest.approx(90 * DEG)


def test_walking_edges_backwards_turns_right():
    g = _square()
    r = g.route(g.position("ab", 3.0), "d")  # back along ab to a (3 m), then up da backwards (3 m)
    assert r.length_m == 6.0 and r.nodes == ("a", "d")
    assert _pieces(r) == [("ab", False, 3.0, 0.0), ("da", False, 3.0, 0.0)]
    (t,) = r.turns
    assert t.node_id == "a" and t.angle_rad == pytest.approx(-90 * DEG)  # heading west, then north


def test_mid_edge_start_and_goal():
    g = _square()
    r = g.route(g.position("ab", 1.0), g.position("cd", 0.5))  # cd from c: (3.5, 3); via a: 7.5 m
    assert r.length_m == pytest.approx(3.0 + 3.0 + 0.5)
    assert _pieces(r) == [("ab", True, 1.0, 4.0), ("bc", True, 0.0, 3.0), ("cd", True, 0.0, 0.5)]
    assert r.nodes == ("b", "c")
    assert [t.node_id for t in r.turns] == ["b", "c"]
    assert [t.at_m for t in r.turns] == [3.0, 6.0]
    assert r.start.x_m == 1.0 and r.goal.x_m == 3.5 and r.goal.y_m == 3.0


def test_same_edge_both_ways():
    g = _square()
    fwd = g.route(g.position("ab", 1.0), g.position("ab", 3.5))
    back = g.route(g.position("ab", 3.5), g.position("ab", 1.0))
    assert (fwd.length_m, _pieces(fwd), fwd.nodes, fwd.turns) == (2.5, [("ab", True, 1.0, 3.5)], (), ())
    assert (back.length_m, _pieces(back)) == (2.5, [("ab", False, 3.5, 1.0)])


def test_one_way_edge_forces_the_long_way_round():
    g = _square(one_way="ab")
    assert g.route("a", "b").length_m == 4.0
    r = g.route("b", "a")  # cannot walk ab backwards: b->c->d->a
    assert r.length_m == 10.0 and r.nodes == ("b", "c", "d", "a")
    r = g.route(g.position("ab", 3.0), g.position("ab", 1.0))  # same one-way edge, behind us
    assert r.length_m == pytest.approx(1.0 + 3 + 4 + 3 + 1.0)
    assert _pieces(r)[0] == ("ab", True, 3.0, 4.0) and _pieces(r)[-1] == ("ab", True, 0.0, 1.0)


def test_one_way_unreachable_raises_usage_error():
    v = Venue("v", "V", nodes=(Node("a", 0, 0), Node("b", 4, 0)), edges=(Edge("ab", "a", "b", bidirectional=False),))
    with pytest.raises(UsageError, match="no route"):
        VenueGraph(v).route("b", "a")


def test_disconnected_raises_usage_error():
    v = Venue("v", "V", nodes=(Node("a", 0, 0), Node("b", 4, 0), Node("c", 0, 5), Node("d", 4, 5)),
              edges=(Edge("ab", "a", "b"), Edge("cd", "c", "d")))
    with pytest.raises(UsageError):
        VenueGraph(v).route("a", "d")


def test_parallel_edges_take_the_shorter_tape():
    nodes = (Node("a", 0, 0), Node("b", 4, 0))
    edges = (Edge("long", "a", "b", points=((2.0, 3.0),)), Edge("short", "a", "b", points=((2.0, -1.0),)))
    g = VenueGraph(Venue("v", "V", nodes=nodes, edges=edges))
    assert g.graph.number_of_edges("a", "b") == 2
    r = g.route("a", "b")
    assert [p.edge_id for p in r.pieces] == ["short"] and r.length_m == pytest.approx(2 * math.sqrt(5))
    # around the loop from mid-long back to the same place the other way is never shorter
    r = g.route(g.position("long", 1.0), g.position("short", 1.0))
    assert [p.edge_id for p in r.pieces] == ["long", "short"]
    assert r.length_m == pytest.approx(1.0 + 1.0)


def test_turn_angles_use_polyline_tangents_at_the_node():
    # the first edge arrives at b heading north (last segment), the next leaves heading west
    nodes = (Node("a", 0, 0), Node("b", 4, 4), Node("c", 0, 4.5))
    edges = (Edge("ab", "a", "b", points=((4.0, 0.0),)), Edge("bc", "b", "c", points=((3.0, 4.0),)))
    r = VenueGraph(Venue("v", "V", nodes=nodes, edges=edges)).route("a", "c")
    assert r.turns[0].angle_rad == pytest.approx(90 * DEG)
    r = VenueGraph(Venue("v", "V", nodes=nodes, edges=edges)).route("c", "a")
    assert r.turns[0].angle_rad == pytest.approx(-90 * DEG)


def test_u_turn_is_pi_and_straight_is_zero():
    nodes = (Node("a", 0, 0), Node("b", 4, 0), Node("c", 8, 0), Node("d", 2, 0.0001))
    edges = (Edge("ab", "a", "b"), Edge("bc", "b", "c"))
    r = VenueGraph(Venue("v", "V", nodes=nodes[:3], edges=edges)).route("a", "c")
    assert r.turns[0].angle_rad == pytest.approx(0.0)
    edges = (Edge("ab", "a", "b"), Edge("bd", "b", "d", bidirectional=False))
    r = VenueGraph(Venue("v", "V", nodes=nodes, edges=edges)).route("a", "d")
    assert abs(r.turns[0].angle_rad) == pytest.approx(math.pi, abs=1e-3)


def test_nearest_and_cross_track_sign():
    g = _square()
    p = g.nearest(2.0, 0.5)  # inside the square: left of ab walked a->b
    assert (p.edge_id, p.offset_m, p.x_m, p.y_m) == ("ab", 2.0, 2.0, 0.0)
    assert p.distance_m == pytest.approx(0.5) and p.cross_track_m == pytest.approx(0.5)
    q = g.nearest(2.0, -0.25)
    assert q.cross_track_m == pytest.approx(-0.25) and q.bearing_rad == 0.0
    r = g.nearest(4.5, 1.0)  # right of bc walked b->c (heading north)
    assert (r.edge_id, r.offset_m) == ("bc", 1.0) and r.cross_track_m == pytest.approx(-0.5)
    assert r.bearing_rad == pytest.approx(math.pi / 2)


def test_candidates_within_radius_nearest_first():
    g = _square()
    found = g.candidates(3.8, 0.1, 0.5)
    assert [c.edge_id for c in found] == ["ab", "bc"]
    assert found[0].distance_m == pytest.approx(0.1) and found[1].distance_m == pytest.approx(0.2)
    assert g.candidates(2.0, 1.5, 0.5) == []


def test_candidates_prefiltered_equal_every_segment_projected():
    """The bounding-box search gives exactly what projecting on every segment gives (values, order)."""
    import random

    nodes = (Node("a", 0, 0), Node("b", 4, 0), Node("c", 4, 3), Node("d", 0, 3))
    edges = (Edge("ab", "a", "b"), Edge("bc", "b", "c", points=((5.0, 1.0), (4.5, 2.0))),
             Edge("cd", "c", "d"), Edge("da", "d", "a"), Edge("ac", "a", "c", points=((2.0, 1.5),)))
    g = VenueGraph(Venue("v", "V", nodes=nodes, edges=edges))
    rng = random.Random(7)
    for _ in range(3000):
        x, y, r = rng.uniform(-3.0, 8.0), rng.uniform(-3.0, 6.0), rng.choice([0.2, 1.0, 3.0, 8.0])
        assert repr(g.candidates(x, y, r)) == repr(g._candidates_all(x, y, r))
    assert g.candidates(2.0, 0.0, 0.0)[0].edge_id == "ab"  # on the tape, radius 0
    assert [c.edge_id for c in g.candidates(2.0, 1.5, math.inf)] == [c.edge_id for c in g._candidates_all(2.0, 1.5, math.inf)]


def test_position_is_clamped_and_bearing_follows_the_segment():
    nodes = (Node("a", 0, 0), Node("b", 3, 3))
    g = VenueGraph(Venue("v", "V", nodes=nodes, edges=(Edge("ab", "a", "b", points=((3.0, 0.0),)),)))
    assert g.position("ab", -1.0).offset_m == 0.0 and g.position("ab", 99.0).offset_m == 6.0
    p = g.position("ab", 4.0)
    assert (p.x_m, p.y_m) == (3.0, 1.0) and p.bearing_rad == pytest.approx(math.pi / 2)


def test_resolve_node_poi_id_name_and_landmark():
    g = _square()
    assert g.resolve("c").x_m == 4.0 and g.resolve("c").y_m == 3.0
    desk = g.resolve("front desk")  # by name, case-insensitive
    assert (desk.edge_id, desk.offset_m) == ("ab", 2.0) and desk == g.resolve("desk")
    lamp = g.resolve("lamp")
    assert (lamp.edge_id, lamp.offset_m, lamp.x_m, lamp.y_m) == ("bc", 1.0, 4.0, 1.0)
    m = g.resolve("m7")
    assert (m.edge_id, m.offset_m) == ("cd", pytest.approx(0.1))
    with pytest.raises(UsageError, match="nowhere") as info:
        g.resolve("nowhere")
    assert "desk" in info.value.hint and "m7" in info.value.hint


def test_route_by_names_and_route_point():
    g = _square()
    r = g.route("Front Desk", "lamp")
    assert r.length_m == pytest.approx(2.0 + 1.0)
    mid = g.route_point(r, 2.5)
    assert (mid.edge_id, mid.x_m, mid.y_m) == ("bc", 4.0, 0.5) and mid.bearing_rad == pytest.approx(math.pi / 2)
    back = g.route(g.position("cd", 1.0), "a")  # walks cd forward then da
    p = g.route_point(back, 4.0)  # 3 m to d, then 1 m down da
    assert (p.edge_id, p.x_m, p.y_m) == ("da", 0.0, 2.0) and p.bearing_rad == pytest.approx(-math.pi / 2)
    rev = g.route("b", "a")
    q = g.route_point(rev, 1.0)
    assert (q.x_m, q.y_m) == (3.0, 0.0) and abs(q.bearing_rad) == pytest.approx(math.pi)
    assert g.route_point(rev, -5).x_m == 4.0 and g.route_point(rev, 50).x_m == 0.0
    for route in (r, back, rev, g.route("c", "a")):  # the bearing alone is route_point's, also at vertices and ends
        for along in [-1.0, 0.0, 0.5, 1.0, 2.5, 3.0, 4.0, 6.5, 7.0, 99.0]:
            assert g.route_bearing(route, along) == g.route_point(route, along).bearing_rad


def test_route_polyline_in_walking_order():
    g = _square()
    r = g.route(g.position("ab", 3.0), g.position("bc", 2.0))
    assert list(g.route_polyline(r).coords) == [(3.0, 0.0), (4.0, 0.0), (4.0, 2.0)]
    r = g.route("b", "a")
    assert list(g.route_polyline(r).coords) == [(4.0, 0.0), (0.0, 0.0)]
    assert g.route_polyline(r).length == pytest.approx(r.length_m)


def test_start_at_a_node_whose_edge_is_one_way_into_it():
    # resolve('b') sits at the end of one-way ab; leaving b along bc must still work
    v = Venue("v", "V", nodes=(Node("a", 0, 0), Node("b", 4, 0), Node("c", 4, 3)),
              edges=(Edge("ab", "a", "b", bidirectional=False), Edge("bc", "b", "c")))
    r = VenueGraph(v).route("b", "c")
    assert r.length_m == 3.0 and r.turns == ()


def test_unknown_node_in_edge_is_a_venue_error():
    v = Venue("v", "V", nodes=(Node("a", 0, 0),), edges=(Edge("ab", "a", "zz"),))
    with pytest.raises(VenueError, match="zz"):
        VenueGraph(v)


def test_tape_position_type_is_plain_frozen_value():
    p = TapePosition("ab", 1.0, 1.0, 0.0, 0.0)
    with pytest.raises(AttributeError):
        p.offset_m = 2.0  # type: ignore[misc]


def test_project_on_an_edge_agrees_with_shapely_away_from_vertices():
    """VenueGraph.project_on (plain floats, the map matcher's hot path) against shapely's project."""
    import random

    from shapely.geometry import Point

    from runtime.venue.loader import load_venue

    rng = random.Random(5)
    venues = Path(__file__).resolve().parents[3] / "venues"
    checked = 0
    for vid in ("demo-museum", "farm-cultural-park"):
        g = VenueGraph(load_venue(venues / vid))
        for e in g.venue.edges:
            for _ in range(100):
                near = g.position(e.id, rng.uniform(0.0, g.length(e.id)))  # near the tape, as the matcher asks
                x, y = near.x_m + rng.uniform(-3.0, 3.0), near.y_m + rng.uniform(-3.0, 3.0)
                got = g.project_on(e.id, x, y)
                offset = float(g.line(e.id).project(Point(x, y)))
                ref = g.position(e.id, offset)
                assert got.offset_m == pytest.approx(offset, abs=1e-9)
                assert (got.x_m, got.y_m) == pytest.approx((ref.x_m, ref.y_m), abs=1e-9)
                assert got.distance_m == pytest.approx(math.hypot(x - ref.x_m, y - ref.y_m), abs=1e-9)
                on_vertex = any(math.dist((got.x_m, got.y_m), v) < 1e-9 for v in g.line(e.id).coords)
                if not on_vertex:  # at a vertex the bearing (and the cross-track sign) is a convention
                    assert got.bearing_rad == pytest.approx(ref.bearing_rad, abs=1e-12)
                    dx, dy = x - ref.x_m, y - ref.y_m
                    cross = math.cos(ref.bearing_rad) * dy - math.sin(ref.bearing_rad) * dx
                    assert got.cross_track_m == pytest.approx(cross, abs=1e-9)
                    checked += 1
    assert checked > 500
