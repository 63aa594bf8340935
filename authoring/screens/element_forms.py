"""The fields of each add/edit form and how typed values become an edit (pure, no Textual widgets).

Each ``*_form`` returns ``(title, fields, note, apply)`` where ``apply(session, values)`` performs
the edit on an :class:`~authoring.model.session.EditSession` and returns the id to select. Typed
numbers are parsed here; a bad one raises :class:`EditError` naming the field, which the form
shows in place.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

from authoring.errors import EditError
from authoring.model import edits
from authoring.model.session import EditSession
from authoring.screens.dialogs import Field
from runtime.venue.fields import LANGUAGE_CODE
from runtime.venue.i18n import with_texts
from runtime.venue.model import LANDMARK_KINDS, NODE_KINDS, POI_SIDES, TAPE_COLORS, GeoRef, Venue

__all__ = ["BEARING_NOTE", "connector_form", "connector_problems", "stale_translations", "node_form", "bearing_form", "edge_form", "landmark_form", "poi_form", "messages_form", "edit_form", "venue_form", "rename_form", "underlay_form"]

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


def poi_form(x_m: float, y_m: float, *, name: str = "", category: str = "", note: str = "") -> Form:
    fields = [
        Field("name", "name", name),
        Field("description", "spoken description", "", "long", help="ctrl+o or OK saves; enter here is a new line"),
        Field("x", "x [m]", f"{x_m:.2f}"),
        Field("y", "y [m]", f"{y_m:.2f}"),
        Field("side", "side of the tape", "auto", "select", ("auto", *POI_SIDES), help="auto = where x, y lies"),
        Field("radius", "announce radius [m]", "4"),
        Field("category", "category", category),
        Field("destination", "a destination users can pick", True, "bool"),
    ]

    def apply(s: EditSession, v: dict[str, Any]) -> str:
        return s.apply(
            "add POI", edits.add_poi, v["name"], _num(v, "x", "x_m"), _num(v, "y", "y_m"), description=v["description"],
            side=None if v["side"] == "auto" else v["side"], radius_m=_num(v, "radius", "radius_m"),
            destination=bool(v["destination"]), category=v["category"],
        )

    return "Add a point of interest", fields, (note + " " if note else "") + "Snapped onto the nearest tape (edge + offset).", apply


def messages_form(venue: Venue, edge_id: str) -> Form:
    edge = venue.edge(edge_id)
    fwd, back = f"entering from {edge.from_node} (walking {edge.from_node}->{edge.to_node})", f"entering from {edge.to_node} (walking {edge.to_node}->{edge.from_node})"
    fields = [
        Field("forward", _label(venue, fwd), edge.messages.forward), *_lang_fields(venue, edge.messages, "forward", fwd),
        Field("backward", _label(venue, back), edge.messages.backward), *_lang_fields(venue, edge.messages, "backward", back),
    ]

    def apply(s: EditSession, v: dict[str, Any]) -> str:
        texts = dict(v)
        i18n = _take_texts(s.venue, s.venue.edge(edge_id).messages, texts).i18n
        s.apply("edge messages", edits.set_edge_messages, edge_id, texts["forward"], texts["backward"], i18n)
        return edge_id

    return f"Spoken messages of tape {edge_id}", fields, "Said when a walker enters the tape from that end.", apply


LANG_SEP = "__"  # a form field "name__it": the name in Italian


def _lang_fields(venue: Venue, holder: Any, field: str, label: str, kind: str = "text") -> list[Field]:
    """The field in each of the venue's other languages ("name [it]"), after the default one: its
    translation, empty when it has none (not the default language's text, which OK would then save
    as the translation: the validator's missing-translation warning gone, the English said as Italian)."""
    return [Field(f"{field}{LANG_SEP}{code}", f"{label} [{code}]", _translation(holder, field, code), kind)
            for code in venue.spoken_languages[1:]]


def _translation(holder: Any, field: str, code: str) -> str:
    return next((text for f, c, text in getattr(holder, "i18n", ()) if f == field and c == code), "")


def stale_translations(fields: list[Field], values: dict[str, Any]) -> str:
    """A notice when a text was changed in the default language but its text in another language,
    there before, was left as it was (an Italian visitor would hear the old instruction): what the
    form shows under its fields. A notice, not a refusal: the translation may still be right."""
    from runtime.guidance.i18n import LANGUAGE_NAMES

    before = {f.name: f.value for f in fields}
    said = []
    for f in fields:
        if LANG_SEP not in f.name:
            continue
        field, code = f.name.split(LANG_SEP, 1)
        if field not in values or f.name not in values or not str(f.value).strip():
            continue
        if _same(values[field], before[field]) or not _same(values[f.name], f.value):
            continue
        label = f.label.rsplit(" [", 1)[0]
        said.append(f"{label}: the {LANGUAGE_NAMES.get(code, code)} text [{code}] was not changed: check it still says the same.")
    return "\n".join(said)


def _same(a: Any, b: Any) -> bool:
    return " ".join(str(a).split()) == " ".join(str(b).split())


def _label(venue: Venue, label: str) -> str:
    return f"{label} [{venue.language}]" if len(venue.spoken_languages) > 1 else label


def _take_texts(venue: Venue, holder: Any, changes: dict[str, Any]) -> Any:
    """``holder`` with the texts of the per-language fields in ``changes`` (which loses those keys)."""
    by_field: dict[str, dict[str, str]] = {}
    for key in [k for k in changes if LANG_SEP in k]:
        field, code = key.split(LANG_SEP, 1)
        by_field.setdefault(field, {})[code] = str(changes.pop(key)).strip()
    for field, texts in by_field.items():
        holder = with_texts(holder, field, texts, venue.language)
    return holder


def _edit_fields(venue: Venue, kind: str, item: Any) -> list[Field]:
    if kind == "node":
        return [Field("x_m", "x [m]", f"{item.x_m:g}"), Field("y_m", "y [m]", f"{item.y_m:g}"), Field("kind", "kind", item.kind, "select", NODE_KINDS),
                Field("name", _label(venue, "name"), item.name), *_lang_fields(venue, item, "name", "name"),
                *([Field("level", "level", item.level, "select", tuple(lv.id for lv in venue.levels),
                         help=", ".join(f"{lv.id}: {lv.name}" for lv in venue.levels))] if venue.levels else [])]
    if kind == "connector":
        raise EditError("a connector is edited in its own form", hint="C, or enter on the connector")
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
            Field("size_m", "size [m]", f"{item.size_m:g}"), Field("marker_id", "marker id", str(item.marker_id)), Field("payload", "QR payload", item.payload),
            Field("text", _label(venue, "spoken text"), item.text, "long"), *_lang_fields(venue, item, "text", "spoken text", "long"),
        ]
    where = [Field("offset_m", f"offset along tape {item.edge} [m]", f"{item.offset_m:g}", help="from its from-node")] if item.edge and item.offset_m is not None else []
    return [
        Field("name", _label(venue, "name"), item.name), *_lang_fields(venue, item, "name", "name"),
        Field("description", _label(venue, "spoken description"), item.description, "long"),
        *_lang_fields(venue, item, "description", "spoken description", "long"), *where, Field("side", "side", item.side, "select", POI_SIDES),
        Field("radius_m", "announce radius [m]", f"{item.radius_m:g}"), Field("category", "category", item.category), Field("destination", "destination", item.destination, "bool"),
        Field("audio", "recorded description", item.audio, help="a file in the venue folder, e.g. audio/cafe.wav"),
    ]


def _edit_changes(venue: Venue, kind: str, v: dict[str, Any], element_id: str = "") -> dict[str, Any]:
    changes = dict(v)
    for key in ("x_m", "y_m", "orientation_deg", "size_m", "radius_m", "offset_m"):
        if key in changes:
            changes[key] = _num(v, key, key)
    if "marker_id" in changes:
        try:
            changes["marker_id"] = int(str(v["marker_id"]).strip())
        except ValueError:
            raise EditError(f"marker id must be a whole number, got {v['marker_id']!r}") from None
    if any(LANG_SEP in k for k in changes):
        changes["i18n"] = _take_texts(venue, edits.element(venue, kind, element_id), changes).i18n
    if kind == "edge":
        changes["points"] = edits.parse_points(changes["points"])
        left, right = changes.pop("left"), changes.pop("right")
        changes["colors"] = None if (left, right) == (venue.tape.left_color, venue.tape.right_color) else (left, right)
    return changes


def edit_form(venue: Venue, kind: str, element_id: str) -> Form:
    if kind == "connector":
        return connector_form(venue, connector_id=element_id)
    item = edits.element(venue, kind, element_id)

    def apply(s: EditSession, v: dict[str, Any]) -> str:
        changes = _edit_changes(s.venue, kind, v, element_id)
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
        Field("name", _label(venue, "venue name"), venue.name), *_lang_fields(venue, venue, "name", "venue name"),
        Field("description", _label(venue, "description"), venue.description), *_lang_fields(venue, venue, "description", "description"),
        Field("languages", "languages", ", ".join(venue.spoken_languages),
              help=f"codes, the default ({venue.language}) first, e.g. {venue.language}, it; each text then has a field per language"),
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
        left, right, band = v["left"], v["right"], _num(v, "band", "band_width_m")
        from dataclasses import replace

        codes = [c.strip() for c in str(v.get("languages", "")).replace(";", ",").split(",") if c.strip()]
        bad = [c for c in codes if not LANGUAGE_CODE.match(c)]
        if bad:
            raise EditError(f"languages: {bad[0]!r} is not a language code; write codes like en, it, pt-BR")
        if codes and codes[0] != venue.language:
            raise EditError(f"languages: the first is the venue's default language, {venue.language}; add the others after it "
                            f"(the default of a venue is changed in venue.yaml, `language:`)")
        langs = tuple(dict.fromkeys(codes)) if len(set(codes)) > 1 else ()
        texts = {k: val for k, val in v.items() if LANG_SEP in k}

        def change(ven: Venue) -> Venue:
            ven = _take_texts(ven, ven, texts) if texts else ven
            # the tape's other fields (the colours calibrated at the site) are not in this form: kept
            tape = replace(ven.tape, left_color=left, right_color=right, band_width_m=band)
            return replace(ven, name=v["name"] or ven.name, description=v["description"], geo=new_geo, tape=tape, languages=langs)

        s.apply("venue properties", change)
        return None

    return "Venue properties", fields, "The geo-reference is used by the GeoJSON export and compass bearings.", apply




UNDERLAY_NOTE = (
    "PNG/JPEG, PDF or GeoJSON; a file outside the venue folder is copied into plans/. Place an image by pixels "
    "per metre (a PDF's are points: 1:100 is 28.35) and its top-left corner, or by two reference points (a plan "
    "pixel, and where it really is); with neither, by a floor_info.json beside it."
)


def _pair(values: dict[str, Any], name: str, label: str) -> tuple[float, float] | None:
    text = str(values[name]).strip()
    if not text:
        return None
    parts = [p for p in text.replace(";", ",").replace(" ", ",").split(",") if p]
    if len(parts) != 2:
        raise EditError(f"{label} must be two numbers 'a, b', got {text!r}")
    return _num({"v": parts[0]}, "v", label), _num({"v": parts[1]}, "v", label)


def underlay_form(editor: Any, index: int | None) -> Form:
    """Add (``index`` None) or change the ``index``-th underlay of the editor's venue."""
    from pathlib import Path

    from authoring.model.underlay import add_underlay_file, floor_info_placement, from_two_points, set_underlay
    from runtime.venue.model import Underlay

    venue = editor.session.venue
    old = venue.underlays[index] if index is not None else None
    pixel = editor.image_pixel_at_cursor()
    fields = [
        Field("file", "plan file", old.file if old else "", help="a path, or ~/..."),
        Field("ppm", "pixels per metre", f"{old.px_per_m:g}" if old and old.px_per_m else "", help="empty: from the references"),
        Field("top_left", "top-left corner at x, y [m]", f"{old.top_left[0]:g}, {old.top_left[1]:g}" if old and old.kind == "image" else ""),
        Field("rotation", "rotation [deg]", f"{old.rotation_deg:g}" if old else "0", help="CCW from +x"),
        Field("ref1_px", "reference 1: plan pixel u, v", f"{pixel[0]:.0f}, {pixel[1]:.0f}" if pixel else "", help="prefilled: the cursor's"),
        Field("ref1_m", "is at venue x, y [m]", ""),
        Field("ref2_px", "reference 2: plan pixel u, v", ""),
        Field("ref2_m", "is at venue x, y [m]", ""),
    ]
    if old is not None:
        fields.append(Field("remove", "remove this plan", False, "bool"))

    def apply(s: EditSession, v: dict[str, Any]) -> None:
        from dataclasses import replace

        if v.get("remove"):
            s.apply(f"remove plan {old.file}", set_underlay, index, None)
            editor.notify(f"removed the plan {old.file} from the venue (the file stays in the folder; u undoes)", markup=False)
            return None
        typed = str(v["file"]).strip()
        if not typed:
            raise EditError("give the plan file", hint="a PNG/JPEG image, a PDF or a GeoJSON file")
        probe = Underlay(typed)
        if probe.kind == "":
            raise EditError(f"{typed!r} is not a PNG/JPEG image, a PDF or a GeoJSON plan", hint="give a .png, .jpg, .jpeg, .pdf, .geojson or .json file")
        source = Path(typed).expanduser()
        source = source if source.is_absolute() or not (s.folder / source).is_file() else s.folder / source
        if probe.kind == "geojson":
            new_geo, assumed = _plan_geo(s, source)
            rel = add_underlay_file(s.folder, source)
            new = Underlay(rel)
            said = f"; {assumed}" if assumed else ""
            if new_geo is not None:
                said += f"; the venue's origin is now the plan's south-west corner ({new_geo.lat_deg:.6f}, {new_geo.lon_deg:.6f}): change it with i"
            s.apply(f"plan {rel}", lambda ven: set_underlay(replace(ven, geo=new_geo or ven.geo), index, new))
            editor.notify(f"plan {rel} placed by its own coordinates{said}", markup=False, timeout=8)
            return None
        refs = [_pair(v, k, label) for k, label in (("ref1_px", "reference 1 pixel"), ("ref1_m", "reference 1 venue point"),
                                                      ("ref2_px", "reference 2 pixel"), ("ref2_m", "reference 2 venue point"))]
        ppm = _opt_num(v, "ppm", "pixels per metre")
        corner = _pair(v, "top_left", "top-left corner")
        rotation = _num(v, "rotation", "rotation [deg]") if str(v["rotation"]).strip() else 0.0
        how = "as typed"
        if all(r is not None for r in refs):
            ppm, corner, rotation = from_two_points(*refs)
            how = "by the two reference points"
        elif any(r is not None for r in refs[2:]) or (refs[1] is not None and ppm is None):
            raise EditError("two reference points need a pixel and a venue point each", hint="fill all four, or give pixels per metre")
        elif refs[0] is not None and refs[1] is not None:  # one point: the scale and rotation stay, the plan moves
            if ppm is None:
                raise EditError("one reference point moves the plan; it also needs pixels per metre", hint="give pixels per metre, or a second reference point")
            at = Underlay("x.png", ppm, (0.0, 0.0), rotation)
            from authoring.model.underlay import pixel_to_venue

            px, py = pixel_to_venue(at, *refs[0])
            corner = (refs[1][0] - px, refs[1][1] - py)
            how = "by reference point 1"
        if ppm is None:
            info = floor_info_placement(source) if source.is_file() else None
            if info is None:
                raise EditError("the plan's scale is unknown", hint="give pixels per metre (a wall's length on the plan in pixels / in metres), or two reference points")
            ppm, info_corner, how = info
            corner = corner or info_corner
        if not (ppm > 0):
            raise EditError(f"pixels per metre must be above 0, got {ppm:g}")
        from authoring.model.underlay import image_size

        image_size(source)  # refuses a file that is not an image before anything is copied
        rel = add_underlay_file(s.folder, source)
        new = Underlay(rel, round(ppm, 6), (round((corner or (0.0, 0.0))[0], 3) + 0.0, round((corner or (0.0, 0.0))[1], 3) + 0.0), round(rotation, 3) + 0.0)
        s.apply(f"plan {rel}", set_underlay, index, new)
        editor.notify(f"plan {rel}: {new.px_per_m:.4g} px/m, top-left at ({new.top_left[0]:g}, {new.top_left[1]:g}), rotated {new.rotation_deg:g} deg ({how})", markup=False, timeout=8)
        return None

    return ("Change the plan under the map" if old else "Place a floor plan under the map"), fields, UNDERLAY_NOTE, apply


def _plan_geo(s: EditSession, source: Any) -> tuple[GeoRef | None, str]:
    """(the geo-reference a GeoJSON plan needs when the venue has none: its south-west corner, what the reader
    assumed); refuses a plan it cannot place."""
    from authoring.geojson import read_geojson
    from authoring.plan import plan_frame, plan_origin, read_plan

    data = read_geojson(source)
    new_geo = plan_origin(data) if s.venue.geo is None and plan_frame(data) != "local metres" else None
    plan = read_plan(data, s.venue.geo or new_geo, source=str(source))
    return new_geo, plan.note


def _stacked(venue: Venue, node_id: str, level: str, within_m: float = 2.0) -> str:
    """The tape end on ``level`` nearest above or below node ``node_id`` (a lift's door on another floor), or ""."""
    try:
        base = venue.node(node_id)
    except KeyError:
        return ""
    near = sorted((math.hypot(n.x_m - base.x_m, n.y_m - base.y_m), n.id) for n in venue.nodes
                  if n.level == level and n.kind == "end" and math.hypot(n.x_m - base.x_m, n.y_m - base.y_m) <= within_m)
    return near[0][1] if near else ""


def connector_problems(s_or_venue: Any, connector_id: str) -> list[str]:
    """What the validator says about a connector and its nodes (and levels no connector reaches), one line each."""
    from runtime.venue.validate import validate_venue

    venue = s_or_venue.venue if isinstance(s_or_venue, EditSession) else s_or_venue
    found = s_or_venue.problems() if isinstance(s_or_venue, EditSession) else validate_venue(venue)
    try:
        k = venue.connector(connector_id)
    except KeyError:
        return []
    mine = {k.id, *k.nodes}
    return [f"{'E' if p.severity == 'error' else 'W'} {p.message}" for p in found
            if p.element in mine or p.code == "level-unreachable"]


#: the connector form's texts (call, floor buttons, also said) are several-line boxes: enter there is a new line
TEXT_BOX_KEYS = "In a text box enter is a new line: ctrl+o is OK."


def connector_form(venue: Venue, node_id: str = "", connector_id: str = "") -> Form:
    """Add (``connector_id`` empty) or edit a lift, stairs, an escalator or a ramp between levels.

    One node field per level: a lift's door on each level it serves (empty: it does not stop there),
    the two ends of stairs, an escalator or a ramp; ``direction`` says which end is ``from`` (the
    handrail side is as walked from->to, an escalator runs from->to)."""
    from runtime.venue.levels import levels_by_ordinal
    from runtime.venue.model import CONNECTOR_KINDS, DOOR_SIDES, HANDRAIL_SIDES, Connector

    old = venue.connector(connector_id) if connector_id else None
    levels = levels_by_ordinal(venue)
    by_level = {lv.id: "" for lv in levels}
    if old is not None:
        for n in old.nodes:
            try:
                by_level[venue.node(n).level] = n
            except KeyError:
                pass
        unplaced = [n for n in old.nodes if n not in by_level.values()]  # unknown nodes, or two on one level
    else:
        unplaced = []
        if node_id:
            try:
                own = venue.node(node_id).level
            except KeyError:
                own = ""
            if own in by_level:
                by_level[own] = node_id
                for lv in by_level:
                    if lv != own:
                        by_level[lv] = _stacked(venue, node_id, lv)
    ordinal = {lv.id: lv.ordinal for lv in levels}
    direction = "up"
    if old is not None and old.kind != "lift" and len(old.nodes) == 2:
        a, b = (venue.node(n).level if n in {x.id for x in venue.nodes} else "" for n in old.nodes)
        if a in ordinal and b in ordinal and ordinal[a] > ordinal[b]:
            direction = "down"
    kind = old.kind if old is not None else "lift"
    blank = old if old is not None else Connector("", kind, ())  # a new one: no text in any language yet
    fields = [Field("kind", "kind", kind, "select", CONNECTOR_KINDS),
              Field("name", _label(venue, "spoken name (optional)"), old.name if old else "", help="empty: the lift, the stairs"),
              *_lang_fields(venue, blank, "name", "spoken name (optional)")]
    for lv in levels:
        fields.append(Field(f"at_{lv.id}", f"level {lv.id} ({lv.name}): node", by_level[lv.id],
                            help="lift: door; empty: no stop"))
    if unplaced:
        fields.append(Field("other_nodes", "nodes on no level shown", ", ".join(unplaced), help="fix or clear: commas"))
    fields += [
        Field("direction", "from -> to (not lift)", direction, "select", ("up", "down"),
              help="up: from the lower level"),
        Field("steps", "steps (stairs)", str(old.steps) if old and old.steps else "", help="people count them"),
        Field("handrail", "handrail (from -> to)", (old.handrail or "unknown") if old else "unknown", "select",
              ("unknown", *HANDRAIL_SIDES), help="as walked from -> to"),
        Field("one_way", "one way only (stairs, ramp)", bool(old and old.kind in ("stairs", "ramp") and not old.bidirectional), "bool"),
        Field("length", "length [m] (not lift)", f"{old.length_m:g}" if old and old.length_m else "", help="empty: from the heights"),
        Field("door", "lift: way out", old.door if old else "behind", "select", DOOR_SIDES,
              help="facing into the car"),
        Field("wait", "lift: usual wait [s]", f"{old.wait_s:g}" if old else "30"),
        Field("call", _label(venue, "lift: call button"), old.call if old else "", "long", help="said at its door"),
        *_lang_fields(venue, blank, "call", "lift: call button", "long"),
        Field("buttons", _label(venue, "lift: floor buttons"), old.buttons if old else "", "long", help="said inside the car"),
        *_lang_fields(venue, blank, "buttons", "lift: floor buttons", "long"),
        Field("text", _label(venue, "also said at its start"), old.text if old else "", "long", help="e.g. A landing half way."),
        *_lang_fields(venue, blank, "text", "also said at its start", "long"),
    ]

    def apply(s: EditSession, v: dict[str, Any]) -> str:
        v = dict(v)  # the per-language texts ("call__it") become the connector's i18n, as a POI's do
        i18n = _take_texts(s.venue, s.venue.connector(old.id) if old is not None else blank, v).i18n
        steps_text = str(v["steps"]).strip()
        if steps_text and not steps_text.isdigit():
            raise EditError(f"steps must be a whole number, got {steps_text!r}")
        chosen = [(lv, str(v[f"at_{lv.id}"]).strip()) for lv in levels]
        for lv, n in chosen:
            if not n:
                continue
            try:
                actual = s.venue.node(n).level
            except KeyError:
                raise EditError(f"level {lv.id}: no node {n!r}", hint="give the id of its node on that level (space on it shows it)") from None
            if actual != lv.id:
                raise EditError(f"node {n!r} is on level {actual or '(none)'}, not level {lv.id}",
                                hint=f"put it in the level {actual} field" if actual else "give the node a level first (enter on it)")
        nodes = [n for _lv, n in chosen if n] + [n.strip() for n in str(v.get("other_nodes", "")).split(",") if n.strip()]
        if v["kind"] != "lift" and len(nodes) == 2 and v["direction"] == "down":
            nodes.reverse()
        wait = _num(v, "wait", "lift's usual wait [s]") if str(v["wait"]).strip() else 30.0
        length = _num(v, "length", "length [m]") if str(v["length"]).strip() else 0.0
        handrail = v["handrail"] if v["kind"] != "lift" and v["handrail"] != "unknown" else ""
        common = dict(name=v["name"], steps=int(steps_text or 0), handrail=handrail, bidirectional=not v["one_way"],
                      door=v["door"], call=v["call"], buttons=v["buttons"], wait_s=wait, length_m=length, text=v["text"], i18n=i18n)
        if old is None:
            return s.apply("add connector", edits.add_connector, v["kind"], nodes, **common)
        s.apply(f"edit connector {old.id}", edits.edit_connector, old.id, v["kind"], nodes, **common)
        return old.id

    if old is None:
        note = ("One node per level: a lift's door on each level it serves; stairs, an escalator or a ramp: its two "
                "ends (from -> to: up or down). Lay the tape to each end first (t); the problems panel says what is missing. "
                + TEXT_BOX_KEYS)
        return "Add a lift, stairs, escalator or ramp between levels", fields, note, apply
    said = connector_problems(venue, old.id)
    note = "Now: " + (" | ".join(said) if said else "no problems.") + " " + TEXT_BOX_KEYS
    return f"Edit {old.kind} {old.id}", fields, note, apply
