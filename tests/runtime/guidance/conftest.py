"""A small hand-built venue for the guidance tests.

    W(-8,10) ---- J "Hall" (0,10) ---- E(10,10)   Cafe (destination) at (10, 10.6)
                       |
                       |   desk (0.8, 5) right of the tape walking north
                       |
                    S (0,0)                          N (0,20) above J, Garden at (0, 20.5)
"""

from __future__ import annotations

import pytest

from runtime.venue.graph import VenueGraph
from runtime.venue.model import Edge, EdgeMessages, Landmark, Node, Poi, Venue


@pytest.fixture(scope="module")
def hall() -> VenueGraph:
    venue = Venue(
        id="hall", name="Hall",
        nodes=(Node("S", 0, 0, "end", "Start"), Node("J", 0, 10, "junction", "Hall"), Node("E", 10, 10, "end"),
               Node("W", -8, 10, "end"), Node("N", 0, 20, "end")),
        edges=(Edge("s_j", "S", "J", messages=EdgeMessages("Hall ahead.", "Back to the start.")),
               Edge("j_e", "J", "E", messages=EdgeMessages("East corridor, towards the cafe.")),
               Edge("j_w", "J", "W"), Edge("j_n", "J", "N")),
        landmarks=(Landmark("m_j", "aruco", 0.0, 9.5, dictionary="DICT_4X4_50", marker_id=0, text="Hall junction."),
                   Landmark("m_quiet", "aruco", 0.0, 2.0, dictionary="DICT_4X4_50", marker_id=1)),
        pois=(Poi("cafe", "Cafe", 10.0, 10.6, side="left", radius_m=3.0, destination=True),
              Poi("desk", "Ticket desk", 0.8, 5.0, "Audio guides here.", side="right", radius_m=2.0),
              Poi("poster", "Poster", 5.0, 9.3, side="right", radius_m=2.0),
              Poi("garden", "Garden", 0.0, 20.5, side="ahead", destination=True),
              Poi("shed", "Shed", -7.0, 12.0, side="right", radius_m=1.0)),
    )
    return VenueGraph(venue)


@pytest.fixture(scope="module")
def zigzag() -> VenueGraph:
    """S(0,0) -> A(0,10) right -> B(3,10) left -> C(3,20): two turns 3 m apart."""
    venue = Venue(
        id="zigzag", name="Zigzag",
        nodes=(Node("S", 0, 0, "end"), Node("A", 0, 10, "corner"), Node("B", 3, 10, "corner"), Node("C", 3, 20, "end")),
        edges=(Edge("sa", "S", "A"), Edge("ab", "A", "B"), Edge("bc", "B", "C")),
        pois=(Poi("top", "Top", 3.0, 20.0, side="ahead", destination=True),),
    )
    return VenueGraph(venue)
