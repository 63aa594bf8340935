"""Where the walker is along a route: along-route distance from the map match, and off-route tests.

A match (edge e, offset o) lies on route piece k when e is the piece's edge and o is within its
offsets (with a tolerance); then along = start_m(k) + (o - start_offset(k)) for a piece walked
forward, start_m(k) + (start_offset(k) - o) backward. An edge may be walked twice on one route (rare),
so of the pieces that fit, the one whose along is nearest the previous along wins. Behind the start
on the first edge counts as on the route with a negative along (the walker set off the wrong way:
the residual grows and the wrong-way warning handles it, no new route is needed).

A match on no piece is "near" the route while it is within ``reroute_m`` of the route polyline
(e.g. the first decimetres of another branch at a junction: map matching may pick any edge at a
node), and "off" the route beyond it: the navigator then plans a new route.
"""

from __future__ import annotations

import math

import numpy as np
import shapely
from shapely.geometry import Point

from runtime.values import MapMatch
from runtime.venue.graph import Route, TapePosition, VenueGraph
from runtime.venue.model import Venue

__all__ = ["NEAR_ROUTE", "OFF_ROUTE", "ON_ROUTE", "RouteTracker"]

ON_ROUTE, NEAR_ROUTE, OFF_ROUTE = "on", "near", "off"
OFFSET_TOL_M = 0.5  # [m] a match this far beyond a piece's ends still counts as on it


class RouteTracker:
    """Follows one route: the along-route distance of the walker and whether they left it."""

    def __init__(self, graph: VenueGraph, route: Route, reroute_m: float = 1.0) -> None:
        self.graph = graph
        self.route = route
        self.reroute_m = reroute_m
        self.polyline = graph.route_polyline(route)
        self.along_m = 0.0
        self.piece_index = 0

    @property
    def residual_m(self) -> float:
        """Distance left to the goal along the route [m] (0 once past it)."""
        return max(self.route.length_m - self.along_m, 0.0)

    def locate(self, match: MapMatch) -> tuple[float, int] | None:
        """(along_m, piece index) of a match on the route, or None when its edge piece is not there."""
        best: tuple[float, int] | None = None
        for k, piece in enumerate(self.route.pieces):
            if piece.edge_id != match.edge_id:
                continue
            lo, hi = sorted((piece.start_offset_m, piece.end_offset_m))
            if k == 0:  # behind the start on the first edge is still this route (turned around)
                lo, hi = (0.0, hi) if piece.forward else (lo, self.graph.length(piece.edge_id))
            if not lo - OFFSET_TOL_M <= match.offset_m <= hi + OFFSET_TOL_M:
                continue
            delta = match.offset_m - piece.start_offset_m
            along = piece.start_m + (delta if piece.forward else -delta)
            if best is None or abs(along - self.along_m) < abs(best[0] - self.along_m):
                best = (along, k)
        return best

    def distance_from_route_m(self, x_m: float, y_m: float) -> float:
        """Straight distance from a point to the route [m]: its polyline, or the whole first edge
        (behind the start counts as on the route, see the module docstring)."""
        p = Point(x_m, y_m)
        d = float(self.polyline.distance(p))
        if self.route.pieces:
            d = min(d, float(self.graph.line(self.route.pieces[0].edge_id).distance(p)))
        return d

    def update(self, match: MapMatch) -> str:
        """Advance with a new match; ON_ROUTE, NEAR_ROUTE (along kept) or OFF_ROUTE."""
        found = self.locate(match)
        if found is not None:
            self.along_m, self.piece_index = found
            return ON_ROUTE
        if self.distance_from_route_m(match.x_m, match.y_m) <= self.reroute_m:
            return NEAR_ROUTE
        return OFF_ROUTE

    def point(self, along_m: float | None = None) -> TapePosition:
        """The route position at ``along_m`` (default: the walker's), bearing in walking direction."""
        a = self.along_m if along_m is None else along_m
        return self.graph.route_point(self.route, min(max(a, 0.0), self.route.length_m))

    def bearing_rad(self) -> float:
        """Walking direction of the route at the walker's position [rad]."""
        return self.graph.route_bearing(self.route, min(max(self.along_m, 0.0), self.route.length_m))

    @staticmethod
    def heading_against(heading_rad: float, bearing_rad: float) -> float:
        """Absolute angle between a heading and the route's walking direction [rad]."""
        return abs(math.remainder(heading_rad - bearing_rad, 2.0 * math.pi))


MARKER_ON_ROUTE_M = 1.0  # [m] a marker this close to the route's line is passed over by the camera


def markers_along(venue: Venue, polyline: shapely.LineString) -> tuple[float, ...]:
    """The distances along ``polyline`` (a route's line) of the venue's markers that lie on it
    (within :data:`MARKER_ON_ROUTE_M`), sorted."""
    if not venue.landmarks:
        return ()
    pts = shapely.points(np.array([[lm.x_m, lm.y_m] for lm in venue.landmarks], dtype=float))
    near = shapely.distance(polyline, pts) <= MARKER_ON_ROUTE_M
    return tuple(sorted(float(m) for m in shapely.line_locate_point(polyline, pts[near])))
