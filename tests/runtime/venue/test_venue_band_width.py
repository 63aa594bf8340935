"""A band width per edge (issue 18: "the band width is per venue and per edge"): load, validate, save,
patch, GeoJSON out and in. The runtime's use of it: tests/runtime/fusion/test_pipeline.py and
tests/runtime/vision/test_vision_no_false_tape.py."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import pytest

from authoring.geojson import venue_to_geojson
from authoring.geojson_import import geojson_to_venue
from authoring.errors import GeoJsonError
from runtime.venue.loader import parse_venue
from runtime.venue.roundtrip import patch_venue_text
from runtime.venue.validate import validate_venue
from runtime.venue.writer import venue_to_yaml

GOOD = (Path(__file__).parent / "fixtures" / "good.yaml").read_text(encoding="utf-8")
NARROW = GOOD.replace("  - {id: bc, from: b, to: c}", "  - {id: bc, from: b, to: c, band_width_m: 0.025}")


def _errors(text: str) -> list:
    """The loader's and the validator's errors (as ``arianna validate`` reports them)."""
    venue, problems, broken = parse_venue(text)
    if venue is not None:
        problems = problems + validate_venue(venue, broken=broken)
    return [p for p in problems if p.severity == "error"]


def test_an_edge_has_its_own_band_width_or_the_venues() -> None:
    venue, problems, _ = parse_venue(NARROW)
    assert venue is not None and not [p for p in problems if p.severity == "error"]
    bc, ab = venue.edge("bc"), venue.edge("ab")
    assert bc.band_width_m == 0.025 and ab.band_width_m is None
    assert venue.edge_band_width(bc) == 0.025 and venue.edge_band_width(ab) == 0.05


@pytest.mark.parametrize("value, words", [
    ("0", "outside 0.01 .. 0.5"), ("-0.02", "outside"), ("0.9", "outside"), (".nan", "finite"),
    ("5", "5 centimetres is 0.05"), ("40", "40 centimetres is 0.4"), ("48", "in metres"),
    ("120", "120 millimetres is 0.12"), ("wide", "must be a number"),
])
def test_a_bad_edge_band_width_is_an_error_that_says_where_and_what(value: str, words: str) -> None:
    errors = _errors(GOOD.replace("  - {id: bc, from: b, to: c}", f"  - {{id: bc, from: b, to: c, band_width_m: {value}}}"))
    assert len(errors) == 1, errors
    e = errors[0]
    assert e.element == "bc" and e.line == 14 and words in e.message, e


def test_the_venue_default_says_metres_too() -> None:
    errors = _errors(GOOD.replace("band_width_m: 0.05}", "band_width_m: 5}"))
    assert len(errors) == 1 and "5 centimetres is 0.05" in errors[0].message


def test_it_round_trips_through_the_writer_and_the_patcher() -> None:
    venue, _, _ = parse_venue(NARROW)
    again, problems, _ = parse_venue(venue_to_yaml(venue))
    assert again == venue and "band_width_m: 0.025" in venue_to_yaml(venue)
    plain, _, _ = parse_venue(GOOD)
    text = patch_venue_text(GOOD, plain, venue)  # the author's file, only the changed edge touched
    assert text is not None and parse_venue(text)[0] == venue
    assert [a for a, b in zip(GOOD.splitlines(), text.splitlines()) if a != b] == ["  - {id: bc, from: b, to: c}"]
    back = patch_venue_text(text, venue, replace(venue, edges=tuple(replace(e, band_width_m=None) for e in venue.edges)))
    assert back == GOOD  # and taken off again


def test_it_round_trips_through_geojson() -> None:
    venue, _, _ = parse_venue(NARROW)
    data = json.loads(json.dumps(venue_to_geojson(venue)))
    tapes = {f["properties"]["id"]: f["properties"] for f in data["features"] if f["properties"]["kind"] == "tape"}
    assert tapes["bc"]["band_width_m"] == 0.025 and "band_width_m" not in tapes["ab"]  # the default is not copied
    back = geojson_to_venue(data, venue.id)
    assert {e.id: e.band_width_m for e in back.edges} == {"ab": None, "bc": 0.025, "bd": None}
    tapes_bad = json.loads(json.dumps(data))
    for f in tapes_bad["features"]:
        if f["properties"].get("id") == "bc":
            f["properties"]["band_width_m"] = "2 cm"
    with pytest.raises(GeoJsonError, match="band_width_m '2 cm' must be a number of metres"):
        geojson_to_venue(tapes_bad, venue.id)
