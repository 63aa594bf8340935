"""The fields of each add/edit form and how typed values become an edit (pure, no Textual widgets).

Each ``*_form`` returns ``(title, fields, note, apply)`` where ``apply(session, values)`` performs
the edit on an :class:`~authoring.model.session.EditSession` and returns the id to select. Typed
numbers are parsed here; a bad one raises :class:`EditError` naming the field, which the form
shows in place.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from authoring.errors import EditError
from authoring.model import edits
from authoring.model.session import EditSession
from authoring.screens.dialogs import Field
from runtime.venue.model import LANDMARK_KINDS, NODE_KINDS, POI_SIDES, TAPE_COLORS, GeoRef, TapeStyle, Venue

__all__ = ["BEARING_NOTE", "node_form", "bearing_form", "edge_form", "landmark_form", "poi_form", "messages_form", "edit_form", "venue_form", "rename_form"]

Form = tuple[str, list[Field], str, Callable[[EditSession, dict[str, Any]], str | None]]
BEARING_NOTE = (
    "Bearing = compass bearing in degrees, clockwise from north (0 = north, 90 = east). Without a "
    "geo-reference north is the plan's +y axis (up on the map)."
)


def _num(values: dict[str, Any], name: str, label: str) -> float:
    """The typed number of form field ``name``; ``label`` is an :data:`edits.NUMBERS` key (its range and wording) or the field's label."""
    if label in edits.NUMBERS:
        return edits.number(label, str(values[name]))
    text = str(values[name]).strip()
    try:
        value = float(text)
    except ValueError:
        raise EditError(f"{label} must be a number, got {text!r}") from None
    if value != value or value in (float("inf"), float("-inf")):
        raise EditError(f"{label} must be a number, got {text!r}")
    return value


def _opt_num(values: dict[str, Any], name: str, label: str) -> float | None:
    return None if not str(values[name]).strip() else _num(values, name, label)


def node_form(x_m: float, y_m: float) -> Form:
    fields = [
        Field("x", "x [m]", f"{x_m:.2f}", help="right/east"),
        Field("y", "y [m]", f"{y_m:.2f}", help="up/north"),
        Field("kind", "kind", "junction", "select", NODE_KINDS),
        Field("name", "name (optional)", ""),
    ]

    def apply(s: EditSession, v: dict[str, Any]) -> str:
        return s.apply("add node", edits.add_node, _num(v, "x", "x_m"), _num(v, "y", "y_m"), v["kind"], v["name"])

    return "Add a node at venue coordinates", fields, "Prefilled with the cursor position.", apply


def bearing_form(from_id: str) -> Form:
    fields = [
        Field("from", "from node", from_id),
        Field("bearing", "bearing [deg]", "", help="compass, clockwise from north"),
        Field("distance", "distance [m]", "", help="tape measure"),
        Field("connect", "lay a tape from the node to the new one", True, "bool"),
    ]

    def apply(s: EditSession, v: dict[str, Any]) -> str:
        return s.apply("add node by bearing", edits.add_node_from, v["from"], _num(v, "bearing", "bearing_deg"), _num(v, "distance", "distance_m"), connect=bool(v["connect"]))

    return "Add a node by bearing and distance", fields, BEARING_NOTE, apply


def edge_form(venue: Venue, from_id: str, to_id: str) -> Form:
    left, right = venue.tape.left_color, venue.tape.right_color
    fields = [
        Field("from", "from node", from_id),
        Field("to", "to node", to_id),
        Field("points", "intermediate points", "", help="x,y; x,y in metres, in order from->to"),
        Field("left", "left color (walking from->to)", left, "select", TAPE_COLORS),
        Field("right", "right color", right, "select", TAPE_COLORS),
    ]

    def apply(s: EditSession, v: dict[str, Any]) -> str:
        colors = None if (v["left"], v["right"]) == (left, right) else (v["left"], v["right"])
        return s.apply("add tape", edits.add_edge, v["from"], v["to"], edits.parse_points(v["points"]), colors)

    return "Lay a tape between two nodes", fields, "Select two nodes first (space on each) to prefill.", apply


def landmark_form(venue: Venue, x_m: float, y_m: float) -> Form:
    next_id = edits.next_marker_id(venue)
    fields = [
        Field("x", "x [m]", f"{x_m:.2f}"),
        Field("y", "y [m]", f"{y_m:.2f}"),
        Field("kind", "kind", "aruco", "select", LANDMARK_KINDS),
        Field("dictionary", "ArUco dictionary", edits.DEFAULT_DICTIONARY),
        Field("size", "printed size [m]", "0.15", help="side of the black square"),
        Field("orientation", "orientation [deg]", "", help="top edge, CCW from +x; empty = along the tape"),
        Field("text", "spoken text", ""),
        Field("payload", "QR payload", "", help="empty = arianna:<venue-id>:<id>"),
    ]

    def apply(s: EditSession, v: dict[str, Any]) -> str:
        return s.apply(
            "add landmark", edits.add_landmark, _num(v, "x", "x_m"), _num(v, "y", "y_m"), kind=v["kind"],
            dictionary=v["dictionary"] or edits.DEFAULT_DICTIONARY, size_m=_num(v, "size", "size_m"),
            orientation_deg=_opt_num(v, "orientation", "orientation_deg"), payload=v["payload"], text=v["text"],
        )

    note = f"Snapped onto the nearest tape. The next free ArUco id ({next_id} in {edits.DEFAULT_DICTIONARY}) is assigned automatically."
    return "Add a landmark", fields, note, apply


def poi_form(x_m: float, y_m: float) -> Form:
    fields = [
        Field("name", "name", ""),
        Field("description", "spoken description", "", "long", help="ctrl+o or OK saves; enter here is a new line"),
        Field("x", "x [m]", f"{x_m:.2f}"),
        Field("y", "y [m]", f"{y_m:.2f}"),
        Field("side", "side of the tape", "auto", "select", ("auto", *POI_SIDES), help="auto = where x, y lies"),
        Field("radius", "announce radius [m]", "4"),
        Field("category", "category", ""),
        Field("destination", "a destination users can pick", True, "bool"),
    ]

    def apply(s: EditSession, v: dict[str, Any]) -> str:
        return s.apply(
            "add POI", edits.add_poi, v["name"], _num(v, "x", "x_m"), _num(v, "y", "y_m"), description=v["description"],
            side=None if v["side"] == "auto" else v["side"], radius_m=_num(v, "radius", "radius_m"),
            destination=bool(v["destination"]), category=v["category"],
        )

    return "Add a point of interest", fields, "Snapped onto the nearest tape (edge + offset).", apply


def messages_form(venue: Venue, edge_id: str) -> Form:
    edge = venue.edge(edge_id)
    fields = [
        Field("forward", f"entering from {edge.from_node} (walking {edge.from_node}->{edge.to_node})", edge.messages.forward),
        Field("backward", f"entering from {edge.to_node} (walking {edge.to_node}->{edge.from_node})", edge.messages.backward),
    ]

    def apply(s: EditSession, v: dict[str, Any]) -> str:
        s.apply("edge messages", edits.set_edge_messages, edge_id, v["forward"], v["backward"])
        return edge_id

    return f"Spoken messages of tape {edge_id}", fields, "Said when a walker enters the tape from that end.", apply


def _edit_fields(venue: Venue, kind: str, item: Any) -> list[Field]:
    if kind == "node":
        return [Field("x_m", "x [m]", f"{item.x_m:g}"), Field("y_m", "y [m]", f"{item.y_m:g}"), Field("kind", "kind", item.kind, "select", NODE_KINDS), Field("name", "name", item.name)]
    if kind == "edge":
        left, right = venue.edge_colors(item)
        pts = "; ".join(f"{x:g},{y:g}" for x, y in item.points)
        return [
            Field("points", "intermediate points", pts, help="x,y; x,y"), Field("left", "left color", left, "select", TAPE_COLORS),
            Field("right", "right color", right, "select", TAPE_COLORS), Field("bidirectional", "walkable both ways", item.bidirectional, "bool"),
            Field("environment", "environment", item.environment, "select", ("indoor", "outdoor")), Field("surface", "surface", item.surface),
        ]
    if kind == "landmark":
        return [
            Field("x_m", "x [m]", f"{item.x_m:g}"), Field("y_m", "y [m]", f"{item.y_m:g}"), Field("orientation_deg", "orientation [deg]", f"{item.orientation_deg:g}", help="CCW from +x"),
            Field("size_m", "size [m]", f"{item.size_m:g}"), Field("marker_id", "marker id", str(item.marker_id)), Field("payload", "QR payload", item.payload), Field("text", "spoken text", item.text, "long"),
        ]
    where = [Field("offset_m", f"offset along tape {item.edge} [m]", f"{item.offset_m:g}", help="from its from-node")] if item.edge and item.offset_m is not None else []
    return [
        Field("name", "name", item.name), Field("description", "spoken description", item.description, "long"), *where, Field("side", "side", item.side, "select", POI_SIDES),
        Field("radius_m", "announce radius [m]", f"{item.radius_m:g}"), Field("category", "category", item.category), Field("destination", "destination", item.destination, "bool"),
        Field("audio", "recorded description", item.audio, help="a file in the venue folder, e.g. audio/cafe.wav"),
    ]


def _edit_changes(venue: Venue, kind: str, v: dict[str, Any]) -> dict[str, Any]:
    changes = dict(v)
    for key in ("x_m", "y_m", "orientation_deg", "size_m", "radius_m", "offset_m"):
        if key in changes:
            changes[key] = _num(v, key, key)
    if "marker_id" in changes:
        try:
            changes["marker_id"] = int(str(v["marker_id"]).strip())
        except ValueError:
            raise EditError(f"marker id must be a whole number, got {v['marker_id']!r}") from None
    if kind == "edge":
        changes["points"] = edits.parse_points(changes["points"])
        left, right = changes.pop("left"), changes.pop("right")
        changes["colors"] = None if (left, right) == (venue.tape.left_color, venue.tape.right_color) else (left, right)
    return changes


def edit_form(venue: Venue, kind: str, element_id: str) -> Form:
    item = edits.element(venue, kind, element_id)

    def apply(s: EditSession, v: dict[str, Any]) -> str:
        changes = _edit_changes(s.venue, kind, v)
        if kind == "node":
            s.apply(f"move/edit node {element_id}", lambda ven: edits.update(edits.move_node(ven, element_id, changes.pop("x_m"), changes.pop("y_m")), kind, element_id, **changes))
        else:
            s.apply(f"edit {kind} {element_id}", edits.update, kind, element_id, **changes)
        return element_id

    return f"Edit {kind} {element_id}", _edit_fields(venue, kind, item), "", apply


def rename_form(kind: str, element_id: str) -> Form:
    fields = [Field("new_id", "new id", element_id, help="letters, digits, - and _")]

    def apply(s: EditSession, v: dict[str, Any]) -> str:
        s.apply(f"rename {kind} {element_id}", edits.rename, kind, element_id, str(v["new_id"]))
        return str(v["new_id"]).strip()

    note = "Every reference is updated: the tapes of a node, the POIs on a tape, the nodes named after a POI."
    return f"Rename {kind} {element_id}", fields, note, apply


def venue_form(venue: Venue) -> Form:
    geo = venue.geo
    fields = [
        Field("name", "venue name", venue.name), Field("description", "description", venue.description),
        Field("lat", "origin latitude [deg]", f"{geo.lat_deg:.7f}" if geo else "", help="empty = no geo-reference"),
        Field("lon", "origin longitude [deg]", f"{geo.lon_deg:.7f}" if geo else ""),
        Field("bearing", "bearing of +y [deg]", f"{geo.bearing_deg:g}" if geo else "0", help="clockwise from north"),
        Field("left", "default left color", venue.tape.left_color, "select", TAPE_COLORS),
        Field("right", "default right color", venue.tape.right_color, "select", TAPE_COLORS),
        Field("band", "band width [m]", f"{venue.tape.band_width_m:g}"),
    ]

    def apply(s: EditSession, v: dict[str, Any]) -> None:
        lat, lon = _opt_num(v, "lat", "lat_deg"), _opt_num(v, "lon", "lon_deg")
        if (lat is None) != (lon is None):
            raise EditError("give both latitude and longitude, or neither")
        new_geo = GeoRef(lat, lon, _num(v, "bearing", "bearing_deg")) if lat is not None and lon is not None else None
        tape = TapeStyle(v["left"], v["right"], _num(v, "band", "band_width_m"))
        from dataclasses import replace

        s.apply("venue properties", lambda ven: replace(ven, name=v["name"] or ven.name, description=v["description"], geo=new_geo, tape=tape))
        return None

    return "Venue properties", fields, "The geo-reference is used by the GeoJSON export and compass bearings.", apply


