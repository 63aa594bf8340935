"""Graph queries on a venue: tape geometry, nearest tape, shortest routes (also mid-edge), turns.

The tape graph is a networkx MultiGraph keyed by edge id (two tapes may join the same two nodes).
Routes: the directed version of the graph (both directions for bidirectional edges, from->to only
for one-way edges) gets two virtual nodes, START and GOAL, joined to the ends of the start and
goal edges by the partial pieces of those edges (and START->GOAL directly when both are on the
same edge and the direction is allowed); Dijkstra on edge length gives the shortest route.
Zero-length pieces (a start or goal exactly at a node) are dropped.

Turn angle at a node: with b_in the walking bearing of the last segment before the node and b_out
that of the first segment after it (polyline-aware, reversed by pi on pieces walked to->from),
angle = wrap(b_out - b_in) in (-pi, pi].

Sign conventions: ``cross_track_m`` is + when the point lies to the LEFT of the edge walked
from->to; turn ``angle_rad`` is + for a left (CCW) turn, in (-pi, pi].
"""

from __future__ import annotations

import heapq
import math
from collections.abc import Iterable
from dataclasses import dataclass
from itertools import count

import networkx as nx
import numpy as np
import shapely
from shapely.geometry import LineString

from runtime.errors import UsageError, VenueError
from runtime.gcpause import without_gc
from runtime.venue.geometry import (
    EdgeGeometry,
    SegmentStack,
    edge_points,
    point_at,
    point_on,
    project_point,
    stack_segments,
    sub_points,
    wrap_angle,
)
from runtime.venue.model import Landmark, Node, Venue
from runtime.venue.spatial import Grid

__all__ = ["TapePosition", "RoutePiece", "Turn", "Route", "VenueGraph"]


@dataclass(frozen=True, slots=True)
class TapePosition:
    """A position on the tape graph.

    Attributes:
        edge_id: the edge; offset_m: distance along it from its from-node [m].
        x_m, y_m: the point on the tape [m]; bearing_rad: edge direction (from->to) there.
        distance_m: distance from the query point to the tape (0 for exact positions) [m].
        cross_track_m: signed distance of the query point, + left of from->to [m].
    """

    edge_id: str
    offset_m: float
    x_m: float
    y_m: float
    bearing_rad: float
    distance_m: float = 0.0
    cross_track_m: float = 0.0


@dataclass(frozen=True, slots=True)
class RoutePiece:
    """One oriented stretch of a route along one edge.

    Attributes:
        forward: True when walked from->to (offsets increase), False when walked to->from.
        start_offset_m, end_offset_m: offsets along the edge where the piece starts and ends.
        length_m: abs(end - start).
        start_m: distance along the whole route at which the piece starts [m].
    """

    edge_id: str
    forward: bool
    start_offset_m: float
    end_offset_m: float
    length_m: float
    start_m: float


@dataclass(frozen=True, slots=True)
class Turn:
    """The change of direction at a node the route passes.

    Attributes:
        node_id: the node; at_m: distance along the route of the node [m].
        angle_rad: signed turn (+ left), in (-pi, pi]; 0 means straight on.
        x_m, y_m: the node position.
        from_edge, to_edge: the edges before and after.
        branches: number of edges meeting at the node (>2 means a junction decision).
    """

    node_id: str
    at_m: float
    angle_rad: float
    x_m: float
    y_m: float
    from_edge: str
    to_edge: str
    branches: int


@dataclass(frozen=True, slots=True)
class Route:
    """A route: oriented pieces, the nodes passed, its length and the turn at every node passed."""

    start: TapePosition
    goal: TapePosition
    pieces: tuple[RoutePiece, ...]
    nodes: tuple[str, ...]
    length_m: float
    turns: tuple[Turn, ...]



_START, _GOAL = "\x00start", "\x00goal"  # virtual route nodes (cannot clash with venue ids)
_EPS_M = 1e-9  # [m] pieces shorter than this are dropped
SEGMENT_CELL_M = 4.0  # [m] grid cell of the tape segments (the map matcher asks within 3 m)
POINT_CELL_M = 8.0  # [m] grid cell of nodes and landmarks
BLOCKS_KEPT = 4096  # grid spans whose segment rows VenueGraph keeps (a few MB at most)


def _listing(names: Iterable[str], limit: int = 30) -> str:
    names = list(names)
    text = ", ".join(names[:limit]) or "(none)"
    return text + (f", ... ({len(names)} in all)" if len(names) > limit else "")


def _describe(place: TapePosition | str) -> str:
    if isinstance(place, str):
        return repr(place)
    return f"{place.offset_m:.2f} m along edge {place.edge_id!r}"


class VenueGraph:
    """Geometry and graph of a loaded venue.

    Attributes:
        venue: the venue.
        graph: ``networkx.MultiGraph``; nodes are node ids with ``x_m, y_m`` attributes; edges are
            keyed by edge id and carry ``line`` (shapely LineString from->to), ``length_m``,
            ``edge_id`` and ``from_node``.

    Example:
        >>> from runtime.venue.model import Venue, Node, Edge
        >>> v = Venue(id="v", name="V", nodes=(Node("a", 0, 0), Node("b", 4, 0), Node("c", 4, 3)),
        ...           edges=(Edge("ab", "a", "b"), Edge("bc", "b", "c")))
        >>> g = VenueGraph(v)
        >>> r = g.route("a", "c")
        >>> r.length_m, [round(math.degrees(t.angle_rad)) for t in r.turns]
        (7.0, [90])
    """

    venue: Venue
    graph: nx.MultiGraph

    @without_gc  # thousands of dicts and geometries that all live on: see runtime/gcpause.py
    def __init__(self, venue: Venue) -> None:
        self.venue = venue
        self._nodes = {n.id: n for n in venue.nodes}
        self._edges: dict[str, EdgeGeometry] = {}
        self.graph = nx.MultiGraph()
        for n in venue.nodes:
            self.graph.add_node(n.id, x_m=n.x_m, y_m=n.y_m)
        for e, (pts, cum, line) in zip(venue.edges, _polylines(self._nodes, venue)):
            geom = EdgeGeometry(e, pts, cum, line)
            self._edges[e.id] = geom
            self.graph.add_edge(e.from_node, e.to_node, key=e.id, line=geom.line,
                                length_m=geom.length_m, edge_id=e.id, from_node=e.from_node)
        self._succ = self._successors()
        self._geoms = list(self._edges.values())
        self._segments = stack_segments(self._geoms)
        self._rows = _segment_rows(self._segments, self._geoms)
        seg = self._segments
        self._grid = Grid.of_segments(np.hstack([seg.a, seg.a + seg.d]) if seg is not None else [], SEGMENT_CELL_M)
        self._blocks: dict[tuple[int, int, int, int], list[tuple]] = {}  # grid span -> its rows (see _block)
        self._node_edges: dict[str, list[tuple[str, bool]]] = {}  # node -> (edge id, at its to-node), venue order
        for e in venue.edges:
            if e.id in self._edges and self._edges[e.id].edge is e:
                self._node_edges.setdefault(e.from_node, []).append((e.id, False))
                self._node_edges.setdefault(e.to_node, []).append((e.id, True))
        self._node_grid: Grid | None = None  # built on first use
        self._mark_grid: Grid | None = None
        self._places: tuple[dict, dict, dict, dict] | None = None

    def _successors(self) -> dict[str, list[tuple[str, float, tuple]]]:
        """node -> [(successor, length, piece)] of the directed graph (:meth:`_directed`) in its
        adjacency order (nodes in venue order, a node's successors in the order their first tape
        was added); of parallel tapes the shortest, the first of equal ones, as networkx's Dijkstra
        weighs a multigraph and the route's piece was picked. Built without networkx (100 000
        add_edge calls at 50 000 tapes)."""
        keyed: dict[str, dict[str, list]] = {n: {} for n in self._nodes}
        for g in self._edges.values():
            e = g.edge
            keyed[e.from_node].setdefault(e.to_node, []).append((g.length_m, (e.id, True, 0.0, g.length_m)))
            if e.bidirectional:
                keyed[e.to_node].setdefault(e.from_node, []).append((g.length_m, (e.id, False, g.length_m, 0.0)))
        return {v: [(u, *min(hops, key=_first)) for u, hops in nbrs.items()] for v, nbrs in keyed.items()}

    @property
    def _digraph(self) -> nx.MultiDiGraph:
        """The directed graph (routes: both ways on bidirectional tapes), made on demand."""
        return self._directed()

    def _directed(self) -> nx.MultiDiGraph:
        dg = nx.MultiDiGraph()
        dg.add_nodes_from(self._nodes)
        for g in self._edges.values():
            e = g.edge
            dg.add_edge(e.from_node, e.to_node, key=(e.id, True), length_m=g.length_m,
                        piece=(e.id, True, 0.0, g.length_m))
            if e.bidirectional:
                dg.add_edge(e.to_node, e.from_node, key=(e.id, False), length_m=g.length_m,
                            piece=(e.id, False, g.length_m, 0.0))
        return dg

    # ------------------------------------------------------------------ geometry of one edge

    def _geom(self, edge_id: str) -> EdgeGeometry:
        try:
            return self._edges[edge_id]
        except KeyError:
            raise UsageError(f"unknown edge {edge_id!r}", where=self.venue.id,
                             hint=f"edges are: {_listing(self._edges)}") from None

    def line(self, edge_id: str) -> LineString:
        """The edge's polyline from its from-node to its to-node."""
        return self._geom(edge_id).line

    def length(self, edge_id: str) -> float:
        """The edge's length [m]."""
        return self._geom(edge_id).length_m

    @property
    def has_tape(self) -> bool:
        """True when the venue has at least one tape segment."""
        return bool(self._rows)

    @property
    def total_length_m(self) -> float:
        """Sum of all tape lengths [m]."""
        return float(sum(g.length_m for g in self._edges.values()))

    def position(self, edge_id: str, offset_m: float) -> TapePosition:
        """The exact position at ``offset_m`` along ``edge_id`` (clamped to the edge)."""
        g = self._geom(edge_id)
        offset = min(max(float(offset_m), 0.0), g.length_m)
        x, y, bearing = point_on(g.segments, g.vertices[0], offset)
        return TapePosition(edge_id, offset, x, y, bearing)

    def project_on(self, edge_id: str, x_m: float, y_m: float) -> TapePosition:
        """The nearest point of one given edge to (x_m, y_m), with distance and signed cross-track
        (+ left of the edge's direction at the foot point)."""
        g = self._geom(edge_id)
        offset_m, fx, fy, bearing = project_point(g.vertices, x_m, y_m)
        dx, dy = x_m - fx, y_m - fy
        cross_m = math.cos(bearing) * dy - math.sin(bearing) * dx
        return TapePosition(edge_id, min(offset_m, g.length_m), fx, fy, bearing, math.hypot(dx, dy), cross_m)

    # ------------------------------------------------------------------ nearest tape

    def nearest(self, x_m: float, y_m: float) -> TapePosition:
        """The nearest tape position to a point, with distance and signed cross-track."""
        if not self._rows:
            raise UsageError("the venue has no tape", where=self.venue.id,
                             hint="add at least one edge between two nodes")
        found = self._nearest_near(x_m, y_m)
        if found is not None:
            return _tape_position(found[1], found[2], found[3], found[4], found[5], found[0], found[6])
        proj = self._project(x_m, y_m)
        return self._foot(int(np.argmin(proj[2])), *proj)

    def _nearest_near(self, x_m: float, y_m: float) -> tuple | None:
        """The nearest tape position as a :meth:`hits` item, searched within growing radii (the
        nearest segment within a radius is the nearest of all: any other is farther than the
        radius; of equal distances the first segment, as argmin), None when the point is far from
        all tape (then a scan of every segment is cheaper than more cells) or not finite."""
        if not (math.isfinite(x_m) and math.isfinite(y_m)):
            return None
        radius = SEGMENT_CELL_M
        for _ in range(12):  # up to 4 km
            found = self._nearest_within(x_m, y_m, radius)
            if found is not None:
                return found
            radius *= 2.0
        return None

    def _nearest_within(self, x_m: float, y_m: float, radius_m: float) -> tuple | None:
        """``self.hits(x_m, y_m, radius_m)[0]`` (None when empty) without projecting the point's
        distance on every segment: numpy's hypot (the distance :meth:`hits` reports) only for the
        segments whose squared distance is within 1e-9 of the least (any segment nearer by hypot
        is among them: both are within a few units of the last place of the exact value)."""
        reach = radius_m * (1.0 + 1e-9) + 1e-9
        left, right, below, above = x_m - reach, x_m + reach, y_m - reach, y_m + reach
        feet = []
        least = math.inf
        for row in self._block(left, right, below, above):
            if row[8] <= right and row[9] >= left and row[10] <= above and row[11] >= below:
                ax, ay, dx, dy, len2 = row[0], row[1], row[2], row[3], row[4]
                rx, ry = x_m - ax, y_m - ay
                t = (rx * dx + ry * dy) / len2
                t = 0.0 if t < 0.0 else (1.0 if t > 1.0 else t)  # = min(max(t, 0.0), 1.0), NaN kept
                fx, fy = ax + t * dx, ay + t * dy
                ex, ey = x_m - fx, y_m - fy
                d2 = ex * ex + ey * ey
                if d2 <= least * (1.0 + 1e-9) + 1e-200:
                    feet.append((d2, ex, ey, t, fx, fy, rx, ry, row))
                    if d2 < least:
                        least = d2
        close = [f for f in feet if f[0] <= least * (1.0 + 1e-9) + 1e-200]
        if not close:
            return None
        dists = np.hypot([f[1] for f in close], [f[2] for f in close]).tolist()
        best = min(range(len(close)), key=dists.__getitem__)  # the first of equal ones
        if not dists[best] <= radius_m:
            return None
        _, _, _, t, fx, fy, rx, ry, row = close[best]
        return _hit(dists[best], t, fx, fy, rx, ry, row)

    def candidates(self, x_m: float, y_m: float, radius_m: float) -> list[TapePosition]:
        """The nearest position on every edge within ``radius_m`` of the point, nearest first.

        A finite radius first keeps the segments the grid files near the point and whose bounding
        box, widened by the radius, holds it (a segment farther away cannot be within it), in
        segment order, then projects on those in floats:
        the same values and order as :meth:`_project` on every segment (its einsum is the plain
        two-term sum; the distance is numpy's hypot, which is not always ``math.hypot``).
        """
        if not math.isfinite(radius_m):
            return self._candidates_all(x_m, y_m, radius_m)
        make = _tape_position
        out: list[TapePosition] = []
        for dist, t, fx, fy, rx, ry, row in self._nearest_feet(x_m, y_m, radius_m):
            seg_len = row[12]
            out.append(make(row[13], min(row[5] + t * seg_len, row[14]), fx, fy, row[6], dist,
                            (row[2] * ry - row[3] * rx) / seg_len))
        return out

    def hits(self, x_m: float, y_m: float, radius_m: float) -> list[tuple]:
        """:meth:`candidates` as plain tuples ``(distance_m, edge_id, offset_m, x_m, y_m,
        bearing_rad, cross_track_m)``, for callers that read a few fields of each (the map
        matcher): no object per candidate."""
        if not math.isfinite(radius_m):
            return [_hit_of(p) for p in self._candidates_all(x_m, y_m, radius_m)]
        return [_hit(*foot) for foot in self._nearest_feet(x_m, y_m, radius_m)]

    def nearest_hit(self, x_m: float, y_m: float) -> tuple:
        """:meth:`nearest` as a :meth:`hits` item (the map matcher's candidate when none is near)."""
        return _hit_of(self.nearest(x_m, y_m))

    def _nearest_feet(self, x_m: float, y_m: float, radius_m: float) -> list[tuple]:
        """Per edge within a finite ``radius_m``, nearest first, the foot on its nearest segment:
        ``(distance, t along the segment, foot x, foot y, point x and y from the segment's start,
        the segment's row)``. The per-segment work is plain floats, the distances one numpy
        ``hypot`` call for all the segments near the point."""
        reach = radius_m * (1.0 + 1e-9) + 1e-9  # [m] (rounding never drops a segment at the radius)
        left, right, below, above = x_m - reach, x_m + reach, y_m - reach, y_m + reach
        feet, exs, eys = [], [], []
        for row in self._block(left, right, below, above):
            if row[8] <= right and row[9] >= left and row[10] <= above and row[11] >= below:
                ax, ay, dx, dy, len2 = row[0], row[1], row[2], row[3], row[4]
                rx, ry = x_m - ax, y_m - ay
                t = (rx * dx + ry * dy) / len2
                t = 0.0 if t < 0.0 else (1.0 if t > 1.0 else t)  # = min(max(t, 0.0), 1.0), NaN kept
                fx, fy = ax + t * dx, ay + t * dy
                exs.append(x_m - fx)
                eys.append(y_m - fy)
                feet.append((t, fx, fy, rx, ry, row))
        if not feet:
            return []
        dists = np.hypot(exs, eys).tolist()
        if len(feet) == 1:
            return [(dists[0], *feet[0])] if dists[0] <= radius_m else []
        # nearest first; equal distances in segment order, as argsort(kind="stable")
        order = [(d, i) for i, d in enumerate(dists) if d <= radius_m]
        order.sort()
        out: list[tuple] = []
        seen: set[int] = set()
        for dist, i in order:
            foot = feet[i]
            k = foot[5][7]
            if k not in seen:
                seen.add(k)
                out.append((dist, *foot))
        return out

    def _block(self, left: float, right: float, below: float, above: float) -> list[tuple]:
        """The rows of the segments the grid files in the cells of a box, in segment order; kept by
        the cells' span (a walker's queries fall in a few spans for metres of walk), at most
        ``BLOCKS_KEPT`` spans (then all are forgotten)."""
        grid = self._grid
        span = grid.span(left, right, below, above)
        if span is None:
            return self._rows
        block = self._blocks.get(span)
        if block is None:
            if len(self._blocks) >= BLOCKS_KEPT:
                self._blocks.clear()
            rows = self._rows
            block = self._blocks[span] = [rows[i] for i in grid.in_span(span)]
        return block

    def _candidates_all(self, x_m: float, y_m: float, radius_m: float) -> list[TapePosition]:
        """:meth:`candidates` by projecting on every segment at once (any radius, also infinite)."""
        proj = self._project(x_m, y_m)
        if proj is None:
            return []
        dist = proj[2]
        close = np.nonzero(dist <= radius_m)[0]
        out: list[TapePosition] = []
        seen: set[int] = set()
        for i in close[np.argsort(dist[close], kind="stable")]:
            k = int(self._segments.edge_of[i])
            if k not in seen:
                seen.add(k)
                out.append(self._foot(int(i), *proj))
        return out

    def _project(self, x_m: float, y_m: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None:
        """(rel, t, dist, foot) of the point against every segment (see the geometry module)."""
        s = self._segments
        if s is None:
            return None
        p = np.array([x_m, y_m], dtype=float)
        rel = p - s.a
        t = np.clip(np.einsum("ij,ij->i", rel, s.d) / s.len2, 0.0, 1.0)
        foot = s.a + t[:, None] * s.d
        return rel, t, np.hypot(*(p - foot).T), foot

    def _foot(self, i: int, rel: np.ndarray, t: np.ndarray, dist: np.ndarray, foot: np.ndarray) -> TapePosition:
        s = self._segments
        g = self._geoms[int(s.edge_of[i])]
        seg_len = math.sqrt(s.len2[i])
        cross = (s.d[i, 0] * rel[i, 1] - s.d[i, 1] * rel[i, 0]) / seg_len
        return TapePosition(g.edge.id, float(min(s.start_off[i] + t[i] * seg_len, g.length_m)),
                            float(foot[i, 0]), float(foot[i, 1]), float(s.bearing[i]),
                            float(dist[i]), float(cross))

    # ------------------------------------------------------------------ named places

    def resolve(self, ref: str) -> TapePosition:
        """A named place as a tape position: a node id, a POI id or name, or a landmark id.

        Raises:
            UsageError: unknown name (the message lists what exists).
        """
        v = self.venue
        if ref in self._nodes:
            return self._node_position(ref)
        pois, poi_names, marks, node_names = self._named()
        poi = pois.get(ref) or poi_names.get(ref.casefold())
        if poi is not None:
            if poi.edge and poi.edge in self._edges and poi.offset_m is not None:
                return self.position(poi.edge, poi.offset_m)
            return self.nearest(poi.x_m, poi.y_m)
        if ref in marks:
            return self.nearest(marks[ref].x_m, marks[ref].y_m)
        node = node_names.get(ref.casefold())
        if node is not None:
            return self._node_position(node.id)
        raise UsageError(
            f"no node, point of interest or landmark called {ref!r} in venue {v.id!r}",
            hint=f"nodes: {_listing(self._nodes)}; points of interest: "
                 f"{_listing([f'{p.id} ({p.name})' for p in v.pois])}; landmarks: {_listing(marks)}",
        )

    def _named(self) -> tuple[dict, dict, dict, dict]:
        """(POIs by id, POIs by casefolded name, landmarks by id, nodes by casefolded name); of
        repeated keys the first in venue order, as a scan would find; built once."""
        if self._places is None:
            v = self.venue
            pois = {p.id: p for p in v.pois}  # (the last of a repeated id, as the dict always did)
            marks = {lm.id: lm for lm in v.landmarks}
            poi_names: dict = {}
            for p in v.pois:
                poi_names.setdefault(p.name.casefold(), p)
            node_names: dict = {}
            for n in v.nodes:
                if n.name:
                    node_names.setdefault(n.name.casefold(), n)
            self._places = (pois, poi_names, marks, node_names)
        return self._places

    def node_edges(self, node_id: str) -> list[tuple[str, bool]]:
        """The tapes at a node in venue order, as (edge id, True when the node is its to-node); a
        tape from and to the node twice. Empty for an unknown node or one without tape."""
        return list(self._node_edges.get(node_id, ()))

    def nodes_near(self, x_m: float, y_m: float, r_m: float) -> list[Node]:
        """The nodes within the square of half-side ``r_m`` around a point (and perhaps a few more
        near it), in venue order: callers test the distance exactly."""
        if self._node_grid is None:
            self._node_grid = Grid.of_points([(n.x_m, n.y_m) for n in self.venue.nodes], POINT_CELL_M)
        nodes = self.venue.nodes
        return [nodes[i] for i in self._node_grid.near(x_m, y_m, r_m)]

    def landmarks_near(self, x_m: float, y_m: float, r_m: float) -> list[Landmark]:
        """The landmarks within the square of half-side ``r_m`` around a point (perhaps a few more),
        in venue order."""
        if self._mark_grid is None:
            self._mark_grid = Grid.of_points([(m.x_m, m.y_m) for m in self.venue.landmarks], POINT_CELL_M)
        marks = self.venue.landmarks
        return [marks[i] for i in self._mark_grid.near(x_m, y_m, r_m)]

    def _node_position(self, node_id: str) -> TapePosition:
        for eid, at_end in self._node_edges.get(node_id, ())[:1]:
            return self.position(eid, self._edges[eid].length_m if at_end else 0.0)
        raise UsageError(f"node {node_id!r} has no tape attached", where=self.venue.id,
                         hint="connect it with an edge, or choose another place")

    # ------------------------------------------------------------------ routes

    def route(self, start: TapePosition | str, goal: TapePosition | str) -> Route:
        """Shortest route between two positions (mid-edge allowed) or named places.

        Respects one-way edges (``bidirectional: false``). Raises UsageError if unreachable.
        """
        s = self.resolve(start) if isinstance(start, str) else start
        g = self.resolve(goal) if isinstance(goal, str) else goal
        found = self._shortest(*self._virtual(s, g))
        if found is None:
            raise UsageError(
                f"no route from {_describe(start)} to {_describe(goal)} in venue {self.venue.id!r}",
                hint="the places are on disconnected tapes, or one-way tapes point the other way",
            ) from None
        return self._assemble(s, g, *found)

    def _virtual(self, s: TapePosition, g: TapePosition) -> tuple[list, dict]:
        """The virtual hops of a query: (START's hops, node -> its hop to GOAL), each hop
        ``(to, length, piece)``, in the order a copy of the digraph with START and GOAL added would
        hold them (START's to its edge's to-node, from-node, then GOAL; GOAL's after a node's own)."""
        es, eg = self._geom(s.edge_id), self._geom(g.edge_id)
        so, go = min(max(s.offset_m, 0.0), es.length_m), min(max(g.offset_m, 0.0), eg.length_m)
        start: list = []
        to_goal: dict = {}

        def hop(u: str, v: str, eid: str, forward: bool, a: float, b: float) -> None:
            item = (v, abs(b - a), (eid, forward, a, b))
            if u == _START:
                start.append(item)
            else:
                to_goal[u] = item

        e = es.edge
        hop(_START, e.to_node, e.id, True, so, es.length_m)
        if e.bidirectional or so <= _EPS_M:
            hop(_START, e.from_node, e.id, False, so, 0.0)
        e = eg.edge
        hop(e.from_node, _GOAL, e.id, True, 0.0, go)
        if e.bidirectional or go >= eg.length_m - _EPS_M:
            hop(e.to_node, _GOAL, e.id, False, eg.length_m, go)
        if s.edge_id == g.edge_id and (go >= so or e.bidirectional or so - go <= _EPS_M):
            hop(_START, _GOAL, e.id, go >= so, so, go)
        return start, to_goal

    def _shortest(self, start: list, to_goal: dict) -> tuple[list, list] | None:
        """(nodes, pieces) of the shortest START -> GOAL path, None when there is none.

        networkx's Dijkstra (``dijkstra_path``) step for step on the directed graph plus the
        virtual hops, without copying the graph: the same heap order (distance, then push count),
        the same strict improvement rule and successor order, the shortest of parallel tapes (the
        first of equal ones), so the same path and the same floats."""
        succ = self._succ
        dist: dict = {}
        seen: dict = {_START: 0}
        pred: dict = {_START: None}
        push, pop, c = heapq.heappush, heapq.heappop, count()
        fringe = [(0, next(c), _START)]
        while fringe:
            d, _, v = pop(fringe)
            if v in dist:
                continue
            dist[v] = d
            if v == _GOAL:
                break
            hops = start if v == _START else succ.get(v, ())
            extra = to_goal.get(v)
            for u, w, piece in (hops if extra is None else [*hops, extra]):
                vu = d + w
                if u in dist:
                    continue
                if u not in seen or vu < seen[u]:
                    seen[u] = vu
                    push(fringe, (vu, next(c), u))
                    pred[u] = (v, piece)
        if _GOAL not in dist:
            return None
        path, hops, node = [], [], _GOAL
        while node != _START:
            path.append(node)
            node, piece = pred[node]
            hops.append(piece)
        path.append(_START)
        return path[::-1], hops[::-1]

    def _assemble(self, s: TapePosition, g: TapePosition, path: list, hops: list) -> Route:
        pieces: list[RoutePiece] = []
        turns: list[Turn] = []
        at_m = 0.0
        for i, (eid, forward, a, b) in enumerate(hops):
            node = path[i]
            if pieces and node not in (_START, _GOAL) and abs(b - a) > _EPS_M:
                prev = pieces[-1]
                turns.append(self._turn(node, at_m, prev, eid, forward, a))
            if abs(b - a) > _EPS_M:
                pieces.append(RoutePiece(eid, forward, a, b, abs(b - a), at_m))
                at_m += abs(b - a)
        nodes = self._nodes_passed(pieces)
        start = self.position(s.edge_id, s.offset_m)
        goal = self.position(g.edge_id, g.offset_m)
        return Route(start, goal, tuple(pieces), nodes, at_m, tuple(turns))

    def _nodes_passed(self, pieces: list[RoutePiece]) -> tuple[str, ...]:
        """Every node the pieces start or end at, in walking order, without repeats in a row."""
        out: list[str] = []
        for p in pieces:
            g = self._edges[p.edge_id]
            for off in (p.start_offset_m, p.end_offset_m):
                node = g.edge.from_node if off <= _EPS_M else g.edge.to_node if off >= g.length_m - _EPS_M else None
                if node is not None and (not out or out[-1] != node):
                    out.append(node)
        return tuple(out)

    def _turn(self, node: str, at_m: float, prev: RoutePiece, eid: str, forward: bool, a: float) -> Turn:
        gin, gout = self._edges[prev.edge_id], self._edges[eid]
        b_in = point_at(gin.vertices, prev.end_offset_m)[2] + (0.0 if prev.forward else math.pi)
        b_out = point_at(gout.vertices, a)[2] + (0.0 if forward else math.pi)
        n = self._nodes[node]
        return Turn(node, at_m, wrap_angle(b_out - b_in), n.x_m, n.y_m, prev.edge_id, eid,
                    int(self.graph.degree(node)))

    def route_point(self, route: Route, along_m: float) -> TapePosition:
        """The position ``along_m`` metres along a route (clamped), bearing in walking direction."""
        if not route.pieces:
            return route.start
        piece, offset = self._route_offset(route, along_m)
        pos = self.position(piece.edge_id, offset)
        if piece.forward:
            return pos
        # at a vertex point_at gives the segment with the lower offsets: the one walked next
        return TapePosition(pos.edge_id, pos.offset_m, pos.x_m, pos.y_m, wrap_angle(pos.bearing_rad + math.pi))

    def route_bearing(self, route: Route, along_m: float) -> float:
        """``route_point(route, along_m).bearing_rad`` without building the position (the guidance
        engine asks for the walking direction at every pose)."""
        if not route.pieces:
            return route.start.bearing_rad
        piece, offset = self._route_offset(route, along_m)
        g = self._geom(piece.edge_id)
        bearing = point_on(g.segments, g.vertices[0], min(max(float(offset), 0.0), g.length_m))[2]
        return bearing if piece.forward else wrap_angle(bearing + math.pi)

    @staticmethod
    def _route_offset(route: Route, along_m: float) -> tuple[RoutePiece, float]:
        """The piece of a route (with pieces) ``along_m`` metres along it (clamped), and the edge offset there."""
        along = min(max(along_m, 0.0), route.length_m)
        piece = next((p for p in route.pieces if along <= p.start_m + p.length_m), route.pieces[-1])
        step = min(along - piece.start_m, piece.length_m)
        return piece, piece.start_offset_m + (step if piece.forward else -step)

    def route_polyline(self, route: Route) -> LineString:
        """The route as one LineString in walking order."""
        pts: list[tuple[float, float]] = []
        for p in route.pieces:
            for q in sub_points(self._edges[p.edge_id], p.start_offset_m, p.end_offset_m):
                if not pts or math.dist(pts[-1], q) > 1e-12:
                    pts.append(q)
        if len(pts) == 1:
            pts.append(pts[0])
        if not pts:
            pts = [(route.start.x_m, route.start.y_m)] * 2
        return LineString(pts)


def _polylines(nodes: dict, venue: Venue) -> list[tuple[list, list[float], LineString]]:
    """Per edge, in venue order: its vertices (floats), cumulative offsets and LineString, made for
    all edges at once (one np.hypot over every step, one shapely.linestrings call); the offsets are
    summed in order, as np.cumsum does, so every value is EdgeGeometry's own."""
    all_pts, counts = [], []
    for e in venue.edges:
        try:
            pts = edge_points(nodes, e)
        except KeyError as exc:
            raise VenueError(
                f"edge {e.id!r} refers to unknown node {exc.args[0]!r}",
                where=venue.source or venue.id,
                hint="run `arianna validate` on the venue and fix its errors first",
            ) from None
        all_pts.extend(pts)
        counts.append(len(pts))
    if not all_pts:
        return []
    xy = np.asarray(all_pts, dtype=float)
    steps = np.hypot(xy[1:, 0] - xy[:-1, 0], xy[1:, 1] - xy[:-1, 1]).tolist()
    lines = shapely.linestrings(xy, indices=np.repeat(np.arange(len(counts)), counts))
    flat = xy.tolist()
    out, start = [], 0
    for k, n in enumerate(counts):
        cum = [0.0]
        for step in steps[start:start + n - 1]:
            cum.append(cum[-1] + step)
        out.append(([tuple(q) for q in flat[start:start + n]], cum, lines[k]))
        start += n
    return out


def _first(item: tuple) -> float:
    return item[0]


def _segment_rows(s: SegmentStack | None, geoms: list[EdgeGeometry]) -> list[tuple]:
    """Per segment, in floats: (ax, ay, dx, dy, len2, start offset, bearing, edge index, x_min,
    x_max, y_min, y_max of its bounding box, its length, its edge's id, its edge's length), for
    :meth:`VenueGraph.hits`."""
    if s is None:
        return []
    rows = []
    for (ax, ay), (dx, dy), len2, off, bearing, k in zip(s.a.tolist(), s.d.tolist(), s.len2.tolist(),
                                                        s.start_off.tolist(), s.bearing.tolist(), s.edge_of.tolist()):
        g = geoms[k]
        rows.append((ax, ay, dx, dy, len2, off, bearing, k, min(ax, ax + dx), max(ax, ax + dx),
                     min(ay, ay + dy), max(ay, ay + dy), math.sqrt(len2), g.edge.id, float(g.length_m)))
    return rows


def _hit(dist: float, t: float, fx: float, fy: float, rx: float, ry: float, row: tuple) -> tuple:
    """A :meth:`VenueGraph.hits` item from a segment's foot (t along it, the foot, the point
    relative to the segment's start)."""
    seg_len = row[12]
    return (dist, row[13], min(row[5] + t * seg_len, row[14]), fx, fy, row[6], (row[2] * ry - row[3] * rx) / seg_len)


def _hit_of(p: TapePosition) -> tuple:
    """A :meth:`VenueGraph.hits` item from a tape position."""
    return (p.distance_m, p.edge_id, p.offset_m, p.x_m, p.y_m, p.bearing_rad, p.cross_track_m)


def _fast_init():
    """A TapePosition made by setting its slots directly: the frozen dataclass's ``__init__`` sets
    each field through ``object.__setattr__`` (about twice the cost), and the map matcher and the
    tracker make several per pose. The same object (fields, equality, hash, repr)."""
    new = object.__new__
    s_edge, s_off, s_x, s_y, s_bearing, s_dist, s_cross = (TapePosition.__dict__[f].__set__ for f in TapePosition.__slots__)

    def make(edge_id: str, offset_m: float, x_m: float, y_m: float, bearing_rad: float,
             distance_m: float = 0.0, cross_track_m: float = 0.0) -> TapePosition:
        p = new(TapePosition)
        s_edge(p, edge_id)
        s_off(p, offset_m)
        s_x(p, x_m)
        s_y(p, y_m)
        s_bearing(p, bearing_rad)
        s_dist(p, distance_m)
        s_cross(p, cross_track_m)
        return p

    return make


_tape_position = _fast_init()
