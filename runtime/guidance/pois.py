"""Where a point of interest is for the walker, from the route's geometry at the moment of speaking.

The POI is projected onto the route near the walker (the stretch ``WINDOW_M`` either side of the
walker's along-route distance a): its foot at along f, and its lateral offset l from the route,
+ left of the walking direction there. Then, walking the route forwards:

* the next bend b of the route (a node's turn or a bend inside an edge, :func:`bends_along`)
  makes the callout wait while the walker is within ``SPEAK_M`` of it or through it (less than
  ``PAST_TURN_M`` beyond): the sentence would run into the turn, where left and right change; and
  while the POI lies after it (f > b). The POI is then said once the
  walker is past the turn, with the side seen from the new direction (it is "after the turn, on
  your left" when said);
* |l| >= ``SIDE_MIN_M``: "left" / "right" while f >= a - ``BEHIND_M``, "behind" once it is passed;
* |l| < ``SIDE_MIN_M`` (on the tape): "here" within ``AT_POI_M``, "ahead" when f > a (nothing but
  straight tape between: turns were handled above), else "behind".

Walking against the route (heading more than 90 degrees off it) or off it, the route says nothing
about left and right: the callout has no side (``""``).

The POI file's ``side`` is not used here: it is the author's hint for one direction of one edge,
checked against the geometry by the validator (``side-mismatch``, runtime.venue.checks_geometry).

Example::

    >>> callout_side(PoiPlace(along_m=12.0, lateral_m=0.4), 9.0, ())
    'left'
    >>> callout_side(PoiPlace(along_m=12.0, lateral_m=0.4), 9.0, (10.0,)) is None  # after a turn: wait
    True
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from shapely.geometry import LineString, Point
from shapely.ops import substring

from runtime.venue.model import Poi
from runtime.venue.spatial import Grid

__all__ = ["AT_POI_M", "PoiCallouts", "PoiPlace", "bends_along", "callout_side", "poi_place"]

SIDE_MIN_M = 0.3  # [m] closer than this to the route line the POI is on the tape (no left/right)
AT_POI_M = 0.5  # [m] a POI on the tape this close along the route is where the walker is
SPEAK_M = 3.0  # [m] walked while a callout is spoken (~2.5 s at 1.2 m/s): it must not run into a turn
PAST_TURN_M = 1.0  # [m] this far beyond a turn the walker faces the new way
BEHIND_M = 1.0  # [m] a POI this far behind along the route has been passed
WINDOW_M = 10.0  # [m] the stretch of route either side of the walker the POI is projected on
FORGET_M = 5.0  # [m] a queued POI this far beyond its radius is not said any more
SCAN_MAX = 64  # [-] more POIs left than this: only those a grid files near the walker are tested


@dataclass(frozen=True, slots=True)
class PoiPlace:
    """A POI's foot on the route (along it [m]) and its lateral offset there [m], + left."""

    along_m: float
    lateral_m: float


def poi_place(route_line: LineString, bearing_at, xy: tuple[float, float], along_m: float,
              window_m: float = WINDOW_M) -> PoiPlace:
    """Project ``xy`` onto the route stretch ``along_m`` +- ``window_m``.

    Args:
        route_line: the route polyline in walking order (``VenueGraph.route_polyline``).
        bearing_at: along_m -> walking direction of the route there [rad].
        xy: the POI; along_m: the walker's along-route distance [m].
    """
    lo = max(along_m - window_m, 0.0)
    hi = min(along_m + window_m, route_line.length)
    piece = substring(route_line, lo, hi) if hi > lo else route_line
    p = Point(xy)
    if piece.geom_type == "Point":  # a zero-length stretch
        foot_along = lo
        fx, fy = piece.x, piece.y
    else:
        d = float(piece.project(p))
        foot_along = lo + d
        foot = piece.interpolate(d)
        fx, fy = foot.x, foot.y
    b = bearing_at(foot_along)
    dx, dy = xy[0] - fx, xy[1] - fy
    return PoiPlace(foot_along, math.cos(b) * dy - math.sin(b) * dx)


def callout_side(place: PoiPlace, along_m: float, bends_at_m: Sequence[float]) -> str | None:
    """The side to say now ("left", "right", "ahead", "here", "behind"), or None: wait (a turn
    comes first, see the module docstring). ``bends_at_m``: where the route turns [m], in order."""
    for at_m in bends_at_m:
        if along_m >= at_m + PAST_TURN_M:
            continue  # behind the walker
        if along_m > at_m - SPEAK_M or place.along_m > at_m:
            return None  # the sentence would run into the turn, or the POI lies after it
        break
    gap_m = place.along_m - along_m
    if abs(place.lateral_m) >= SIDE_MIN_M:
        if gap_m < -BEHIND_M:
            return "behind"
        return "left" if place.lateral_m > 0 else "right"
    if abs(gap_m) <= AT_POI_M:
        return "here"
    return "ahead" if gap_m > 0 else "behind"


def bends_along(route_line: LineString, min_rad: float) -> tuple[float, ...]:
    """Along-route distances [m] of the route polyline's vertices where it turns by ``min_rad`` or
    more (nodes and the bends inside an edge alike)."""
    xy = list(route_line.coords)
    out, along = [], 0.0
    for i in range(1, len(xy) - 1):
        along += math.dist(xy[i - 1], xy[i])
        a_in = math.atan2(xy[i][1] - xy[i - 1][1], xy[i][0] - xy[i - 1][0])
        a_out = math.atan2(xy[i + 1][1] - xy[i][1], xy[i + 1][0] - xy[i][0])
        if abs(math.remainder(a_out - a_in, 2.0 * math.pi)) >= min_rad:
            out.append(along)
    return tuple(out)


class PoiCallouts:
    """The POIs not called out yet: queued when the walker comes within their radius, handed out
    one at a time with the side to say (:func:`callout_side`); dropped once the walker is
    ``FORGET_M`` beyond a queued POI's radius without it having been said."""

    def __init__(self, pois: Sequence[Poi]) -> None:
        self._left = [(p.x_m, p.y_m, p.radius_m, p) for p in pois]
        self.queue: list[Poi] = []
        self._reach_m = max((q[2] for q in self._left), default=0.0)  # [m] the largest radius
        self._grid: tuple[list, Grid] | None = None  # (the _left it files, the grid)

    def _nearby(self, x_m: float, y_m: float) -> list:
        """The POIs left that may be within their radius of (x, y), in venue order: all of them
        when few, else those a grid (cell: the largest radius) files near the point."""
        if len(self._left) <= SCAN_MAX:
            return self._left
        if self._grid is None or self._grid[0] is not self._left:
            self._grid = (self._left, Grid.of_points([(q[0], q[1]) for q in self._left], max(self._reach_m, 1.0)))
        return [self._left[i] for i in self._grid[1].near(x_m, y_m, self._reach_m)]

    def skip_near(self, x_m: float, y_m: float, within_m: float) -> None:
        """Never call out the POIs within ``within_m`` of (x, y): where the walk starts, the walker
        knows where they are ("You are at Main exit" is no first sentence at the entrance)."""
        self._left = [q for q in self._left if math.hypot(q[0] - x_m, q[1] - y_m) > within_m]

    def reach(self, x_m: float, y_m: float) -> None:
        """Queue the POIs within their radius of (x, y); forget queued ones now far away."""
        near = [q for q in self._nearby(x_m, y_m) if math.hypot(q[0] - x_m, q[1] - y_m) <= q[2]]
        if near:
            self.queue.extend(q[3] for q in near)
            self._left = [q for q in self._left if q not in near]
        self.queue = [p for p in self.queue if math.hypot(p.x_m - x_m, p.y_m - y_m) <= p.radius_m + FORGET_M]

    def next(self, route_line: LineString, bearing_at, bends_at_m: Sequence[float], along_m: float,
             on_route: bool, sigma_m: float = 0.0) -> tuple[Poi, str] | None:
        """The first queued POI that may be said now and its side ("" off the route), or None.
        A POI whose radius is smaller than the position's sigma ``sigma_m`` waits (the walker may
        not be near it at all)."""
        for i, p in enumerate(self.queue):
            if sigma_m > p.radius_m:
                continue
            side = ""
            if on_route:
                side = callout_side(poi_place(route_line, bearing_at, (p.x_m, p.y_m), along_m), along_m, bends_at_m)
                if side is None:
                    continue
            del self.queue[i]
            return p, side
        return None
