"""GeoJSON floor plans: the polygons of rooms, shops and walls drawn under the map, and their named
units offered as POI candidates.

**Which coordinates a file holds** (:func:`plan_crs`). GeoJSON (RFC 7946) is WGS84 longitude,
latitude. Older files name a CRS in a ``crs`` member, at the top or on each geometry (GeoJSON
2008), as a ``name`` (``urn:ogc:def:crs:EPSG::3857``) or a ``link`` to a definition. This module
places:

* WGS84 (no ``crs``, or one naming EPSG:4326 / CRS84);
* Web Mercator (EPSG:3857 and its aliases 900913, 3785, 102100, 102113, sr-org:6928), converted
  exactly to WGS84 first: ``lon = x / R``, ``lat = 2 atan(exp(y / R)) - pi/2`` (R = 6 378 137 m);
* venue metres, when the file says ``"arianna": {"frame": "local-metres"}``.

A file that names Web Mercator but whose coordinates all lie within a metre of the equator and
meridian while they read as plausible degrees (as the mall map of the indoor-location
competition does: each geometry links to sr-org:6928, but its numbers are 120.07 E, 30.29 N)
is read as degrees, and the note says so. Any other CRS, and numbers that cannot be degrees in
a file that names no CRS, are refused with a :class:`~authoring.errors.GeoJsonError` saying what
to export instead.

**Units**: each Polygon/MultiPolygon feature with a ``name`` (or ``display``; IMDF's
``{"en": ...}`` names too), except a floor/level/building outline (``category``, ``type`` or
``feature_type`` naming one), is a :class:`Unit`: a candidate POI. Its door is taken as the point
of its outline nearest the tapes (the POI then snaps onto the tape on the unit's side), or its
centre while there is no tape.
"""

from __future__ import annotations

import html
import math
from dataclasses import dataclass
from functools import cached_property
from typing import Any

from shapely import STRtree
from shapely.geometry import LineString, Point, Polygon
from shapely.ops import nearest_points

from authoring.errors import GeoJsonError
from authoring.geojson import LocalFrame
from runtime.venue.model import GeoRef

__all__ = ["Unit", "Plan", "plan_crs", "read_plan", "plan_origin", "plan_frame", "unit_at", "mercator_to_wgs84", "MERCATOR_R_M"]

MERCATOR_R_M = 6378137.0  # [m] the sphere of EPSG:3857
WGS84_NAMES = ("crs84", "epsg::4326", "epsg:4326", "epsg/4326", "4326/")
MERCATOR_NAMES = ("3857", "900913", "3785", "102100", "102113", "sr-org/6928", "sr-org:6928", "pseudo-mercator", "pseudo_mercator")
OUTLINE_TYPES = ("floor", "level", "building", "venue", "footprint")  # a feature of this type is the outline, not a unit
MAX_RINGS = 20_000  # [rings] a plan with more is refused (a floor has hundreds)


@dataclass(frozen=True, slots=True)
class Unit:
    """A named room or shop of a plan, in venue metres."""

    name: str
    category: str
    outline: tuple[tuple[float, float], ...]  # exterior ring
    centre: tuple[float, float]  # a point inside it

    def door(self, tapes: list[LineString]) -> tuple[float, float]:
        """Where a POI for this unit goes: the point of its outline nearest the tapes (its centre without tapes)."""
        if not tapes:
            return self.centre
        ring = LineString(self.outline)
        best = min(tapes, key=ring.distance)
        p, _ = nearest_points(ring, best)
        return float(p.x), float(p.y)


@dataclass(frozen=True)
class Plan:
    """A GeoJSON plan placed in the venue frame: every ring to draw, the named units, how it was read."""

    rings: tuple[tuple[tuple[float, float], ...], ...]
    units: tuple[Unit, ...]
    crs: str  # "WGS84", "Web Mercator" or "local metres"
    note: str = ""  # what the reader assumed, said to the user

    @cached_property
    def _shapes(self) -> tuple[STRtree, list[Polygon]]:
        polys = [Polygon(u.outline).buffer(0) for u in self.units]
        return STRtree(polys), polys

    @property
    def bounds(self) -> tuple[float, float, float, float] | None:
        xs = [x for r in self.rings for x, _ in r]
        ys = [y for r in self.rings for _, y in r]
        return (min(xs), min(ys), max(xs), max(ys)) if xs else None


def _crs_names(data: dict[str, Any], features: list[Any]) -> list[str]:
    """Every CRS name or link the file gives (top level and per geometry), lower case."""
    found = []

    def take(crs: Any) -> None:
        if isinstance(crs, dict) and isinstance(crs.get("properties"), dict):
            props = crs["properties"]
            value = props.get("name") or props.get("href")
            if value:
                found.append(str(value)[:200])

    take(data.get("crs"))
    for f in features:
        if isinstance(f, dict):
            take(f.get("crs"))
            if isinstance(f.get("geometry"), dict):
                take(f["geometry"].get("crs"))
    return sorted(set(found))


def _coords(geom: Any) -> list[list[tuple[float, float]]]:
    """The rings (or lines) of a geometry as lists of (x, y); [] for what is not drawn."""
    if not isinstance(geom, dict):
        return []
    kind, c = geom.get("type"), geom.get("coordinates")
    try:
        if kind == "Polygon":
            parts = c
        elif kind == "MultiPolygon":
            parts = [ring for poly in c for ring in poly]
        elif kind == "LineString":
            parts = [c]
        elif kind == "MultiLineString":
            parts = c
        elif kind == "GeometryCollection":
            return [r for g in geom.get("geometries") or [] for r in _coords(g)]
        else:
            return []
        out = []
        for ring in parts:
            pts = [(float(p[0]), float(p[1])) for p in ring]
            if len(pts) >= 2 and all(math.isfinite(v) for p in pts for v in p):
                out.append(pts)
        return out
    except (TypeError, ValueError, IndexError, OverflowError):
        raise GeoJsonError(f"a {kind} has coordinates that are not [x, y] numbers", hint="export the layer again as GeoJSON") from None


def _degrees(points: list[tuple[float, float]]) -> bool:
    return all(-180 <= x <= 180 and -90 <= y <= 90 for x, y in points)


def plan_crs(data: dict[str, Any], points: list[tuple[float, float]]) -> tuple[str, str]:
    """(crs, note): "WGS84", "Web Mercator" or "local metres", and what was assumed.

    Raises:
        GeoJsonError: a CRS this module cannot place, or numbers that cannot be degrees.
    """
    meta = data.get("arianna") if isinstance(data.get("arianna"), dict) else {}
    if meta.get("frame") == "local-metres":
        return "local metres", ""
    if meta.get("frame") not in (None, "WGS84"):  # e.g. "mars-km": never silently taken as WGS84 (issue 24 F16)
        raise GeoJsonError(f"'arianna.frame' is {str(meta.get('frame'))[:40]!r}, which is not a frame this importer knows",
                           hint="use \"WGS84\" (longitude, latitude) or \"local-metres\" (x, y in metres)")
    names = _crs_names(data, data.get("features") if isinstance(data.get("features"), list) else [])
    mercator = [n for n in names if any(k in n.lower() for k in MERCATOR_NAMES)]
    wgs84 = [n for n in names if any(k in n.lower() for k in WGS84_NAMES)]
    other = [n for n in names if n not in mercator and n not in wgs84]
    if other:
        raise GeoJsonError(f"the plan's coordinates are in {other[0]!r}, a coordinate system this editor cannot place",
                           hint="export the layer as WGS84 (EPSG:4326) or Web Mercator (EPSG:3857); QGIS: Export > Save "
                           "Features As > CRS EPSG:4326")
    span = (max(x for x, _ in points) - min(x for x, _ in points), max(y for _, y in points) - min(y for _, y in points)) if points else (0, 0)
    if mercator:
        if _degrees(points) and max(span) < 1.0 and max(span) > 1e-6:
            return "WGS84", (f"the file names {mercator[0]} (Web Mercator metres) but its coordinates span "
                             f"{max(span):.4g} units and read as degrees ({points[0][0]:.5f}, {points[0][1]:.5f}): "
                             "read as WGS84 longitude, latitude")
        return "Web Mercator", ""
    if not _degrees(points):
        bad = next(p for p in points if not _degrees([p]))
        raise GeoJsonError(f"coordinate [{bad[0]:.6g}, {bad[1]:.6g}] is not WGS84 [longitude, latitude] and the file "
                           "names no coordinate system", hint="export it as WGS84 (EPSG:4326); if the numbers are metres "
                           "of the venue, add \"arianna\": {\"frame\": \"local-metres\"} at the top of the file")
    return "WGS84", ""


def mercator_to_wgs84(x: float, y: float) -> tuple[float, float]:
    return math.degrees(x / MERCATOR_R_M), math.degrees(2 * math.atan(math.exp(y / MERCATOR_R_M)) - math.pi / 2)


def _features(data: Any) -> list[dict[str, Any]]:
    if not isinstance(data, dict):
        raise GeoJsonError("the plan is not a GeoJSON object", hint="give a FeatureCollection of polygons")
    if data.get("type") == "Feature":
        return [data]
    if data.get("type") != "FeatureCollection" or not isinstance(data.get("features"), list):
        raise GeoJsonError(f"the plan's top-level type is {str(data.get('type'))[:40]!r}, not a FeatureCollection",
                           hint="give a FeatureCollection of polygons (rooms, shops, walls)")
    return [f for f in data["features"] if isinstance(f, dict)]


def _name(props: dict[str, Any]) -> str:
    name = props.get("name") or props.get("display") or ""
    if isinstance(name, dict):  # IMDF: {"en": "Cafe", ...}
        name = name.get("en") or next(iter(name.values()), "")
    return html.unescape(str(name)).strip()[:80]


def _category(props: dict[str, Any]) -> str:
    for key in ("feature_type", "type", "category"):
        value = props.get(key)
        if isinstance(value, str):
            return value
    return ""


def plan_frame(data: dict[str, Any]) -> str:
    """The coordinates a plan is in: "WGS84", "Web Mercator" or "local metres" (see :func:`plan_crs`)."""
    points = [p for f in _features(data) for r in _coords(f.get("geometry")) for p in r]
    return plan_crs(data, points)[0]


def plan_origin(data: dict[str, Any]) -> GeoRef:
    """A geo-reference for a venue started from this plan: the south-west corner of its data (WGS84)."""
    features = _features(data)
    points = [p for f in features for r in _coords(f.get("geometry")) for p in r]
    if not points:
        raise GeoJsonError("the plan has no polygons or lines", hint="export the layer of rooms, shops or walls")
    crs, _ = plan_crs(data, points)
    if crs == "Web Mercator":
        points = [mercator_to_wgs84(*p) for p in points]
    if crs == "local metres":
        raise GeoJsonError("a plan in local metres has no geo-reference", hint="its coordinates are venue metres already")
    return GeoRef(round(min(y for _, y in points), 7), round(min(x for x, _ in points), 7), 0.0)


def read_plan(data: dict[str, Any], geo: GeoRef | None, *, source: str = "plan") -> Plan:
    """Place a parsed GeoJSON plan in the venue frame (``geo``: the venue's geo-reference).

    Raises:
        GeoJsonError: nothing to draw, a CRS it cannot place, WGS84 without a venue geo-reference.
    """
    features = _features(data)
    shapes = [(f, _coords(f.get("geometry"))) for f in features]
    points = [p for _, rings in shapes for r in rings for p in r]
    if not points:
        raise GeoJsonError("the plan has no polygons or lines to draw", where=source, hint="export the layer of rooms, shops or walls")
    if sum(len(r) for _, r in shapes) > MAX_RINGS:
        raise GeoJsonError(f"the plan has more than {MAX_RINGS} rings", where=source, hint="export one floor only")
    try:
        crs, note = plan_crs(data, points)
    except GeoJsonError as exc:
        raise GeoJsonError(exc.message, where=source, hint=exc.hint) from None
    if crs == "local metres":
        conv = lambda x, y: (x, y)  # noqa: E731
    else:
        if geo is None:
            raise GeoJsonError(f"the plan is in {crs} coordinates but the venue has no geo-reference", where=source,
                               hint="set the venue's origin latitude and longitude (i in the editor), or start the venue "
                               "from the plan with `arianna import-geojson PLAN --out FOLDER`")
        frame = LocalFrame(geo)
        if crs == "Web Mercator":
            conv = lambda x, y: frame.to_venue(*mercator_to_wgs84(x, y))  # noqa: E731
        else:
            conv = frame.to_venue
    rings, units = [], []
    for f, parts in shapes:
        placed = [tuple((round(a, 3), round(b, 3)) for a, b in (conv(x, y) for x, y in ring)) for ring in parts]
        rings.extend(placed)
        props = f.get("properties") if isinstance(f.get("properties"), dict) else {}
        gtype = (f.get("geometry") or {}).get("type")
        name = _name(props)
        if not name or gtype not in ("Polygon", "MultiPolygon") or _category(props).lower() in OUTLINE_TYPES:
            continue
        outline = max(placed, key=lambda r: Polygon(r).area if len(r) >= 3 else 0.0)
        if len(outline) < 3:
            continue
        poly = Polygon(outline)
        inside = poly.centroid if poly.is_valid and poly.contains(poly.centroid) else poly.representative_point()
        units.append(Unit(name, _category(props), outline, (round(inside.x, 3), round(inside.y, 3))))
    return Plan(tuple(rings), tuple(units), crs, note)


def unit_at(plan: Plan, x_m: float, y_m: float) -> Unit | None:
    """The smallest unit containing a venue point (None outside every unit)."""
    tree, polys = plan._shapes
    hits = [(polys[k].area, plan.units[k]) for k in tree.query(Point(x_m, y_m), predicate="within").tolist()]
    return min(hits, key=lambda h: h[0])[1] if hits else None
