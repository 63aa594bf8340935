"""Stairs entered facing the wrong way (review of issue 22): in civic-library the tape reaches the
top of the stairs heading west and the flight goes down to the east; nothing said to turn round
(8450e8e covered the far end only). Now the walker's heading at the tape end is compared with the
connector's direction of travel, both from the plan."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest

from runtime.guidance.floors import connector_texts, facing_text
from runtime.venue.levelroute import LevelRouter
from runtime.venue.loader import load_venue

VENUE = Path(__file__).resolve().parents[3] / "venues" / "civic-library"


@pytest.fixture(scope="module")
def library():
    return load_venue(VENUE)


def _stairs_leg(venue, start, goal):
    route = LevelRouter(venue).route(start, goal, "avoid-escalators" if start == "entrance" else "shortest")
    (leg,) = [c for c in route.connectors]
    assert leg.connector.id == "stairs"
    return leg


def test_going_down_the_stairs_from_the_top_the_walker_is_told_to_turn_around(library):
    leg = _stairs_leg(library, "maps_end", "entrance")
    first = connector_texts(library, leg)[0]
    assert first == ("Turn around: the stairs go down behind you. The stairs to level 0, Ground floor: "
                     "18 steps down, handrail on your left.")


def test_going_up_they_are_ahead_and_nothing_is_added(library):
    leg = _stairs_leg(library, "entrance", "map_room")
    assert facing_text(library, leg) == ""
    assert connector_texts(library, leg)[0] == "The stairs to level 1, First floor: 18 steps up, handrail on your right."


@pytest.mark.parametrize("y, said", [(8.0, "Turn left: the stairs go down on your left."),
                                     (2.0, "Turn right: the stairs go down on your right.")])
def test_a_tape_reaching_the_top_from_the_side_says_which_side(library, y, said):
    """The upper tape bent to reach the top from the north (heading south: the flight, going east,
    is on the walker's left) or from the south."""
    edges = tuple(dataclasses.replace(e, points=((-11.0, y),)) if e.id == "stairs_landing" else e for e in library.edges)
    venue = dataclasses.replace(library, edges=edges)
    assert facing_text(venue, _stairs_leg(library, "maps_end", "entrance")) == said


def test_a_switchback_stair_whose_ends_overlap_on_the_plan_says_nothing(library):
    nodes = tuple(dataclasses.replace(n, x_m=-5.4) if n.id == "stairs_1" else n for n in library.nodes)
    venue = dataclasses.replace(library, nodes=nodes)
    assert facing_text(venue, _stairs_leg(library, "maps_end", "entrance")) == ""
