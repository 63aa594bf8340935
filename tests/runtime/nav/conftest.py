"""The bundled demo-museum venue, loaded once per test module."""

from __future__ import annotations

import pytest

from runtime.venue.graph import VenueGraph
from runtime.venue.loader import find_venue, load_venue


@pytest.fixture(scope="module")
def museum() -> VenueGraph:
    return VenueGraph(load_venue(find_venue("demo-museum")))
