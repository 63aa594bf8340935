"""Plain polyline geometry shared by the loader, the validator and the graph.

An edge's polyline is its from-node, its intermediate ``points`` and its to-node. Offsets are arc
length from the first vertex. For a segment A->B of length L and a point P, the projection
parameter is t = clamp(((P - A) . (B - A)) / L^2, 0, 1); the foot is A + t (B - A); the signed
cross-track is cross(B - A, P - A) / L (+ when P is left of A->B, i.e. CCW).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from runtime.venue.model import Edge, Node, Venue

__all__ = ["Point", "poi_point", "edge_points", "polyline_length", "point_at", "wrap_angle"]

Point = tuple[float, float]


def edge_points(nodes: dict[str, Node], edge: Edge) -> tuple[Point, ...]:
    """The vertices of ``edge`` from its from-node to its to-node (KeyError for an unknown node)."""
    a, b = nodes[edge.from_node], nodes[edge.to_node]
    return ((a.x_m, a.y_m), *edge.points, (b.x_m, b.y_m))


def polyline_length(points: Sequence[Point]) -> float:
    """Sum of the segment lengths [m]."""
    return sum(math.dist(p, q) for p, q in zip(points, points[1:]))


def point_at(points: Sequence[Point], offset_m: float) -> tuple[float, float, float]:
    """(x_m, y_m, bearing_rad) at ``offset_m`` along the polyline, clamped to its ends.

    The bearing is the direction of the segment the offset falls on (zero-length segments are
    skipped); for a polyline of zero length it is 0.
    """
    segs = [(p, q, math.dist(p, q)) for p, q in zip(points, points[1:]) if math.dist(p, q) > 0.0]
    if not segs:
        x, y = points[0]
        return float(x), float(y), 0.0
    remaining = max(0.0, offset_m)
    for p, q, length in segs:
        if remaining <= length:
            break
        remaining -= length
    else:
        remaining = length
    t = remaining / length
    x = p[0] + t * (q[0] - p[0])
    y = p[1] + t * (q[1] - p[1])
    return x, y, math.atan2(q[1] - p[1], q[0] - p[0])


def wrap_angle(angle_rad: float) -> float:
    """``angle_rad`` wrapped into (-pi, pi]."""
    wrapped = math.remainder(angle_rad, 2.0 * math.pi)
    return math.pi if wrapped == -math.pi else wrapped


def poi_point(venue: Venue, edge_id: str, offset_m: float) -> tuple[float, float]:
    """(x_m, y_m) of the point ``offset_m`` along ``edge_id`` (NaN, NaN when it cannot be placed)."""
    nodes = {n.id: n for n in venue.nodes}
    try:
        x, y, _ = point_at(edge_points(nodes, venue.edge(edge_id)), offset_m)
    except KeyError:
        return math.nan, math.nan
    return x, y
