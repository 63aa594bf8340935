"""GeoJSON: export in local metres or WGS84, import of tapes with junctions, clear errors on bad files."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from authoring.errors import GeoJsonError
from authoring.geojson import LocalFrame, read_geojson, venue_to_geojson
from authoring.geojson_import import geojson_to_venue
from runtime.cli import main
from runtime.venue.loader import load_venue
from runtime.venue.model import GeoRef

VENUES_DIR = Path(__file__).resolve().parents[2] / "venues"  # the bundled venues


def _fc(*features, **top):
    return {"type": "FeatureCollection", "features": list(features), **top}


def _line(coords, **props):
    return {"type": "Feature", "geometry": {"type": "LineString", "coordinates": coords}, "properties": props}


def _point(xy, **props):
    return {"type": "Feature", "geometry": {"type": "Point", "coordinates": xy}, "properties": props}


LOCAL = {"arianna": {"frame": "local-metres"}}


def test_local_frame_round_trips_and_matches_a_known_distance():
    frame = LocalFrame(GeoRef(45.0, 9.0, 30.0))
    assert frame.to_venue(*frame.to_wgs84(12.5, -40.0)) == pytest.approx((12.5, -40.0), abs=1e-6)
    lon, lat = LocalFrame(GeoRef(45.0, 9.0, 0.0)).to_wgs84(0.0, 1000.0)
    assert lon == pytest.approx(9.0) and (lat - 45.0) * 111_131.7 == pytest.approx(1000.0, rel=1e-3)  # 1 deg lat at 45 N


def test_bundled_venue_round_trips_through_geojson():
    venue = load_venue(VENUES_DIR / "farm-cultural-park")
    data = venue_to_geojson(venue)
    assert data["arianna"]["frame"] == "WGS84" and data["arianna"]["venue"] == venue.id
    back = geojson_to_venue(json.loads(json.dumps(data)), venue.id)
    assert {n.id for n in back.nodes} == {n.id for n in venue.nodes}
    for n in venue.nodes:
        assert (back.node(n.id).x_m, back.node(n.id).y_m) == pytest.approx((n.x_m, n.y_m), abs=0.002)
    assert len(back.edges) == len(venue.edges) and len(back.pois) == len(venue.pois)
    assert {(lm.id, lm.marker_id) for lm in back.landmarks} == {(lm.id, lm.marker_id) for lm in venue.landmarks}


def test_lines_meeting_crossing_and_ending_on_each_other_become_junctions():
    data = _fc(
        _line([[0, 0], [10, 0]], id="main", left_color="red", right_color="white"),
        _line([[5, -5], [5, 5]]),  # crosses main at (5, 0)
        _line([[10.1, 0.1], [10, 8], [0, 8]]),  # ends within tolerance of main's end, bends
        _line([[2, 8], [2, 12]]),  # T: starts on the previous line's interior
        _point([5, 0.1], kind="node", id="hub", name="Hub"),
        _point([3, 0.2], kind="aruco", id="m1", size_m=0.1),
        _point([9, 9], kind="poi", name="Cafe", description="coffee"),
        _point([1, 1]),  # no kind: skipped
        **LOCAL,
    )
    v = geojson_to_venue(data, "site")
    hub = v.node("hub")
    assert (hub.x_m, hub.y_m, hub.kind, hub.name) == (5, 0, "junction", "Hub")
    assert sum(1 for e in v.edges if "hub" in (e.from_node, e.to_node)) == 4
    corner = [n for n in v.nodes if (n.x_m, n.y_m) == (10, 0)]
    assert len(corner) == 1 and corner[0].kind == "corner"
    bent = [e for e in v.edges if e.points == ((10.0, 8.0),)]
    assert len(bent) == 1
    t_nodes = [n for n in v.nodes if (n.x_m, n.y_m) == (2, 8)]
    assert len(t_nodes) == 1 and t_nodes[0].kind == "junction"
    assert v.edge_colors(next(e for e in v.edges if e.colors)) == ("red", "white")
    assert v.landmark("m1").marker_id == 0 and v.landmark("m1").size_m == 0.1
    assert v.pois[0].name == "Cafe" and v.pois[0].edge and v.pois[0].side == "right"
    assert len(v.nodes) == 8 and len(v.edges) == 7


def test_plain_wgs84_gets_a_south_west_origin():
    data = _fc(_line([[9.0, 45.0], [9.001, 45.0]]))
    v = geojson_to_venue(data, "site")
    assert v.geo == GeoRef(45.0, 9.0, 0.0)
    assert v.node("n2").x_m == pytest.approx(78.8, abs=0.2) and v.node("n2").y_m == pytest.approx(0, abs=1e-3)


@pytest.mark.parametrize(
    ("data", "message"),
    [
        ({"type": "Topology"}, "expected a FeatureCollection"),
        (_fc(_point([0, 0], kind="poi", name="x")), "no LineString"),
        (_fc({"type": "Feature", "geometry": {"type": "Polygon", "coordinates": []}, "properties": {}}), "Polygon"),
        (_fc(_line([[0, 0]])), "at least two"),
        (_fc(_line([[0, 0], ["a", 1]])), "at least two"),
        (_fc(_line([[0, 0], [500, 300]])), "not WGS84"),
        (_fc(_line([[0, 0], [5, 0]]), _point([1, 0], kind="poi"), **LOCAL), "needs a name"),
        (_fc(_line([[0, 0], [5, 0]]), _point([1, 0], kind="bench"), **LOCAL), "kind 'bench' is unknown"),
        (_fc(_line([[0, 0], [5, 0]], left_color="pink", right_color="blue"), **LOCAL), "tape colors"),
        (_fc(_line([[4e5, 4.5e6], [4e5, 4.5e6 + 9]]), crs={"type": "name", "properties": {"name": "urn:ogc:def:crs:EPSG::32633"}}), "EPSG:4326"),
    ],
)
def test_bad_geojson_gives_a_clear_error(data, message):
    with pytest.raises(GeoJsonError, match=message):
        geojson_to_venue(data, "site")


def test_every_problem_is_listed_in_one_error():
    data = _fc(_line([[0, 0]]), _line([[1, 1]]), {"type": "Nope"})
    with pytest.raises(GeoJsonError, match=r"3 problem\(s\)") as info:
        geojson_to_venue(data, "site")
    assert "feature 0" in str(info.value) and "feature 2" in str(info.value)


def test_file_reading_errors(tmp_path):
    bad = tmp_path / "bad.geojson"
    bad.write_text('{"type": "FeatureCollection",\n "features": [,]}')
    with pytest.raises(GeoJsonError, match="not valid JSON") as info:
        read_geojson(bad)
    assert ":2:" in info.value.where
    big = tmp_path / "big.geojson"
    big.write_text(" " * 2000)
    with pytest.raises(GeoJsonError, match="over the 1000-byte limit"):
        read_geojson(big, max_bytes=1000)
    with pytest.raises(GeoJsonError, match="cannot read"):
        read_geojson(tmp_path / "missing.geojson")


def test_cli_export_then_import_gives_a_valid_venue(tmp_path, capsys):
    out = tmp_path / "dm.geojson"
    assert main(["export", str(VENUES_DIR / "demo-museum"), "--geojson", str(out)]) == 0
    assert main(["import-geojson", str(out), "--out", str(tmp_path / "copy"), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert summary["errors"] == 0 and summary["tapes"] == len(load_venue(VENUES_DIR / "demo-museum").edges)
    assert load_venue(tmp_path / "copy").id == "copy"
    assert main(["import-geojson", str(out), "--out", str(tmp_path / "copy")]) == 2  # exists, no --force
    (tmp_path / "junk.geojson").write_text("[1, 2]")
    assert main(["import-geojson", str(tmp_path / "junk.geojson"), "--out", str(tmp_path / "j")]) == 2
    assert "not a JSON object" in capsys.readouterr().err
