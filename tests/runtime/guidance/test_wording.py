"""The shared turn wording: binning, phrases, combined turns, edge messages and arrival lines."""

from __future__ import annotations

import math

import pytest

from runtime.guidance.wording import (
    Instruction, arrival_text, distance_phrase, route_instructions, turn_class, turn_phrase,
)
from runtime.venue.graph import VenueGraph
from runtime.venue.model import Edge, EdgeMessages, Node, Poi, Venue


@pytest.mark.parametrize(("deg", "phrase"), [
    (0, "continue straight"), (22.5, "continue straight"), (-22.4, "continue straight"),
    (23, "bear left"), (-59.9, "bear right"), (60, "bear left"),
    (61, "turn left"), (-90, "turn right"), (120, "turn left"),
    (121, "turn sharp left"), (-179, "turn sharp right"), (180, "turn sharp left"),
])
def test_turn_phrase_bins(deg: float, phrase: str):
    assert turn_phrase(math.radians(deg)) == phrase


def test_turn_class_and_small_phrases():
    assert [turn_class(math.radians(d)) for d in (10, 40, 90, 150)] == ["straight", "slight", "turn", "sharp"]
    assert distance_phrase(6.4) == "In 6 metres" and distance_phrase(1.2) == "In 1 metre" and distance_phrase(0.3) == "Now"
    assert arrival_text("Cafe", "left") == "You have arrived at Cafe, on your left."
    assert arrival_text("Cafe", "ahead") == "You have arrived at Cafe, straight ahead."
    assert arrival_text("the end") == "You have arrived at the end."


def _venue() -> Venue:
    """a(0,0) -> b(6,0) junction with a spur to s(6,-3); b -> c(6,1.5) (left) -> d(4,1.5) (left again, 1.5 m later)
    (right) -> e(4,10) -> f(0,10); a POI on the left of de walked d->e."""
    nodes = (Node("a", 0, 0, "end"), Node("b", 6, 0, "junction", "the fountain"), Node("s", 6, -3, "end"),
             Node("c", 6, 1.5, "corner"), Node("d", 4, 1.5, "corner"), Node("e", 4, 10, "end"),
             Node("f", 0, 10, "end"))
    edges = (Edge("ab", "a", "b", messages=EdgeMessages("Long corridor.", "Back to the door.")),
             Edge("bs", "b", "s"), Edge("bc", "b", "c"), Edge("cd", "c", "d"),
             Edge("de", "d", "e", messages=EdgeMessages("Gallery.", "")), Edge("ef", "e", "f"))
    pois = (Poi("art", "Big painting", 3.6, 9.0, side="left", description="A big painting."),)
    return Venue("w", "W", nodes=nodes, edges=edges, pois=pois)


def test_route_instructions_combine_close_turns_and_add_messages():
    g = VenueGraph(_venue())
    r = g.route("a", "art")
    steps = route_instructions(g, r)
    assert all(isinstance(i, Instruction) for i in steps)
    assert [(i.kind, i.text) for i in steps] == [
        ("start", "Follow the tape for 6 metres."),
        ("message", "Long corridor."),
        ("turn", "In 6 metres, turn left at the fountain, then left."),
        ("turn", "In 2 metres, turn right."),  # counted from c, the second of the combined turns
        ("message", "Gallery."),
        ("arrive", "You have arrived at Big painting, on your left."),
    ]
    turn = steps[2]
    assert turn.node_id == "b" and turn.at_m == 6.0 and turn.angle_rad == pytest.approx(math.pi / 2)
    assert steps[-1].at_m == pytest.approx(r.length_m) and steps[4].at_m == pytest.approx(9.5)


def test_arrival_side_flips_when_walking_the_edge_backwards():
    g = VenueGraph(_venue())
    r = g.route("f", "art")  # walks de from e towards d: the painting is now on the right
    assert route_instructions(g, r, goal_ref="Big painting")[-1].text == "You have arrived at Big painting, on your right."


def test_straight_through_a_junction_is_spoken_and_a_plain_corner_is_not():
    nodes = (Node("a", 0, 0), Node("b", 5, 0, name="the hall"), Node("c", 10, 0), Node("s", 5, 4), Node("k", 14, 0.5))
    edges = (Edge("ab", "a", "b"), Edge("bc", "b", "c"), Edge("bs", "b", "s"), Edge("ck", "c", "k"))
    g = VenueGraph(Venue("v", "V", nodes=nodes, edges=edges))
    steps = route_instructions(g, g.route("a", "k"))
    assert [(i.kind, i.text) for i in steps] == [
        ("start", "Follow the tape for 5 metres."),
        ("straight", "In 5 metres, continue straight through the junction at the hall."),
        ("arrive", "You have arrived at k."),
    ]


def test_distances_count_from_the_previous_instruction():
    nodes = (Node("a", 0, 0), Node("b", 10, 0), Node("c", 10, 7), Node("d", 3, 7))
    edges = (Edge("ab", "a", "b"), Edge("bc", "b", "c"), Edge("cd", "c", "d"))
    g = VenueGraph(Venue("v", "V", nodes=nodes, edges=edges))
    texts = [i.text for i in route_instructions(g, g.route("a", "d"))]
    assert texts[1:3] == ["In 10 metres, turn left.", "In 7 metres, turn left."]


def test_a_walk_without_turns_starts_with_its_length():
    nodes = (Node("a", 0, 0), Node("b", 7.4, 0, name="the desk"))
    g = VenueGraph(Venue("v", "V", nodes=nodes, edges=(Edge("ab", "a", "b"),)))
    assert [i.text for i in route_instructions(g, g.route("a", "b"))] == [
        "Follow the tape for 7 metres.", "You have arrived at the desk."]
