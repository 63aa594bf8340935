"""GeoJSON import never lets anything but the project's own errors out, whatever it is fed (issue 9).

Random JSON documents, mutated copies of a bundled venue's export, random bytes through the file
reader, and the command itself; a venue that imports cleanly must also validate and save. Hypothesis
runs derandomized with a bounded number of examples, so the tests are fast and repeatable.
"""

from __future__ import annotations

import copy
import json
import math
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from authoring.geojson import read_geojson, venue_to_geojson
from authoring.geojson_import import geojson_to_venue
from runtime.cli import main
from runtime.errors import AriannaError
from runtime.venue.loader import find_venue, load_venue, read_venue
from runtime.venue.validate import validate_venue
from runtime.venue.writer import save_venue
from tests.fuzz_helpers import doc_paths

FUZZ = settings(max_examples=60, derandomize=True, deadline=2000,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large,
                                       HealthCheck.function_scoped_fixture])
EXPORT = venue_to_geojson(load_venue(find_venue("demo-museum")))

numbers = st.one_of(st.integers(-10**6, 10**6), st.floats(allow_nan=True, allow_infinity=True),
                    st.integers(min_value=10**300, max_value=10**400), st.floats(-50, 50))
scalars = st.one_of(st.none(), st.booleans(), numbers, st.text(max_size=12),
                    st.sampled_from(["Feature", "FeatureCollection", "LineString", "MultiLineString", "Point",
                                     "Polygon", "aruco", "qr", "poi", "node", "local-metres", "WGS84", "junction",
                                     "blue", "yellow", "DICT_4X4_50"]))
keys = st.one_of(st.text(max_size=8), st.sampled_from(
    ["type", "features", "geometry", "coordinates", "properties", "kind", "id", "name", "arianna", "frame", "geo",
     "lat_deg", "lon_deg", "marker_id", "dictionary", "payload", "left_color", "right_color", "node_kind"]))
json_docs = st.recursive(scalars, lambda kids: st.one_of(st.lists(kids, max_size=5),
                                                          st.dictionaries(keys, kids, max_size=5)), max_leaves=30)


def _import(data, tmp_path: Path | None = None) -> None:
    """Import, and when it works validate and save it: the path `arianna import-geojson` takes."""
    try:
        venue = geojson_to_venue(data, "fuzz", source="fuzz.geojson")
    except AriannaError as exc:
        assert exc.message  # a clear message, never an empty one
        return
    problems = validate_venue(venue)
    assert all(p.severity in ("error", "warning") for p in problems)
    if tmp_path is not None and not any(p.severity == "error" for p in problems):
        save_venue(venue, tmp_path / "v" / "venue.yaml")
        again, problems = read_venue(tmp_path / "v")
        assert again is not None, [str(p) for p in problems]


@FUZZ
@given(json_docs)
def test_random_json_documents(doc):
    if isinstance(doc, dict):
        _import(doc)
    _import({"type": "FeatureCollection", "features": [doc]})


@FUZZ
@given(st.data())
def test_mutated_exports(tmp_path, data):
    doc = copy.deepcopy(EXPORT)
    for _ in range(data.draw(st.integers(1, 4))):
        paths = [p for p in doc_paths(doc) if p]
        path = data.draw(st.sampled_from(paths))
        parent = doc
        for key in path[:-1]:
            parent = parent[key]
        action = data.draw(st.sampled_from(["replace", "delete", "duplicate", "number"]))
        if action == "replace":
            parent[path[-1]] = data.draw(json_docs)
        elif action == "number":
            parent[path[-1]] = data.draw(numbers)
        elif action == "delete":
            del parent[path[-1]]
        elif isinstance(parent, list):
            parent.append(copy.deepcopy(parent[path[-1]]))
    _import(doc, tmp_path)


@FUZZ
@given(st.binary(max_size=400))
def test_random_bytes_through_the_reader(tmp_path, data):
    f = tmp_path / "x.geojson"
    f.write_bytes(data)
    try:
        _import(read_geojson(f))
    except AriannaError as exc:
        assert exc.message


def test_the_bundled_export_imports_validates_and_saves(tmp_path):
    _import(copy.deepcopy(EXPORT), tmp_path)
    venue, _ = read_venue(tmp_path / "v")
    assert venue is not None and len(venue.edges) == len(load_venue(find_venue("demo-museum")).edges)


def test_non_finite_and_huge_coordinates_are_named(tmp_path):
    for bad in ([math.nan, 0.0], [1e308 * 10, 0.0], [0.0, -math.inf]):
        doc = {"type": "FeatureCollection", "arianna": {"frame": "local-metres"},
               "features": [{"type": "Feature", "properties": {},
                             "geometry": {"type": "LineString", "coordinates": [[0, 0], bad]}}]}
        with pytest.raises(AriannaError, match="feature 0"):
            geojson_to_venue(doc, "x")


def test_a_file_over_the_size_limit_is_refused_with_a_message(tmp_path, capsys):
    big = tmp_path / "big.geojson"
    big.write_text(json.dumps(EXPORT) + " " * 2000)
    with pytest.raises(AriannaError, match="limit"):
        read_geojson(big, max_bytes=1000)
    assert main(["import-geojson", str(tmp_path / "missing.geojson"), "--out", str(tmp_path / "v")]) == 2
    assert "cannot read" in capsys.readouterr().err and not (tmp_path / "v" / "venue.yaml").exists()


def test_a_huge_integer_coordinate_is_named():
    doc = {"type": "FeatureCollection", "arianna": {"frame": "local-metres"},
           "features": [{"type": "Feature", "properties": {},
                         "geometry": {"type": "LineString", "coordinates": [[0, 0], [10**400, 0]]}}]}
    with pytest.raises(AriannaError, match="feature 0"):
        geojson_to_venue(doc, "x")


def test_deeply_nested_json_is_refused_with_a_message(tmp_path):
    f = tmp_path / "deep.geojson"
    f.write_text("[" * 100_000 + "]" * 100_000)
    with pytest.raises(AriannaError):
        read_geojson(f)


def test_a_name_with_a_lone_surrogate_never_gives_an_unloadable_venue(tmp_path):
    doc = json.loads(json.dumps(EXPORT).replace('"name": "Demo Museum"', '"name": "Demo \\ud800 Museum"'))
    try:
        venue = geojson_to_venue(doc, "x")
        save_venue(venue, tmp_path / "v" / "venue.yaml")
    except AriannaError:
        return  # refused with a message: fine
    again, problems = read_venue(tmp_path / "v")
    assert again is not None, [str(p) for p in problems]


def test_finite_but_huge_coordinates_and_numbers_are_named_not_crashes():
    """Found by a longer, randomised run of the mutation fuzz: 1e200 m overflowed shapely's substring
    and GEOS's project; a huge integer size_m overflowed float()."""
    line = {"type": "Feature", "properties": {},
            "geometry": {"type": "LineString", "coordinates": [[0, 0], [1e200, 0]]}}
    doc = {"type": "FeatureCollection", "arianna": {"frame": "local-metres"}, "features": [line]}
    with pytest.raises(AriannaError, match="feature 0.*within"):
        geojson_to_venue(doc, "x")
    doc = copy.deepcopy(EXPORT)
    marker = next(f for f in doc["features"] if f["properties"].get("kind") == "aruco")
    marker["properties"]["size_m"] = 10**400
    with pytest.raises(AriannaError, match="too large|out of range|int too large"):
        geojson_to_venue(doc, "x")
