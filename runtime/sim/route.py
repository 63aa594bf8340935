"""From waypoints in a venue to the passes the walker walks (laps, back and forth, stops at POIs).

``plan_walk`` routes between consecutive waypoints with :class:`runtime.venue.graph.VenueGraph`
and joins the legs into one route. A route that ends where it starts (a loop) is walked ``laps``
times without stopping, as one pass; an open route is walked back and forth, one pass per
direction, with a turn on the spot in between. With ``duration_s`` passes are added until the
estimated walking time exceeds it (the walk is cut at exactly ``duration_s`` later).

Stops (``stop_at_pois``): every point of interest within ``POI_STOP_RADIUS_M`` of the route's
first pass is a rest of ``poi_stop_s`` at its projection on the route (not at the very start or
end); with laps or passes the stops are repeated on each pass.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
from shapely.geometry import LineString, Point

from runtime.errors import UsageError
from runtime.sim.config import SimConfig
from runtime.sim.walker import Rest
from runtime.venue.graph import Route, VenueGraph
from runtime.venue.model import Venue

__all__ = ["POI_STOP_RADIUS_M", "WalkPlan", "plan_walk", "join_routes", "rests_for"]

POI_STOP_RADIUS_M = 1.5  # [m]
_CLOSED_M = 0.05  # [m] a route whose ends are this close is a loop


@dataclass(frozen=True, eq=False)
class WalkPlan:
    """The polylines to walk and the planned rests (``at_m`` are along the rounded path, set later)."""

    route: Route
    polyline: np.ndarray
    passes: tuple[np.ndarray, ...]
    closed: bool
    stops: tuple[tuple[int, float, str], ...]  # (pass index, along the pass [m], poi id)


def join_routes(routes: list[Route]) -> Route:
    """One Route from consecutive legs (pieces and turns shifted along; the joins are not turns)."""
    if len(routes) == 1:
        return routes[0]
    pieces, turns, nodes, offset = [], [], [], 0.0
    for r in routes:
        pieces.extend(replace(p, start_m=p.start_m + offset) for p in r.pieces)
        turns.extend(replace(t, at_m=t.at_m + offset) for t in r.turns)
        nodes.extend(n for n in r.nodes if not nodes or n != nodes[-1])
        offset += r.length_m
    return Route(routes[0].start, routes[-1].goal, tuple(pieces), tuple(nodes), offset, tuple(turns))


def _polyline(graph: VenueGraph, routes: list[Route]) -> np.ndarray:
    pts: list[tuple[float, float]] = []
    for r in routes:
        for q in graph.route_polyline(r).coords:
            if not pts or math.dist(pts[-1], q) > 1e-9:
                pts.append((float(q[0]), float(q[1])))
    if len(pts) < 2:
        raise UsageError("the route has no length: start and destination are the same place",
                         hint="choose a destination away from the start, or use --via")
    return np.asarray(pts)


def _stops(venue: Venue, line: np.ndarray, cfg: SimConfig) -> list[tuple[float, str]]:
    if not cfg.stop_at_pois:
        return []
    ls = LineString(line)
    out = []
    for poi in venue.pois:
        p = Point(poi.x_m, poi.y_m)
        if ls.distance(p) <= POI_STOP_RADIUS_M:
            along = float(ls.project(p))
            if 1.0 < along < ls.length - 1.0:
                out.append((along, poi.id))
    return sorted(out)


def plan_walk(venue: Venue, graph: VenueGraph, waypoints: list[str], cfg: SimConfig) -> WalkPlan:
    """Route the waypoints and lay out the passes and stops of the walk."""
    if len(waypoints) < 2:
        raise UsageError("a walk needs a start and a destination", hint="give --from A --to B")
    routes = [graph.route(a, b) for a, b in zip(waypoints, waypoints[1:])]
    route = join_routes(routes)
    line = _polyline(graph, routes)
    closed = math.dist(line[0], line[-1]) < _CLOSED_M
    length = float(np.sum(np.hypot(*np.diff(line, axis=0).T)))
    stops_one = _stops(venue, line, cfg)
    n_passes = cfg.laps
    if cfg.duration_s > 0:
        per_pass_s = length / (cfg.speed_mps * cfg.turn_slowdown**0.5) + len(stops_one) * cfg.poi_stop_s + cfg.turnaround_s
        n_passes = max(1, int(math.ceil(1.3 * (cfg.duration_s - cfg.stand_still_s) / per_pass_s)) + 1)
    if closed:
        lap = line[1:]
        passes = (np.vstack([line] + [lap] * (n_passes - 1)),)
        stops = tuple((0, k * length + a, pid) for k in range(n_passes) for a, pid in stops_one)
    else:
        passes = tuple(line if k % 2 == 0 else line[::-1].copy() for k in range(n_passes))
        stops = tuple((k, a if k % 2 == 0 else length - a, pid) for k in range(n_passes) for a, pid in stops_one)
    return WalkPlan(route, line, passes, closed, stops)


def rests_for(plan: WalkPlan, pass_ends_m: tuple[float, ...], pass_lengths_m: list[float], cfg: SimConfig) -> list[Rest]:
    """The walk's rests along the rounded path: start, POI stops, turnarounds, end."""
    rests = [Rest(0.0, cfg.stand_still_s, 0.0, "start")]
    starts = [0.0] + list(pass_ends_m[:-1])
    for k, along, pid in plan.stops:
        # the rounded pass is slightly shorter than the polyline; scale the stop onto it
        raw = float(np.sum(np.hypot(*np.diff(plan.passes[k], axis=0).T)))
        rests.append(Rest(starts[k] + along * pass_lengths_m[k] / raw, cfg.poi_stop_s, 0.0, f"poi:{pid}"))
    for e in pass_ends_m[:-1]:
        rests.append(Rest(e, cfg.turnaround_s, math.pi, "turnaround"))
    rests.append(Rest(pass_ends_m[-1], cfg.end_still_s, 0.0, "end"))
    return rests
