"""The known start pose of a navigated walk (the paper assumes initial position and heading known).

A start place (node, POI or landmark) gives its tape position; the heading is the walking direction
of the route from there to the destination (the user faces the way they will walk), or the tape's
bearing when the two coincide. A recording's ground truth gives its first sample.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from runtime.guidance.engine import find_poi
from runtime.values import TruthSample
from runtime.venue.graph import VenueGraph

__all__ = ["StartPose", "start_from_place", "start_from_truth"]


@dataclass(frozen=True, slots=True)
class StartPose:
    """Where and facing which way the walk starts, in the venue frame."""

    t_s: float
    x_m: float
    y_m: float
    heading_rad: float


def start_from_place(graph: VenueGraph, place: str, destination: str | None = None) -> StartPose:
    """The start at a named place, facing along the route to ``destination``.

    Raises:
        UsageError: unknown place or destination (the message lists what exists).
    """
    pos = graph.resolve(place)
    heading = pos.bearing_rad
    if destination is not None:
        route = graph.route(pos, graph.resolve(find_poi(graph.venue, destination).id))
        if route.length_m > 0.0:
            heading = graph.route_point(route, 0.0).bearing_rad
    return StartPose(0.0, pos.x_m, pos.y_m, heading)


def start_from_truth(truth: Sequence[TruthSample]) -> StartPose:
    """The first ground-truth sample as the start."""
    s = truth[0]
    return StartPose(s.t_s, s.x_m, s.y_m, s.heading_rad)
