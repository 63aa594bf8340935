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
import numpy as np
import shapely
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
#: two straight tapes from one node at an angle whose cosine is at most this are MIN_GAP_M apart
#: outside the node's clearance zone (a buffer of 4 or more segments a quarter circle holds the disc
#: of radius NODE_CLEARANCE_M cos(pi / 16)); a hair of margin against rounding
_R_INSIDE_M = NODE_CLEARANCE_M * math.cos(math.pi / 16.0)  # [m]
_COS_APART = math.cos(2.0 * math.asin(MIN_GAP_M * (1.0 + 1e-6) / (2.0 * _R_INSIDE_M))) - 1e-9


def run(c: Checker) -> None:
    """Run every geometric rule, adding problems to ``c``."""
    lines = _usable_lines(c)
    _crossings(c, lines)
    _off_tape(c, lines)
    _graph(c, lines)


def _usable_lines(c: Checker) -> dict[str, tuple[Edge, LineString]]:
    """Edges whose nodes exist and whose coordinates are finite, as LineStrings; length rules.

    The LineStrings and their self-crossing test are made for all edges at once (shapely's array
    functions: the same geometries, without a Python call each); the problems come in edge order."""
    nodes: dict = {}
    for n in c.venue.nodes:
        nodes.setdefault(n.id, n)
    events: list[tuple] = []  # in edge order: ("problem", severity, edge, field, message, code) or ("line", edge, k)
    coords: list = []
    which: list[int] = []  # per coordinate: the number of its geometry
    coords_of: list[int] = []  # per geometry: its number of coordinates
    for e in c.venue.edges:
        if e.from_node == e.to_node:
            events.append(("problem", "error", e, "to", f"edge {e.id!r} starts and ends at node {e.from_node!r}; a "
                           "loop needs at least two nodes on it (split the tape with a corner node)", "self-loop"))
            continue
        try:
            pts = edge_points(nodes, e)
        except KeyError:
            continue
        if not all(math.isfinite(v) and abs(v) <= 1e5 for p in pts for v in p):
            continue
        length = polyline_length(pts)
        if length < ZERO_LENGTH_M:
            events.append(("problem", "error", e, "", f"edge {e.id!r} has zero length: nodes {e.from_node!r} and "
                           f"{e.to_node!r} are at the same place; move one or remove the edge", "zero-length"))
            continue
        if length < SHORT_EDGE_M:
            events.append(("problem", "warning", e, "", f"edge {e.id!r} is only {length:.2f} m long; the camera may "
                           f"not see it as a tape (merge it with its neighbour or make it at least {SHORT_EDGE_M} m)",
                           "short-edge"))
        events.append(("line", e, len(coords_of)))
        which.extend([len(coords_of)] * len(pts))
        coords_of.append(len(pts))
        coords.extend(pts)
    built: list[LineString] = []
    simple: list[bool] = []
    if coords:
        geoms = shapely.linestrings(np.asarray(coords, dtype=float), indices=np.asarray(which))
        built, simple = geoms.tolist(), shapely.is_simple(geoms).tolist()
    out: dict[str, tuple[Edge, LineString]] = {}
    for ev in events:
        if ev[0] == "problem":
            _, severity, e, field, message, code = ev
            c.add(severity, "edges", e, field, message, code)
            continue
        _, e, k = ev
        line = built[k]
        if not simple[k]:
            c.error("edges", e, "points", f"edge {e.id!r} crosses itself; reorder its points or split it "
                    "with a node where it crosses", "tape-self-cross")
        if e.id not in out:
            out[e.id] = (e, line)
    return out


def _crossings(c: Checker, lines: dict[str, tuple[Edge, LineString]]) -> None:
    """Every pair of tapes within MIN_GAP_M of each other (an STRtree query), checked by :func:`_pair`.

    The GEOS operations run on all pairs at once (shapely's array functions: the same operations,
    so the same results, without a Python call each), and what depends on one tape and the nodes
    it shares with another (the zones around shared nodes and the tape outside them) is computed
    once per tape and node set, not once per pair: O(n log n) for n tapes, as they meet at
    junctions. Problems come in the pairs' order, as checked one by one."""
    items = list(lines.values())
    if len(items) < 2:
        return
    geoms = np.array([line for _, line in items], dtype=object)
    i_all, j_all = STRtree(geoms).query(geoms, predicate="dwithin", distance=MIN_GAP_M)
    keep = i_all < j_all
    i_all, j_all = i_all[keep], j_all[keep]
    cache = _Zones(items, geoms)
    slow = ~cache.clearly_apart(i_all, j_all)
    pairs = list(zip(i_all[slow].tolist(), j_all[slow].tolist()))
    if not pairs:
        return
    inter = shapely.intersection(geoms[i_all[slow]], geoms[j_all[slow]])
    empty = shapely.is_empty(inter).tolist()
    point = (shapely.get_type_id(inter) == 0).tolist()  # a single point
    px, py = shapely.get_x(inter).tolist(), shapely.get_y(inter).tolist()  # (NaN when not a point)
    verdicts: list = []
    left, right = [], []
    for k, (i, j) in enumerate(pairs):
        at = (px[k], py[k]) if point[k] and not empty[k] else None
        verdict = cache.pair(i, j, None if empty[k] else inter[k], at)
        if verdict is not None and verdict[0] == "gap":  # the two tapes outside the zones: measured below
            left.append(verdict[1])
            right.append(verdict[2])
            verdict = len(left) - 1
        verdicts.append(verdict)
    gaps = shapely.distance(np.array(left, dtype=object), np.array(right, dtype=object)).tolist() if left else []
    for (i, j), verdict in zip(pairs, verdicts):
        (ea, _), (eb, _) = items[i], items[j]
        if isinstance(verdict, int):
            if gaps[verdict] < MIN_GAP_M:
                c.warn("edges", eb, "", f"tapes {ea.id!r} and {eb.id!r} come within {gaps[verdict]:.2f} m of each "
                       f"other; the camera may see both: keep them at least {MIN_GAP_M} m apart", "tapes-close")
        elif verdict is not None:
            _, how, p = verdict
            c.error("edges", eb, "", f"tapes {ea.id!r} and {eb.id!r} {how} at ({p.x:.2f}, {p.y:.2f}) without "
                    "a node there; add a junction node and split both edges at it, or move one", "tapes-cross")


class _Zones:
    """The per-tape and per-node-set parts of the pair check, each computed once."""

    def __init__(self, items: list[tuple[Edge, LineString]], geoms: np.ndarray) -> None:
        self.items = items
        xy, which = shapely.get_coordinates(geoms, return_index=True)
        starts = np.searchsorted(which, np.arange(len(items)))
        ends = np.append(starts[1:], len(which)) - 1
        self._first, self._last = xy[starts], xy[ends]
        self._straight = (ends - starts) == 1  # two coordinates: one straight segment
        self._node_ends = [(e.from_node, e.to_node) for e, _ in items]
        first, last = self._first.tolist(), self._last.tolist()
        # tape -> {its from-node: its first point, its to-node: its last point} (line.coords[0], [-1])
        self._ends = [{e.from_node: tuple(first[k]), e.to_node: tuple(last[k])} for k, (e, _) in enumerate(items)]
        self._touch: dict[frozenset, object] = {}  # shared nodes -> their TOUCH_TOL_M zone
        self._clear: dict[frozenset, object] = {}  # shared nodes -> their NODE_CLEARANCE_M zone
        self._outside: dict[tuple[int, frozenset], object] = {}  # (tape, shared nodes) -> tape minus the zone

    def clearly_apart(self, i: np.ndarray, j: np.ndarray) -> np.ndarray:
        """Per pair, True when the check cannot find a problem: two straight tapes from one shared
        node at an angle wide enough that, outside the node's clearance zone (a polygon holding the
        disc of radius ``r = NODE_CLEARANCE_M cos(pi / 16)``), they are at least ``2 r sin(angle / 2)``
        >= MIN_GAP_M apart; straight tapes from one point meet only there. Most pairs, at
        junctions, are such: they skip the GEOS operations."""
        ok = self._straight[i] & self._straight[j]
        nodes = self._node_ends
        a_from = np.zeros(len(i), dtype=bool)  # the shared node is tape i's from-node (else its to-node)
        b_from = np.zeros(len(i), dtype=bool)
        one = np.zeros(len(i), dtype=bool)
        for k in np.flatnonzero(ok).tolist():
            (fa, ta), (fb, tb) = nodes[i[k]], nodes[j[k]]
            common = {fa, ta} & {fb, tb}
            if len(common) == 1:
                (n,) = common
                one[k], a_from[k], b_from[k] = True, fa == n, fb == n
        ok &= one
        first, last = self._first, self._last
        apex = np.where(a_from[:, None], first[i], last[i])
        far_a = np.where(a_from[:, None], last[i], first[i]) - apex
        far_b = np.where(b_from[:, None], last[j], first[j]) - np.where(b_from[:, None], first[j], last[j])
        norm = np.hypot(far_a[:, 0], far_a[:, 1]) * np.hypot(far_b[:, 0], far_b[:, 1])
        with np.errstate(invalid="ignore", divide="ignore"):
            cos = (far_a[:, 0] * far_b[:, 0] + far_a[:, 1] * far_b[:, 1]) / norm
        return ok & (norm > 0) & (cos <= _COS_APART)

    def _points(self, i: int, shared: frozenset) -> MultiPoint:
        ends = self._ends[i]
        return MultiPoint([ends[n] for n in shared])

    def _zone(self, table: dict, radius_m: float, i: int, shared: frozenset):
        zone = table.get(shared)
        if zone is None:
            zone = table[shared] = self._points(i, shared).buffer(radius_m)
        return zone

    def _out(self, i: int, shared: frozenset):
        key = (i, shared)
        got = self._outside.get(key)
        if got is None:
            got = self._outside[key] = self.items[i][1].difference(self._zone(self._clear, NODE_CLEARANCE_M, i, shared))
        return got

    def pair(self, i: int, j: int, inter, at: tuple[float, float] | None):
        """None (fine), ("cross", how, point) when the tapes meet away from shared nodes, or ("gap",
        a, b): the two tapes outside the shared nodes' clearance zones, whose gap decides.
        ``inter``: their intersection (None when empty); ``at``: its coordinates when one point."""
        (ea, la), (eb, lb) = self.items[i], self.items[j]
        shared = frozenset({ea.from_node, ea.to_node} & {eb.from_node, eb.to_node})
        ends = self._ends[i]
        # a single point at a shared node is the centre of that node's zone: nothing is left outside it
        if shared and inter is not None and not (at is not None and any(ends[n] == at for n in shared)):
            inter = inter.difference(self._zone(self._touch, TOUCH_TOL_M, i, shared))
        elif shared:
            inter = None
        if inter is not None and not inter.is_empty:
            how = "cross or touch" if not shared else "meet away from their shared node"
            return "cross", how, inter.representative_point()
        if not shared:
            return "gap", la, lb
        outside_a, outside_b = self._out(i, shared), self._out(j, shared)
        if outside_a.is_empty or outside_b.is_empty:
            return None
        return "gap", outside_a, outside_b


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


def _graph(c: Checker, lines: dict[str, tuple[Edge, LineString]], extra: list[tuple[str, str]] = ()) -> None:
    """Isolated nodes, disconnected parts, one-way traps; ``extra``: directed (a, b) hops that are
    not tape (a venue with levels: its connectors).

    On plain dicts (networkx's graphs cost ~1 s to build at 50 000 tapes): the parts are sets, the
    same whatever the search order; a part is strongly connected when one node reaches all of
    it and all of it reaches that node. Only a part that is not gets networkx's condensation (the
    same digraph, built in the same order, so the same warning)."""
    degree: dict[str, int] = {n.id: 0 for n in c.venue.nodes}
    nbrs: dict[str, set[str]] = {n: set() for n in degree}
    succ: dict[str, set[str]] = {}
    pred: dict[str, set[str]] = {}
    directed: list[tuple[str, str]] = []  # in the order the digraph of old added them

    def tape(a: str, b: str) -> None:
        for n in (a, b):
            degree[n] = degree.get(n, 0) + 1
            nbrs.setdefault(n, set())
        nbrs[a].add(b)
        nbrs[b].add(a)

    def hop(a: str, b: str) -> None:
        directed.append((a, b))
        succ.setdefault(a, set()).add(b)
        pred.setdefault(b, set()).add(a)
        succ.setdefault(b, set())
        pred.setdefault(a, set())

    for e, _ in lines.values():
        tape(e.from_node, e.to_node)
        hop(e.from_node, e.to_node)
        if e.bidirectional:
            hop(e.to_node, e.from_node)
    for a, b in extra:
        tape(a, b)
        hop(a, b)
    nodes = {}
    for n in c.venue.nodes:
        nodes.setdefault(n.id, n)
    attached = {e.from_node for e in c.venue.edges} | {e.to_node for e in c.venue.edges}
    for nid, n in nodes.items():
        if degree.get(nid, 0) == 0 and nid not in attached:
            c.warn("nodes", n, "", f"node {nid!r} has no tape; connect it with an edge or remove it", "isolated-node")
    parts = sorted((p for p in _parts(nbrs) if len(p) > 1 or degree[next(iter(p))] > 0),
                   key=lambda p: (-len(p), min(p)))
    for part in parts[1:]:
        first = nodes[sorted(part)[0]]
        c.warn("nodes", first, "", f"nodes {', '.join(sorted(part)[:6])}{' ...' if len(part) > 6 else ''} are "
               f"not connected to the main tape network (from {sorted(parts[0])[0]!r}); routes cannot "
               "reach them: join them with a tape if walkers should", "disconnected")
    dg = None
    for part in parts:
        inside = [n for n in part if n in succ]
        if len(inside) < 2 or (len(_reached(succ, inside[0])) == len(inside)
                               and len(_reached(pred, inside[0])) == len(inside)):
            continue
        if dg is None:
            dg = nx.DiGraph()
            dg.add_edges_from(directed)
        _one_way(c, dg.subgraph(part), nodes)


def _parts(nbrs: dict[str, set[str]]) -> list[set[str]]:
    """The connected parts of an undirected graph given by its neighbour sets."""
    seen: set[str] = set()
    out = []
    for start in nbrs:
        if start not in seen:
            part = _reached(nbrs, start)
            seen |= part
            out.append(part)
    return out


def _reached(adj: dict[str, set[str]], start: str) -> set[str]:
    """Every node reachable from ``start`` (itself included)."""
    found = {start}
    todo = [start]
    while todo:
        for m in adj[todo.pop()]:
            if m not in found:
                found.add(m)
                todo.append(m)
    return found


def _one_way(c: Checker, dg: nx.DiGraph, nodes: dict) -> None:
    if dg.number_of_nodes() < 2 or nx.is_strongly_connected(dg):
        return
    cond = nx.condensation(dg)
    # which components to name, by their members' ids: the condensation numbers its components in
    # the order it found them, which follows the subgraph's node order (a set's: it changed with
    # PYTHONHASHSEED, and so did the warning)
    members = cond.graph["mapping"]
    ids: dict[int, list[str]] = {}
    for n, s in members.items():
        ids.setdefault(s, []).append(n)
    for group in ids.values():
        group.sort()
    sink = min((s for s in cond.nodes if cond.out_degree(s) == 0), key=lambda s: ids[s][0])
    other = min((s for s in cond.nodes if s != sink), key=lambda s: ids[s][0])
    sink_nodes, other_nodes = ids[sink], ids[other]
    c.warn("nodes", nodes[sink_nodes[0]], "", f"one-way tapes leave walkers stuck: from node {sink_nodes[0]!r} "
           f"there is no way to node {other_nodes[0]!r}; make a tape bidirectional or add a way back",
           "one-way-unreachable")
