"""Graph queries on a venue: tape geometry, nearest tape, shortest routes (also mid-edge), turns.

CONTRACT STUB — the signatures and value types below are the agreed interface; the foundation
work fills in the bodies (networkx MultiGraph keyed by edge id, shapely LineStrings).

Sign conventions: ``cross_track_m`` is + when the point lies to the LEFT of the edge walked
from->to; turn ``angle_rad`` is + for a left (CCW) turn, in (-pi, pi].
"""

from __future__ import annotations

from dataclasses import dataclass

import networkx as nx
from shapely.geometry import LineString

from runtime.venue.model import Venue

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


class VenueGraph:
    """Geometry and graph of a loaded venue.

    Attributes:
        venue: the venue.
        graph: ``networkx.MultiGraph``; nodes are node ids with ``x_m, y_m`` attributes; edges are
            keyed by edge id and carry ``line`` (shapely LineString from->to), ``length_m``,
            ``edge_id`` and ``from_node``.
    """

    venue: Venue
    graph: nx.MultiGraph

    def __init__(self, venue: Venue) -> None:
        raise NotImplementedError

    def line(self, edge_id: str) -> LineString:
        """The edge's polyline from its from-node to its to-node."""
        raise NotImplementedError

    def length(self, edge_id: str) -> float:
        """The edge's length [m]."""
        raise NotImplementedError

    @property
    def total_length_m(self) -> float:
        """Sum of all tape lengths [m]."""
        raise NotImplementedError

    def position(self, edge_id: str, offset_m: float) -> TapePosition:
        """The exact position at ``offset_m`` along ``edge_id`` (clamped to the edge)."""
        raise NotImplementedError

    def nearest(self, x_m: float, y_m: float) -> TapePosition:
        """The nearest tape position to a point, with distance and signed cross-track."""
        raise NotImplementedError

    def candidates(self, x_m: float, y_m: float, radius_m: float) -> list[TapePosition]:
        """The nearest position on every edge within ``radius_m`` of the point, nearest first."""
        raise NotImplementedError

    def resolve(self, ref: str) -> TapePosition:
        """A named place as a tape position: a node id, a POI id or name, or a landmark id.

        Raises:
            UsageError: unknown name (the message lists what exists).
        """
        raise NotImplementedError

    def route(self, start: TapePosition | str, goal: TapePosition | str) -> Route:
        """Shortest route between two positions (mid-edge allowed) or named places.

        Respects one-way edges (``bidirectional: false``). Raises UsageError if unreachable.
        """
        raise NotImplementedError

    def route_point(self, route: Route, along_m: float) -> TapePosition:
        """The position ``along_m`` metres along a route (clamped), bearing in walking direction."""
        raise NotImplementedError

    def route_polyline(self, route: Route) -> LineString:
        """The route as one LineString in walking order."""
        raise NotImplementedError
