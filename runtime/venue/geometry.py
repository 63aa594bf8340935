"""Plain polyline geometry shared by the loader, the validator and the graph.

An edge's polyline is its from-node, its intermediate ``points`` and its to-node. Offsets are arc
length from the first vertex. For a segment A->B of length L and a point P, the projection
parameter is t = clamp(((P - A) . (B - A)) / L^2, 0, 1); the foot is A + t (B - A); the signed
cross-track is cross(B - A, P - A) / L (+ when P is left of A->B, i.e. CCW).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from shapely.geometry import LineString

from runtime.venue.model import Edge, Node, Venue

__all__ = [
    "Point", "poi_point", "edge_points", "polyline_length", "point_at", "point_on", "segments_of", "project_point",
    "wrap_angle",
    "EdgeGeometry", "SegmentStack", "stack_segments", "sub_points",
]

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
    return point_on(segments_of(points), points[0], offset_m)


def segments_of(points: Sequence[Point]) -> list[tuple[Point, Point, float]]:
    """The polyline's segments of non-zero length as ``(p, q, length_m)`` (for :func:`point_on`)."""
    return [(p, q, math.dist(p, q)) for p, q in zip(points, points[1:]) if math.dist(p, q) > 0.0]


def point_on(segs: list[tuple[Point, Point, float]], first: Point, offset_m: float) -> tuple[float, float, float]:
    """:func:`point_at` on the polyline's :func:`segments_of` (``first``: its first point), so that
    an edge's segments are listed once, not at every query."""
    if not segs:
        x, y = first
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


def project_point(points: Sequence[Point], x_m: float, y_m: float) -> tuple[float, float, float, float]:
    """(offset_m, foot x_m, foot y_m, bearing_rad) of the polyline's nearest point to (x_m, y_m).

    The module docstring's segment projection, in plain floats (this runs at the map matcher's
    rate, where a shapely ``project`` per call costs ~4x more). On a tie (up to rounding) the
    earlier segment wins, so a foot on a vertex takes the bearing of the segment before it, as
    :func:`point_at` gives it for the vertex's offset.
    """
    best = (math.inf, 0.0, float(points[0][0]), float(points[0][1]), 0.0)
    start_m = 0.0
    for (ax, ay), (bx, by) in zip(points, points[1:]):
        dx, dy = bx - ax, by - ay
        len2 = dx * dx + dy * dy
        if len2 <= 0.0:
            continue
        t = min(max(((x_m - ax) * dx + (y_m - ay) * dy) / len2, 0.0), 1.0)
        fx, fy = ax + t * dx, ay + t * dy
        d2 = (x_m - fx) ** 2 + (y_m - fy) ** 2
        length = math.sqrt(len2)
        if d2 < best[0] * (1.0 - 1e-12) - 1e-18:  # a foot on a vertex (a tie up to rounding): the earlier segment
            best = (d2, start_m + t * length, fx, fy, math.atan2(dy, dx))
        start_m += length
    return best[1], best[2], best[3], best[4]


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


class EdgeGeometry:
    """One edge's vertices, its :func:`segments_of`, cumulative offsets ``cum_m``, LineString ``line``
    and ``length_m``."""

    def __init__(self, edge: Edge, vertices: np.ndarray | list, cum_m: list[float] | None = None,
                 line: LineString | None = None) -> None:
        """``cum_m`` and ``line``, when given, must be what this would compute (the graph makes them
        for all edges at once: np.hypot over every step, summed in order as np.cumsum does, and
        shapely.linestrings)."""
        self.edge = edge
        # (given with cum_m: already tuples of floats)
        self.vertices = list(vertices) if cum_m is not None else [tuple(map(float, p)) for p in vertices]
        self.segments = segments_of(self.vertices)  # (p, q, length_m) of the non-degenerate segments
        if cum_m is None:
            steps = np.hypot(*np.diff(np.asarray(vertices, dtype=float), axis=0).T) if len(vertices) > 1 else np.zeros(0)
            self.cum_m = np.concatenate(([0.0], np.cumsum(steps)))
        else:
            self.cum_m = np.array(cum_m, dtype=float)
        self.length_m = float(self.cum_m[-1])
        self.line = LineString(self.vertices) if line is None else line


@dataclass(frozen=True)
class SegmentStack:
    """All non-degenerate segments of all edges stacked, for vectorised projection."""

    a: np.ndarray  # (S, 2) segment starts [m]
    d: np.ndarray  # (S, 2) segment vectors [m]
    len2: np.ndarray  # (S,) squared lengths [m^2]
    start_off: np.ndarray  # (S,) offset of the segment start along its edge [m]
    bearing: np.ndarray  # (S,) segment direction [rad]
    bounds: list[tuple[int, int]]  # per edge (in venue order): its slice of the arrays
    edge_of: np.ndarray  # (S,) index of the segment's edge in venue order


def stack_segments(geoms: list[EdgeGeometry]) -> SegmentStack | None:
    """Stack the segments of ``geoms`` (None when there is none)."""
    a, d, off, bounds = [], [], [], []
    for g in geoms:
        lo = len(a)
        for i in range(len(g.vertices) - 1):
            p, q = g.vertices[i], g.vertices[i + 1]
            if math.dist(p, q) > 0.0:
                a.append(p)
                d.append((q[0] - p[0], q[1] - p[1]))
                off.append(float(g.cum_m[i]))
        bounds.append((lo, len(a)))
    if not a:
        return None
    a_arr, d_arr = np.asarray(a), np.asarray(d)
    edge_of = np.concatenate([np.full(hi - lo, k, dtype=int) for k, (lo, hi) in enumerate(bounds)])
    return SegmentStack(a_arr, d_arr, np.einsum("ij,ij->i", d_arr, d_arr), np.asarray(off),
                        np.arctan2(d_arr[:, 1], d_arr[:, 0]), bounds, edge_of)


def sub_points(g: EdgeGeometry, a: float, b: float) -> list[tuple[float, float]]:
    """Vertices of ``g`` between offsets a and b, in the order a -> b."""
    lo, hi = min(a, b), max(a, b)
    inner = [g.vertices[i] for i in range(len(g.vertices)) if lo < g.cum_m[i] < hi]
    pts = [point_at(g.vertices, lo)[:2], *inner, point_at(g.vertices, hi)[:2]]
    return pts if a <= b else pts[::-1]
