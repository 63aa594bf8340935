"""What the tape detector should see in a frame, from the true pose: the reference for vision tests.

For a phone at floor point ``p`` with heading ``psi`` (device +y on the floor), take the nearest
tape position ``q`` on the venue graph, with edge bearing ``b`` (from->to: the direction along which
the edge's left color lies on the left). Then, in the conventions of
:class:`runtime.values.TapeObservation`,

    angle_rad = wrap(b - psi)                          (tape direction relative to device +y, CCW +)
    offset_m  = (q - p) . (sin psi, -cos psi)          (+ when the tape is to the right)

``distance_m`` is |q - p|; a frame far from every tape (more than ~1.5 m) will not show it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from runtime.venue.graph import VenueGraph

__all__ = ["TapeTruth", "tape_truth"]


@dataclass(frozen=True, slots=True)
class TapeTruth:
    """The true tape angle [rad] and offset [m] seen from a pose, the edge and its distance [m]."""

    angle_rad: float
    offset_m: float
    edge_id: str
    distance_m: float


def tape_truth(graph: VenueGraph, x_m: float, y_m: float, heading_rad: float) -> TapeTruth:
    """The nearest tape as a tape observation would report it from the floor point (x, y)."""
    pos = graph.nearest(x_m, y_m)
    angle = math.remainder(pos.bearing_rad - heading_rad, 2.0 * math.pi)
    dx, dy = pos.x_m - x_m, pos.y_m - y_m
    offset = dx * math.sin(heading_rad) - dy * math.cos(heading_rad)
    return TapeTruth(angle, offset, pos.edge_id, math.hypot(dx, dy))
