"""Hand-built tape graphs for the map-matching tests."""

from __future__ import annotations

import pytest

from runtime.venue.graph import VenueGraph
from runtime.venue.model import Edge, Node, Venue


@pytest.fixture(scope="module")
def tee() -> VenueGraph:
    """A T: A(0,0) -e1- B(10,0) -e2- C(20,0), and B -e3- D(10,10)."""
    venue = Venue(
        id="tee", name="Tee",
        nodes=(Node("A", 0, 0, "end"), Node("B", 10, 0), Node("C", 20, 0, "end"), Node("D", 10, 10, "end")),
        edges=(Edge("e1", "A", "B"), Edge("e2", "B", "C"), Edge("e3", "B", "D")),
    )
    return VenueGraph(venue)


@pytest.fixture(scope="module")
def ladder() -> VenueGraph:
    """Two parallel tapes 1.2 m apart, P (y=0) and Q (y=1.2), joined only at their far ends."""
    venue = Venue(
        id="ladder", name="Ladder",
        nodes=(Node("P0", 0, 0, "end"), Node("P1", 20, 0, "corner"), Node("Q0", 0, 1.2, "end"),
               Node("Q1", 20, 1.2, "corner")),
        edges=(Edge("P", "P0", "P1"), Edge("Q", "Q0", "Q1"), Edge("R", "P1", "Q1")),
    )
    return VenueGraph(venue)
