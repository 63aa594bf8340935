"""GeoJSON out of a venue, and the frame conversions and file reading shared with the importer.

Export: nodes, tapes (edges), landmarks and POIs become features. Every feature's properties
carry ``kind``: ``"node"``, ``"tape"``, ``"aruco"``/``"qr"`` (landmarks) or ``"poi"``, plus the
element's fields. A top-level ``"arianna"`` member says the frame and the venue:

    {"format": "arianna-geojson/1", "venue": id, "name": ..., "frame": "WGS84" | "local-metres",
     "geo": {"lat_deg", "lon_deg", "bearing_deg"} | null}

With a geo-reference (origin ``lat0, lon0``; venue +y at compass bearing ``beta``) coordinates are
WGS84 ``[lon, lat]`` from a local tangent plane, fine at venue scale (error << 1 mm over 1 km):

    E = x cos(beta) + y sin(beta),          N = -x sin(beta) + y cos(beta)
    lat = lat0 + deg(N / M),                lon = lon0 + deg(E / (N_r cos(lat0)))

with the WGS84 meridian radius ``M = a (1 - e^2) / (1 - e^2 sin^2 lat0)^1.5`` and prime-vertical
radius ``N_r = a / sqrt(1 - e^2 sin^2 lat0)``. The inverse is used on import. Without one, the
coordinates are the venue's own metres ``[x, y]`` (not RFC 7946 WGS84; the ``arianna`` member
says so).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from authoring.errors import GeoJsonError
from authoring.model.geometry import edge_coords
from runtime.venue.model import GeoRef, Venue

__all__ = [
    "FORMAT",
    "MAX_GEOJSON_BYTES",
    "LocalFrame",
    "venue_to_geojson",
    "write_geojson",
    "read_geojson",
]

FORMAT = "arianna-geojson/1"
MAX_GEOJSON_BYTES = 16 * 1024 * 1024  # [bytes] larger files are refused (a venue is a few kB)
WGS84_A_M = 6378137.0  # [m] semi-major axis
WGS84_E2 = 6.69437999014e-3  # [-] first eccentricity squared


@dataclass(frozen=True, slots=True)
class LocalFrame:
    """Conversion between venue metres and WGS84 degrees around a :class:`GeoRef` origin."""

    geo: GeoRef

    def _radii(self) -> tuple[float, float]:
        s2 = math.sin(math.radians(self.geo.lat_deg)) ** 2
        meridian = WGS84_A_M * (1 - WGS84_E2) / (1 - WGS84_E2 * s2) ** 1.5
        prime = WGS84_A_M / math.sqrt(1 - WGS84_E2 * s2)
        return meridian, prime * math.cos(math.radians(self.geo.lat_deg))

    def to_wgs84(self, x_m: float, y_m: float) -> tuple[float, float]:
        """Venue (x_m, y_m) -> (lon_deg, lat_deg)."""
        b = math.radians(self.geo.bearing_deg)
        east = x_m * math.cos(b) + y_m * math.sin(b)
        north = -x_m * math.sin(b) + y_m * math.cos(b)
        meridian, parallel = self._radii()
        return self.geo.lon_deg + math.degrees(east / parallel), self.geo.lat_deg + math.degrees(north / meridian)

    def to_venue(self, lon_deg: float, lat_deg: float) -> tuple[float, float]:
        """(lon_deg, lat_deg) -> venue (x_m, y_m)."""
        meridian, parallel = self._radii()
        east = math.radians(lon_deg - self.geo.lon_deg) * parallel
        north = math.radians(lat_deg - self.geo.lat_deg) * meridian
        b = math.radians(self.geo.bearing_deg)
        return east * math.cos(b) - north * math.sin(b), east * math.sin(b) + north * math.cos(b)


def _point(frame: LocalFrame | None, x_m: float, y_m: float) -> list[float]:
    if frame is None:
        return [round(x_m, 4), round(y_m, 4)]
    lon, lat = frame.to_wgs84(x_m, y_m)
    return [round(lon, 9), round(lat, 9)]


def _feature(geometry: dict[str, Any], properties: dict[str, Any]) -> dict[str, Any]:
    return {"type": "Feature", "id": properties["id"], "geometry": geometry, "properties": properties}


def venue_to_geojson(venue: Venue, level: str | None = None) -> dict[str, Any]:
    """The venue as a GeoJSON FeatureCollection (see the module docstring for the layout).

    A venue with levels: every feature has a ``level`` property (the level id, as IMDF's features
    name their level) and ``level_ordinal``; connectors are features of kind ``connector`` (a lift: a
    Point per stop; stairs, escalator, ramp: a LineString from its ``from`` to its ``to`` end, with
    ``levels``); the ``arianna`` member lists the levels. ``level``: only that level's features (and
    the connectors that stop there). A one-floor venue's export is as before.
    """
    from runtime.venue.levels import on_level

    whole = venue
    if level is not None:
        venue = on_level(venue, level)
    frame = LocalFrame(venue.geo) if venue.geo else None
    features = []
    for n in venue.nodes:
        props = {"kind": "node", "id": n.id, "node_kind": n.kind, "name": n.name}
        features.append(_feature({"type": "Point", "coordinates": _point(frame, n.x_m, n.y_m)}, props))
    for e in venue.edges:
        coords = edge_coords(venue, e)
        if coords is None:
            continue
        left, right = venue.edge_colors(e)
        props = {
            "kind": "tape", "id": e.id, "from": e.from_node, "to": e.to_node, "left_color": left,
            "right_color": right, "bidirectional": e.bidirectional, "environment": e.environment,
            "surface": e.surface, "message_forward": e.messages.forward, "message_backward": e.messages.backward,
        }
        if e.band_width_m is not None:  # only a tape's own (the venue's default is not copied to every tape)
            props["band_width_m"] = e.band_width_m
        features.append(_feature({"type": "LineString", "coordinates": [_point(frame, x, y) for x, y in coords]}, props))
    for lm in venue.landmarks:
        props = {
            "kind": lm.kind, "id": lm.id, "dictionary": lm.dictionary, "marker_id": lm.marker_id,
            "payload": lm.payload, "size_m": lm.size_m, "orientation_deg": lm.orientation_deg, "text": lm.text,
        }
        features.append(_feature({"type": "Point", "coordinates": _point(frame, lm.x_m, lm.y_m)}, props))
    for p in venue.pois:
        props = {
            "kind": "poi", "id": p.id, "name": p.name, "description": p.description, "side": p.side,
            "radius_m": p.radius_m, "category": p.category, "destination": p.destination, "audio": p.audio,
        }
        features.append(_feature({"type": "Point", "coordinates": _point(frame, p.x_m, p.y_m)}, props))
    geo = {"lat_deg": venue.geo.lat_deg, "lon_deg": venue.geo.lon_deg, "bearing_deg": venue.geo.bearing_deg} if venue.geo else None
    meta = {"format": FORMAT, "venue": venue.id, "name": venue.name, "frame": "WGS84" if frame else "local-metres", "geo": geo}
    if whole.levels:
        _levels(whole, frame, features, level)
        meta["levels"] = [{"id": lv.id, "name": lv.name, "ordinal": lv.ordinal, "height_m": lv.height_m}
                          for lv in whole.levels if level is None or lv.id == level]
    return {"type": "FeatureCollection", "arianna": meta, "features": features}


def _levels(venue: Venue, frame: LocalFrame | None, features: list[dict[str, Any]], only: str | None) -> None:
    """Give each feature its level; add the connectors (see :func:`venue_to_geojson`)."""
    ordinal = {lv.id: lv.ordinal for lv in venue.levels}
    nodes = {n.id: n for n in venue.nodes}
    level_of = {n.id: n.level for n in venue.nodes}
    level_of.update({e.id: level_of.get(e.from_node, "") for e in venue.edges})
    level_of.update({m.id: m.level for m in venue.landmarks})
    level_of.update({p.id: p.level for p in venue.pois})
    for f in features:
        lv = level_of.get(f["properties"]["id"], "")
        f["properties"].update(level=lv, level_ordinal=ordinal.get(lv))
    for k in venue.connectors:
        ends = [nodes[n] for n in k.nodes if n in nodes]
        levels = [n.level for n in ends]
        if only is not None and only not in levels:
            continue
        props = {"kind": "connector", "connector_kind": k.kind, "name": k.spoken_name, "levels": levels,
                 "steps": k.steps, "handrail": k.handrail, "bidirectional": k.bidirectional}
        if k.kind == "lift":
            for n in ends:
                if only is None or n.level == only:
                    features.append(_feature({"type": "Point", "coordinates": _point(frame, n.x_m, n.y_m)},
                                             {**props, "id": f"{k.id}@{n.id}", "connector": k.id, "node": n.id,
                                              "level": n.level, "level_ordinal": ordinal.get(n.level)}))
        elif len(ends) == 2:
            features.append(_feature({"type": "LineString", "coordinates": [_point(frame, n.x_m, n.y_m) for n in ends]},
                                     {**props, "id": k.id, "connector": k.id, "from": ends[0].id, "to": ends[1].id,
                                      "level": ends[0].level, "level_ordinal": ordinal.get(ends[0].level)}))


def write_geojson(venue: Venue, path: str | Path, level: str | None = None) -> Path:
    """Write :func:`venue_to_geojson` to ``path`` atomically; returns the path."""
    from runtime.fsio import atomic_write_text

    return atomic_write_text(path, json.dumps(venue_to_geojson(venue, level), indent=1, ensure_ascii=False) + "\n")


def read_geojson(path: str | Path, *, max_bytes: int = MAX_GEOJSON_BYTES) -> dict[str, Any]:
    """Read a GeoJSON file as a dict.

    Raises:
        GeoJsonError: missing, too large, not UTF-8, not JSON (with line and column), not an object.
    """
    path = Path(path)
    try:
        size = path.stat().st_size
    except OSError as exc:
        raise GeoJsonError(f"cannot read the GeoJSON file: {exc.strerror}", where=str(path)) from None
    if size > max_bytes:
        raise GeoJsonError(f"file is {size} bytes, over the {max_bytes}-byte limit", where=str(path), hint="a venue's GeoJSON is a few kB; export only the tape layer")
    try:
        text = path.read_bytes().decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise GeoJsonError(f"not UTF-8 text (byte {exc.start})", where=str(path), hint="save it as UTF-8 GeoJSON") from None
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise GeoJsonError(f"not valid JSON: {exc.msg}", where=f"{path}:{exc.lineno}:{exc.colno}", hint="export it again as GeoJSON") from None
    except RecursionError:
        raise GeoJsonError("the JSON is nested too deeply to be GeoJSON", where=str(path), hint="export it again as GeoJSON") from None
    except ValueError as exc:  # an integer of thousands of digits ("Exceeds the limit ... for integer string conversion")
        raise GeoJsonError(f"a number in the file cannot be read ({exc})", where=str(path),
                           hint="coordinates are decimal numbers of a few digits; export it again as GeoJSON") from None
    if not isinstance(data, dict):
        raise GeoJsonError("the top level is not a JSON object", where=str(path), hint="a GeoJSON file is a FeatureCollection object")
    return data
