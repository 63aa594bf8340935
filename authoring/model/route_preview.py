"""Route preview: the route between two places and the instructions the navigator would speak.

Uses the runtime's own code (:class:`runtime.venue.graph.VenueGraph` and
:func:`runtime.guidance.wording.route_instructions`), so what the installer hears here is what a
user will hear.
"""

from __future__ import annotations

from dataclasses import dataclass

from runtime.venue.model import Venue

__all__ = ["Preview", "place_choices", "preview_route"]


@dataclass(frozen=True, slots=True)
class Preview:
    """A previewed route: its polyline in walking order [m], length [m] and instructions."""

    coords: tuple[tuple[float, float], ...]
    length_m: float
    instructions: tuple  # runtime.guidance.wording.Instruction values
    #: a venue with levels: (level id, the route's polyline on that level) in walking order
    legs: tuple[tuple[str, tuple[tuple[float, float], ...]], ...] = ()

    def coords_on(self, level: str | None) -> tuple[tuple[float, float], ...]:
        """The route's polyline on one level (all of it in a one-floor venue)."""
        if not self.legs or level is None:
            return self.coords
        return tuple(pt for lv, pts in self.legs if lv == level for pt in pts)


def place_choices(venue: Venue) -> list[tuple[str, str]]:
    """(label, ref) of the places a route can start or end at: destinations first, then other POIs, nodes."""
    at = (lambda el: f", level {el.level}" if venue.levels and el.level else "")
    out = [(f"{p.name} ({p.id}{at(p)})", p.id) for p in venue.pois if p.destination]
    out += [(f"{p.name} ({p.id}, not a destination{at(p)})", p.id) for p in venue.pois if not p.destination]
    out += [(f"node {n.id}" + (f" {n.name}" if n.name else "") + (f" (level {n.level})" if venue.levels else ""), n.id)
            for n in venue.nodes]
    return out


def preview_route(venue: Venue, start: str, goal: str, profile: str = "shortest", lang: str | None = None) -> Preview:
    """The route from ``start`` to ``goal`` (POI, node or landmark ids) and its spoken instructions,
    in ``lang`` (default: the venue's language; a venue with levels: English so far).

    A venue with levels: the route across levels the person's ``profile`` allows
    (:class:`runtime.venue.levelroute.LevelRouter`), worded by :mod:`runtime.guidance.floors`; its
    polyline joins the legs of every level in walking order (a connector is the straight line
    between its ends).

    Raises:
        AriannaError: unknown place, unreachable goal (with the profile's reason), or a venue the graph
        cannot be built from.
    """
    from runtime.guidance.wording import route_instructions
    from runtime.venue.graph import VenueGraph

    if venue.levels:
        from runtime.guidance.floors import level_route_instructions
        from runtime.venue.levelroute import LevelRouter

        router = LevelRouter(venue)
        lroute = router.route(start, goal, profile)
        coords: list[tuple[float, float]] = []
        legs = []
        for leg in lroute.floors:
            pts = tuple((float(x), float(y)) for x, y in router.graph(leg.level).route_polyline(leg.route).coords)
            coords += pts
            legs.append((leg.level, pts))
        return Preview(tuple(coords), float(lroute.length_m), tuple(level_route_instructions(router, lroute, goal)), tuple(legs))
    graph = VenueGraph(venue)
    route = graph.route(start, goal)
    coords = tuple((float(x), float(y)) for x, y in graph.route_polyline(route).coords)
    return Preview(coords, float(route.length_m), tuple(route_instructions(graph, route, venue, goal_ref=goal, lang=lang)))
