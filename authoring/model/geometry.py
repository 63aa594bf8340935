"""Plane geometry the editor needs on a venue that may still be incomplete.

Works on any :class:`~runtime.venue.model.Venue`, also one the runtime's validator rejects (an
edge to a missing node is skipped), which is why it does not build a
:class:`~runtime.venue.graph.VenueGraph`.

Bearing convention shown to installers (they measure with a compass and a tape measure): a
**compass bearing** ``b`` in degrees clockwise from north. Without a geo-reference, north is the
plan's +y axis. With one, the venue +y axis points ``geo.bearing_deg`` clockwise from north, so
the bearing in the plan is ``p = b - geo.bearing_deg`` and a distance ``d`` gives

    dx_m = d * sin(p),   dy_m = d * cos(p).

A point ``q`` snapped onto an edge polyline gets the nearest point ``s`` (shapely ``project`` /
``interpolate``), the offset along the edge from its from-node, the edge direction ``t`` there
and the signed cross-track ``c = t x (q - s)`` (z of the 2-D cross product), + when ``q`` lies
to the LEFT of the edge walked from->to, as in :mod:`runtime.venue.graph`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from shapely.geometry import LineString, Point

from runtime.venue.model import Edge, Venue

__all__ = [
    "Snap",
    "edge_coords",
    "edge_line",
    "snap_to_tapes",
    "point_from_bearing",
    "bearing_between",
    "split_coords",
    "venue_bounds",
]

MIN_EDGE_M = 1e-6  # [m] shorter polylines are degenerate and cannot be snapped onto


@dataclass(frozen=True, slots=True)
class Snap:
    """A point snapped onto a tape.

    Attributes:
        edge_id: the edge; offset_m: distance along it from its from-node [m].
        x_m, y_m: the snapped point [m]; bearing_deg: edge direction there, CCW from +x [deg].
        distance_m: distance of the query point to the tape [m].
        cross_track_m: signed distance, + to the left of the edge walked from->to [m].
    """

    edge_id: str
    offset_m: float
    x_m: float
    y_m: float
    bearing_deg: float
    distance_m: float
    cross_track_m: float

    @property
    def side(self) -> str:
        """"left" or "right" of the tape walked from->to ("ahead" when on the tape)."""
        if abs(self.cross_track_m) < 1e-9:
            return "ahead"
        return "left" if self.cross_track_m > 0 else "right"


def edge_coords(venue: Venue, edge: Edge) -> list[tuple[float, float]] | None:
    """The edge polyline from->to (from-node, intermediate points, to-node); None if a node is missing."""
    ids = {n.id: n for n in venue.nodes}
    a, b = ids.get(edge.from_node), ids.get(edge.to_node)
    if a is None or b is None:
        return None
    return [(a.x_m, a.y_m), *[(float(x), float(y)) for x, y in edge.points], (b.x_m, b.y_m)]


def edge_line(venue: Venue, edge: Edge) -> LineString | None:
    """The edge as a shapely LineString, None when a node is missing or it has no length."""
    coords = edge_coords(venue, edge)
    if coords is None:
        return None
    line = LineString(coords)
    return line if line.length > MIN_EDGE_M else None


def _direction_at(line: LineString, offset_m: float) -> tuple[float, float]:
    """Unit direction of ``line`` at ``offset_m`` (of the segment holding it)."""
    coords = list(line.coords)
    along = 0.0
    for (x0, y0), (x1, y1) in zip(coords, coords[1:]):
        seg = math.hypot(x1 - x0, y1 - y0)
        if seg > MIN_EDGE_M and (along + seg >= offset_m - 1e-9 or (x1, y1) == coords[-1]):
            return (x1 - x0) / seg, (y1 - y0) / seg
        along += seg
    (x0, y0), (x1, y1) = coords[0], coords[-1]
    seg = max(math.hypot(x1 - x0, y1 - y0), MIN_EDGE_M)
    return (x1 - x0) / seg, (y1 - y0) / seg


def snap_to_tapes(venue: Venue, x_m: float, y_m: float, edge_id: str | None = None) -> Snap | None:
    """Snap a point onto the nearest tape (or onto ``edge_id``); None when the venue has no tape."""
    best: Snap | None = None
    q = Point(x_m, y_m)
    for edge in venue.edges:
        if edge_id is not None and edge.id != edge_id:
            continue
        line = edge_line(venue, edge)
        if line is None:
            continue
        offset = float(line.project(q))
        s = line.interpolate(offset)
        tx, ty = _direction_at(line, offset)
        cross = tx * (y_m - s.y) - ty * (x_m - s.x)
        dist = float(q.distance(s))
        if best is None or dist < best.distance_m:
            best = Snap(edge.id, offset, float(s.x), float(s.y), math.degrees(math.atan2(ty, tx)), dist, cross)
    return best


def point_from_bearing(venue: Venue, x_m: float, y_m: float, bearing_deg: float, distance_m: float) -> tuple[float, float]:
    """The point ``distance_m`` from (x_m, y_m) at compass ``bearing_deg`` (clockwise from north)."""
    plan_deg = bearing_deg - (venue.geo.bearing_deg if venue.geo else 0.0)
    p = math.radians(plan_deg)
    return x_m + distance_m * math.sin(p), y_m + distance_m * math.cos(p)


def bearing_between(venue: Venue, x0_m: float, y0_m: float, x1_m: float, y1_m: float) -> tuple[float, float]:
    """(compass bearing [deg, 0..360), distance [m]) from one point to another; the inverse of :func:`point_from_bearing`."""
    dx, dy = x1_m - x0_m, y1_m - y0_m
    plan_deg = math.degrees(math.atan2(dx, dy))
    bearing = (plan_deg + (venue.geo.bearing_deg if venue.geo else 0.0)) % 360.0
    return bearing, math.hypot(dx, dy)


def split_coords(coords: list[tuple[float, float]], offset_m: float) -> tuple[list[tuple[float, float]], list[tuple[float, float]], tuple[float, float]]:
    """Cut a polyline at ``offset_m``: (points before, points after, cut point), intermediate points only.

    The returned point lists exclude both end nodes and the cut point itself, ready to become the
    ``points`` of the two halves of a split edge.
    """
    line = LineString(coords)
    cut = line.interpolate(offset_m)
    before: list[tuple[float, float]] = []
    after: list[tuple[float, float]] = []
    along = 0.0
    for i, (x, y) in enumerate(coords):
        if i > 0:
            along += math.hypot(x - coords[i - 1][0], y - coords[i - 1][1])
        if i in (0, len(coords) - 1):
            continue
        if along < offset_m - 1e-9:
            before.append((x, y))
        elif along > offset_m + 1e-9:
            after.append((x, y))
    return before, after, (float(cut.x), float(cut.y))


def venue_bounds(venue: Venue) -> tuple[float, float, float, float] | None:
    """(min_x, min_y, max_x, max_y) of everything drawn [m], None for an empty venue."""
    xs: list[float] = []
    ys: list[float] = []
    for n in venue.nodes:
        xs.append(n.x_m)
        ys.append(n.y_m)
    for e in venue.edges:
        for x, y in e.points:
            xs.append(x)
            ys.append(y)
    for item in (*venue.landmarks, *venue.pois):
        xs.append(item.x_m)
        ys.append(item.y_m)
    if not xs:
        return None
    return min(xs), min(ys), max(xs), max(ys)
