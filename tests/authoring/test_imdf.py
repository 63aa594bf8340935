"""IMDF export (issue 22): the archive of civic-library checked against the IMDF 1.0.0 structure
(required files, feature types, geometry types, every property key of each type and the ones
that may not be null, UUID ids stable across exports, every reference resolving), and the
clear refusals (no geo-reference, no address, no category), each exit 2."""

from __future__ import annotations

import json
import shutil
import uuid
import zipfile
from pathlib import Path

import pytest

from authoring.imdf import FILES, amenity_category
from runtime.cli import main

VENUES_DIR = Path(__file__).resolve().parents[2] / "venues"
ORIGIN = (41.8902, 12.4922)
ADDRESS = ["--category", "communitycenter", "--address", "1 Piazza della Biblioteca", "--locality", "Roma",
           "--country", "IT", "--province", "IT-RM"]

#: IMDF 1.0.0: feature type -> (geometry types allowed, every property key, keys that may not be null)
SPEC = {
    "address": ((None,), {"address", "unit", "locality", "province", "country", "postal_code", "postal_code_ext",
                          "postal_code_vanity"}, {"address", "locality", "country"}),
    "venue": (("Polygon", "MultiPolygon"), {"category", "restriction", "name", "alt_name", "hours", "phone", "website",
                                             "display_point", "address_id"}, {"category", "name", "display_point", "address_id"}),
    "level": (("Polygon", "MultiPolygon"), {"category", "restriction", "outdoor", "ordinal", "name", "short_name",
                                             "display_point", "address_id", "building_ids"}, {"category", "outdoor", "ordinal", "name"}),
    "unit": (("Polygon", "MultiPolygon"), {"category", "restriction", "accessibility", "name", "alt_name", "level_id",
                                            "display_point"}, {"category", "level_id"}),
    "opening": (("LineString",), {"category", "accessibility", "access_control", "door", "name", "alt_name",
                                  "display_point", "level_id"}, {"category", "level_id"}),
    "amenity": (("Point",), {"category", "accessibility", "name", "alt_name", "hours", "phone", "website", "unit_ids",
                             "address_id", "correlation_id"}, {"category", "unit_ids"}),
    "relationship": ((None, "Point", "LineString", "Polygon"), {"category", "direction", "origin", "intermediary",
                                                                "destination", "hours"}, {"category", "direction"}),
    "detail": (("LineString", "MultiLineString"), {"level_id"}, {"level_id"}),
}


#: the IMDF 1.0.0 AMENITY-CATEGORY values the exporter may write (OGC 20-094, Categories: the list
#: runs from "amphitheater" to "yoga"; "seating" is new in 1.0.0 per its CHANGELOG, "unspecified"
#: is a value of the list itself, not a placeholder)
SPEC_AMENITY_CATEGORIES = {"atm", "eatingdrinking", "elevator", "entry", "escalator", "exhibit", "firstaid", "foodservice",
                           "information", "landmark", "ramp", "restroom", "seating", "stairs", "unspecified"}


def _library_with_geo(tmp_path: Path) -> Path:
    folder = tmp_path / "civic-library"
    shutil.copytree(VENUES_DIR / "civic-library", folder)
    text = (folder / "venue.yaml").read_text()
    (folder / "venue.yaml").write_text(text.replace("units: metres\n", f"units: metres\ngeo: {{lat_deg: {ORIGIN[0]}, "
                                                                         f"lon_deg: {ORIGIN[1]}, bearing_deg: 20.0}}\n", 1))
    return folder


def _export(folder: Path, out: Path, capsys) -> dict[str, dict]:
    assert main(["export", str(folder), "--imdf", str(out), *ADDRESS]) == 0
    assert "IMDF 1.0.0" in capsys.readouterr().out
    with zipfile.ZipFile(out) as z:
        assert sorted(z.namelist()) == sorted(FILES)
        return {name: json.loads(z.read(name)) for name in z.namelist()}


def _positions(geometry: dict) -> list[list[float]]:
    coords, out = geometry["coordinates"], []

    def walk(c):
        if isinstance(c[0], (int, float)):
            out.append(c)
        else:
            for x in c:
                walk(x)

    walk(coords)
    return out


def _ring_area(ring: list[list[float]]) -> float:
    return sum(x0 * y1 - x1 * y0 for (x0, y0), (x1, y1) in zip(ring, ring[1:])) / 2


def test_civic_library_as_imdf_has_every_file_type_key_and_reference(tmp_path, capsys):
    files = _export(_library_with_geo(tmp_path), tmp_path / "library.zip", capsys)
    manifest = files["manifest.json"]
    assert manifest["version"] == "1.0.0" and manifest["language"] == "en" and manifest["created"].endswith("Z")
    assert all(e.startswith("imdf:extension:") for e in manifest["extensions"])
    by_id: dict[str, dict] = {}
    for name, data in files.items():
        if name == "manifest.json":
            continue
        ftype = name.removesuffix(".geojson")
        geometries, keys, required = SPEC[ftype]
        assert data["type"] == "FeatureCollection" and data["features"], name
        for f in data["features"]:
            assert f["type"] == "Feature" and f["feature_type"] == ftype
            assert str(uuid.UUID(f["id"])) == f["id"] and f["id"] not in by_id  # a UUID, unique in the archive
            by_id[f["id"]] = f
            geometry = f["geometry"]
            assert (geometry["type"] if geometry else None) in geometries, (ftype, geometry)
            assert keys <= set(f["properties"]), (ftype, keys - set(f["properties"]))
            assert all(f["properties"][k] is not None for k in required), (ftype, f["properties"])
            for label in ("name", "alt_name", "short_name"):
                value = f["properties"].get(label)
                assert value is None or (isinstance(value, dict) and value and all(
                    isinstance(k, str) and isinstance(v, str) and v for k, v in value.items())), (ftype, label, value)
            if geometry:
                for lon, lat in _positions(geometry):  # WGS84, at the library (a few tens of metres from its origin)
                    assert abs(lat - ORIGIN[0]) < 0.001 and abs(lon - ORIGIN[1]) < 0.001
                if geometry["type"] == "Polygon":
                    ring = geometry["coordinates"][0]
                    assert ring[0] == ring[-1] and _ring_area(ring) > 0  # closed, counter-clockwise (RFC 7946)

    def of(ftype):
        return [f for f in by_id.values() if f["feature_type"] == ftype]

    levels = {f["id"]: f["properties"] for f in of("level")}
    assert sorted((p["ordinal"], p["name"]["en"]) for p in levels.values()) == [(0, "Ground floor"), (1, "First floor")]
    units = {f["id"]: f for f in of("unit")}
    for f in of("unit") + of("opening") + of("detail"):
        assert f["properties"]["level_id"] in levels
    for f in of("amenity"):
        assert f["properties"]["unit_ids"] and set(f["properties"]["unit_ids"]) <= set(units)
    assert of("venue")[0]["properties"]["address_id"] == of("address")[0]["id"]
    for f in of("relationship"):
        for end in ("origin", "destination"):
            ref = f["properties"][end]
            assert by_id[ref["id"]]["feature_type"] == ref["feature_type"]
    # the POIs, each on its level's unit, categories by the table (Toilets by its name: its category is "service")
    pois = {f["properties"]["name"]["en"]: f for f in of("amenity") if f["properties"]["correlation_id"] is None}
    assert set(pois) == {"Information desk", "Toilets", "Reading room desks", "Map room"}
    assert pois["Toilets"]["properties"]["category"] == "restroom"
    assert pois["Map room"]["properties"]["category"] == "exhibit"
    level_of_unit = {uid: u["properties"]["level_id"] for uid, u in units.items()}
    assert levels[level_of_unit[pois["Map room"]["properties"]["unit_ids"][0]]]["ordinal"] == 1
    # the connectors: the lift between its two doors, the stairs both ways, the up escalator one way
    rel = {f["properties"]["category"]: f["properties"] for f in of("relationship")}
    assert set(rel) == {"elevator", "stairs", "escalator"}
    assert rel["escalator"]["direction"] == "directed" and rel["stairs"]["direction"] == "undirected"
    assert rel["stairs"]["arianna_connector"]["steps"] == 18
    up = [by_id[rel["escalator"][end]["id"]]["properties"]["level_id"] for end in ("origin", "destination")]
    assert [levels[lid]["ordinal"] for lid in up] == [0, 1]
    lift_doors = [f for f in of("amenity") if f["properties"]["category"] == "elevator"]
    assert len(lift_doors) == 2 and len({f["properties"]["correlation_id"] for f in lift_doors}) == 1
    assert sorted(f["properties"]["name"]["en"] for f in lift_doors) == ["The lift, First floor", "The lift, Ground floor"]
    stairs_ends = [f for f in of("amenity") if f["properties"]["category"] == "stairs"]  # the foot and the top
    assert len(stairs_ends) == 2 and len({f["properties"]["correlation_id"] for f in stairs_ends}) == 1
    assert {levels[level_of_unit[f["properties"]["unit_ids"][0]]]["ordinal"] for f in stairs_ends} == {0, 1}
    assert {f["properties"]["category"] for f in of("amenity")} <= SPEC_AMENITY_CATEGORIES
    assert len(of("detail")) == 11  # every tape


def test_ids_are_the_same_every_export_and_the_zip_is_replaced_whole(tmp_path, capsys):
    folder = _library_with_geo(tmp_path)
    out = tmp_path / "out" / "library.zip"
    first = _export(folder, out, capsys)
    second = _export(folder, out, capsys)
    ids = lambda files: sorted(f["id"] for n, d in files.items() if n != "manifest.json" for f in d["features"])  # noqa: E731
    assert ids(first) == ids(second)
    assert sorted(p.name for p in out.parent.iterdir()) == ["library.zip"]  # no temporary file left beside it
    with zipfile.ZipFile(out) as z:  # regular files, readable once unzipped (a web server serves them)
        assert {oct(info.external_attr >> 16) for info in z.infolist()} == {"0o100644"}
    # another venue id gives other ids
    text = (folder / "venue.yaml").read_text()
    (folder / "venue.yaml").write_text(text.replace("id: civic-library", "id: civic-library-2", 1))
    assert not set(ids(first)) & set(ids(_export(folder, tmp_path / "other.zip", capsys)))


def test_a_venue_without_geo_reference_address_or_category_is_refused(tmp_path, capsys):
    out = tmp_path / "x.zip"
    assert main(["export", "civic-library", "--imdf", str(out), *ADDRESS]) == 2
    said = capsys.readouterr().err
    assert "has no geo-reference" in said and "lat_deg" in said and not out.exists()
    folder = _library_with_geo(tmp_path)
    assert main(["export", str(folder), "--imdf", str(out), "--category", "communitycenter"]) == 2
    assert "postal address" in capsys.readouterr().err
    assert main(["export", str(folder), "--imdf", str(out), *ADDRESS[2:]]) == 2
    assert "needs its category" in capsys.readouterr().err
    assert main(["export", str(folder), "--imdf", str(out), *ADDRESS[:-4], "--country", "Italy"]) == 2
    assert "ISO 3166-1" in capsys.readouterr().err and not out.exists()


def test_the_summary_names_only_what_this_venue_has_that_imdf_lacks(tmp_path, capsys):
    import yaml

    library = _library_with_geo(tmp_path)
    assert main(["export", str(library), "--imdf", str(tmp_path / "library.zip"), *ADDRESS]) == 0
    said = capsys.readouterr().out
    assert "not in IMDF: markers, spoken texts, stairs' steps and handrails" in said
    folder = tmp_path / "one-floor"  # the library without levels, connectors and markers: nothing of that is said
    src = yaml.safe_load((library / "venue.yaml").read_text())
    for key in ("levels", "connectors", "landmarks"):
        src.pop(key)
    for item in src["nodes"] + src["pois"]:
        item.pop("level", None)
    src["nodes"] = [n for n in src["nodes"] if n["id"] in {"entrance", "lobby", "desk", "toilets_end", "lift_0", "stairs_0",
                                                           "escalator_0"}]
    src["edges"] = [e for e in src["edges"] if e["from"] in {n["id"] for n in src["nodes"]} and e["to"] in {n["id"] for n in src["nodes"]}]
    src["pois"] = [p for p in src["pois"] if p.get("edge") in {e["id"] for e in src["edges"]} or "edge" not in p]
    folder.mkdir()
    (folder / "venue.yaml").write_text(yaml.safe_dump(src, sort_keys=False))
    assert main(["export", str(folder), "--imdf", str(tmp_path / "one.zip"), *ADDRESS]) == 0
    said = capsys.readouterr().out
    assert "not in IMDF: spoken texts, rooms and walls (none in the venue)" in said and "stairs" not in said.split("not in IMDF")[1]


def test_the_help_says_what_does_not_map(capsys):
    with pytest.raises(SystemExit):
        main(["export", "--help"])
    text = capsys.readouterr().out
    assert "Not carried by IMDF" in text and "markers" in text and "spoken texts" in text


def test_the_category_table_writes_only_imdf_amenity_categories():
    from authoring.imdf import AMENITY_CATEGORIES, CONNECTOR_AMENITY

    assert set(AMENITY_CATEGORIES.values()) | set(CONNECTOR_AMENITY.values()) | {"unspecified"} <= SPEC_AMENITY_CATEGORIES


@pytest.mark.parametrize(("category", "name", "expected"), [
    ("exhibition", "Map room", "exhibit"), ("service", "Toilets", "restroom"), ("", "Information desk", "information"),
    ("service", "Cloakroom", "unspecified"), ("Food", "Bar", "foodservice")])
def test_poi_categories_map_by_the_table_then_the_name(category, name, expected):
    assert amenity_category(category, name) == expected
