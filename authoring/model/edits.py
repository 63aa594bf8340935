"""Pure edits of a venue: each takes a :class:`Venue` and returns a new one (values are frozen).

Because an edit never mutates, undo and redo in :mod:`authoring.model.session` are just a stack
of venues. Ids are assigned as ``n1, n2, ...`` (nodes), ``e1, ...`` (edges), ``lm1, ...``
(landmarks) and ``poi1, ...`` (POIs), always the first free number. A POI placed on a tape keeps
``edge`` + ``offset_m``; its ``x_m, y_m`` are re-derived from them after every edit so they never
go stale when a node moves.
"""

from __future__ import annotations

import math
import re
from dataclasses import fields, replace
from typing import Any

from authoring.errors import EditError
from shapely.geometry import LineString, Point

from authoring.model.geometry import edge_coords, edge_line, point_from_bearing, snap_to_tapes, split_coords
from runtime.venue.validate import LIMITS
from runtime.venue.model import (
    CONNECTOR_KINDS,
    DOOR_SIDES,
    HANDRAIL_SIDES,
    LANDMARK_KINDS,
    NODE_KINDS,
    POI_SIDES,
    TAPE_COLORS,
    Connector,
    Edge,
    EdgeMessages,
    Landmark,
    Node,
    Poi,
    Venue,
)

__all__ = [
    "KINDS",
    "NUMBERS",
    "number",
    "DEFAULT_DICTIONARY",
    "next_id",
    "next_marker_id",
    "element",
    "add_node",
    "add_node_from",
    "move_node",
    "add_edge",
    "split_edge",
    "add_edge_point",
    "swap_colors",
    "set_edge_messages",
    "add_landmark",
    "add_poi",
    "update",
    "delete",
]

#: element kind -> (Venue field, id prefix, value type)
KINDS: dict[str, tuple[str, str, type]] = {
    "node": ("nodes", "n", Node),
    "edge": ("edges", "e", Edge),
    "landmark": ("landmarks", "lm", Landmark),
    "poi": ("pois", "poi", Poi),
    "connector": ("connectors", "", Connector),  # ids from the kind: lift1, stairs1 (see add_connector)
}
DEFAULT_DICTIONARY = "DICT_4X4_50"
DICTIONARY_SIZES = {"50": 50, "100": 100, "250": 250, "1000": 1000}  # markers per dictionary


def _items(venue: Venue, kind: str) -> tuple[Any, ...]:
    if kind not in KINDS:
        raise EditError(f"unknown element kind {kind!r}", hint=f"use one of {', '.join(KINDS)}")
    return getattr(venue, KINDS[kind][0])


def _all_ids(venue: Venue) -> set[str]:
    return {item.id for kind in KINDS for item in _items(venue, kind)}


#: field name -> (what a form calls it, low, high): the runtime validator's ranges, so that the
#: editor refuses at once what ``arianna validate`` would call an error
NUMBERS: dict[str, tuple[str, float, float]] = {
    "x_m": ("x [m]", *LIMITS["coordinate"]),
    "y_m": ("y [m]", *LIMITS["coordinate"]),
    "size_m": ("printed size [m]", *LIMITS["size_m"]),
    "radius_m": ("announce radius [m]", *LIMITS["radius_m"]),
    "orientation_deg": ("orientation [deg]", *LIMITS["orientation_deg"]),
    "bearing_deg": ("bearing [deg]", *LIMITS["bearing_deg"]),
    "distance_m": ("distance [m]", 0.01, 10_000.0),
    "offset_m": ("offset along the tape [m]", 0.0, 2 * LIMITS["coordinate"][1]),
    "lat_deg": ("origin latitude [deg]", *LIMITS["lat_deg"]),
    "lon_deg": ("origin longitude [deg]", *LIMITS["lon_deg"]),
    "band_width_m": ("band width [m]", *LIMITS["band_width_m"]),
}


def _finite(name: str, value: float) -> float:
    """``value`` as a float within the range of field ``name`` (:data:`NUMBERS`); EditError in the form's words otherwise."""
    label, low, high = NUMBERS.get(name, (name, -math.inf, math.inf))
    try:
        v = float(str(value).strip()) if isinstance(value, str) else float(value)
    except (TypeError, ValueError):
        raise EditError(f"{label} must be a number, got {value!r}") from None
    if not math.isfinite(v):
        raise EditError(f"{label} must be a number, got {value!r}", hint="type digits, e.g. 2.5")
    if not low <= v <= high:
        raise EditError(f"{label} must be between {low:g} and {high:g}, got {v:g}")
    return v


def number(name: str, value: object) -> float:
    """A typed value of field ``name`` (a :data:`NUMBERS` key) as a float, checked as every edit checks it."""
    return _finite(name, value)  # type: ignore[arg-type]


def _floor_mm(value: float) -> float:
    return math.floor(value * 1000.0 + 1e-6) / 1000.0


def _offset_on(venue: Venue, edge_id: str, offset_m: float) -> float:
    """An offset along a tape rounded to the millimetre and never past its end (so the validator accepts it)."""
    line = edge_line(venue, venue.edge(edge_id))
    length = _floor_mm(line.length) if line is not None else 0.0
    return min(max(round(offset_m, 3), 0.0), length)


def next_id(venue: Venue, kind: str) -> str:
    """The first free id ``<prefix><k>`` for an element kind (ids are unique across kinds)."""
    prefix = KINDS[kind][1]
    used = _all_ids(venue)
    k = 1
    while f"{prefix}{k}" in used:
        k += 1
    return f"{prefix}{k}"


def next_marker_id(venue: Venue, dictionary: str = DEFAULT_DICTIONARY) -> int:
    """The smallest ArUco id of ``dictionary`` no landmark uses yet."""
    used = {lm.marker_id for lm in venue.landmarks if lm.kind == "aruco" and lm.dictionary == dictionary}
    size = DICTIONARY_SIZES.get(dictionary.rsplit("_", 1)[-1], 1000)
    for k in range(size):
        if k not in used:
            return k
    raise EditError(f"every marker id of {dictionary} is used", hint="pick a larger dictionary, e.g. DICT_4X4_100")


def element(venue: Venue, kind: str, element_id: str) -> Any:
    """The element of ``kind`` with ``element_id`` (EditError if absent)."""
    for item in _items(venue, kind):
        if item.id == element_id:
            return item
    raise EditError(f"no {kind} with id {element_id!r}")


def _with(venue: Venue, kind: str, items: list[Any]) -> Venue:
    return _refresh_pois(replace(venue, **{KINDS[kind][0]: tuple(items)}))


def _refresh_pois(venue: Venue) -> Venue:
    """Re-derive x, y of POIs placed by edge + offset (clamped onto the edge)."""
    pois = []
    for p in venue.pois:
        if p.edge and p.offset_m is not None:
            try:
                line = edge_line(venue, venue.edge(p.edge))
            except KeyError:
                line = None
            if line is not None:
                pt = line.interpolate(min(max(p.offset_m, 0.0), line.length))
                p = replace(p, x_m=float(pt.x), y_m=float(pt.y))
        pois.append(p)
    return replace(venue, pois=tuple(pois))


def add_node(venue: Venue, x_m: float, y_m: float, kind: str = "junction", name: str = "") -> tuple[Venue, str]:
    """Add a node at absolute venue coordinates; returns (venue, new id)."""
    if kind not in NODE_KINDS:
        raise EditError(f"node kind {kind!r} is unknown", hint=f"use one of {', '.join(NODE_KINDS)}")
    node = Node(next_id(venue, "node"), _finite("x_m", x_m), _finite("y_m", y_m), kind, name)
    return _with(venue, "node", [*venue.nodes, node]), node.id


def add_node_from(venue: Venue, from_id: str, bearing_deg: float, distance_m: float, *, connect: bool = True, kind: str = "junction") -> tuple[Venue, str]:
    """Add a node ``distance_m`` from node ``from_id`` at compass ``bearing_deg``, optionally taped to it."""
    base = element(venue, "node", from_id)
    distance = _finite("distance_m", distance_m)
    x, y = point_from_bearing(venue, base.x_m, base.y_m, _finite("bearing_deg", bearing_deg), distance)
    venue, node_id = add_node(venue, round(x, 3), round(y, 3), kind)
    if connect:
        venue, _ = add_edge(venue, from_id, node_id)
    return venue, node_id


def move_node(venue: Venue, node_id: str, x_m: float, y_m: float) -> Venue:
    """Move a node; the edges follow, POIs on them keep their offsets."""
    node = element(venue, "node", node_id)
    moved = replace(node, x_m=_finite("x_m", x_m), y_m=_finite("y_m", y_m))
    return _with(venue, "node", [moved if n.id == node_id else n for n in venue.nodes])


def _colors(colors: tuple[str, str] | None) -> tuple[str, str] | None:
    if colors is None:
        return None
    left, right = colors
    for c in (left, right):
        if c not in TAPE_COLORS:
            raise EditError(f"tape color {c!r} is unknown", hint=f"use one of {', '.join(TAPE_COLORS)}")
    return (left, right)


def add_edge(venue: Venue, from_id: str, to_id: str, points: tuple[tuple[float, float], ...] = (), colors: tuple[str, str] | None = None) -> tuple[Venue, str]:
    """Tape from one node to another through intermediate ``points``; returns (venue, new id)."""
    element(venue, "node", from_id)
    element(venue, "node", to_id)
    if from_id == to_id and not points:
        raise EditError(f"an edge from {from_id} to itself needs intermediate points")
    pts = tuple((_finite("x_m", x), _finite("y_m", y)) for x, y in points)
    edge = Edge(next_id(venue, "edge"), from_id, to_id, pts, _colors(colors))
    return _with(venue, "edge", [*venue.edges, edge]), edge.id


def split_edge(venue: Venue, edge_id: str, x_m: float, y_m: float) -> tuple[Venue, str]:
    """Split an edge at the point of it nearest (x_m, y_m); the new node is a junction.

    The first half keeps the id, the second gets a new one; both keep colors, direction,
    environment and surface; the forward message stays on the first half, the backward one on
    the second. POIs on the edge move to the half they lie on.
    """
    edge = element(venue, "edge", edge_id)
    snap = snap_to_tapes(venue, x_m, y_m, edge_id)
    line = edge_line(venue, edge)
    if snap is None or line is None:
        raise EditError(f"edge {edge_id} has no length to split")
    if snap.offset_m < 0.01 or snap.offset_m > line.length - 0.01:
        raise EditError(f"the split point is at an end of {edge_id}", hint="pick a point along the tape, not at a node")
    before, after, cut = split_coords(list(line.coords), snap.offset_m)
    venue, node_id = add_node(venue, round(cut[0], 3), round(cut[1], 3), "junction")
    second_id = next_id(venue, "edge")
    first = replace(edge, to_node=node_id, points=tuple(before), messages=EdgeMessages(edge.messages.forward, ""))
    second = replace(edge, id=second_id, from_node=node_id, points=tuple(after), messages=EdgeMessages("", edge.messages.backward))
    edges = []
    for e in venue.edges:
        edges.extend([first, second] if e.id == edge_id else [e])
    venue = replace(venue, edges=tuple(edges))
    pois = []
    for p in venue.pois:
        if p.edge == edge_id and p.offset_m is not None:
            # the cut node is rounded to the mm, so the halves' lengths are measured, not subtracted
            if p.offset_m > snap.offset_m:
                p = replace(p, edge=second_id, offset_m=_offset_on(venue, second_id, p.offset_m - snap.offset_m))
            else:
                p = replace(p, offset_m=_offset_on(venue, edge_id, p.offset_m))
        pois.append(p)
    return _refresh_pois(replace(venue, pois=tuple(pois))), node_id


def add_edge_point(venue: Venue, edge_id: str, x_m: float, y_m: float) -> Venue:
    """Bend a tape through (x_m, y_m): the point becomes an intermediate point in the nearest segment."""
    edge = element(venue, "edge", edge_id)
    coords = edge_coords(venue, edge)
    if coords is None:
        raise EditError(f"edge {edge_id} has a missing node")
    x, y = round(_finite("x_m", x_m), 3), round(_finite("y_m", y_m), 3)
    if any(math.hypot(x - cx, y - cy) < 0.01 for cx, cy in coords):
        raise EditError(f"({x}, {y}) is already a point of {edge_id}", hint="move the cursor to where the tape bends")
    q = Point(x, y)
    nearest = min(range(len(coords) - 1), key=lambda i: LineString(coords[i : i + 2]).distance(q))
    points = list(edge.points)
    points.insert(nearest, (x, y))
    return update(venue, "edge", edge_id, points=tuple(points))


def swap_colors(venue: Venue, edge_id: str) -> Venue:
    """Swap which tape color is on the left of an edge walked from->to."""
    edge = element(venue, "edge", edge_id)
    left, right = venue.edge_colors(edge)
    return update(venue, "edge", edge_id, colors=(right, left))


def set_edge_messages(venue: Venue, edge_id: str, forward: str, backward: str, i18n: tuple | None = None) -> Venue:
    """Spoken messages on entering an edge: ``forward`` from its from-node, ``backward`` from its to-node;
    ``i18n``: their texts in the venue's other languages (None: kept as they are)."""
    kept = element(venue, "edge", edge_id).messages.i18n if i18n is None else i18n
    return update(venue, "edge", edge_id, messages=EdgeMessages(forward.strip(), backward.strip(), tuple(kept)))


def add_landmark(venue: Venue, x_m: float, y_m: float, *, kind: str = "aruco", dictionary: str = DEFAULT_DICTIONARY, size_m: float = 0.15, orientation_deg: float | None = None, payload: str = "", text: str = "", snap: bool = True) -> tuple[Venue, str]:
    """Add a landmark snapped onto the nearest tape with the next free marker id.

    ``orientation_deg`` defaults to the tape direction there (the marker's top edge points along
    the tape from->to); a QR landmark gets ``payload`` (default ``arianna:<venue id>:<landmark id>``,
    the convention of venues/README.md).
    """
    if kind not in LANDMARK_KINDS:
        raise EditError(f"landmark kind {kind!r} is unknown", hint=f"use one of {', '.join(LANDMARK_KINDS)}")
    size = _finite("size_m", size_m)
    x, y = _finite("x_m", x_m), _finite("y_m", y_m)
    orientation = 90.0
    s = snap_to_tapes(venue, x, y) if snap else None
    if s is not None:
        x, y, orientation = round(s.x_m, 3), round(s.y_m, 3), round(s.bearing_deg % 360.0, 1)
    if orientation_deg is not None:
        orientation = _finite("orientation_deg", orientation_deg) % 360.0
    lm_id = next_id(venue, "landmark")
    if kind == "aruco":
        lm = Landmark(lm_id, kind, x, y, orientation, size, dictionary, next_marker_id(venue, dictionary), "", text)
    else:
        lm = Landmark(lm_id, kind, x, y, orientation, size, "", -1, payload or f"arianna:{venue.id}:{lm_id}", text)
    return _with(venue, "landmark", [*venue.landmarks, lm]), lm_id


def add_poi(venue: Venue, name: str, x_m: float, y_m: float, *, description: str = "", side: str | None = None, radius_m: float = 4.0, destination: bool = True, category: str = "") -> tuple[Venue, str]:
    """Add a POI snapped onto the nearest tape (edge + offset); ``side`` defaults to where the point lies."""
    if not name.strip():
        raise EditError("a POI needs a name", hint="the name is what users choose and hear")
    if side is not None and side not in POI_SIDES:
        raise EditError(f"POI side {side!r} is unknown", hint=f"use one of {', '.join(POI_SIDES)}")
    radius = _finite("radius_m", radius_m)
    x, y = _finite("x_m", x_m), _finite("y_m", y_m)
    s = snap_to_tapes(venue, x, y)
    poi_id = next_id(venue, "poi")
    if s is None:
        poi = Poi(poi_id, name.strip(), x, y, description.strip(), side=side or "ahead", radius_m=radius, category=category.strip(), destination=destination)
    else:
        poi = Poi(poi_id, name.strip(), s.x_m, s.y_m, description.strip(), s.edge_id, _offset_on(venue, s.edge_id, s.offset_m), side or s.side, radius, category.strip(), destination)
    return _with(venue, "poi", [*venue.pois, poi]), poi_id


def update(venue: Venue, kind: str, element_id: str, /, **changes: Any) -> Venue:
    """Change fields of one element (``id`` cannot change here).

    The first three are positional-only, so a node's own ``kind`` field can be among ``changes``.
    """
    item = element(venue, kind, element_id)
    names = {f.name for f in fields(KINDS[kind][2])}
    unknown = set(changes) - names
    if unknown or "id" in changes:
        raise EditError(f"cannot set {', '.join(sorted(unknown | ({'id'} & set(changes))))} of a {kind}")
    if kind == "edge" and "colors" in changes:
        changes["colors"] = _colors(changes["colors"])
    for key in ("x_m", "y_m", "size_m", "radius_m", "orientation_deg", "offset_m"):
        if key in changes and changes[key] is not None:
            changes[key] = _finite(key, changes[key])
    new = replace(item, **changes)
    if kind == "poi" and new.edge and new.offset_m is not None and "offset_m" in changes:
        line = edge_line(venue, venue.edge(new.edge))
        if line is not None and new.offset_m > line.length + 1e-9:
            raise EditError(f"offset along the tape [m] must be at most {_floor_mm(line.length):g} (tape {new.edge} is {line.length:.2f} m long), got {new.offset_m:g}")
    return _with(venue, kind, [new if i.id == element_id else i for i in _items(venue, kind)])


def delete(venue: Venue, kind: str, element_id: str) -> Venue:
    """Delete one element; deleting a node deletes its edges, POIs on deleted edges keep their x, y."""
    element(venue, kind, element_id)
    venue = _with(venue, kind, [i for i in _items(venue, kind) if i.id != element_id])
    if kind == "node":
        gone = {e.id for e in venue.edges if element_id in (e.from_node, e.to_node)}
        venue = replace(venue, edges=tuple(e for e in venue.edges if e.id not in gone))
        venue = replace(venue, connectors=tuple(_without_stop(k, element_id) for k in venue.connectors
                                                if k.id not in connectors_lost(venue, element_id)))
    else:
        gone = {element_id} if kind == "edge" else set()
    if gone:
        venue = replace(venue, pois=tuple(replace(p, edge="", offset_m=None) if p.edge in gone else p for p in venue.pois))
    return venue


def connectors_at(venue: Venue, node_id: str) -> list[Connector]:
    """The connectors with an end (a lift: a stop) at node ``node_id``."""
    return [k for k in venue.connectors if node_id in k.nodes]


def connectors_lost(venue: Venue, node_id: str) -> set[str]:
    """Ids of the connectors deleting node ``node_id`` deletes too: stairs, escalators and ramps ending
    there, lifts left with one stop (a lift with more loses the stop only)."""
    return {k.id for k in connectors_at(venue, node_id) if k.kind != "lift" or len(k.nodes) <= 2}


def _without_stop(k: Connector, node_id: str) -> Connector:
    return replace(k, nodes=tuple(n for n in k.nodes if n != node_id)) if node_id in k.nodes else k


__all__ += ["connectors_at", "connectors_lost"]


def parse_points(text: str) -> tuple[tuple[float, float], ...]:
    """Parse intermediate points typed as ``x,y; x,y`` (spaces allowed)."""
    pts = []
    for chunk in filter(None, (c.strip() for c in re.split(r"[;\n]", text))):
        parts = [p for p in re.split(r"[,\s]+", chunk) if p]
        if len(parts) != 2:
            raise EditError(f"point {chunk!r} is not 'x,y'", hint="type points as x,y; x,y in metres")
        pts.append((_finite("x_m", parts[0]), _finite("y_m", parts[1])))
    return tuple(pts)


__all__.append("parse_points")


def move_element(venue: Venue, kind: str, element_id: str, x_m: float, y_m: float) -> Venue:
    """Move a node (its tapes follow), a landmark, or a POI (re-snapped onto the nearest tape, edge + offset)."""
    if kind == "node":
        return move_node(venue, element_id, x_m, y_m)
    x, y = round(_finite("x_m", x_m), 3), round(_finite("y_m", y_m), 3)
    if kind == "landmark":
        return update(venue, "landmark", element_id, x_m=x, y_m=y)
    if kind == "poi":
        poi = element(venue, "poi", element_id)
        s = snap_to_tapes(venue, x, y) if poi.edge else None
        if s is None:
            return update(venue, "poi", element_id, x_m=x, y_m=y)
        return update(venue, "poi", element_id, edge=s.edge_id, offset_m=_offset_on(venue, s.edge_id, s.offset_m))
    if kind == "connector":
        raise EditError("a connector cannot be moved by itself", hint="move its nodes (its doors, or the foot and top): it follows them")
    raise EditError(f"a {kind} cannot be moved by itself", hint="move its nodes: the tape follows them")


def rename(venue: Venue, kind: str, old_id: str, new_id: str) -> Venue:
    """Give an element a new id, updating every reference to it (tapes' nodes, POIs' tapes, nodes' landmark POIs)."""
    from runtime.venue.validate import ID_PATTERN

    element(venue, kind, old_id)
    new_id = new_id.strip()
    if new_id == old_id:
        return venue
    if not ID_PATTERN.match(new_id):
        raise EditError(f"id {new_id!r} is not valid", hint="letters, digits, '-' and '_', starting with a letter or digit, at most 64")
    if new_id in _all_ids(venue):
        raise EditError(f"id {new_id!r} is already used", hint="ids are unique across nodes, tapes, landmarks and POIs")
    venue = _with(venue, kind, [replace(i, id=new_id) if i.id == old_id else i for i in _items(venue, kind)])
    if kind == "node":
        venue = replace(venue, edges=tuple(replace(e, from_node=new_id if e.from_node == old_id else e.from_node,
                                                   to_node=new_id if e.to_node == old_id else e.to_node) for e in venue.edges),
                        connectors=tuple(replace(k, nodes=tuple(new_id if n == old_id else n for n in k.nodes))
                                         if old_id in k.nodes else k for k in venue.connectors))
    elif kind == "edge":
        venue = replace(venue, pois=tuple(replace(p, edge=new_id) if p.edge == old_id else p for p in venue.pois))
    elif kind == "poi":
        venue = replace(venue, nodes=tuple(replace(n, landmark=new_id) if n.landmark == old_id else n for n in venue.nodes))
    return venue


__all__ += ["move_element", "rename"]


def _auto_kind(degree: int) -> str:
    """The node kind a traced node gets from its number of tapes."""
    return {0: "end", 1: "end", 2: "corner"}.get(degree, "junction")


def _degree(venue: Venue, node_id: str) -> int:
    return sum((e.from_node == node_id) + (e.to_node == node_id) for e in venue.edges)


def trace_to(venue: Venue, from_id: str | None, x_m: float, y_m: float, *, node_snap_m: float, tape_snap_m: float) -> tuple[Venue, str]:
    """Trace a tape from node ``from_id`` to a point, as one edit; returns (venue, the node reached).

    The point is an existing node when one is within ``node_snap_m`` (closing a loop), else a new
    junction splitting the tape within ``tape_snap_m`` (a branch), else a new node there (to the
    cm). With ``from_id`` None nothing is taped: the node reached is where the next trace starts.
    Nodes whose kind was what their tape count gave (end, corner, junction) follow the new count.

    Raises:
        EditError: the point is the start node, or the two nodes are already taped directly.
    """
    x, y = _finite("x_m", x_m), _finite("y_m", y_m)
    degrees_before = {n.id: _degree(venue, n.id) for n in venue.nodes}
    near = [(math.hypot(n.x_m - x, n.y_m - y), n.id) for n in venue.nodes]
    near = [d for d in near if d[0] <= node_snap_m]
    if near:
        target = min(near)[1]
    else:
        s = snap_to_tapes(venue, x, y)
        line = edge_line(venue, venue.edge(s.edge_id)) if s is not None else None
        if s is not None and line is not None and s.distance_m <= tape_snap_m and 0.01 < s.offset_m < line.length - 0.01:
            venue, target = split_edge(venue, s.edge_id, x, y)
        else:
            venue, target = add_node(venue, round(x, 2) + 0.0, round(y, 2) + 0.0, "end")
    if from_id is not None:
        element(venue, "node", from_id)
        if target == from_id:
            raise EditError(f"the cursor is on node {from_id}, where the tape starts", hint="move the cursor to where the tape goes, then t")
        if any({e.from_node, e.to_node} == {from_id, target} and not e.points for e in venue.edges):
            raise EditError(f"nodes {from_id} and {target} are already joined by a tape", hint="move the cursor elsewhere")
        venue, _ = add_edge(venue, from_id, target)
    nodes = []
    for n in venue.nodes:
        before = degrees_before.get(n.id)
        if before is None or n.kind == _auto_kind(before) or (n.id == target and before is None):
            n = replace(n, kind=_auto_kind(_degree(venue, n.id)))
        nodes.append(n)
    return replace(venue, nodes=tuple(nodes)), target


__all__ += ["trace_to"]


def _connector_fields(venue: Venue, kind: str, nodes: list[str], *, name: str, steps: int, handrail: str,
                      bidirectional: bool | None, door: str, call: str, buttons: str, wait_s: float, length_m: float,
                      text: str, i18n: tuple = ()) -> dict[str, Any]:
    """The checked fields of a connector (what :func:`add_connector` and :func:`edit_connector` refuse in
    the form's words: what the validator would call an error about the connector itself); ``i18n``: its
    texts in the venue's other languages (a lift's call and buttons ones dropped for other kinds, as the
    texts themselves are)."""
    if not venue.levels:
        raise EditError("connectors join levels, but this venue has one floor",
                        hint="add `levels:` to venue.yaml first (venues/README.md, Levels and connectors)")
    if kind not in CONNECTOR_KINDS:
        raise EditError(f"connector kind {kind!r} is unknown", hint=f"use one of {', '.join(CONNECTOR_KINDS)}")
    ids = [n.strip() for n in nodes if n.strip()]
    known = {n.id: n for n in venue.nodes}
    missing = [n for n in ids if n not in known]
    if missing:
        raise EditError(f"no node {missing[0]!r}", hint="give node ids (a lift: its door on each level it serves)")
    if (kind == "lift" and len(ids) < 2) or (kind != "lift" and len(ids) != 2):
        raise EditError(f"a {kind} needs " + ("two or more stops (one node per level)" if kind == "lift" else
                                              "two nodes: from and to"), hint="e.g. lift_0, lift_1")
    if len(set(ids)) != len(ids):
        raise EditError(f"node {next(n for n in ids if ids.count(n) > 1)!r} is given twice", hint="one node per level")
    levels = {lv.id for lv in venue.levels}
    for n in ids:
        if known[n].level not in levels:
            raise EditError(f"node {n!r} is on no level of this venue" + (f" (it says {known[n].level!r})" if known[n].level else ""),
                            hint="select the node, enter, and choose its level")
    on = [known[n].level for n in ids]
    twice = next((lv for lv in on if on.count(lv) > 1), None)
    if twice is not None:
        both = [n for n in ids if known[n].level == twice]
        raise EditError(f"{', '.join(both)} are both on level {twice}: a connector joins different levels",
                        hint="a lift: one door node per level; stairs, escalator, ramp: one end on each level")
    if handrail and handrail not in HANDRAIL_SIDES:
        raise EditError(f"handrail {handrail!r} is unknown", hint=f"use one of {', '.join(HANDRAIL_SIDES)}")
    if door not in DOOR_SIDES:
        raise EditError(f"door {door!r} is unknown", hint=f"use one of {', '.join(DOOR_SIDES)}")
    if not (isinstance(steps, int) and 0 <= steps <= 1000):
        raise EditError(f"steps must be a whole number from 0 (unknown) to 1000, got {steps!r}")
    if not (math.isfinite(wait_s) and 0.0 <= wait_s <= 600.0):
        raise EditError(f"the lift's usual wait must be 0 to 600 s, got {wait_s:g}")
    if not (math.isfinite(length_m) and 0.0 <= length_m <= 1000.0):
        raise EditError(f"length must be 0 (from the heights) to 1000 m, got {length_m:g}")
    lift = kind == "lift"
    two_way = kind != "escalator" if bidirectional is None or kind in ("lift", "escalator") else bool(bidirectional)
    return dict(kind=kind, nodes=tuple(ids), name=name.strip(), steps=int(steps) if kind == "stairs" else 0,
                handrail=handrail if not lift else "", bidirectional=two_way, door=door if lift else "behind",
                call=call.strip() if lift else "", buttons=buttons.strip() if lift else "",
                wait_s=float(wait_s) if lift else 30.0, length_m=float(length_m) if not lift else 0.0, text=text.strip(),
                i18n=tuple(sorted((f, code, t.strip()) for f, code, t in i18n if t.strip() and (lift or f not in ("call", "buttons")))))


def add_connector(venue: Venue, kind: str, nodes: list[str], *, name: str = "", steps: int = 0, handrail: str = "",
                  bidirectional: bool | None = None, door: str = "behind", call: str = "", buttons: str = "",
                  wait_s: float = 30.0, length_m: float = 0.0, text: str = "", i18n: tuple = ()) -> tuple[Venue, str]:
    """Add a lift (``nodes``: its stops, one per level) or stairs / escalator / ramp (``nodes``:
    from, to) to a venue with levels; returns (venue, new id ``<kind><k>``). Refused here: unknown
    nodes, nodes on no level or two on one level, a wrong count; the venue's other rules (a tape
    to each end, its kind ``end``, every level reachable) are the validator's: the panel lists them.
    ``i18n``: its texts in the venue's other languages, (field, language, text) triples."""
    values = _connector_fields(venue, kind, nodes, name=name, steps=steps, handrail=handrail, bidirectional=bidirectional,
                               door=door, call=call, buttons=buttons, wait_s=wait_s, length_m=length_m, text=text, i18n=i18n)
    used = _all_ids(venue)
    k = 1
    while f"{kind}{k}" in used:
        k += 1
    new = Connector(f"{kind}{k}", **values)
    return replace(venue, connectors=(*venue.connectors, new)), new.id


def edit_connector(venue: Venue, connector_id: str, kind: str, nodes: list[str], *, name: str = "", steps: int = 0,
                   handrail: str = "", bidirectional: bool | None = None, door: str = "behind", call: str = "",
                   buttons: str = "", wait_s: float = 30.0, length_m: float = 0.0, text: str = "",
                   i18n: tuple | None = None) -> Venue:
    """Change every field of connector ``connector_id`` (its id stays: ``rename`` changes it), checked
    as :func:`add_connector` checks a new one; ``i18n``: its texts in the other languages (None: kept)."""
    old = element(venue, "connector", connector_id)
    values = _connector_fields(venue, kind, nodes, name=name, steps=steps, handrail=handrail, bidirectional=bidirectional,
                               door=door, call=call, buttons=buttons, wait_s=wait_s, length_m=length_m, text=text,
                               i18n=old.i18n if i18n is None else i18n)
    return update(venue, "connector", connector_id, **values)


__all__ += ["add_connector", "edit_connector"]
