"""GeoJSON of a venue with levels (issue 22): a ``level`` property on every feature (as IMDF does),
connectors as features, one level's export on its own, and a clear refusal to import several levels."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from authoring.errors import GeoJsonError
from authoring.geojson import venue_to_geojson
from authoring.geojson_import import geojson_to_venue
from runtime.cli import main
from runtime.venue.loader import load_venue

VENUES = Path(__file__).resolve().parents[2] / "venues"


def test_every_feature_names_its_level_and_the_connectors_are_features():
    v = load_venue(VENUES / "civic-library")
    data = venue_to_geojson(v)
    props = [f["properties"] for f in data["features"]]
    assert all(p["level"] in ("0", "1") for p in props)
    by_id = {p["id"]: p for p in props}
    assert by_id["lift_1"]["level"] == "1" and by_id["lift_1"]["level_ordinal"] == 1
    assert by_id["entrance_lobby"]["level"] == "0" and by_id["reading_room"]["level"] == "1"
    stairs = next(f for f in data["features"] if f["properties"]["id"] == "stairs")
    assert stairs["geometry"]["type"] == "LineString" and stairs["properties"]["levels"] == ["0", "1"]
    assert stairs["properties"]["steps"] == 18 and {"lift@lift_0", "lift@lift_1"} <= set(by_id)
    assert [lv["id"] for lv in data["arianna"]["levels"]] == ["0", "1"]


def test_a_one_floor_export_is_unchanged():
    data = venue_to_geojson(load_venue(VENUES / "demo-museum"))
    assert "levels" not in data["arianna"]
    assert not any("level" in f["properties"] for f in data["features"])


def test_one_level_exports_alone_and_imports_back_as_that_floor(tmp_path):
    out = tmp_path / "first.geojson"
    assert main(["export", "civic-library", "--geojson", str(out), "--level", "1"]) == 0
    data = json.loads(out.read_text())
    assert {f["properties"]["level"] for f in data["features"] if f["properties"]["kind"] != "connector"} == {"1"}
    floor = geojson_to_venue(data, "first-floor")
    assert {n.id for n in floor.nodes} == {"stairs_1", "landing", "lift_1", "reading", "maps_end", "escalator_1"}
    assert main(["export", "civic-library", "--geojson", str(tmp_path / "x.geojson"), "--level", "7"]) == 2


def test_importing_several_levels_is_refused_with_what_to_do():
    with pytest.raises(GeoJsonError, match="2 levels") as info:
        geojson_to_venue(venue_to_geojson(load_venue(VENUES / "civic-library")), "both")
    assert "--level" in info.value.hint
