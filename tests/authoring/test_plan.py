"""GeoJSON plans (issue 21): the real mall map of the indoor-location competition is read in the right
coordinate system, lines up with the floor's own image and size, and starts a venue to trace over."""

from __future__ import annotations

import copy
import json
import math
from pathlib import Path

import numpy as np
import pytest

from authoring.errors import GeoJsonError
from authoring.geojson import LocalFrame, read_geojson
from authoring.geojson_import import geojson_to_venue
from authoring.plan import MERCATOR_R_M, plan_origin, read_plan, unit_at
from runtime.cli import main
from runtime.venue.loader import check_venue
from runtime.venue.model import GeoRef

SITE = Path(__file__).resolve().parents[2].parent / "shared" / "data" / "indoor-location-site1"
needs_site = pytest.mark.skipif(not (SITE / "geojson_map.json").is_file(), reason="../shared/data/indoor-location-site1 is not here")


def _mall():
    data = read_geojson(SITE / "geojson_map.json")
    return data, read_plan(data, plan_origin(data))


@needs_site
def test_the_mall_map_is_degrees_although_its_geometries_link_to_web_mercator():
    data, plan = _mall()
    assert plan.crs == "WGS84" and "sr-org/6928" in plan.note and "read as degrees" in plan.note
    info = json.loads((SITE / "floor_info.json").read_text())["map_info"]
    x0, y0, x1, y1 = plan.bounds
    assert (x0, y0) == pytest.approx((0.0, 0.0), abs=0.01)  # the origin is the south-west corner of the data
    assert x1 - x0 == pytest.approx(info["width"], rel=0.005) and y1 - y0 == pytest.approx(info["height"], rel=0.005)
    assert len(plan.rings) == 174 and len(plan.units) == 172  # 173 features, the floor outline is not a unit
    assert {"STARBUCKS COFFEE", "UNIQLO", "CHOW&RAY", "adidas"} <= {u.name for u in plan.units}


@needs_site
def test_the_floor_image_placed_by_floor_info_covers_the_same_shops_as_the_map():
    import cv2

    _data, plan = _mall()
    image = cv2.imread(str(SITE / "floor_image.png"), cv2.IMREAD_UNCHANGED)
    height, width = image.shape[:2]
    info = json.loads((SITE / "floor_info.json").read_text())["map_info"]
    ppm = width / info["width"]
    drawn = np.zeros((height, width), np.uint8)
    for unit in plan.units:
        cv2.fillPoly(drawn, [np.array([[x * ppm, (info["height"] - y) * ppm] for x, y in unit.outline], np.int32)], 1)
    dark = (image[:, :, :3] < 60).all(axis=2)
    shops = (image[:, :, 3] > 128) & ~dark  # the plan's filled units (the outer wall is drawn black)
    iou = (shops & (drawn > 0)).sum() / (shops | (drawn > 0)).sum()
    assert iou > 0.9, iou


@needs_site
def test_the_recorded_walks_stay_out_of_the_shops():
    _data, plan = _mall()
    waypoints = []
    for walk in sorted((SITE / "path_data_files").glob("*.txt"))[:8]:
        for line in walk.read_text(encoding="utf-8", errors="replace").splitlines():
            parts = line.split("\t")
            if len(parts) >= 4 and parts[1] == "TYPE_WAYPOINT":
                waypoints.append((float(parts[2]), float(parts[3])))
    assert len(waypoints) > 20
    uniqlo = next(u for u in plan.units if u.name == "UNIQLO")
    assert unit_at(plan, *uniqlo.centre) == uniqlo  # the test below can see a walk inside a shop
    inside = [w for w in waypoints if unit_at(plan, *w) is not None]
    assert len(inside) <= 0.05 * len(waypoints), inside


def _square(coords_crs=None, top_crs=None, scale=1.0, at=(0.0, 0.0)):
    ring = [[at[0], at[1]], [at[0] + scale, at[1]], [at[0] + scale, at[1] + scale], [at[0], at[1] + scale], [at[0], at[1]]]
    geom = {"type": "Polygon", "coordinates": [ring]}
    if coords_crs:
        geom["crs"] = coords_crs
    data = {"type": "FeatureCollection", "features": [{"type": "Feature", "properties": {"name": "Shop"}, "geometry": geom}]}
    if top_crs:
        data["crs"] = top_crs
    return data


def test_web_mercator_is_converted_exactly():
    lon, lat = 12.4680, 41.8530
    x = math.radians(lon) * MERCATOR_R_M
    y = MERCATOR_R_M * math.log(math.tan(math.pi / 4 + math.radians(lat) / 2))
    data = _square(top_crs={"type": "name", "properties": {"name": "urn:ogc:def:crs:EPSG::3857"}}, scale=20.0, at=(x, y))
    plan = read_plan(data, GeoRef(lat, lon, 0.0))
    assert plan.crs == "Web Mercator"
    x0, y0, x1, y1 = plan.bounds
    assert (x0, y0) == pytest.approx((0.0, 0.0), abs=0.01)
    lon1 = math.degrees((x + 20.0) / MERCATOR_R_M)  # the far corner, by the inverse projection written out
    lat1 = math.degrees(2 * math.atan(math.exp((y + 20.0) / MERCATOR_R_M)) - math.pi / 2)
    assert (x1, y1) == pytest.approx(LocalFrame(GeoRef(lat, lon, 0.0)).to_venue(lon1, lat1), abs=0.002)
    k = math.cos(math.radians(lat))  # 20 Mercator metres are about 20 cos(lat) metres on the ground
    assert (x1 - x0, y1 - y0) == pytest.approx((20 * k, 20 * k), rel=5e-3)


@pytest.mark.parametrize(("data", "message"), [
    (_square(top_crs={"type": "name", "properties": {"name": "urn:ogc:def:crs:EPSG::32633"}}, scale=30, at=(4e5, 4.5e6)), "cannot place"),
    (_square(scale=30, at=(4e5, 4.5e6)), "not WGS84"),
    ({"type": "FeatureCollection", "features": []}, "no polygons"),
    ({"type": "Topology"}, "not a FeatureCollection"),
])
def test_a_plan_it_cannot_place_is_refused_clearly(data, message):
    with pytest.raises(GeoJsonError, match=message):
        read_plan(data, GeoRef(45.0, 9.0))


def test_wgs84_needs_the_venue_geo_reference_and_local_metres_do_not():
    with pytest.raises(GeoJsonError, match="no geo-reference"):
        read_plan(_square(scale=0.001, at=(9.0, 45.0)), None)
    local = _square(scale=5.0)
    local["arianna"] = {"frame": "local-metres"}
    plan = read_plan(local, None)
    assert plan.bounds == (0.0, 0.0, 5.0, 5.0) and plan.units[0].name == "Shop" and plan.units[0].centre == (2.5, 2.5)


@needs_site
def test_import_geojson_starts_a_venue_with_the_mall_map_as_its_plan(tmp_path, capsys):
    out = tmp_path / "mall"
    assert main(["import-geojson", str(SITE / "geojson_map.json"), "--out", str(out), "--name", "Mall"]) == 0
    said = capsys.readouterr().out
    assert "172 named units" in said and "read as WGS84" in said and "trace the tapes" in said
    venue, problems = check_venue(out)
    assert [u.file for u in venue.underlays] == ["plans/geojson_map.geojson"]
    assert (out / "plans" / "geojson_map.geojson").read_bytes() == (SITE / "geojson_map.json").read_bytes()
    assert venue.geo == GeoRef(30.292467, 120.07416, 0.0)
    assert [p.code for p in problems] == ["no-tape"]  # the tapes are traced next, in the editor
    text = (out / "venue.yaml").read_text()
    assert "nodes:" not in text and "pois:" not in text  # empty sections are not written: the first additions are pure


@needs_site
def test_geojson_to_venue_takes_lines_beside_polygons():
    data = copy.deepcopy(read_geojson(SITE / "geojson_map.json"))
    data["features"].append({"type": "Feature", "properties": {}, "geometry": {"type": "LineString", "coordinates": [
        [120.0750, 30.2930], [120.0755, 30.2930]]}})
    venue = geojson_to_venue(data, "mall")
    assert len(venue.edges) == 1 and venue.edges[0].id == "e1"
    length = math.dist((venue.nodes[0].x_m, venue.nodes[0].y_m), (venue.nodes[1].x_m, venue.nodes[1].y_m))
    assert length == pytest.approx(0.0005 * 111_320 * math.cos(math.radians(30.293)), rel=0.01)  # 0.0005 deg of longitude
