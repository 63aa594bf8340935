"""Saving venues: round-trip of every bundled venue, stable order, atomic with a .bak."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest
import yaml

from runtime.venue.loader import load_venue
from runtime.venue.model import Edge, EdgeMessages, GeoRef, Node, Poi, Venue
from runtime.venue.writer import save_venue, venue_to_dict, venue_to_yaml
VENUES_DIR = Path(__file__).resolve().parents[3] / "venues"

BUNDLED = sorted(p.parent.name for p in VENUES_DIR.glob("*/venue.yaml"))


def test_the_three_bundled_venues_exist():
    assert {"roma-tre-lab", "farm-cultural-park", "demo-museum"} <= set(BUNDLED)


@pytest.mark.parametrize("name", BUNDLED)
def test_bundled_venue_round_trips(name: str, tmp_path: Path):
    venue = load_venue(VENUES_DIR / name)
    written = save_venue(venue, tmp_path / name)
    assert written == tmp_path / name / "venue.yaml"
    again = load_venue(tmp_path / name)
    assert again == venue
    save_venue(again, tmp_path / name)
    assert written.read_text() == venue_to_yaml(venue)  # stable: saving twice gives the same text
    assert (tmp_path / name / "venue.yaml.bak").read_text() == written.read_text()


def test_key_order_is_stable_and_documented():
    d = venue_to_dict(load_venue(VENUES_DIR / "farm-cultural-park"))
    assert list(d) == ["format", "id", "name", "description", "units", "geo", "tape",
                       "nodes", "edges", "landmarks", "pois"]
    assert list(d["nodes"][0]) == ["id", "x", "y", "kind", "name"]
    assert list(d["landmarks"][0])[:4] == ["id", "kind", "dictionary", "marker_id"]


def test_odd_values_survive_a_round_trip(tmp_path: Path):
    venue = Venue(
        id="odd", name="Caffè «Ñandú» 2024", description="line one\nline two: with a colon",
        geo=GeoRef(-33.8688, 151.2093, 359.5),
        nodes=(Node("a", 0.1 + 0.2, -1e-7, "end", "yes"), Node("b", 12345.678901234, 0.0, "end", "null")),
        edges=(Edge("ab", "a", "b", points=((3.0, 1e-3),), colors=("red", "white"), bidirectional=False,
                    environment="outdoor", surface="gravel", messages=EdgeMessages("on", "")),),
        pois=(Poi("p", "123", 5.0, 0.0, description="'quoted' \"both\"", edge="ab", offset_m=5.0,
                  side="ahead", radius_m=2.5, category="x", destination=True, audio="audio/p.ogg"),),
    )
    save_venue(venue, tmp_path / "odd" / "venue.yaml")
    again = load_venue(tmp_path / "odd")
    assert dataclasses.replace(again, pois=()) == dataclasses.replace(venue, pois=())
    (p,) = again.pois
    assert (p.name, p.description, p.edge, p.offset_m) == ("123", "'quoted' \"both\"", "ab", 5.0)
    assert p.audio == "audio/p.ogg"


def test_save_keeps_the_previous_version_as_bak(tmp_path: Path):
    venue = load_venue(VENUES_DIR / "roma-tre-lab")
    path = tmp_path / "lab" / "venue.yaml"
    save_venue(venue, path)
    first = path.read_text()
    save_venue(dataclasses.replace(venue, name="Renamed lab"), path)
    assert (tmp_path / "lab" / "venue.yaml.bak").read_text() == first
    assert yaml.safe_load(path.read_text())["name"] == "Renamed lab"
    assert sorted(p.name for p in path.parent.iterdir()) == ["venue.yaml", "venue.yaml.bak"]
