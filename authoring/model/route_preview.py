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


def place_choices(venue: Venue) -> list[tuple[str, str]]:
    """(label, ref) of the places a route can start or end at: destinations first, then other POIs, nodes."""
    out = [(f"{p.name} ({p.id})", p.id) for p in venue.pois if p.destination]
    out += [(f"{p.name} ({p.id}, not a destination)", p.id) for p in venue.pois if not p.destination]
    out += [(f"node {n.id}" + (f" {n.name}" if n.name else ""), n.id) for n in venue.nodes]
    return out


def preview_route(venue: Venue, start: str, goal: str) -> Preview:
    """The route from ``start`` to ``goal`` (POI, node or landmark ids) and its spoken instructions.

    Raises:
        AriannaError: unknown place, unreachable goal, or a venue the graph cannot be built from.
    """
    from runtime.guidance.wording import route_instructions
    from runtime.venue.graph import VenueGraph

    graph = VenueGraph(venue)
    route = graph.route(start, goal)
    coords = tuple((float(x), float(y)) for x, y in graph.route_polyline(route).coords)
    return Preview(coords, float(route.length_m), tuple(route_instructions(graph, route, venue, goal_ref=goal)))
