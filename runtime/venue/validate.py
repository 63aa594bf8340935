"""Validation of a venue: every problem in one pass, each with file, line, element id and a fix.

:func:`validate_venue` runs the value rules here (ids, enums, colors, ranges, finiteness,
references, markers, spoken texts) and the geometric rules of :mod:`runtime.venue.checks_geometry`
(zero-length edges, self loops, crossing or touching tapes, markers and POIs off the tape,
connectivity, one-way reachability). It works on any :class:`Venue`, loaded or built in code.
"""

from __future__ import annotations

import math
import re
from collections import defaultdict
from dataclasses import dataclass
from collections.abc import Collection
from functools import lru_cache
from pathlib import Path, PurePosixPath, PureWindowsPath
from typing import Any

from runtime.errors import Problem
from runtime.gcpause import without_gc
from runtime.venue.model import (
    ENVIRONMENTS, LANDMARK_KINDS, NODE_KINDS, POI_SIDES, TAPE_COLORS, Landmark, Venue, line_key,
)

__all__ = ["ID_PATTERN", "LIMITS", "Checker", "DiskCheck", "validate_venue", "find_problems", "run_disk_check", "sort_problems", "aruco_dictionary_size", "aruco_dictionaries"]

ID_PATTERN = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_-]{0,63}$")
#: name -> (low, high, low inclusive) for numeric fields
LIMITS = {
    "coordinate": (-100_000.0, 100_000.0),  # [m] |x|, |y| within 100 km of the origin
    "band_width_m": (0.01, 0.5),  # [m]
    "size_m": (0.03, 2.0),  # [m] printed marker side
    "radius_m": (0.1, 100.0),  # [m] POI announce radius
    "lat_deg": (-90.0, 90.0),
    "lon_deg": (-180.0, 180.0),
    "bearing_deg": (-360.0, 360.0),
    "orientation_deg": (-360.0, 360.0),
    "px_per_m": (0.001, 10_000.0),  # [px/m] an underlay image: 1 px per km .. 10 px per mm
    "rotation_deg": (-360.0, 360.0),
}
MAX_NAME_BYTES = 255  # [bytes] longest file or folder name most file systems take (NAME_MAX)
MAX_PATH_BYTES = 1024  # [bytes] longest asset path accepted (well under PATH_MAX)


class Checker:
    """Collects problems for one venue, finding each element's line in ``venue.lines``."""

    def __init__(self, venue: Venue, broken: Collection[str] = (), *, defer_disk: bool = False) -> None:
        self.venue = venue
        self.broken = set(broken)
        self.file = venue.source or f"<venue {venue.id}>"
        #: problems in the order found; with ``defer_disk`` also a :class:`DiskCheck` where an asset
        #: file would have been looked up (the rest depends on the file's text alone)
        self.problems: list[Problem | DiskCheck] = []
        self.defer_disk = defer_disk
        self._occurrence: dict[int, int] = {}
        for section in ("levels", "nodes", "edges", "connectors", "landmarks", "pois"):
            seen: dict[str, int] = defaultdict(int)
            for el in getattr(venue, section):
                self._occurrence[id(el)] = seen[el.id]
                seen[el.id] += 1

    def key(self, section: str, el: Any) -> str:
        """The line key of an element (repeated ids get their own key)."""
        return line_key(section, el.id, self._occurrence.get(id(el), 0))

    def line(self, key: str, field: str = "") -> int | None:
        """The line of ``key.field``, else of ``key``."""
        lines = self.venue.lines
        return lines.get(f"{key}.{field}") if field and f"{key}.{field}" in lines else lines.get(key)

    def add(self, severity: str, section: str, el: Any, field: str, message: str, code: str) -> None:
        """Report a problem about element ``el`` of ``section`` (``el`` None: a venue-level key)."""
        if el is None:
            self.problems.append(Problem(severity, self.file, self.venue.lines.get(field), field or "(venue)",
                                         message, code))
            return
        key = self.key(section, el)
        self.problems.append(Problem(severity, self.file, self.line(key, field), el.id, message, code))

    def error(self, section: str, el: Any, field: str, message: str, code: str) -> None:
        """An error."""
        self.add("error", section, el, field, message, code)

    def warn(self, section: str, el: Any, field: str, message: str, code: str) -> None:
        """A warning."""
        self.add("warning", section, el, field, message, code)

    def choice(self, section: str, el: Any, field: str, value: str, allowed: tuple[str, ...], what: str,
               code: str = "bad-enum") -> bool:
        """Check ``value`` is one of ``allowed``; True when it is."""
        if value in allowed:
            return True
        near = [a for a in allowed if a == value.strip().lower()]
        hint = f" (write {near[0]!r}: names are lower case)" if near else ""
        self.error(section, el, field, f"{what} {value!r} is not one of {', '.join(allowed)}{hint}", code)
        return False

    def number(self, section: str, el: Any, field: str, value: float, limit: str) -> bool:
        """Check ``value`` is finite and within ``LIMITS[limit]``; True when it is."""
        if not math.isfinite(value):
            self.error(section, el, field, f"`{field}` is {value}; give a finite number", "not-finite")
            return False
        lo, hi = LIMITS[limit]
        if not lo <= value <= hi:
            self.error(section, el, field, f"`{field}` is {value:g}, outside {lo:g} .. {hi:g}", "out-of-range")
            return False
        return True


@dataclass(frozen=True)
class DiskCheck:
    """Where a check of an asset file on disk belongs in the problem order (see :func:`find_problems`)."""

    section: str
    element: Any
    field: str
    rel: str


def sort_problems(problems: list[Problem]) -> list[Problem]:
    """Errors first, then warnings, each in file order (stable: same line, order found)."""
    order = {"error": 0, "warning": 1}
    return sorted(problems, key=lambda p: (order.get(p.severity, 2), p.line if p.line is not None else 0))


@without_gc  # builds geometry and graphs for every element: see runtime/gcpause.py
def find_problems(venue: Venue, *, broken: Collection[str] = (), defer_disk: bool = False) -> list[Problem | DiskCheck]:
    """Every rule, the problems in the order found (unsorted); with ``defer_disk`` the asset files
    are not looked up but a :class:`DiskCheck` marks each place (:func:`run_disk_check` does it)."""
    from runtime.venue import checks_geometry

    c = Checker(venue, broken, defer_disk=defer_disk)
    _venue_fields(c)
    _ids(c)
    _nodes(c)
    _edges(c)
    _landmarks(c)
    _pois(c)
    _underlays(c)
    _languages(c)
    if c.venue.levels or c.venue.connectors:
        from runtime.venue import checks_levels

        checks_levels.run(c)
    else:
        for section in ("nodes", "landmarks", "pois"):
            for el in getattr(c.venue, section):
                if el.level:
                    c.error(section, el, "level", f"`level` {el.level!r} is given, but the venue declares no "
                            "`levels`; add a `levels:` list (id, name, ordinal) or remove `level`", "no-levels")
        checks_geometry.run(c)
    return c.problems


def run_disk_check(c: Checker, check: DiskCheck) -> None:
    """Look up a deferred asset file now, adding its problems to ``c``."""
    _asset_on_disk_checked(c, check.section, check.element, check.field, check.rel,
                           PurePosixPath(check.rel.replace("\\", "/")))


def validate_venue(venue: Venue, *, broken: Collection[str] = ()) -> list[Problem]:
    """Every problem of ``venue``: errors first in file order, then warnings.

    Args:
        venue: the venue (loaded, or built in code).
        broken: line keys of elements the loader had to leave out (and ``"id"``/``"name"`` when
            the venue's own were missing); they are not reported again.
    """
    return sort_problems(find_problems(venue, broken=broken))  # type: ignore[arg-type]


def _color_model(c: Checker, cal) -> None:
    """A calibrated colour: a known name, boxes within OpenCV's HSV ranges, low <= high (hue may wrap)."""
    field = f"tape.color_models.{cal.name}"
    c.choice("", None, field, cal.name, TAPE_COLORS, "tape color", "bad-color")
    if sum(1 for o in c.venue.tape.color_models if o.name == cal.name) > 1:
        c.error("", None, field, f"colour {cal.name!r} is calibrated twice; keep one", "duplicate-id")
    for k, (h0, h1, s0, s1, v0, v1) in enumerate(cal.hsv):
        bad = [what for what, ok in (("hue", 0 <= h0 <= 179 and 0 <= h1 <= 179),
                                     ("saturation", 0 <= s0 <= s1 <= 255), ("value", 0 <= v0 <= v1 <= 255)) if not ok]
        if bad:
            c.error("", None, f"{field}.hsv.{k}", f"box {k + 1} of colour {cal.name!r} has a bad {' and '.join(bad)} "
                    "range: hue 0..179 (low > high wraps through red), saturation and value 0..255, low <= high; "
                    "run arianna calibrate again", "out-of-range")


def _venue_fields(c: Checker) -> None:
    v = c.venue
    if not ID_PATTERN.match(v.id) and "id" not in c.broken:
        c.error("", None, "id", f"venue id {v.id!r} must be 1-64 letters, digits, '-' or '_' "
                "(it names the folder and QR payloads)", "bad-id")
    if not v.name.strip() and "name" not in c.broken:
        c.error("", None, "name", "the venue needs a `name` users will hear", "missing-field")
    t = v.tape
    for field, color in (("tape.left_color", t.left_color), ("tape.right_color", t.right_color)):
        c.choice("", None, field, color, TAPE_COLORS, "tape color", "bad-color")
    if t.left_color == t.right_color:  # single-colour tape (issue 18): the vision stage says the order is unresolved
        c.warn("", None, "tape.left_color", f"single-colour tape ({t.left_color} both sides): the camera cannot tell "
               "which way along a tape the walker faces; the runtime takes it from the phone's heading and the map. "
               "Use two colours where you can",
               "single-color")
    _band_width(c, "", None, "tape.band_width_m", t.band_width_m)
    for cal in t.color_models:
        _color_model(c, cal)
    if v.geo is not None:
        for field in ("lat_deg", "lon_deg", "bearing_deg"):
            c.number("", None, f"geo.{field}", getattr(v.geo, field), field)
    if not v.edges and not any(k.startswith("edges.") for k in c.broken):
        c.error("", None, "edges", "the venue has no tape: add at least one edge between two nodes",
                "no-tape")


def _band_width(c: Checker, section: str, el: Any, field: str, value: float) -> None:
    """A band width: metres within ``LIMITS``; a value that reads as centimetres or millimetres says so."""
    lo, hi = LIMITS["band_width_m"]
    if math.isfinite(value) and hi < value <= 500.0:
        unit = "centimetres" if value <= 50.0 else "millimetres"
        metres = value / (100.0 if unit == "centimetres" else 1000.0)
        c.error(section, el, field, f"`{field}` is {value:g}, outside {lo:g} .. {hi:g}: it is in metres "
                f"(one colour band); {value:g} {unit} is {metres:g}", "out-of-range")
        return
    c.number(section, el, field, value, "band_width_m")


def _ids(c: Checker) -> None:
    first: dict[str, tuple[str, Any]] = {}
    for section in ("nodes", "edges", "connectors", "landmarks", "pois"):
        for el in getattr(c.venue, section):
            if not ID_PATTERN.match(el.id):
                c.error(section, el, "id", f"id {el.id!r} must be 1-64 letters, digits, '-' or '_', "
                        "starting with a letter or digit", "bad-id")
            if el.id in first:
                other_section, other = first[el.id]
                where = c.line(c.key(other_section, other))
                c.error(section, el, "id", f"id {el.id!r} is already used by {other_section[:-1]} "
                        f"{el.id!r}" + (f" at line {where}" if where else "") + "; ids must be unique "
                        "across nodes, edges, connectors, landmarks and POIs: rename one", "duplicate-id")
            else:
                first[el.id] = (section, el)


def _nodes(c: Checker) -> None:
    poi_ids = {p.id for p in c.venue.pois}
    for n in c.venue.nodes:
        c.number("nodes", n, "x", n.x_m, "coordinate")
        c.number("nodes", n, "y", n.y_m, "coordinate")
        c.choice("nodes", n, "kind", n.kind, NODE_KINDS, "node kind")
        if n.landmark and n.landmark not in poi_ids:
            c.error("nodes", n, "landmark", f"landmark {n.landmark!r} is not a POI id; a node's landmark names "
                    f"the point of interest its turns are spoken at (known: {', '.join(sorted(poi_ids)) or 'none'})",
                    "unknown-ref")


def _edges(c: Checker) -> None:
    node_ids = {n.id for n in c.venue.nodes}
    for e in c.venue.edges:
        for field, ref in (("from", e.from_node), ("to", e.to_node)):
            if ref not in node_ids and line_key("nodes", ref) not in c.broken:
                c.error("edges", e, field, f"edge {e.id!r} goes {field} node {ref!r}, which does not exist; "
                        "add the node or fix the id", "unknown-ref")
        for i, (x, y) in enumerate(e.points):
            for value in (x, y):
                if not c.number("edges", e, f"points.{i}", value, "coordinate"):
                    break
        if e.colors is not None:
            for color in e.colors:
                c.choice("edges", e, "colors", color, TAPE_COLORS, "tape color", "bad-color")
            if e.colors[0] == e.colors[1]:
                c.error("edges", e, "colors", "left and right colors must differ", "same-colors")
        c.choice("edges", e, "environment", e.environment, ENVIRONMENTS, "environment")
        if e.band_width_m is not None:  # this tape's own band width (issue 18), else the venue's
            _band_width(c, "edges", e, "band_width_m", e.band_width_m)


@lru_cache(maxsize=1)
def aruco_dictionaries() -> dict[str, int]:
    """OpenCV's predefined ArUco dictionaries: name -> number of markers."""
    import cv2

    out = {}
    for name in dir(cv2.aruco):
        if name.startswith("DICT_") and isinstance(getattr(cv2.aruco, name), int):
            out[name] = int(cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, name)).bytesList.shape[0])
    return out


def aruco_dictionary_size(name: str) -> int | None:
    """How many markers the dictionary holds, or None for an unknown name."""
    return aruco_dictionaries().get(name)


def _landmarks(c: Checker) -> None:
    seen_ids: dict[tuple[str, int], str] = {}
    seen_payloads: dict[str, str] = {}
    for lm in c.venue.landmarks:
        c.number("landmarks", lm, "x", lm.x_m, "coordinate")
        c.number("landmarks", lm, "y", lm.y_m, "coordinate")
        c.number("landmarks", lm, "size_m", lm.size_m, "size_m")
        c.number("landmarks", lm, "orientation_deg", lm.orientation_deg, "orientation_deg")
        if lm.kind == "aruco":
            _aruco(c, lm, seen_ids)
        elif lm.kind == "qr":
            if not lm.payload:
                c.error("landmarks", lm, "payload", "a QR landmark needs the `payload` text printed in it",
                        "missing-field")
            elif lm.payload in seen_payloads:
                c.error("landmarks", lm, "payload", f"QR payload {lm.payload!r} is also used by landmark "
                        f"{seen_payloads[lm.payload]!r}; a reading could not tell them apart", "duplicate-marker")
            else:
                seen_payloads[lm.payload] = lm.id
            if lm.dictionary or lm.marker_id != -1:
                c.warn("landmarks", lm, "dictionary", "a QR landmark ignores `dictionary` and `marker_id`; "
                       "remove them", "ignored-field")
        else:
            c.choice("landmarks", lm, "kind", lm.kind, LANDMARK_KINDS, "landmark kind")


def _aruco(c: Checker, lm: Landmark, seen: dict[tuple[str, int], str]) -> None:
    size = aruco_dictionary_size(lm.dictionary)
    if not lm.dictionary:
        c.error("landmarks", lm, "dictionary", "an ArUco landmark needs `dictionary`, e.g. DICT_4X4_50",
                "missing-field")
    elif size is None:
        near = [d for d in aruco_dictionaries() if d.upper() == lm.dictionary.upper()]
        c.error("landmarks", lm, "dictionary", f"unknown ArUco dictionary {lm.dictionary!r}"
                + (f" (did you mean {near[0]}?)" if near else "; use an OpenCV name such as DICT_4X4_50, "
                   "DICT_5X5_100 or DICT_6X6_250"), "unknown-dictionary")
    if lm.marker_id < 0:
        c.error("landmarks", lm, "marker_id", "an ArUco landmark needs `marker_id` (0 or more)", "missing-field")
    elif size is not None and lm.marker_id >= size:
        c.error("landmarks", lm, "marker_id", f"marker_id {lm.marker_id} is not in {lm.dictionary}, "
                f"which holds ids 0..{size - 1}", "out-of-range")
    elif size is not None:
        k = (lm.dictionary, lm.marker_id)
        if k in seen:
            c.error("landmarks", lm, "marker_id", f"{k[0]} marker {k[1]} is also used by landmark "
                    f"{seen[k]!r}; give each marker its own id", "duplicate-marker")
        else:
            seen[k] = lm.id
    if lm.payload:
        c.warn("landmarks", lm, "payload", "an ArUco landmark ignores `payload`; remove it", "ignored-field")


def _pois(c: Checker) -> None:
    edges = {e.id for e in c.venue.edges}
    names: dict[str, str] = {}
    for p in c.venue.pois:
        if p.edge:
            if p.edge not in edges:
                if line_key("edges", p.edge) not in c.broken:
                    c.error("pois", p, "edge", f"POI {p.id!r} is placed on edge {p.edge!r}, which does not "
                            "exist; fix the edge id or give x and y", "unknown-ref")
            elif p.offset_m is not None and not math.isfinite(p.offset_m):
                c.error("pois", p, "offset_m", f"`offset_m` is {p.offset_m}; give a finite number", "not-finite")
        else:
            c.number("pois", p, "x", p.x_m, "coordinate")
            c.number("pois", p, "y", p.y_m, "coordinate")
        c.number("pois", p, "radius_m", p.radius_m, "radius_m")
        c.choice("pois", p, "side", p.side, POI_SIDES, "side")
        if not p.name.strip():
            c.error("pois", p, "name", "the POI needs a `name` users will hear", "missing-field")
        elif p.name.casefold() in names:
            c.warn("pois", p, "name", f"name {p.name!r} is also the name of POI {names[p.name.casefold()]!r}; "
                   "users choose destinations by name: make them differ", "duplicate-name")
        else:
            names[p.name.casefold()] = p.id
        if p.audio:
            _asset(c, "pois", p, "audio", p.audio)
        if p.destination and not p.description.strip():
            c.warn("pois", p, "description", f"destination {p.name!r} has no spoken `description`; "
                   "add one sentence saying what is there", "no-description")


def _underlays(c: Checker) -> None:
    """Underlays are drawn by the editor only, but a venue folder must stay complete and portable."""
    from runtime.venue.model import UNDERLAY_IMAGE_SUFFIXES, UNDERLAY_PLAN_SUFFIXES

    seen: set[str] = set()
    for i, u in enumerate(c.venue.underlays):
        where = f"underlays.{i}"
        if not u.file.strip():
            c.error("", None, f"{where}.file", f"underlay {i + 1} has an empty `file`; give the plan's path in "
                    "the venue folder, e.g. plans/floor.png", "missing-field")
            continue
        _asset(c, "", None, f"{where}.file", u.file)
        if u.kind == "":
            c.error("", None, f"{where}.file", f"underlay {_short(u.file)!r} is not a file type the editor draws: "
                    f"give an image ({', '.join(UNDERLAY_IMAGE_SUFFIXES)}) or a GeoJSON plan "
                    f"({', '.join(UNDERLAY_PLAN_SUFFIXES)})", "bad-underlay")
        if u.file in seen:
            c.warn("", None, f"{where}.file", f"underlay {_short(u.file)!r} is listed twice; remove one", "duplicate-underlay")
        seen.add(u.file)
        if u.kind == "image":
            if u.px_per_m is None:
                c.error("", None, where, f"underlay image {_short(u.file)!r} needs `px_per_m` (image pixels per "
                        "metre) to be drawn to scale", "missing-field")
            else:
                c.number("", None, f"{where}.px_per_m", u.px_per_m, "px_per_m")
            for value in u.top_left:
                if not c.number("", None, f"{where}.top_left", value, "coordinate"):
                    break
            c.number("", None, f"{where}.rotation_deg", u.rotation_deg, "rotation_deg")
        elif u.kind == "geojson" and (u.px_per_m is not None or u.top_left != (0.0, 0.0) or u.rotation_deg):
            c.warn("", None, where, f"a GeoJSON underlay is placed by its own coordinates: `px_per_m`, `top_left` "
                   f"and `rotation_deg` of {_short(u.file)!r} are ignored; remove them", "ignored-field")


def _languages(c: Checker) -> None:
    """Each spoken text in every language the venue declares; translations only in declared ones;
    languages the navigator speaks (its own sentences would be English otherwise)."""
    from runtime.guidance.i18n import LANGUAGES, base_language

    v = c.venue
    declared = v.spoken_languages
    for code in declared:
        if base_language(code) not in LANGUAGES:
            c.warn("", None, "languages" if code != v.language else "language",
                   f"the navigator's own sentences (turns, distances, arrival) are not translated into {code!r}: "
                   f"they would be spoken in English; it speaks {', '.join(LANGUAGES)}", "unsupported-language")
    for code in declared[1:]:  # destinations are chosen by name in each language too
        seen: dict[str, str] = {}
        for p in v.pois:
            name = next((t for f, lang, t in p.i18n if f == "name" and lang == code and t.strip()), "")
            if not name:
                continue
            if name.casefold() in seen:
                c.warn("pois", p, "name", f"the {code!r} name {name!r} is also the {code!r} name of POI "
                       f"{seen[name.casefold()]!r}; users choose destinations by name: make them differ", "duplicate-name")
            else:
                seen[name.casefold()] = p.id
    groups = [("", None, v), *(("nodes", n, n) for n in v.nodes), *(("edges", e, e.messages) for e in v.edges),
              *(("landmarks", lm, lm) for lm in v.landmarks), *(("pois", p, p) for p in v.pois),
              *(("levels", lv, lv) for lv in v.levels), *(("connectors", k, k) for k in v.connectors)]
    from runtime.venue.i18n import TEXT_FIELDS

    for section, el, holder in groups:
        fields = TEXT_FIELDS[type(holder)]
        have = {(f, code) for f, code, text in holder.i18n if text.strip()}
        for f, code, _ in holder.i18n:
            if code not in declared:
                where = f"messages.{f}" if section == "edges" else f
                c.warn(section, el, where, f"`{where}` has a {code!r} text, but the venue's `languages` are "
                       f"{', '.join(declared)}: add {code!r} to `languages` or remove it", "undeclared-language")
        if len(declared) < 2:
            continue
        for f in fields:
            default = getattr(holder, f)
            if not default.strip() and not any(x[0] == f for x in have):
                continue  # no text in any language: nothing to translate
            missing = [code for code in declared
                       if (code == v.language and not default.strip()) or (code != v.language and (f, code) not in have)]
            if missing:
                where = f"messages.{f}" if section == "edges" else f
                what = f"venue {where}" if el is None else f"`{where}`"
                c.warn(section, el, where, f"{what} has no {', '.join(map(repr, missing))} text, so "
                       f"{'that language hears' if len(missing) == 1 else 'those languages hear'} the "
                       f"{v.language!r} one; write `{f}: {{{', '.join(f'{x}: ...' for x in declared)}}}`",
                       "missing-translation")


def _asset(c: Checker, section: str, el: Any, field: str, rel: str) -> None:
    """A file a venue refers to must be inside the venue folder (relative, no ``..``)."""
    path = PurePosixPath(rel.replace("\\", "/"))
    if path.is_absolute() or ".." in path.parts or PureWindowsPath(rel).drive:
        c.error(section, el, field, f"`{field}` {rel!r} points outside the venue folder; give a path "
                "relative to the folder, without '..'", "unsafe-path")
        return
    long_part = next((part for part in path.parts if len(part.encode("utf-8", "surrogatepass")) > MAX_NAME_BYTES), None)
    if long_part is not None or len(rel.encode("utf-8", "surrogatepass")) > MAX_PATH_BYTES:
        what = f"a name of {len(long_part)} characters" if long_part is not None else f"{len(rel)} characters"
        c.error(section, el, field, f"`{field}` {_short(rel)!r} is too long for a file path ({what}; a file "
                f"name may have at most {MAX_NAME_BYTES} bytes); give the file a shorter name", "bad-path")
        return
    if c.defer_disk:
        c.problems.append(DiskCheck(section, el, field, rel))
    else:
        _asset_on_disk_checked(c, section, el, field, rel, path)


def _asset_on_disk_checked(c: Checker, section: str, el: Any, field: str, rel: str, path: PurePosixPath) -> None:
    try:
        _asset_on_disk(c, section, el, field, rel, path)
    except (OSError, ValueError) as exc:  # an unusable name (a NUL byte, ...) or an unreadable folder
        c.error(section, el, field, f"`{field}` {_short(rel)!r} cannot be looked up on disk "
                f"({getattr(exc, 'strerror', None) or exc}); give a plain file name", "bad-path")


def _short(text: str, limit: int = 60) -> str:
    return text if len(text) <= limit else text[:limit] + "..."


def _asset_on_disk(c: Checker, section: str, el: Any, field: str, rel: str, path: PurePosixPath) -> None:
    folder = Path(c.venue.source).parent if c.venue.source else None
    if folder is not None and (folder / path).exists() and not (folder / path).resolve().is_relative_to(folder.resolve()):
        c.error(section, el, field, f"`{field}` {rel!r} leads outside the venue folder through a link; "
                "put the file itself in the folder", "unsafe-path")
        return
    if c.venue.source and Path(c.venue.source).is_file() and not (Path(c.venue.source).parent / path).is_file():
        c.warn(section, el, field, f"`{field}` file {rel!r} is not in the venue folder; add it or fix the path",
               "missing-file")
