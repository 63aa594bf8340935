"""Turn phrases name a junction only by its own name or the POI the author tied to it (issue 20).

The walk: S (0,0) north to an unnamed corner A (0,10), right to E (10,10); the reading room (a
destination) is 3 m past the corner, 1.4 m from it. Before, the turn was "turn right at Reading
room" and 3 m later "You have arrived at Reading room".
"""

from __future__ import annotations

from dataclasses import replace

import pytest
from guidance_helpers import run_walk

from runtime.guidance.wording import route_instructions
from runtime.venue.graph import VenueGraph
from runtime.venue.model import Edge, Node, Poi, Venue
from runtime.venue.validate import validate_venue


def _venue(landmark: str = "") -> Venue:
    return Venue(
        id="library", name="Library",
        nodes=(Node("S", 0, 0, "end", "Door"), Node("A", 0, 10, "corner", landmark=landmark), Node("E", 10, 10, "end")),
        edges=(Edge("sa", "S", "A"), Edge("ae", "A", "E")),
        pois=(Poi("reading", "Reading room", 1.4, 10.4, edge="ae", offset_m=3.0, side="left", radius_m=2.0,
                  destination=True),
              Poi("far", "Far end", 10.0, 10.0, edge="ae", offset_m=10.0, destination=True)),
    )


def _turn_texts(graph: VenueGraph, destination: str, points) -> list[str]:
    eng = run_walk(graph, destination, points)
    return [e.text for e in eng.events if e.kind == "turn"]


@pytest.mark.parametrize("destination, end", [("reading", (3.0, 10.0)), ("far", (10.0, 10.0))])
def test_a_poi_near_an_unnamed_corner_does_not_name_the_turn(destination, end):
    graph = VenueGraph(_venue())
    texts = _turn_texts(graph, destination, [(0, 0), (0, 10), end])
    assert texts == ["In 6 metres, turn right.", "Turn right now."]
    steps = route_instructions(graph, graph.route("S", destination), goal_ref=destination)
    assert [s.text for s in steps if s.kind == "turn"] == ["In 10 metres, turn right."]


def test_a_poi_the_author_tied_to_the_corner_names_it():
    graph = VenueGraph(_venue(landmark="reading"))
    texts = _turn_texts(graph, "far", [(0, 0), (0, 10), (10, 10)])
    assert texts == ["In 6 metres, turn right at Reading room.", "Turn right now at Reading room."]
    steps = route_instructions(graph, graph.route("S", "far"), goal_ref="far")
    assert [s.text for s in steps if s.kind == "turn"] == ["In 10 metres, turn right at Reading room."]


def test_a_landmark_that_is_no_poi_is_an_error():
    problems = validate_venue(_venue(landmark="nowhere"))
    assert [(p.severity, p.code) for p in problems if "landmark" in p.message] == [("error", "unknown-ref")]
    assert not [p for p in validate_venue(_venue(landmark="reading")) if "landmark" in p.message]


def test_the_landmark_survives_a_save_and_load(tmp_path):
    from runtime.venue.loader import load_venue
    from runtime.venue.writer import save_venue

    venue = _venue(landmark="reading")
    path = save_venue(venue, tmp_path / "venue.yaml")
    assert load_venue(path).node("A") == replace(venue.node("A"))
