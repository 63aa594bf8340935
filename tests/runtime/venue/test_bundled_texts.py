"""Bundled venues: a point of interest's description is read whichever way the walker passes it, so it
says no bare side ("the shelf is on the left"): that is false for everyone walking the other way.
(A side with its own reference stays: "a handrail on your right as you go up", "on the right of the
door".) The passing sentence itself says the side, from the direction walked."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from runtime.venue.loader import load_venue

VENUES = sorted((Path(__file__).resolve().parents[3] / "venues").glob("*/venue.yaml"))
BARE_SIDE = re.compile(r"\b(is|are|lies|lie|stands|stand) (on|to) (the|your) (left|right)\b(?![^.]*\b(as you|door)\b)", re.I)


@pytest.mark.parametrize("path", VENUES, ids=lambda p: p.parent.name)
def test_no_poi_description_claims_a_bare_side(path) -> None:
    venue = load_venue(path)
    bad = [(p.id, p.description) for p in venue.pois if BARE_SIDE.search(p.description or "")]
    assert not bad, bad
