"""From waypoints in a venue to the passes the walker walks (laps, back and forth, stops at POIs).

``plan_walk`` routes between consecutive waypoints with :class:`runtime.venue.graph.VenueGraph`
and joins the legs into one route. A route that ends where it starts (a loop) is walked ``laps``
times without stopping, as one pass; an open route is walked back and forth, one pass per
direction, with a turn on the spot in between; a tape vertex that turns more than 120 degrees also
ends a pass (the walker stops and pivots there, as nobody walks round a hairpin at speed). With
``duration_s`` passes are added until the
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
SHARP_TURN_RAD = math.radians(120.0)  # [rad] sharper tape turns are walked by stopping and pivoting


@dataclass(frozen=True, eq=False)
class WalkPlan:
    """The polylines to walk and the planned rests (``at_m`` are along the rounded path, set later)."""

    route: Route
    polyline: np.ndarray
    passes: tuple[np.ndarray, ...]
    closed: bool
    stops: tuple[tuple[int, float, str], ...]  # (pass index, along the pass [m], poi id)
    turns: tuple[float, ...] = ()  # [rad] turned on the spot between pass k and k+1 (+ left)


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
        walks = [np.vstack([line] + [lap] * (n_passes - 1))]
        stops = [(0, k * length + a, pid) for k in range(n_passes) for a, pid in stops_one]
        turns: list[float] = []
    else:
        walks = [line if k % 2 == 0 else line[::-1].copy() for k in range(n_passes)]
        stops = [(k, a if k % 2 == 0 else length - a, pid) for k in range(n_passes) for a, pid in stops_one]
        turns = [math.pi] * (n_passes - 1)
    passes, turns, stops = _split_sharp(walks, turns, stops)
    return WalkPlan(route, line, tuple(passes), closed, tuple(stops), tuple(turns))


def _split_sharp(walks: list[np.ndarray], turns: list[float], stops: list[tuple[int, float, str]]):
    """Split every pass at vertices that turn more than SHARP_TURN_RAD (a pivot on the spot there)."""
    passes, all_turns, index_map = [], [], []
    for k, w in enumerate(walks):
        seg = np.diff(w, axis=0)
        heading = np.arctan2(seg[:, 1], seg[:, 0])
        turn = np.angle(np.exp(1j * np.diff(heading)))
        cuts = [i + 1 for i in np.nonzero(np.abs(turn) > SHARP_TURN_RAD)[0]]
        bounds = [0, *cuts, len(w) - 1]
        along = np.concatenate([[0.0], np.cumsum(np.hypot(seg[:, 0], seg[:, 1]))])
        index_map.append([(len(passes) + j, along[a], along[b]) for j, (a, b) in enumerate(zip(bounds, bounds[1:]))])
        for j, (a, b) in enumerate(zip(bounds, bounds[1:])):
            passes.append(w[a : b + 1])
            if j < len(cuts):
                all_turns.append(float(turn[cuts[j] - 1]))
        if k < len(turns):
            all_turns.append(turns[k])
    new_stops = []
    for k, a, pid in stops:
        j, a0, _ = next((m for m in index_map[k] if a <= m[2]), index_map[k][-1])
        new_stops.append((j, a - a0, pid))
    return passes, all_turns, new_stops


def rests_for(plan: WalkPlan, pass_ends_m: tuple[float, ...], pass_lengths_m: list[float], cfg: SimConfig) -> list[Rest]:
    """The walk's rests along the rounded path: start, POI stops, turnarounds, end."""
    rests = [Rest(0.0, cfg.stand_still_s, 0.0, "start")]
    starts = [0.0] + list(pass_ends_m[:-1])
    for k, along, pid in plan.stops:
        # the rounded pass is slightly shorter than the polyline; scale the stop onto it
        raw = float(np.sum(np.hypot(*np.diff(plan.passes[k], axis=0).T)))
        rests.append(Rest(starts[k] + along * pass_lengths_m[k] / raw, cfg.poi_stop_s, 0.0, f"poi:{pid}"))
    for e, turn in zip(pass_ends_m[:-1], plan.turns):
        rests.append(Rest(e, cfg.turnaround_s * abs(turn) / math.pi, turn, "turnaround"))
    rests.append(Rest(pass_ends_m[-1], cfg.end_still_s, 0.0, "end"))
    return rests
