"""Pure venue edits and editor geometry: ids, bearing convention, snapping, split, delete cascade."""

from __future__ import annotations

import math

import pytest

from authoring.errors import EditError
from authoring.model import edits
from authoring.model.geometry import bearing_between, point_from_bearing, snap_to_tapes
from runtime.venue.model import GeoRef, Venue


def _square() -> Venue:
    v = Venue("t", "T")
    v, a = edits.add_node(v, 0, 0)
    v, b = edits.add_node_from(v, a, 90, 10)  # east
    v, c = edits.add_node_from(v, b, 0, 6)  # north
    return v


def test_bearing_is_compass_clockwise_from_north_and_geo_rotates_it():
    plain = Venue("t", "T")
    assert point_from_bearing(plain, 0, 0, 0, 5) == pytest.approx((0, 5))
    assert point_from_bearing(plain, 0, 0, 90, 5) == pytest.approx((5, 0))
    assert point_from_bearing(plain, 1, 1, 225, math.sqrt(2)) == pytest.approx((0, 0))
    turned = Venue("t", "T", geo=GeoRef(45.0, 9.0, 90.0))  # plan +y points east
    assert point_from_bearing(turned, 0, 0, 90, 5) == pytest.approx((0, 5))
    assert bearing_between(turned, 0, 0, 0, 5) == pytest.approx((90.0, 5.0))


def test_nodes_by_bearing_are_connected_with_sequential_ids():
    v = _square()
    assert [(n.id, n.x_m, n.y_m) for n in v.nodes] == [("n1", 0, 0), ("n2", 10, 0), ("n3", 10, 6)]
    assert [(e.id, e.from_node, e.to_node) for e in v.edges] == [("e1", "n1", "n2"), ("e2", "n2", "n3")]
    with pytest.raises(EditError, match=r"distance \[m\] must be between 0.01 and 10000, got 0"):
        edits.add_node_from(v, "n1", 0, 0)
    with pytest.raises(EditError, match="no node"):
        edits.add_node_from(v, "n9", 0, 1)


def test_snap_reports_side_offset_and_bearing():
    v = _square()
    s = snap_to_tapes(v, 4, 1.5)
    assert (s.edge_id, s.offset_m, s.x_m, s.y_m, s.bearing_deg, s.side) == ("e1", pytest.approx(4), 4, 0, 0, "left")
    assert snap_to_tapes(v, 10.5, 3).side == "right"
    assert snap_to_tapes(Venue("e", "E"), 0, 0) is None


def test_split_makes_a_junction_and_moves_pois_and_messages():
    v = _square()
    v = edits.set_edge_messages(v, "e1", "towards the hall", "towards the entrance")
    v, poi = edits.add_poi(v, "Cafe", 8, -1, description="coffee")
    assert v.poi(poi).edge == "e1" and v.poi(poi).offset_m == pytest.approx(8) and v.poi(poi).side == "right"
    v, node = edits.split_edge(v, "e1", 5, 0.2)
    assert (v.node(node).x_m, v.node(node).y_m, v.node(node).kind) == (5, 0, "junction")
    first, second = v.edge("e1"), v.edge("e3")
    assert (first.from_node, first.to_node, second.from_node, second.to_node) == ("n1", node, node, "n2")
    assert first.messages.forward == "towards the hall" and second.messages.backward == "towards the entrance"
    assert v.poi(poi).edge == "e3" and v.poi(poi).offset_m == pytest.approx(3) and (v.poi(poi).x_m, v.poi(poi).y_m) == pytest.approx((8, 0))
    with pytest.raises(EditError, match="end"):
        edits.split_edge(v, "e1", 0, 0)


def test_split_keeps_intermediate_points_on_their_side():
    v = Venue("t", "T")
    v, a = edits.add_node(v, 0, 0)
    v, b = edits.add_node(v, 10, 10)
    v, e = edits.add_edge(v, a, b, points=((10, 0),))
    v, node = edits.split_edge(v, e, 10, 5)
    assert v.edge(e).points == ((10.0, 0.0),) and v.node(node).x_m == 10 and v.node(node).y_m == 5
    assert v.edge("e2").points == ()


def test_landmarks_get_the_next_free_marker_id_and_snap_onto_the_tape():
    v = _square()
    v, l1 = edits.add_landmark(v, 3, 0.4)
    v, l2 = edits.add_landmark(v, 10.3, 2)
    v, q = edits.add_landmark(v, 1, 0, kind="qr")
    assert [v.landmark(i).marker_id for i in (l1, l2)] == [0, 1]
    assert (v.landmark(l1).x_m, v.landmark(l1).y_m, v.landmark(l1).orientation_deg) == (3, 0, 0)
    assert v.landmark(l2).orientation_deg == 90 and v.landmark(l2).x_m == 10
    assert v.landmark(q).payload == f"arianna:t:{q}" and v.landmark(q).marker_id == -1  # the README convention
    v = edits.delete(v, "landmark", l1)
    v, l3 = edits.add_landmark(v, 5, 0)
    assert v.landmark(l3).marker_id == 0  # the freed id is reused


def test_moving_a_node_moves_pois_on_its_tapes_and_delete_cascades():
    v = _square()
    v, poi = edits.add_poi(v, "Desk", 10, 3)
    v = edits.move_node(v, "n3", 10, 12)
    assert (v.poi(poi).x_m, v.poi(poi).y_m) == pytest.approx((10, 3))  # offset 3 from n2 stays
    v = edits.move_node(v, "n2", 10, 2)
    assert (v.poi(poi).x_m, v.poi(poi).y_m) == pytest.approx((10, 5))
    v = edits.delete(v, "node", "n3")
    assert [e.id for e in v.edges] == ["e1"] and v.poi(poi).edge == "" and v.poi(poi).offset_m is None


def test_bad_values_are_refused_with_the_field_named():
    v = _square()
    with pytest.raises(EditError, match=r"x \[m\] must be a number"):
        edits.add_node(v, "abc", 0)
    with pytest.raises(EditError, match="color 'purple'"):
        edits.add_edge(v, "n1", "n3", colors=("purple", "blue"))
    with pytest.raises(EditError, match="needs a name"):
        edits.add_poi(v, " ", 0, 0)
    with pytest.raises(EditError, match="not 'x,y'"):
        edits.parse_points("1,2; 3")
    assert edits.parse_points("1,2; 3 4") == ((1, 2), (3, 4))
    with pytest.raises(EditError, match="cannot set"):
        edits.update(v, "node", "n1", id="zz")


def test_swap_colors_overrides_the_venue_default():
    v = edits.swap_colors(_square(), "e1")
    assert v.edge_colors(v.edge("e1")) == ("yellow", "blue")


def test_a_poi_moves_along_its_tape_by_offset():
    v, poi = edits.add_poi(_square(), "Desk", 3, 1)
    v = edits.update(v, "poi", poi, offset_m=7.5)
    assert (v.poi(poi).x_m, v.poi(poi).y_m) == pytest.approx((7.5, 0))


def test_bending_a_tape_inserts_the_point_in_the_nearest_segment():
    v = _square()
    v = edits.add_edge_point(v, "e1", 5, -2)
    v = edits.add_edge_point(v, "e1", 8, -1)
    v = edits.add_edge_point(v, "e1", 2, -1)
    assert v.edge("e1").points == ((2, -1), (5, -2), (8, -1))
    with pytest.raises(EditError, match="already a point"):
        edits.add_edge_point(v, "e1", 5, -2)
