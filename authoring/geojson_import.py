"""Start a venue from GeoJSON drawn in QGIS or geojson.io (or exported by :mod:`authoring.geojson`).

* **LineStrings** (and each part of a MultiLineString) become tapes; intermediate vertices are
  kept as edge points. Lines are cut where another line crosses them or ends on them (within
  ``tolerance_m``); the cut pieces' ends within ``tolerance_m`` of each other become one node:
  ``end`` when one tape ends there, ``corner`` for two, ``junction`` for three or more.
* **Points** with ``kind`` = ``aruco``/``qr`` become landmarks at their surveyed coordinates,
  ``poi`` a POI snapped onto the nearest tape (``name`` required), ``node`` names the node it
  lies on (id, node_kind, name). Points without ``kind`` are skipped.
* **Frame**: the ``arianna`` member's ``frame`` (``local-metres`` or ``WGS84``) and ``geo``; plain
  GeoJSON is WGS84 (RFC 7946): the origin becomes the south-west corner of the data, +y north.
  A QGIS ``crs`` member naming a projected system is refused with a hint to export as EPSG:4326.

Every problem is collected (feature index, id, what is wrong) before one :class:`GeoJsonError`.
"""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import replace
from typing import Any

from shapely import STRtree
from shapely.geometry import LineString, Point
from shapely.ops import substring

from authoring.errors import EditError, GeoJsonError
from authoring.geojson import LocalFrame
from authoring.model import edits
from runtime.venue.fields import MAX_POINTS
from runtime.venue.model import LANDMARK_KINDS, NODE_KINDS, TAPE_COLORS, Edge, EdgeMessages, GeoRef, Node, Venue
from runtime.venue.spatial import Grid

__all__ = ["SNAP_TOLERANCE_M", "geojson_to_venue"]

SNAP_TOLERANCE_M = 0.25  # [m] line ends and crossings closer than this are one node
MAX_PROBLEMS_SHOWN = 12  # [problems] listed in one error message
MAX_COORD = 2.1e7  # [m or deg] larger coordinates are refused (Web Mercator reaches 2.004e7 m; huge ones overflow GEOS)


def _fail(problems: list[str], source: str) -> None:
    shown = "\n  ".join(problems[:MAX_PROBLEMS_SHOWN])
    more = f"\n  ... and {len(problems) - MAX_PROBLEMS_SHOWN} more" if len(problems) > MAX_PROBLEMS_SHOWN else ""
    raise GeoJsonError(f"{len(problems)} problem(s) in the GeoJSON:\n  {shown}{more}", where=source, hint="fix the features named above and import again")


def _features(data: dict[str, Any], problems: list[str]) -> list[dict[str, Any]]:
    kind = data.get("type")
    if kind == "Feature":
        return [data]
    if kind != "FeatureCollection" or not isinstance(data.get("features"), list):
        problems.append(f"top-level type is {kind!r}, expected a FeatureCollection with a 'features' list")
        return []
    return data["features"]


WGS84_CRS_NAMES = ("urn:ogc:def:crs:OGC:1.3:CRS84", "urn:ogc:def:crs:EPSG::4326", "EPSG:4326")


def _crs_name(data: dict[str, Any]) -> str | None:
    """The old (2008) GeoJSON ``crs`` name QGIS writes, e.g. ``urn:ogc:def:crs:EPSG::32633``."""
    crs = data.get("crs")
    if isinstance(crs, dict) and isinstance(crs.get("properties"), dict):
        name = crs["properties"].get("name")
        return str(name) if name else None
    return None


def _plan_rings(geom: dict[str, Any]) -> list[list[tuple[float, float]]]:
    """The rings of a Polygon or MultiPolygon that hold [x, y] numbers (others are left out)."""
    c = geom.get("coordinates")
    rings = (c if geom.get("type") == "Polygon" else [r for poly in c for r in poly if isinstance(poly, list)]) if isinstance(c, list) else []
    out = []
    for ring in rings:
        pos = _positions(ring) if isinstance(ring, list) else None
        if pos:
            out.append(pos)
    return out


def _frame(data: dict[str, Any], coords: list[tuple[float, float]], problems: list[str], *, crs_checked: bool = False) -> tuple[LocalFrame | None, GeoRef | None]:
    meta = data.get("arianna") if isinstance(data.get("arianna"), dict) else {}
    if meta.get("frame") == "local-metres":
        return None, None
    if meta.get("frame") not in (None, "WGS84"):
        shown = str(meta.get("frame"))[:40]
        problems.append(f"'arianna.frame' is {shown!r}, which is not a frame this importer knows; use \"WGS84\" "
                        "(longitude, latitude) or \"local-metres\" (x, y in metres)")
        return None, None
    crs = _crs_name(data)
    if crs is not None and crs not in WGS84_CRS_NAMES and not crs_checked:
        problems.append(f"coordinates are in {crs}; export the layer as WGS84 (EPSG:4326), as GeoJSON requires")
        return None, None
    geo = meta.get("geo")
    if isinstance(geo, dict):
        try:
            ref = GeoRef(float(geo["lat_deg"]), float(geo["lon_deg"]), float(geo.get("bearing_deg", 0.0)))
            return LocalFrame(ref), ref
        except (KeyError, TypeError, ValueError):
            problems.append("'arianna.geo' needs numeric lat_deg, lon_deg (and bearing_deg)")
    bad = [(lon, lat) for lon, lat in coords if not (-180 <= lon <= 180 and -90 <= lat <= 90)]
    if bad:
        problems.append(f"coordinate {list(bad[0])} is not WGS84 [lon, lat]; if these are metres, add \"arianna\": {{\"frame\": \"local-metres\"}}")
        return None, None
    if not coords:
        return None, None
    ref = GeoRef(round(min(c[1] for c in coords), 7), round(min(c[0] for c in coords), 7), 0.0)
    return LocalFrame(ref), ref


def _positions(value: Any) -> list[tuple[float, float]] | None:
    if not isinstance(value, list):
        return None
    out = []
    for pos in value:
        if not (isinstance(pos, list) and len(pos) >= 2 and all(isinstance(c, (int, float)) and not isinstance(c, bool) for c in pos[:2])):
            return None
        try:
            if not all(math.isfinite(c) and abs(c) <= MAX_COORD for c in pos[:2]):
                return None
        except OverflowError:  # a JSON integer too large for a float
            return None
        out.append((float(pos[0]), float(pos[1])))
    return out


def _parse(features: list[dict[str, Any]], problems: list[str]) -> tuple[list[tuple[int, dict, list]], list[tuple[int, dict, tuple]]]:
    """Split features into (index, properties, line coords) and (index, properties, point)."""
    lines, points = [], []
    for i, f in enumerate(features):
        where = f"feature {i}"
        if not isinstance(f, dict) or f.get("type") != "Feature" or not isinstance(f.get("geometry"), dict):
            problems.append(f"{where}: not a Feature with a geometry")
            continue
        props = dict(f.get("properties")) if isinstance(f.get("properties"), dict) else {}
        if "id" not in props and isinstance(f.get("id"), (str, int)):
            props["id"] = str(f["id"])  # the Feature's own id member (RFC 7946 3.2)
        where += f" ({props['id']})" if "id" in props else ""
        geom = f["geometry"]
        gtype, coords = geom.get("type"), geom.get("coordinates")
        if gtype == "LineString":
            parts = [coords]
        elif gtype == "MultiLineString" and isinstance(coords, list):
            parts = coords
        elif gtype in ("Polygon", "MultiPolygon"):
            continue  # rooms, shops, walls: the plan drawn under the map (authoring.plan), not tapes
        elif gtype == "Point":
            pos = _positions([coords])
            if pos is None:
                problems.append(f"{where}: Point coordinates must be [x, y] numbers within +-{MAX_COORD:g}")
            else:
                points.append((i, props, pos[0]))
            continue
        else:
            problems.append(f"{where}: geometry {gtype!r} is not used (LineString and MultiLineString are tapes, Point "
                            "landmarks and POIs, Polygon and MultiPolygon the plan)")
            continue
        for part in parts:
            pos = _positions(part)
            if pos is None or len(pos) < 2:
                problems.append(f"{where}: a LineString needs at least two [x, y] positions, numbers within +-{MAX_COORD:g}")
            else:
                lines.append((i, props, pos))
    return lines, points


def _cut_offsets(k: int, lines: list[LineString], tol: float, near: list[int]) -> list[float]:
    """Offsets along line ``k`` where another line crosses it or ends on it (``near``: the lines
    within ``tol`` of it, ascending; no other can cross it or end on it)."""
    line = lines[k]
    offsets = []
    for j in near:
        if j == k:
            continue
        other = lines[j]
        hits = [Point(other.coords[0]), Point(other.coords[-1])]
        hits = [p for p in hits if line.distance(p) <= tol]
        inter = line.intersection(other)
        hits += [g for g in getattr(inter, "geoms", [inter]) if isinstance(g, Point)]
        for p in hits:
            d = float(line.project(p))
            if tol < d < line.length - tol:
                offsets.append(d)
    offsets.sort()
    merged: list[float] = []
    for d in offsets:
        if not merged or d - merged[-1] > tol:
            merged.append(d)
    return merged


def _pieces(lines: list[LineString], tol: float) -> list[tuple[int, LineString]]:
    """Every line cut where others cross it or end on it; the neighbours of each line come from an
    STRtree (O(n log n) for many short lines, not every pair)."""
    if not lines:
        return []
    tree = STRtree(lines)
    src, dst = tree.query(lines, predicate="dwithin", distance=tol)
    near: list[list[int]] = [[] for _ in lines]
    for i, j in zip(src.tolist(), dst.tolist()):
        near[i].append(j)
    out = []
    for k, line in enumerate(lines):
        cuts = [0.0, *_cut_offsets(k, lines, tol, sorted(near[k])), line.length]
        out.extend((k, substring(line, a, b)) for a, b in zip(cuts, cuts[1:]))
    return out


class _Nodes:
    """Node positions made while cutting, with degrees; a point within ``tol`` of a node made before
    is that node (the first such, in the order made), found through a grid of cell ``tol``."""

    def __init__(self, tol: float) -> None:
        self.tol = tol
        self.rows: list[list] = []  # [x, y, degree]
        self._grid = Grid(max(tol, 1e-9), 0)

    def at(self, x: float, y: float) -> int:
        tol = self.tol
        for k in self._grid.near(x, y, tol):
            nx_, ny_, _deg = self.rows[k]
            if math.hypot(nx_ - x, ny_ - y) <= tol:
                self.rows[k][2] += 1
                return k
        self.rows.append([x, y, 1])
        self._grid.add(len(self.rows) - 1, x, y)
        return len(self.rows) - 1


def _edge_from(props: dict, edge_id: str, a: str, b: str, pts: tuple, problems: list[str], where: str) -> Edge:
    colors = None
    left, right = props.get("left_color"), props.get("right_color")
    if left or right:
        if left in TAPE_COLORS and right in TAPE_COLORS:
            colors = (left, right)
        else:
            problems.append(f"{where}: tape colors {left!r}/{right!r} must be among {', '.join(TAPE_COLORS)}")
    messages = EdgeMessages(str(props.get("message_forward") or ""), str(props.get("message_backward") or ""))
    width = props.get("band_width_m")  # this tape's own band width [m]; absent or null: the venue's
    if width is not None and (isinstance(width, bool) or not isinstance(width, (int, float))):
        problems.append(f"{where}: band_width_m {width!r} must be a number of metres (one colour band, e.g. 0.05), "
                        "or left out for the venue's")
        width = None
    return Edge(edge_id, a, b, pts, colors, bool(props.get("bidirectional", True)), str(props.get("environment") or "indoor"), str(props.get("surface") or ""), messages,
                None if width is None else float(width))


def _build_tapes(venue: Venue, parsed: list[tuple[int, dict, list]], tol: float, problems: list[str]) -> Venue:
    lines = [LineString(c) for _, _, c in parsed]
    pieces = _pieces(lines, tol)
    counts = Counter(k for k, _ in pieces)
    made = _Nodes(tol)
    nodes = made.rows
    ends = []
    for k, piece in pieces:
        coords = list(piece.coords)
        ends.append((made.at(*coords[0]), made.at(*coords[-1]), tuple((round(x, 3), round(y, 3)) for x, y in coords[1:-1])))
    kinds = {1: "end", 2: "corner"}
    venue = replace(venue, nodes=tuple(Node(f"n{i + 1}", round(x, 3) + 0.0, round(y, 3) + 0.0, kinds.get(deg, "junction")) for i, (x, y, deg) in enumerate(nodes)))
    edges, used = [], set()
    for (k, _piece), (a, b, pts) in zip(pieces, ends):
        index, props, _ = parsed[k]
        wanted = str(props.get("id") or "")
        edge_id = wanted if wanted and counts[k] == 1 and wanted not in used else f"e{len(edges) + 1}"
        while edge_id in used:
            edge_id += "_"
        used.add(edge_id)
        if a == b and not pts:
            problems.append(f"feature {index}: a tape shorter than the {tol} m snapping tolerance")
            continue
        edges.append(_edge_from(props, edge_id, f"n{a + 1}", f"n{b + 1}", pts, problems, f"feature {index}"))
    return replace(venue, edges=tuple(edges))


def _name_node(venue: Venue, props: dict, x: float, y: float, tol: float, problems: list[str], where: str) -> Venue:
    near = [n for n in venue.nodes if math.hypot(n.x_m - x, n.y_m - y) <= tol]
    if not near:
        return venue
    node = near[0]
    kind = props.get("node_kind") or node.kind
    if kind not in NODE_KINDS:
        problems.append(f"{where}: node_kind {kind!r} must be one of {', '.join(NODE_KINDS)}")
        return venue
    new_id = str(props.get("id") or node.id)
    if new_id != node.id and new_id in {i.id for i in (*venue.nodes, *venue.edges)}:
        new_id = node.id
    renamed = Node(new_id, node.x_m, node.y_m, kind, str(props.get("name") or node.name))
    edges = tuple(replace(e, from_node=new_id if e.from_node == node.id else e.from_node, to_node=new_id if e.to_node == node.id else e.to_node) for e in venue.edges)
    return replace(venue, nodes=tuple(renamed if n.id == node.id else n for n in venue.nodes), edges=edges)


def _add_point(venue: Venue, props: dict, x: float, y: float, tol: float, problems: list[str], where: str) -> Venue:
    kind = props.get("kind")
    try:
        if kind == "node":
            return _name_node(venue, props, x, y, tol, problems, where)
        if kind in LANDMARK_KINDS:
            venue, lm_id = edits.add_landmark(
                venue, x, y, kind=kind, dictionary=str(props.get("dictionary") or edits.DEFAULT_DICTIONARY),
                size_m=float(props.get("size_m", 0.15)), orientation_deg=props.get("orientation_deg"),
                payload=str(props.get("payload") or ""), text=str(props.get("text") or ""), snap=False,
            )
            lm = venue.landmark(lm_id)
            if kind == "aruco" and isinstance(props.get("marker_id"), int) and props["marker_id"] >= 0:
                lm = replace(lm, marker_id=props["marker_id"])
            return _rename(venue, "landmarks", lm, props)
        if kind == "poi":
            venue, poi_id = edits.add_poi(
                venue, str(props.get("name") or ""), x, y, description=str(props.get("description") or ""),
                side=props.get("side") or None, radius_m=float(props.get("radius_m", 4.0)),
                destination=bool(props.get("destination", True)), category=str(props.get("category") or ""),
            )
            poi = venue.poi(poi_id)
            if props.get("audio"):
                poi = replace(poi, audio=str(props["audio"]))
            return _rename(venue, "pois", poi, props)
    except (EditError, TypeError, ValueError, OverflowError) as exc:  # OverflowError: float() of a huge JSON integer
        problems.append(f"{where}: {exc}")
        return venue
    problems.append(f"{where}: Point kind {kind!r} is unknown (use aruco, qr, poi or node)")
    return venue


def _rename(venue: Venue, field: str, item: Any, props: dict) -> Venue:
    wanted = str(props.get("id") or "")
    taken = {i.id for i in (*venue.nodes, *venue.edges, *venue.landmarks, *venue.pois)}
    new = replace(item, id=wanted) if wanted and wanted not in taken else item
    return replace(venue, **{field: tuple(new if i is item or i.id == item.id else i for i in getattr(venue, field))})


def geojson_to_venue(data: dict[str, Any], venue_id: str, name: str = "", *, tolerance_m: float = SNAP_TOLERANCE_M, source: str = "GeoJSON") -> Venue:
    """Build a venue from a parsed GeoJSON object.

    Raises:
        GeoJsonError: with every problem found (feature index, id, what is wrong).
    """
    from authoring.plan import mercator_to_wgs84, plan_crs

    problems: list[str] = []
    features = _features(data, problems)
    features = [f for f in features if not (isinstance(f, dict) and isinstance(f.get("properties"), dict)
                                            and f["properties"].get("kind") == "connector")]
    levels = {str(f["properties"].get("level")) for f in features if isinstance(f, dict)
              and isinstance(f.get("properties"), dict) and f["properties"].get("level") not in (None, "")}
    if len(levels) > 1:  # tapes are joined by where they meet: two floors would be welded together
        raise GeoJsonError(f"the GeoJSON holds {len(levels)} levels ({', '.join(sorted(levels))}); importing a venue "
                           "with several levels is not supported yet", where=source,
                           hint="import one level at a time (`arianna export VENUE --geojson F --level L`), then add "
                                "the levels and connectors to venue.yaml (venues/README.md, Levels and connectors)")
    lines, points = _parse(features, problems)
    rings = [r for f in features if isinstance(f, dict) and isinstance(f.get("geometry"), dict)
             and f["geometry"].get("type") in ("Polygon", "MultiPolygon") for r in _plan_rings(f["geometry"])]
    if not lines and not rings and not problems:
        problems.append("no LineString features (tapes) and no Polygon with coordinates (a plan): draw the tapes as lines")
    every = [c for _, _, cs in lines for c in cs] + [p for _, _, p in points] + [p for r in rings for p in r]
    crs = "WGS84"
    if every and not problems:
        try:
            crs, _note = plan_crs(data, every)
        except GeoJsonError as exc:
            problems.append(f"{exc.message} ({exc.hint})")
    if crs == "Web Mercator":  # exactly to degrees first; the frame below then works as for WGS84
        lines = [(i, props, [mercator_to_wgs84(*c) for c in cs]) for i, props, cs in lines]
        points = [(i, props, mercator_to_wgs84(*c)) for i, props, c in points]
        every = [mercator_to_wgs84(*c) for c in every]
    frame, geo = _frame(data, every, problems, crs_checked=True) if not problems else (None, None)
    if problems:
        _fail(problems, source)
    conv = (lambda c: frame.to_venue(*c)) if frame else (lambda c: c)
    lines = [(i, props, [conv(c) for c in cs]) for i, props, cs in lines]
    meta = data.get("arianna") if isinstance(data.get("arianna"), dict) else {}
    venue = Venue(id=venue_id, name=name or str(meta.get("name") or venue_id), geo=geo)
    venue = _build_tapes(venue, lines, tolerance_m, problems)
    for i, props, pos in sorted(points, key=lambda item: item[1].get("kind") != "node"):
        where = f"feature {i}" + (f" ({props['id']})" if "id" in props else "")
        if "kind" in props:
            venue = _add_point(venue, props, *conv(pos), tolerance_m, problems, where)
    for e in venue.edges:
        if len(e.points) > MAX_POINTS:
            problems.append(f"tape {e.id}: {len(e.points)} points between its ends, more than the {MAX_POINTS} a tape "
                            "may have; simplify the line (e.g. QGIS Vector > Geometry Tools > Simplify) and export again")
    if problems:
        _fail(problems, source)
    return venue
