"""A venue as an IMDF archive (Apple's Indoor Mapping Data Format 1.0.0, OGC Community Standard 20-094).

IMDF describes a building by its areas: levels and rooms ("units") are polygons, doors
("openings") lie on their walls, amenities are points inside units. An ARIANNA venue is a tape
graph: lines on the floor, junctions, markers, POIs and connectors between levels, with no walls
or rooms. What maps and how (:data:`NOT_MAPPED` says what does not):

==================  ==============================================================================
IMDF file           from the venue
==================  ==============================================================================
manifest.json       version 1.0.0, created (UTC), generated_by, language (the venue's), extensions
address.geojson     one Address from the exporter's ``--address/--locality/--country`` (the venue
                    model has no postal address; IMDF's Venue requires one)
venue.geojson       the Venue: name (every language), category (``--category``), the outline of all
                    levels, display point
level.geojson       one Level per level (ordinal, name, short name = the lift button label), or one
                    level (ordinal 0) for a one-floor venue; its polygon is the *extent of what is
                    mapped on it*: the convex hull of its tapes, nodes, markers and POIs, 2 m out
unit.geojson        one Unit of category ``walkway`` per level, the level's polygon: the model has no
                    rooms, and IMDF places amenities in units
opening.geojson     one Opening (pedestrian) at every connector end (a lift's door on each floor, the
                    foot and top of stairs, escalators, ramps): 1 m across the tape where it ends,
                    centred on the node (the model has no door widths)
amenity.geojson     every POI (category by :func:`amenity_category`, name in every language),
                    and an ``elevator`` / ``escalator`` / ``stairs`` / ``ramp`` amenity at each end of a
                    lift, escalator, stairs, ramp, the ones of one connector sharing a correlation_id
relationship.geojson  every connector: category elevator / stairs / escalator / ramp, from the
                    Opening at one end to the Opening at the other (a lift: between consecutive
                    stops), ``directed`` when it runs one way; its geometry the line between the ends
detail.geojson      every tape as a Detail line on its level (IMDF has no tape: a Detail is "a
                    physical object" drawn on the map); its colours and direction in extension
                    properties (``imdf:extension:arianna:venue#1.0.0``, declared in the manifest)
==================  ==============================================================================

Feature ids are UUIDs, version 5 in a fixed ARIANNA namespace from the venue id, the feature type
and the element id, so an export of the same venue gives the same ids every time (and a change
list between two exports is meaningful). Coordinates are WGS84 ``[lon, lat]`` from the venue's
``geo`` reference (:class:`authoring.geojson.LocalFrame`); a venue without one cannot be exported.
"""

from __future__ import annotations

import io
import json
import math
import re
import uuid
import zipfile
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

from shapely.geometry import LineString, Point, Polygon
from shapely.geometry.polygon import orient
from shapely.ops import unary_union

from authoring.geojson import LocalFrame
from authoring.model.geometry import edge_coords
from runtime.errors import UsageError
from runtime.venue.model import Venue

__all__ = ["IMDF_VERSION", "FILES", "VENUE_CATEGORIES", "AMENITY_CATEGORIES", "NOT_MAPPED", "ImdfAddress",
           "feature_id", "venue_to_imdf", "write_imdf", "amenity_category"]

IMDF_VERSION = "1.0.0"
EXTENSION = "imdf:extension:arianna:venue#1.0.0"  # the arianna_* properties of details and relationships
#: the namespace of every feature id (uuid5 of it and "<venue id>/<feature type>/<element id>")
NAMESPACE = uuid.uuid5(uuid.NAMESPACE_URL, "https://github.com/arianna/venue/imdf")
FILES = ("manifest.json", "address.geojson", "venue.geojson", "level.geojson", "unit.geojson", "opening.geojson",
         "amenity.geojson", "relationship.geojson", "detail.geojson")
LEVEL_MARGIN_M = 2.0  # [m] a level's polygon: what is mapped on it, this far out
OPENING_WIDTH_M = 1.0  # [m] an opening across the tape at a connector's end (no door widths in the model)

#: IMDF 1.0.0 VENUE-CATEGORY values (``--category``)
VENUE_CATEGORIES = ("airport", "airport.intl", "aquarium", "businesscampus", "casino", "communitycenter",
                    "conventioncenter", "governmentfacility", "healthcarefacility", "hotel", "museum",
                    "parkingfacility", "resort", "retailstore", "shoppingcenter", "stadium", "stripmall", "theater",
                    "themepark", "trainstation", "transitstation", "university")

#: a POI's ``category`` (lower case) -> IMDF AMENITY-CATEGORY; any other: "unspecified". Every value
#: here, "unspecified" and the connector ones ("elevator", "escalator", "stairs", "ramp") are
#: AMENITY-CATEGORY values of IMDF 1.0.0 (OGC 20-094, Categories; "seating" is one of the
#: categories its CHANGELOG lists as new in 1.0.0, "unspecified" one of the list's own values)
AMENITY_CATEGORIES: dict[str, str] = {
    "exhibit": "exhibit", "exhibition": "exhibit", "artwork": "exhibit", "art": "exhibit",
    "information": "information", "info": "information", "desk": "information",
    "toilet": "restroom", "toilets": "restroom", "restroom": "restroom", "wc": "restroom",
    "food": "foodservice", "cafe": "foodservice", "café": "foodservice", "restaurant": "foodservice",
    "bar": "eatingdrinking", "drinks": "eatingdrinking",
    "first aid": "firstaid", "firstaid": "firstaid", "atm": "atm", "cash": "atm",
    "entrance": "entry", "entry": "entry", "exit": "entry",
    "landmark": "landmark", "square": "landmark", "seating": "seating", "seats": "seating",
}

#: a connector's kind -> the amenity at each of its ends (a lift's door on each floor, the foot and top of stairs ...)
CONNECTOR_AMENITY = {"lift": "elevator", "escalator": "escalator", "stairs": "stairs", "ramp": "ramp"}

#: what of an ARIANNA venue an IMDF archive does not carry (said in ``arianna export --help`` and the README)
NOT_MAPPED = (
    "rooms, walls and the building's footprint: the model has none, so each level's polygon is the hull of "
    "what is mapped on it and each level has one walkway unit; no building, footprint, section, fixture, "
    "kiosk, occupant or anchor features",
    "tapes are Detail lines; their colours, direction and band width only in the arianna extension "
    "properties, which IMDF readers ignore",
    "ArUco and QR markers, spoken texts (POI descriptions, tape messages, marker texts, a lift's call and "
    "floor-button texts), a POI's side, announce radius and recorded audio: IMDF has no place for them",
    "stairs' step count and handrail side, a lift's way out and wait: only in the arianna extension "
    "properties of the relationship",
    "door widths: every opening is 1 m across the tape where it ends; IMDF doors on walls are not known",
    "a POI whose category and name words are outside the mapping table becomes 'unspecified'; the postal "
    "address and the venue category come from the command line",
)


@dataclass(frozen=True, slots=True)
class ImdfAddress:
    """The venue's postal address (IMDF Address); ``country`` ISO 3166-1 alpha-2, ``province`` ISO 3166-2 or ""."""

    address: str
    locality: str
    country: str
    province: str = ""
    postal_code: str = ""


def feature_id(venue: Venue, feature_type: str, element_id: str) -> str:
    """The stable UUID of one feature: uuid5 of the venue id, the feature type and the element id."""
    return str(uuid.uuid5(NAMESPACE, f"{venue.id}/{feature_type}/{element_id}"))


def amenity_category(category: str, name: str = "") -> str:
    """The IMDF amenity category of a POI: its ``category`` in :data:`AMENITY_CATEGORIES`; a category
    not there (or none): the first word of its ``name`` that is ("Toilets", "Information desk");
    else "unspecified"."""
    found = AMENITY_CATEGORIES.get(category.strip().lower())
    if found is None:
        words = re.findall(r"[^\W\d_]+", name.lower())
        found = next((AMENITY_CATEGORIES[w] for w in words if w in AMENITY_CATEGORIES), "unspecified")
    return found


def _labels(venue: Venue, element: Any, field: str) -> dict[str, str] | None:
    from runtime.venue.i18n import texts_of

    texts = {code: text for code, text in texts_of(element, field, venue.language).items() if text and text.strip()}
    return texts or None


def _feature(fid: str, feature_type: str, geometry: dict | None, properties: dict) -> dict:
    return {"id": fid, "type": "Feature", "feature_type": feature_type, "geometry": geometry, "properties": properties}


def _collection(features: list[dict]) -> dict:
    return {"type": "FeatureCollection", "features": features}


class _Geo:
    """Venue metres -> WGS84 GeoJSON geometries."""

    def __init__(self, venue: Venue) -> None:
        self.frame = LocalFrame(venue.geo)

    def pt(self, x: float, y: float) -> list[float]:
        lon, lat = self.frame.to_wgs84(x, y)
        return [round(lon, 9), round(lat, 9)]

    def geometry(self, shape: Any) -> dict:
        if isinstance(shape, Polygon):
            shape = orient(shape, 1.0)  # RFC 7946: exterior rings counter-clockwise (a rotation keeps it)
            return {"type": "Polygon", "coordinates": [[self.pt(x, y) for x, y in shape.exterior.coords]]}
        if isinstance(shape, LineString):
            return {"type": "LineString", "coordinates": [self.pt(x, y) for x, y in shape.coords]}
        if isinstance(shape, Point):
            return {"type": "Point", "coordinates": self.pt(shape.x, shape.y)}
        raise TypeError(f"no IMDF geometry for {type(shape).__name__}")  # pragma: no cover - internal


def _level_shapes(venue: Venue) -> dict[str, Polygon]:
    """level id -> its polygon: the convex hull of what is mapped on it, :data:`LEVEL_MARGIN_M` out."""
    from runtime.venue.levels import on_level

    levels = [lv.id for lv in venue.levels] or [""]
    out = {}
    for lid in levels:
        view = on_level(venue, lid) if lid else venue
        parts: list[Any] = [Point(n.x_m, n.y_m) for n in view.nodes]
        parts += [Point(m.x_m, m.y_m) for m in view.landmarks] + [Point(p.x_m, p.y_m) for p in view.pois]
        parts += [LineString(c) for e in view.edges if (c := edge_coords(view, e)) is not None and len(c) >= 2]
        hull = unary_union(parts).convex_hull if parts else Point(0.0, 0.0)
        out[lid] = hull.buffer(LEVEL_MARGIN_M, quad_segs=4)
    return out


def _across(venue: Venue, node_id: str) -> LineString:
    """A :data:`OPENING_WIDTH_M` line across the tape that ends at ``node_id``, centred on it."""
    n = venue.node(node_id)
    dx, dy = 1.0, 0.0
    for e in venue.edges:
        if node_id in (e.from_node, e.to_node) and (c := edge_coords(venue, e)) is not None and len(c) >= 2:
            (ax, ay), (bx, by) = (c[-2], c[-1]) if e.to_node == node_id else (c[1], c[0])
            if math.hypot(bx - ax, by - ay) > 1e-6:
                dx, dy = bx - ax, by - ay
                break
    norm = math.hypot(dx, dy)
    px, py = -dy / norm * OPENING_WIDTH_M / 2, dx / norm * OPENING_WIDTH_M / 2
    return LineString([(n.x_m - px, n.y_m - py), (n.x_m + px, n.y_m + py)])


def _check_address(address: ImdfAddress | None) -> ImdfAddress:
    if address is None or not address.address.strip() or not address.locality.strip() or not address.country.strip():
        raise UsageError("an IMDF venue needs its postal address: street, locality and country",
                         hint="give --address '1 Library Square' --locality Springfield --country IT "
                              "(--province IT-RM and --postal-code are optional); the venue file has no address")
    if not re.fullmatch(r"[A-Z]{2}", address.country.strip()):
        raise UsageError(f"--country {address.country!r} is not an ISO 3166-1 alpha-2 code",
                         hint="two capital letters, e.g. IT, GB, US")
    if address.province and not re.fullmatch(r"[A-Z]{2}-[A-Z0-9]{1,3}", address.province.strip()):
        raise UsageError(f"--province {address.province!r} is not an ISO 3166-2 code", hint="e.g. IT-RM, US-CA")
    return address


def venue_to_imdf(venue: Venue, *, category: str, address: ImdfAddress | None,
                  created: datetime | None = None, generated_by: str = "arianna") -> dict[str, dict]:
    """The IMDF archive's files as {file name: JSON object} (see the module docstring).

    Raises:
        UsageError: no geo-reference, an unknown venue category, a missing or malformed address.
    """
    if venue.geo is None:
        raise UsageError(f"venue {venue.id!r} has no geo-reference; IMDF coordinates are WGS84 longitude and latitude",
                         where=venue.source or venue.id,
                         hint="add `geo: {lat_deg: 41.9, lon_deg: 12.5, bearing_deg: 0}` (the origin's latitude and longitude, "
                              "the compass bearing of +y) to venue.yaml, or press i in `arianna author`")
    if category not in VENUE_CATEGORIES:
        raise UsageError(f"venue category {category!r} is not an IMDF venue category",
                         hint="--category one of: " + ", ".join(VENUE_CATEGORIES))
    address = _check_address(address)
    geo = _Geo(venue)
    fid = lambda kind, eid: feature_id(venue, kind, eid)  # noqa: E731
    lang = venue.language
    created = created or datetime.now(timezone.utc)

    address_id = fid("address", "venue")
    addresses = [_feature(address_id, "address", None, {
        "address": address.address.strip(), "unit": None, "locality": address.locality.strip(),
        "province": address.province.strip() or None, "country": address.country.strip(),
        "postal_code": address.postal_code.strip() or None, "postal_code_ext": None, "postal_code_vanity": None})]

    shapes = _level_shapes(venue)
    whole = unary_union(list(shapes.values())).convex_hull
    display = whole.representative_point()
    venues = [_feature(fid("venue", venue.id), "venue", geo.geometry(whole), {
        "category": category, "restriction": None, "name": _labels(venue, venue, "name") or {lang: venue.id},
        "alt_name": None, "hours": None, "phone": None, "website": None,
        "display_point": geo.geometry(display), "address_id": address_id})]

    levels, units, level_of_unit = [], [], {}
    declared = venue.levels or ()
    for lid, shape in shapes.items():
        lv = next((x for x in declared if x.id == lid), None)
        name = {lang: lv.name} if lv is not None else (_labels(venue, venue, "name") or {lang: venue.id})
        from runtime.venue.levels import on_level

        view = on_level(venue, lid) if lid else venue
        outdoor = bool(view.edges) and all(e.environment == "outdoor" for e in view.edges)
        level_id = fid("level", lid or "0")
        levels.append(_feature(level_id, "level", geo.geometry(shape), {
            "category": "unspecified", "restriction": None, "outdoor": outdoor, "ordinal": lv.ordinal if lv else 0,
            "name": name, "short_name": {lang: lv.button_label if lv else "0"},
            "display_point": geo.geometry(shape.representative_point()), "address_id": None, "building_ids": None}))
        unit_id = fid("unit", lid or "0")
        units.append(_feature(unit_id, "unit", geo.geometry(shape), {
            "category": "walkway", "restriction": None, "accessibility": None, "name": None, "alt_name": None,
            "level_id": level_id, "display_point": None}))
        level_of_unit[lid] = (level_id, unit_id)

    def placed(level: str) -> tuple[str, str]:
        return level_of_unit[level if venue.levels else ""]

    openings, amenities, relationships = [], [], []
    nodes = {n.id: n for n in venue.nodes}
    ordinal = {lv.id: lv.ordinal for lv in declared}
    for k in venue.connectors:
        ends = [nodes[n] for n in k.nodes if n in nodes and nodes[n].level in level_of_unit]
        for n in ends:
            name = f"{k.spoken_name}, {next((lv.name for lv in declared if lv.id == n.level), n.level)}"
            name = name[:1].upper() + name[1:]  # a map label: "The lift, Ground floor" (spoken: "the lift")
            openings.append(_feature(fid("opening", f"{k.id}@{n.id}"), "opening", geo.geometry(_across(venue, n.id)), {
                "category": "pedestrian", "accessibility": None, "access_control": None, "door": None,
                "name": {lang: n.name or name}, "alt_name": None, "display_point": geo.geometry(Point(n.x_m, n.y_m)),
                "level_id": placed(n.level)[0]}))
            amenities.append(_feature(fid("amenity", f"{k.id}@{n.id}"), "amenity", geo.geometry(Point(n.x_m, n.y_m)), {
                "category": CONNECTOR_AMENITY[k.kind], "accessibility": None, "name": {lang: name}, "alt_name": None,
                "hours": None, "phone": None, "website": None, "unit_ids": [placed(n.level)[1]], "address_id": None,
                "correlation_id": fid("correlation", k.id)}))
        pairs = list(zip(sorted(ends, key=lambda n: ordinal.get(n.level, 0)),
                         sorted(ends, key=lambda n: ordinal.get(n.level, 0))[1:])) if k.kind == "lift" else \
            ([(ends[0], ends[1])] if len(ends) == 2 else [])
        for a, b in pairs:
            line = LineString([(a.x_m, a.y_m), (b.x_m, b.y_m)])
            relationships.append(_feature(fid("relationship", f"{k.id}:{a.id}:{b.id}"), "relationship",
                                          geo.geometry(line) if line.length >= 0.01 else None, {
                "category": {"lift": "elevator"}.get(k.kind, k.kind),
                "direction": "undirected" if k.bidirectional else "directed",
                "origin": {"id": fid("opening", f"{k.id}@{a.id}"), "feature_type": "opening"},
                "intermediary": None,
                "destination": {"id": fid("opening", f"{k.id}@{b.id}"), "feature_type": "opening"},
                "hours": None,
                "arianna_connector": {"id": k.id, "kind": k.kind, "name": k.spoken_name, "steps": k.steps or None,
                                      "handrail": k.handrail or None, "door": k.door if k.kind == "lift" else None,
                                      "wait_s": k.wait_s if k.kind == "lift" else None}}))

    for p in venue.pois:
        level = p.level if venue.levels else ""
        if level not in level_of_unit:
            continue
        amenities.append(_feature(fid("amenity", p.id), "amenity", geo.geometry(Point(p.x_m, p.y_m)), {
            "category": amenity_category(p.category, p.name), "accessibility": None, "name": _labels(venue, p, "name"),
            "alt_name": None, "hours": None, "phone": None, "website": None, "unit_ids": [placed(level)[1]],
            "address_id": None, "correlation_id": None}))

    details = []
    for e in venue.edges:
        coords = edge_coords(venue, e)
        level = nodes[e.from_node].level if venue.levels and e.from_node in nodes else ""
        if coords is None or len(coords) < 2 or level not in level_of_unit:
            continue
        left, right = venue.edge_colors(e)
        details.append(_feature(fid("detail", e.id), "detail", geo.geometry(LineString(coords)), {
            "level_id": placed(level)[0], "arianna_tape": {"id": e.id, "left_color": left, "right_color": right,
                                                           "bidirectional": e.bidirectional,
                                                           "band_width_m": e.band_width_m or venue.tape.band_width_m}}))

    manifest = {"version": IMDF_VERSION, "created": created.astimezone(timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ"),
                "generated_by": generated_by, "language": lang, "extensions": [EXTENSION] if details or relationships else None}
    return {"manifest.json": manifest, "address.geojson": _collection(addresses), "venue.geojson": _collection(venues),
            "level.geojson": _collection(levels), "unit.geojson": _collection(units),
            "opening.geojson": _collection(openings), "amenity.geojson": _collection(amenities),
            "relationship.geojson": _collection(relationships), "detail.geojson": _collection(details)}


def write_imdf(files: dict[str, dict], path: str | Path) -> Path:
    """Write the archive (:func:`venue_to_imdf`) as a zip, atomically (temp, fsync, rename); returns the path."""
    from runtime.fsio import atomic_write_bytes

    path = Path(path)
    if path.suffix.lower() != ".zip":
        raise UsageError(f"{path.name}: an IMDF archive is a .zip file", hint="name it e.g. venue-imdf.zip")
    buffer = io.BytesIO()
    stamp = datetime.strptime(files["manifest.json"]["created"], "%Y-%m-%dT%H:%M:%SZ").timetuple()[:6]
    with zipfile.ZipFile(buffer, "w", zipfile.ZIP_DEFLATED) as archive:
        for name in FILES:
            info = zipfile.ZipInfo(name, date_time=stamp)
            info.compress_type = zipfile.ZIP_DEFLATED
            info.external_attr = 0o100644 << 16  # a regular file, rw-r--r-- once unzipped (none: 0600 with Info-ZIP)
            archive.writestr(info, json.dumps(files[name], indent=1, ensure_ascii=False) + "\n")
    return atomic_write_bytes(path, buffer.getvalue())
