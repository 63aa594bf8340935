"""Geometric and graph rules of venue validation (called by :func:`validate.validate_venue`).

Two tapes may only meet at a node they share: with A and B their LineStrings and S the points of
their shared nodes, A ∩ B minus a 1 mm neighbourhood of S must be empty. Tapes that do not meet
should be at least ``MIN_GAP_M`` apart outside ``NODE_CLEARANCE_M`` of shared nodes, or the
camera sees both. Markers and POIs must be within ``MAX_OFF_TAPE_M`` of some tape. Graph rules:
isolated nodes, disconnected parts (weak components) and, within a part, one-way edges that leave
some node unreachable from another (more than one strongly connected component).
"""

from __future__ import annotations

import math

import networkx as nx
from shapely import STRtree
from shapely.geometry import LineString, MultiPoint, Point

from runtime.venue.geometry import edge_points, polyline_length
from runtime.venue.model import Edge, Poi
from runtime.venue.validate import Checker

__all__ = ["MAX_OFF_TAPE_M", "SHORT_EDGE_M", "MIN_GAP_M", "run"]

MAX_OFF_TAPE_M = 0.5  # [m] markers and POIs farther than this from every tape are errors
SHORT_EDGE_M = 0.3  # [m] edges shorter than this get a warning
ZERO_LENGTH_M = 1e-6  # [m]
MIN_GAP_M = 0.3  # [m] tapes that do not meet should stay this far apart
NODE_CLEARANCE_M = 0.6  # [m] around a shared node, closeness is expected
TOUCH_TOL_M = 1e-3  # [m]


def run(c: Checker) -> None:
    """Run every geometric rule, adding problems to ``c``."""
    lines = _usable_lines(c)
    _crossings(c, lines)
    _off_tape(c, lines)
    _graph(c, lines)


def _usable_lines(c: Checker) -> dict[str, tuple[Edge, LineString]]:
    """Edges whose nodes exist and whose coordinates are finite, as LineStrings; length rules."""
    nodes: dict = {}
    for n in c.venue.nodes:
        nodes.setdefault(n.id, n)
    out: dict[str, tuple[Edge, LineString]] = {}
    for e in c.venue.edges:
        if e.from_node == e.to_node:
            c.error("edges", e, "to", f"edge {e.id!r} starts and ends at node {e.from_node!r}; a loop "
                    "needs at least two nodes on it (split the tape with a corner node)", "self-loop")
            continue
        try:
            pts = edge_points(nodes, e)
        except KeyError:
            continue
        if not all(math.isfinite(v) and abs(v) <= 1e5 for p in pts for v in p):
            continue
        length = polyline_length(pts)
        if length < ZERO_LENGTH_M:
            c.error("edges", e, "", f"edge {e.id!r} has zero length: nodes {e.from_node!r} and "
                    f"{e.to_node!r} are at the same place; move one or remove the edge", "zero-length")
            continue
        if length < SHORT_EDGE_M:
            c.warn("edges", e, "", f"edge {e.id!r} is only {length:.2f} m long; the camera may not see it "
                   f"as a tape (merge it with its neighbour or make it at least {SHORT_EDGE_M} m)", "short-edge")
        line = LineString(pts)
        if not line.is_simple:
            c.error("edges", e, "points", f"edge {e.id!r} crosses itself; reorder its points or split it "
                    "with a node where it crosses", "tape-self-cross")
        if e.id not in out:
            out[e.id] = (e, line)
    return out


def _crossings(c: Checker, lines: dict[str, tuple[Edge, LineString]]) -> None:
    items = list(lines.values())
    if len(items) < 2:
        return
    geoms = [line for _, line in items]
    tree = STRtree(geoms)
    pairs = tree.query(geoms, predicate="dwithin", distance=MIN_GAP_M)
    for i, j in zip(*pairs):
        if i >= j:
            continue
        _pair(c, items[i], items[j])


def _pair(c: Checker, a: tuple[Edge, LineString], b: tuple[Edge, LineString]) -> None:
    (ea, la), (eb, lb) = a, b
    shared = {ea.from_node, ea.to_node} & {eb.from_node, eb.to_node}
    ends = {ea.from_node: la.coords[0], ea.to_node: la.coords[-1]}
    shared_pts = MultiPoint([ends[n] for n in shared]) if shared else None
    inter = la.intersection(lb)
    if shared_pts is not None and not inter.is_empty:
        inter = inter.difference(shared_pts.buffer(TOUCH_TOL_M))
    if not inter.is_empty:
        p = inter.representative_point()
        how = "cross or touch" if not shared else "meet away from their shared node"
        c.error("edges", eb, "", f"tapes {ea.id!r} and {eb.id!r} {how} at ({p.x:.2f}, {p.y:.2f}) without "
                "a node there; add a junction node and split both edges at it, or move one", "tapes-cross")
        return
    if shared_pts is not None:
        zone = shared_pts.buffer(NODE_CLEARANCE_M)
        la, lb = la.difference(zone), lb.difference(zone)
        if la.is_empty or lb.is_empty:
            return
    gap = la.distance(lb)
    if gap < MIN_GAP_M:
        c.warn("edges", eb, "", f"tapes {ea.id!r} and {eb.id!r} come within {gap:.2f} m of each other; the "
               f"camera may see both: keep them at least {MIN_GAP_M} m apart", "tapes-close")


def _off_tape(c: Checker, lines: dict[str, tuple[Edge, LineString]]) -> None:
    if not lines:
        return
    items = list(lines.values())
    geoms = [line for _, line in items]
    tree = STRtree(geoms)
    for section, els in (("landmarks", c.venue.landmarks), ("pois", c.venue.pois)):
        for el in els:
            if not (math.isfinite(el.x_m) and math.isfinite(el.y_m)) or abs(el.x_m) > 1e5 or abs(el.y_m) > 1e5:
                continue
            pt = Point(el.x_m, el.y_m)
            nearest = geoms[int(tree.nearest(pt))]
            dist = nearest.distance(pt)
            if dist > MAX_OFF_TAPE_M:
                what = "marker" if section == "landmarks" else "point of interest"
                c.error(section, el, "x", f"{what} {el.id!r} is {dist:.2f} m from the nearest tape; it must be "
                        f"within {MAX_OFF_TAPE_M} m (move it, or lay a tape to it)", "off-tape")
    for p in c.venue.pois:
        if p.edge in lines and p.offset_m is not None and math.isfinite(p.offset_m):
            length = lines[p.edge][1].length
            if not 0.0 <= p.offset_m <= length + 1e-9:
                c.error("pois", p, "offset_m", f"offset_m {p.offset_m:g} is outside edge {p.edge!r}, which is "
                        f"{length:.2f} m long", "out-of-range")
        elif not p.edge and p.side in ("left", "right") and math.isfinite(p.x_m + p.y_m) and max(
                abs(p.x_m), abs(p.y_m)) <= 1e5:
            pt = Point(p.x_m, p.y_m)
            _side(c, p, pt, items[int(tree.nearest(pt))])


def _side(c: Checker, p: Poi, pt: Point, nearest: tuple[Edge, LineString]) -> None:
    e, line = nearest
    if line.distance(pt) < 0.05 or line.distance(pt) > MAX_OFF_TAPE_M:
        return
    s = line.project(pt)
    a, b = line.interpolate(max(s - 0.01, 0.0)), line.interpolate(min(s + 0.01, line.length))
    cross = (b.x - a.x) * (pt.y - a.y) - (b.y - a.y) * (pt.x - a.x)
    actual = "left" if cross > 0 else "right"
    if actual != p.side:
        c.warn("pois", p, "side", f"POI {p.id!r} says side {p.side!r}, but it lies to the {actual} of edge "
               f"{e.id!r} walked from {e.from_node!r} to {e.to_node!r} (side is relative to that direction)",
               "side-mismatch")


def _graph(c: Checker, lines: dict[str, tuple[Edge, LineString]]) -> None:
    g = nx.MultiGraph()
    dg = nx.DiGraph()
    g.add_nodes_from(n.id for n in c.venue.nodes)
    for e, _ in lines.values():
        g.add_edge(e.from_node, e.to_node, key=e.id)
        dg.add_edge(e.from_node, e.to_node)
        if e.bidirectional:
            dg.add_edge(e.to_node, e.from_node)
    nodes = {}
    for n in c.venue.nodes:
        nodes.setdefault(n.id, n)
    attached = {e.from_node for e in c.venue.edges} | {e.to_node for e in c.venue.edges}
    for nid, n in nodes.items():
        if g.degree(nid) == 0 and nid not in attached:
            c.warn("nodes", n, "", f"node {nid!r} has no tape; connect it with an edge or remove it", "isolated-node")
    parts = sorted((p for p in nx.connected_components(g) if len(p) > 1 or g.degree(next(iter(p))) > 0),
                   key=lambda p: (-len(p), sorted(p)[0]))
    for part in parts[1:]:
        first = nodes[sorted(part)[0]]
        c.warn("nodes", first, "", f"nodes {', '.join(sorted(part)[:6])}{' ...' if len(part) > 6 else ''} are "
               f"not connected to the main tape network (from {sorted(parts[0])[0]!r}); routes cannot "
               "reach them: join them with a tape if walkers should", "disconnected")
    for part in parts:
        _one_way(c, dg.subgraph(part), nodes)


def _one_way(c: Checker, dg: nx.DiGraph, nodes: dict) -> None:
    if dg.number_of_nodes() < 2 or nx.is_strongly_connected(dg):
        return
    cond = nx.condensation(dg)
    sink = next(s for s in sorted(cond.nodes) if cond.out_degree(s) == 0)
    other = next(s for s in sorted(cond.nodes) if s != sink)
    members = cond.graph["mapping"]
    sink_nodes = sorted(n for n, s in members.items() if s == sink)
    other_nodes = sorted(n for n, s in members.items() if s == other)
    c.warn("nodes", nodes[sink_nodes[0]], "", f"one-way tapes leave walkers stuck: from node {sink_nodes[0]!r} "
           f"there is no way to node {other_nodes[0]!r}; make a tape bidirectional or add a way back",
           "one-way-unreachable")
