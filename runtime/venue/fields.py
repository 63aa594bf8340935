"""Typed field access for the loader: each venue.yaml element mapping -> a model value.

A :class:`Reader` records a :class:`~runtime.errors.Problem` (with the key's line) for every
missing, unknown or mistyped key and returns None for that field; the element builders return
None when the element cannot be built at all. Value ranges and cross-references are the
validator's job (:mod:`runtime.venue.validate`), so that a hand-built Venue is checked the same way.
"""

from __future__ import annotations

import dataclasses
import math
import re
from typing import Any

from runtime.errors import Problem
from runtime.venue.geometry import edge_points, point_at
from runtime.venue.model import (DEFAULT_LANGUAGE, ColorCalibration, Connector, Edge, EdgeMessages, GeoRef, Landmark,
                                 Level, Node, Poi, TapeStyle, Underlay)
from runtime.venue.yamlsrc import KeyPath

__all__ = ["TOP_KEYS", "BUILDERS", "LANGUAGE_CODE", "Reader", "type_name", "geo", "tape", "underlays", "place_poi",
           "languages"]

TOP_KEYS = ("format", "id", "name", "description", "language", "languages", "units", "geo", "tape", "underlays",
            "levels", "nodes", "edges", "connectors", "landmarks", "pois")
NODE_KEYS = ("id", "x", "y", "kind", "name", "landmark", "level")
LEVEL_KEYS = ("id", "name", "ordinal", "height_m", "button")
CONNECTOR_KEYS = ("id", "kind", "name", "stops", "from", "to", "steps", "handrail", "bidirectional", "door",
                  "call", "buttons", "wait_s", "length_m", "text")
EDGE_KEYS = ("id", "from", "to", "points", "colors", "bidirectional", "environment", "surface", "messages",
             "band_width_m")
LANDMARK_KEYS = ("id", "kind", "dictionary", "marker_id", "payload", "x", "y", "orientation_deg",
                 "size_m", "text", "level")
POI_KEYS = ("id", "name", "description", "x", "y", "edge", "offset_m", "side", "radius_m",
            "category", "destination", "audio", "level")
MAX_POINTS = 10_000  # intermediate points per edge
_EXPONENT = re.compile(r"^[-+]?\d+(\.\d*)?[eE][-+]?\d+$")
#: a language code: ISO 639 (two or three letters), optionally a region ("pt-BR")
LANGUAGE_CODE = re.compile(r"^[a-z]{2,3}(-[A-Za-z0-9]{2,8})?$")


def type_name(value: Any) -> str:
    """A user-facing name for the YAML type of ``value``."""
    if isinstance(value, bool):
        return "true/false value"
    if isinstance(value, (int, float)):
        return "number"
    if isinstance(value, str):
        return "text"
    if isinstance(value, list):
        return "list"
    if isinstance(value, dict):
        return "mapping"
    return type(value).__name__


class Reader:
    """Field access that reports problems instead of raising."""

    def __init__(self, file: str, lines: dict[KeyPath, int]) -> None:
        self.file = file
        self.lines = lines
        self.problems: list[Problem] = []
        self.language = DEFAULT_LANGUAGE  # the venue's default language (plain texts are in it)

    def line(self, path: KeyPath) -> int | None:
        """The line of ``path`` or of its nearest recorded parent."""
        for n in range(len(path), -1, -1):
            if path[:n] in self.lines:
                return self.lines[path[:n]]
        return None

    def error(self, path: KeyPath, element: str, message: str, code: str) -> None:
        """Record an error at ``path``."""
        self.problems.append(Problem("error", self.file, self.line(path), element, message, code))

    def mapping(self, value: Any, path: KeyPath, element: str, what: str) -> dict | None:
        """``value`` if it is a mapping with text keys, else an error and None."""
        if not isinstance(value, dict):
            self.error(path, element, f"{what} must be a mapping (`key: value` lines), not a "
                       f"{type_name(value)}", "wrong-type")
            return None
        return value

    def known_keys(self, m: dict, allowed: tuple[str, ...], path: KeyPath, element: str) -> None:
        """An error for every key of ``m`` not in ``allowed``."""
        for key in m:
            if key not in allowed:
                hint = (" (if it is the end of a text cut at a comma, put the whole text in quotes)"
                        if m[key] is None else " (check the spelling)")
                self.error((*path, key), element, f"unknown key {key!r}; the keys here are: "
                           f"{', '.join(allowed)}{hint}", "unknown-key")

    def _get(self, m: dict, key: str, path: KeyPath, element: str, required: bool) -> Any:
        value = m.get(key)
        if value is None and required:
            self.error(path, element, f"missing `{key}`; add it", "missing-field")
        return value

    def text(self, m: dict, key: str, path: KeyPath, element: str, *, required: bool = False,
             free: bool = False) -> str | None:
        """A text value (``free`` text also accepts a number, e.g. a name like 2024)."""
        value = self._get(m, key, path, element, required)
        if value is None or isinstance(value, str):
            return value
        if free and isinstance(value, (int, float)) and not isinstance(value, bool):
            return str(value)
        self.error((*path, key), element, f"`{key}` must be text, not a {type_name(value)}"
                   f" ({value!r:.40}); quote it", "wrong-type")
        return None

    def texts(self, m: dict, key: str, path: KeyPath, element: str, *, required: bool = False,
              free: bool = True, i18n: list | None = None, field: str | None = None) -> str | None:
        """A spoken text: plain (the venue's default language) or a mapping language -> text.

        The default language's text is returned (a mapping without it gives its first text, and
        the validator warns); the others are appended to ``i18n`` as (``field`` or ``key``,
        language, text).
        """
        value = m.get(key)
        if not isinstance(value, dict):
            return self.text(m, key, path, element, required=required, free=free)
        out: dict[str, str] = {}
        for code, text in value.items():
            where = (*path, key, code)
            if not isinstance(code, str) or not LANGUAGE_CODE.match(code):
                self.error(where, element, f"`{key}` holds {code!r}, which is not a language code; write "
                           f"`{key}: {{en: ..., it: ...}}` (ISO 639 codes, e.g. en, it, pt-BR)", "bad-language")
                continue
            if isinstance(text, (int, float)) and not isinstance(text, bool):
                text = str(text)
            if not isinstance(text, str):
                self.error(where, element, f"`{key}.{code}` must be text, not a {type_name(text)}; quote it",
                           "wrong-type")
                continue
            out[code] = text
        if not out:
            if not value:
                self.error((*path, key), element, f"`{key}` is an empty mapping; give a text, or "
                           f"`{key}: {{en: ..., it: ...}}`", "wrong-type")
            return None
        if self.language not in out:
            first = next(iter(out))
            self.problems.append(Problem("warning", self.file, self.line((*path, key)), element,
                                        f"`{key}` has no text in the venue's language {self.language!r}; the "
                                        f"{first!r} one is spoken instead: add `{self.language}: ...`",
                                        "missing-translation"))
        default = out.get(self.language, next(iter(out.values())))
        if i18n is not None:
            i18n.extend((field or key, code, text) for code, text in out.items() if code != self.language)
        return default

    def number(self, m: dict, key: str, path: KeyPath, element: str, *,
               required: bool = False) -> float | None:
        """A number as float (NaN/inf pass through; the validator reports them)."""
        value = self._get(m, key, path, element, required)
        if value is None:
            return None
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            try:
                return float(value)
            except OverflowError:
                self.error((*path, key), element, f"`{key}` is too large a number", "out-of-range")
                return None
        hint = ("; YAML reads exponents without a decimal point as text: write e.g. 1.0e+3"
                if isinstance(value, str) and _EXPONENT.match(value) else "")
        self.error((*path, key), element, f"`{key}` must be a number, not a {type_name(value)}"
                   f" ({value!r:.40}){hint}", "wrong-type")
        return None

    def integer(self, m: dict, key: str, path: KeyPath, element: str) -> int | None:
        """A whole number."""
        value = m.get(key)
        if value is None or (isinstance(value, int) and not isinstance(value, bool)):
            return value
        if isinstance(value, float) and value.is_integer():
            return int(value)
        self.error((*path, key), element, f"`{key}` must be a whole number, not {value!r:.40}",
                   "wrong-type")
        return None

    def boolean(self, m: dict, key: str, path: KeyPath, element: str) -> bool | None:
        """``true`` or ``false``."""
        value = m.get(key)
        if value is None or isinstance(value, bool):
            return value
        self.error((*path, key), element, f"`{key}` must be true or false, not {value!r:.40}",
                   "wrong-type")
        return None

    def pair(self, value: Any, path: KeyPath, element: str, what: str, kind: type) -> tuple | None:
        """A two-item list of numbers (``kind`` float) or of text (``kind`` str)."""
        ok = isinstance(value, list) and len(value) == 2 and all(
            (isinstance(v, (int, float)) and not isinstance(v, bool)) if kind is float else isinstance(v, str)
            for v in value)
        if not ok:
            shape = "[x, y] (two numbers)" if kind is float else "[left, right] (two color names)"
            self.error(path, element, f"{what} must be {shape}, not {value!r:.60}", "wrong-type")
            return None
        try:
            return tuple(kind(v) for v in value)
        except OverflowError:
            self.error(path, element, f"{what} holds too large a number", "out-of-range")
            return None


def _opt(value: Any, default: Any) -> Any:
    return default if value is None else value


def node(r: Reader, item: Any, path: KeyPath, el: str) -> Node | None:
    """A node mapping -> Node."""
    m = r.mapping(item, path, el, "a node")
    if m is None:
        return None
    r.known_keys(m, NODE_KEYS, path, el)
    nid = r.text(m, "id", path, el, required=True)
    x, y = r.number(m, "x", path, el, required=True), r.number(m, "y", path, el, required=True)
    i18n: list = []
    kind, name = r.text(m, "kind", path, el), r.texts(m, "name", path, el, i18n=i18n)
    landmark = r.text(m, "landmark", path, el)
    level = r.text(m, "level", path, el, free=True)
    if nid is None or x is None or y is None:
        return None
    return Node(nid, x, y, _opt(kind, "junction"), _opt(name, ""), _opt(landmark, ""), _opt(level, ""),
                i18n=tuple(sorted(i18n)))


def _points(r: Reader, value: Any, path: KeyPath, el: str) -> tuple | None:
    if value is None:
        return ()
    if not isinstance(value, list) or len(value) > MAX_POINTS:
        r.error((*path, "points"), el, f"`points` must be a list of at most {MAX_POINTS} [x, y] "
                "pairs, e.g. [[1.0, 2.0], [3.0, 2.5]]", "wrong-type")
        return None
    pts = [r.pair(p, (*path, "points", i), el, f"point {i + 1}", float) for i, p in enumerate(value)]
    return None if any(p is None for p in pts) else tuple(pts)


def edge(r: Reader, item: Any, path: KeyPath, el: str) -> Edge | None:
    """An edge mapping -> Edge."""
    m = r.mapping(item, path, el, "an edge")
    if m is None:
        return None
    r.known_keys(m, EDGE_KEYS, path, el)
    eid = r.text(m, "id", path, el, required=True)
    a, b = r.text(m, "from", path, el, required=True), r.text(m, "to", path, el, required=True)
    pts = _points(r, m.get("points"), path, el)
    colors = None if m.get("colors") is None else r.pair(m["colors"], (*path, "colors"), el, "`colors`", str)
    bidir = r.boolean(m, "bidirectional", path, el)
    env, surface = r.text(m, "environment", path, el), r.text(m, "surface", path, el, free=True)
    messages = _messages(r, m.get("messages"), (*path, "messages"), el)
    width = r.number(m, "band_width_m", path, el)  # None when absent (the venue's) or broken (its error)
    if None in (eid, a, b, pts, messages) or (colors is None and m.get("colors") is not None):
        return None
    return Edge(eid, a, b, pts, colors, _opt(bidir, True), _opt(env, "indoor"), _opt(surface, ""), messages, width)


def _messages(r: Reader, value: Any, path: KeyPath, el: str) -> EdgeMessages | None:
    if value is None:
        return EdgeMessages()
    m = r.mapping(value, path, el, "`messages`")
    if m is None:
        return None
    r.known_keys(m, ("forward", "backward"), path, el)
    i18n: list = []
    fwd, back = r.texts(m, "forward", path, el, i18n=i18n), r.texts(m, "backward", path, el, i18n=i18n)
    return EdgeMessages(_opt(fwd, ""), _opt(back, ""), tuple(sorted(i18n)))


def landmark(r: Reader, item: Any, path: KeyPath, el: str) -> Landmark | None:
    """A landmark mapping -> Landmark."""
    m = r.mapping(item, path, el, "a landmark")
    if m is None:
        return None
    r.known_keys(m, LANDMARK_KEYS, path, el)
    lid, kind = r.text(m, "id", path, el, required=True), r.text(m, "kind", path, el, required=True)
    x, y = r.number(m, "x", path, el, required=True), r.number(m, "y", path, el, required=True)
    orient, size = r.number(m, "orientation_deg", path, el), r.number(m, "size_m", path, el)
    dictionary, marker_id = r.text(m, "dictionary", path, el), r.integer(m, "marker_id", path, el)
    i18n: list = []
    payload, text = r.text(m, "payload", path, el, free=True), r.texts(m, "text", path, el, i18n=i18n)
    level = r.text(m, "level", path, el, free=True)
    if None in (lid, kind, x, y):
        return None
    return Landmark(lid, kind, x, y, _opt(orient, 90.0), _opt(size, 0.15), _opt(dictionary, ""),
                    _opt(marker_id, -1), _opt(payload, ""), _opt(text, ""), _opt(level, ""), i18n=tuple(sorted(i18n)))


def poi(r: Reader, item: Any, path: KeyPath, el: str) -> Poi | None:
    """A POI mapping -> Poi (x, y NaN when placed on an edge; :func:`place_poi` fills them)."""
    m = r.mapping(item, path, el, "a point of interest")
    if m is None:
        return None
    r.known_keys(m, POI_KEYS, path, el)
    i18n: list = []
    pid, name = r.text(m, "id", path, el, required=True), r.texts(m, "name", path, el, required=True, i18n=i18n)
    on_edge = m.get("edge") is not None or m.get("offset_m") is not None
    has_xy = m.get("x") is not None or m.get("y") is not None
    if on_edge == has_xy:
        r.error(path, el, "give the position either as `x` and `y` or as `edge` and `offset_m` "
                f"({'not both' if on_edge else 'neither is given'})", "poi-position")
    x = r.number(m, "x", path, el, required=not on_edge)
    y = r.number(m, "y", path, el, required=not on_edge)
    edge_id = r.text(m, "edge", path, el, required=on_edge)
    offset = r.number(m, "offset_m", path, el, required=on_edge)
    desc, side = r.texts(m, "description", path, el, i18n=i18n), r.text(m, "side", path, el)
    radius, cat = r.number(m, "radius_m", path, el), r.text(m, "category", path, el, free=True)
    dest, audio = r.boolean(m, "destination", path, el), r.text(m, "audio", path, el)
    level = r.text(m, "level", path, el, free=True)
    if pid is None or name is None:
        return None
    return Poi(pid, name, _opt(x, math.nan), _opt(y, math.nan), _opt(desc, ""), _opt(edge_id, ""),
               offset, _opt(side, "ahead"), _opt(radius, 4.0), _opt(cat, ""), _opt(dest, False), _opt(audio, ""),
               _opt(level, ""), i18n=tuple(sorted(i18n)))


def place_poi(p: Poi, nodes: dict[str, Node], edges: dict[str, Edge]) -> Poi:
    """Fill ``x_m, y_m`` of a POI given as edge + offset (left NaN when the edge is unknown), and
    its ``level`` from the edge's from-node when the POI does not name one."""
    if not p.edge or p.offset_m is None or p.edge not in edges:
        return p
    try:
        x, y, _ = point_at(edge_points(nodes, edges[p.edge]), p.offset_m)
    except KeyError:
        return p
    level = p.level or nodes[edges[p.edge].from_node].level
    return dataclasses.replace(p, x_m=x, y_m=y, level=level)


def level(r: Reader, item: Any, path: KeyPath, el: str) -> Level | None:
    """A level mapping -> Level."""
    m = r.mapping(item, path, el, "a level")
    if m is None:
        return None
    r.known_keys(m, LEVEL_KEYS, path, el)
    lid = r.text(m, "id", path, el, required=True, free=True)
    i18n: list = []
    name = r.texts(m, "name", path, el, required=True, i18n=i18n)
    ordinal = r.integer(m, "ordinal", path, el)
    if m.get("ordinal") is None:
        r.error(path, el, "missing `ordinal`; add it (0 the ground floor, 1 the floor above, -1 below)",
                "missing-field")
    height = r.number(m, "height_m", path, el)
    button = r.text(m, "button", path, el, free=True)
    if None in (lid, name, ordinal):
        return None
    return Level(lid, name, ordinal, _opt(height, 0.0), _opt(button, ""), tuple(sorted(i18n)))


def connector(r: Reader, item: Any, path: KeyPath, el: str) -> Connector | None:
    """A connector mapping -> Connector (a lift lists ``stops``; the others have ``from`` and ``to``)."""
    m = r.mapping(item, path, el, "a connector")
    if m is None:
        return None
    r.known_keys(m, CONNECTOR_KEYS, path, el)
    cid, kind = r.text(m, "id", path, el, required=True), r.text(m, "kind", path, el, required=True)
    nodes: tuple[str, ...] | None
    if isinstance(kind, str) and kind.strip().lower() == "lift":  # ("Lift": the validator says write 'lift')
        stops = m.get("stops")
        if not (isinstance(stops, list) and stops and all(isinstance(s, str) for s in stops)):
            r.error((*path, "stops") if stops is not None else path, el, "a lift needs `stops`: the list of "
                    "node ids where its door is, one per level it serves, e.g. [lift_0, lift_1]",
                    "missing-field" if stops is None else "wrong-type")
            nodes = None
        else:
            nodes = tuple(stops)
        for key in ("from", "to"):
            if m.get(key) is not None:
                r.error((*path, key), el, f"a lift has `stops`, not `{key}`; list its door nodes in `stops`",
                        "ignored-field")
    else:
        a = r.text(m, "from", path, el, required=True)
        b = r.text(m, "to", path, el, required=True)
        nodes = None if a is None or b is None else (a, b)
        if m.get("stops") is not None:
            r.error((*path, "stops"), el, f"`stops` is for lifts; {kind or 'this connector'} has `from` and `to`",
                    "ignored-field")
    i18n: list = []
    name = r.texts(m, "name", path, el, i18n=i18n)
    steps = r.integer(m, "steps", path, el)
    handrail, door = r.text(m, "handrail", path, el), r.text(m, "door", path, el)
    bidir = r.boolean(m, "bidirectional", path, el)
    call, buttons = r.texts(m, "call", path, el, i18n=i18n), r.texts(m, "buttons", path, el, i18n=i18n)
    wait, length = r.number(m, "wait_s", path, el), r.number(m, "length_m", path, el)
    text = r.texts(m, "text", path, el, i18n=i18n)
    if None in (cid, kind, nodes):
        return None
    return Connector(cid, kind, nodes, _opt(name, ""), _opt(steps, 0), _opt(handrail, ""),
                     _opt(bidir, kind != "escalator"), _opt(door, "behind"), _opt(call, ""), _opt(buttons, ""),
                     _opt(wait, 30.0), _opt(length, 0.0), _opt(text, ""), tuple(sorted(i18n)))


def geo(r: Reader, value: Any) -> GeoRef | None:
    """The optional ``geo`` mapping -> GeoRef."""
    if value is None:
        return None
    m = r.mapping(value, ("geo",), "geo", "`geo`")
    if m is None:
        return None
    r.known_keys(m, ("lat_deg", "lon_deg", "bearing_deg"), ("geo",), "geo")
    lat = r.number(m, "lat_deg", ("geo",), "geo", required=True)
    lon = r.number(m, "lon_deg", ("geo",), "geo", required=True)
    bearing = r.number(m, "bearing_deg", ("geo",), "geo")
    if lat is None or lon is None:  # no GeoRef to validate later: check the fields that are there now
        for key, v in (("lat_deg", lat), ("lon_deg", lon), ("bearing_deg", bearing)):
            _geo_range(r, key, v)
        return None
    return GeoRef(lat, lon, _opt(bearing, 0.0))


def _geo_range(r: Reader, key: str, value: float | None) -> None:
    from runtime.venue.validate import LIMITS

    if value is None:
        return
    lo, hi = LIMITS[key]
    if not math.isfinite(value):
        r.error(("geo", key), "geo", f"`geo.{key}` is {value}; give a finite number", "not-finite")
    elif not lo <= value <= hi:
        r.error(("geo", key), "geo", f"`geo.{key}` is {value:g}, outside {lo:g} .. {hi:g}", "out-of-range")


def languages(r: Reader, doc: dict) -> tuple[str, tuple[str, ...]]:
    """The optional ``language`` (default ``en``) and ``languages`` (a list of codes) of the venue."""
    lang = r.text(doc, "language", ("language",), "language")
    if lang is not None and not LANGUAGE_CODE.match(lang):
        r.error(("language",), "language", f"`language` is {lang!r}, not a language code; write e.g. "
                "`language: it` (ISO 639, as in the mappings of the texts)", "bad-language")
        lang = None
    lang = lang or DEFAULT_LANGUAGE
    value = doc.get("languages")
    if value is None:
        return lang, ()
    if not isinstance(value, list) or not all(isinstance(v, str) and LANGUAGE_CODE.match(v) for v in value):
        r.error(("languages",), "languages", f"`languages` must be a list of language codes, e.g. "
                f"`languages: [{lang}, en]`, not {value!r:.60}", "bad-language")
        return lang, ()
    codes = tuple(dict.fromkeys(value))
    return lang, (lang, *(c for c in codes if c != lang))


def tape(r: Reader, value: Any) -> TapeStyle:
    """The optional ``tape`` mapping -> TapeStyle (defaults for what is missing or broken)."""
    if value is None:
        return TapeStyle()
    m = r.mapping(value, ("tape",), "tape", "`tape`")
    if m is None:
        return TapeStyle()
    r.known_keys(m, ("left_color", "right_color", "band_width_m", "color_models"), ("tape",), "tape")
    d = TapeStyle()
    left, right = r.text(m, "left_color", ("tape",), "tape"), r.text(m, "right_color", ("tape",), "tape")
    width = r.number(m, "band_width_m", ("tape",), "tape")
    models = _color_models(r, m.get("color_models"))
    return TapeStyle(_opt(left, d.left_color), _opt(right, d.right_color), _opt(width, d.band_width_m), models)


def _color_models(r: Reader, value: Any) -> tuple[ColorCalibration, ...]:
    """``tape.color_models``: colour name -> {hsv: [[h_lo, h_hi, s_lo, s_hi, v_lo, v_hi], ...], source: text}.

    Shapes and types here; names and ranges are the validator's. A broken model is left out (the
    named default is used), with its error."""
    if value is None:
        return ()
    path = ("tape", "color_models")
    m = r.mapping(value, path, "tape", "`tape.color_models`")
    if m is None:
        return ()
    out = []
    for name, spec in m.items():
        where = (*path, str(name))
        spec = r.mapping(spec, where, "tape", f"`tape.color_models.{name}`")
        if spec is None:
            continue
        r.known_keys(spec, ("hsv", "source"), where, "tape")
        source = r.text(spec, "source", where, "tape", free=True)
        boxes = spec.get("hsv")
        shape = ("`hsv` must be a list of boxes, each [h_lo, h_hi, s_lo, s_hi, v_lo, v_hi] (six whole "
                 "numbers; arianna calibrate writes them)")
        if (not isinstance(boxes, list) or not boxes or not all(
                isinstance(b, list) and len(b) == 6 and all(isinstance(v, int) and not isinstance(v, bool) for v in b)
                for b in boxes)):
            r.error((*where, "hsv"), "tape", f"{shape}, not {boxes!r:.60}", "wrong-type")
            continue
        out.append(ColorCalibration(str(name), tuple(tuple(b) for b in boxes), source or ""))
    return tuple(out)


UNDERLAY_KEYS = ("file", "px_per_m", "top_left", "rotation_deg")


def underlays(r: Reader, value: Any) -> tuple[Underlay, ...]:
    """The optional ``underlays`` list -> Underlays (an item with a broken field is left out, reported)."""
    if value is None:
        return ()
    if not isinstance(value, list):
        r.error(("underlays",), "underlays", "`underlays` must be a list of mappings (`- file: plan.png`), "
                f"not a {type_name(value)}", "wrong-type")
        return ()
    out = []
    for i, item in enumerate(value):
        path, el = ("underlays", i), f"underlays.{i}"
        m = r.mapping(item, path, el, "an underlay")
        if m is None:
            continue
        r.known_keys(m, UNDERLAY_KEYS, path, el)
        file = r.text(m, "file", path, el, required=True)
        ppm, rot = r.number(m, "px_per_m", path, el), r.number(m, "rotation_deg", path, el)
        corner = None if m.get("top_left") is None else r.pair(m["top_left"], (*path, "top_left"), el, "`top_left`", float)
        if file is None or (corner is None and m.get("top_left") is not None):
            continue
        out.append(Underlay(file, ppm, corner or (0.0, 0.0), _opt(rot, 0.0)))
    return tuple(out)


BUILDERS = {"nodes": node, "edges": edge, "landmarks": landmark, "pois": poi, "levels": level,
            "connectors": connector}
