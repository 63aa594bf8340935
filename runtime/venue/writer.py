"""Write a :class:`~runtime.venue.model.Venue` back to ``venue.yaml``.

:func:`venue_to_dict` gives plain data in a stable key order (the order of venues/README.md),
leaving out values equal to their defaults; :func:`save_venue` dumps it as YAML (coordinate pairs
in flow style, ``[x, y]``) and writes it atomically, keeping the previous file as
``venue.yaml.bak``. Loading what was saved gives an equal Venue (floats are written with
``repr`` precision).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import yaml

from runtime.errors import VenueError
from runtime.fsio import atomic_write_text
from runtime.venue.loader import venue_file
from runtime.venue.model import DEFAULT_LANGUAGE, VENUE_FORMAT, Connector, Edge, GeoRef, Landmark, Level, Node, Poi, TapeStyle, Underlay, Venue

__all__ = ["Texts", "venue_to_dict", "venue_to_yaml", "save_venue", "element_dict", "header_dict"]


class Texts(dict):
    """A text's languages: written in flow style, ``{it: Caffè, en: Cafe}``."""


def _text(element: Any, field: str, lang: str) -> str | dict[str, str]:
    """A spoken text as written: plain text, or {default language: text, other: text} when it has
    translations (:mod:`runtime.venue.i18n`)."""
    value = getattr(element, field)
    others = [(code, text) for f, code, text in element.i18n if f == field and code != lang]
    if not others:
        return value
    return Texts({lang: value, **dict(others)})


def _node(n: Node, lang: str = DEFAULT_LANGUAGE) -> dict[str, Any]:
    d: dict[str, Any] = {"id": n.id, "x": n.x_m, "y": n.y_m, "kind": n.kind}
    if n.name or n.i18n:
        d["name"] = _text(n, "name", lang)
    if n.landmark:
        d["landmark"] = n.landmark
    if n.level:
        d["level"] = n.level
    return d


def _edge(e: Edge, lang: str = DEFAULT_LANGUAGE) -> dict[str, Any]:
    d: dict[str, Any] = {"id": e.id, "from": e.from_node, "to": e.to_node}
    if e.points:
        d["points"] = [[x, y] for x, y in e.points]
    if e.colors is not None:
        d["colors"] = list(e.colors)
    if not e.bidirectional:
        d["bidirectional"] = False
    d["environment"] = e.environment
    if e.surface:
        d["surface"] = e.surface
    if e.band_width_m is not None:
        d["band_width_m"] = e.band_width_m
    msgs = {k: _text(e.messages, k, lang) for k in ("forward", "backward")}
    msgs = {k: v for k, v in msgs.items() if v}
    if msgs:
        d["messages"] = msgs
    return d


def _landmark(lm: Landmark, lang: str = DEFAULT_LANGUAGE) -> dict[str, Any]:
    d: dict[str, Any] = {"id": lm.id, "kind": lm.kind}
    if lm.dictionary:
        d["dictionary"] = lm.dictionary
    if lm.marker_id != -1:
        d["marker_id"] = lm.marker_id
    if lm.payload:
        d["payload"] = lm.payload
    d.update({"x": lm.x_m, "y": lm.y_m, "orientation_deg": lm.orientation_deg, "size_m": lm.size_m})
    if lm.text or lm.i18n:
        d["text"] = _text(lm, "text", lang)
    if lm.level:
        d["level"] = lm.level
    return d


def _poi(p: Poi, lang: str = DEFAULT_LANGUAGE) -> dict[str, Any]:
    d: dict[str, Any] = {"id": p.id, "name": _text(p, "name", lang)}
    description = _text(p, "description", lang)
    if description:
        d["description"] = description
    if p.edge:
        d["edge"] = p.edge
        d["offset_m"] = p.offset_m
    else:
        d["x"], d["y"] = p.x_m, p.y_m
    d.update({"side": p.side, "radius_m": p.radius_m})
    if p.category:
        d["category"] = p.category
    d["destination"] = p.destination
    if p.audio:
        d["audio"] = p.audio
    if p.level and not p.edge:  # a POI on an edge is on its edge's level (the loader fills it)
        d["level"] = p.level
    return d


def _level(lv: Level, lang: str = DEFAULT_LANGUAGE) -> dict[str, Any]:
    d: dict[str, Any] = {"id": lv.id, "name": _text(lv, "name", lang), "ordinal": lv.ordinal, "height_m": lv.height_m}
    if lv.button:
        d["button"] = lv.button
    return d


def _connector(k: Connector, lang: str = DEFAULT_LANGUAGE) -> dict[str, Any]:
    d: dict[str, Any] = {"id": k.id, "kind": k.kind}
    if k.name or any(f == "name" for f, _, _ in k.i18n):
        d["name"] = _text(k, "name", lang)
    if k.kind == "lift":
        d["stops"] = list(k.nodes)
    else:
        d["from"], d["to"] = k.nodes[0], k.nodes[-1]
    if k.steps:
        d["steps"] = k.steps
    if k.handrail:
        d["handrail"] = k.handrail
    if k.bidirectional != (k.kind != "escalator"):
        d["bidirectional"] = k.bidirectional
    if k.kind == "lift":
        d["door"] = k.door
        d["wait_s"] = k.wait_s
    for key in ("call", "buttons", "text"):
        if getattr(k, key) or any(f == key for f, _, _ in k.i18n):
            d[key] = _text(k, key, lang)
    if k.length_m:
        d["length_m"] = k.length_m
    return d


def _geo(g: GeoRef) -> dict[str, float]:
    return {"lat_deg": g.lat_deg, "lon_deg": g.lon_deg, "bearing_deg": g.bearing_deg}


def _tape(t: TapeStyle) -> dict[str, Any]:
    d: dict[str, Any] = {"left_color": t.left_color, "right_color": t.right_color, "band_width_m": t.band_width_m}
    if t.color_models:
        d["color_models"] = {c.name: {"hsv": [list(b) for b in c.hsv], **({"source": c.source} if c.source else {})}
                             for c in t.color_models}
    return d


def _underlay(u: Underlay) -> dict[str, Any]:
    d: dict[str, Any] = {"file": u.file}
    if u.px_per_m is not None:
        d["px_per_m"] = u.px_per_m
    if u.top_left != (0.0, 0.0):
        d["top_left"] = list(u.top_left)
    if u.rotation_deg:
        d["rotation_deg"] = u.rotation_deg
    return d


_ELEMENTS = {"nodes": _node, "edges": _edge, "landmarks": _landmark, "pois": _poi, "levels": _level,
             "connectors": _connector}


def element_dict(section: str, element: Any, language: str = DEFAULT_LANGUAGE) -> dict[str, Any]:
    """One element of ``section`` ("nodes", "edges", "landmarks", "pois") as the plain data written
    for it; ``language``: the venue's default language (the one of its plain texts)."""
    return _ELEMENTS[section](element, language)


def header_dict(venue: Venue) -> dict[str, Any]:
    """The keys of ``venue.yaml`` before the element sections."""
    lang = venue.language
    d: dict[str, Any] = {"format": VENUE_FORMAT, "id": venue.id, "name": _text(venue, "name", lang)}
    description = _text(venue, "description", lang)
    if description:
        d["description"] = description
    if lang != DEFAULT_LANGUAGE or venue.languages:
        d["language"] = lang
    if venue.languages:
        d["languages"] = list(venue.languages)
    d["units"] = "metres"
    if venue.geo is not None:
        d["geo"] = _geo(venue.geo)
    d["tape"] = _tape(venue.tape)
    if venue.underlays:
        d["underlays"] = [_underlay(u) for u in venue.underlays]
    return d


def venue_to_dict(venue: Venue) -> dict[str, Any]:
    """The venue as plain data in the stable key order of ``venue.yaml``."""
    d = header_dict(venue)
    if venue.levels:
        d["levels"] = [_level(lv, venue.language) for lv in venue.levels]
    lang = venue.language
    # an empty section is left out (the loader's default), so the first element added is a pure addition
    for section, items, write in (("nodes", venue.nodes, _node), ("edges", venue.edges, _edge),
                                  ("connectors", venue.connectors, _connector), ("landmarks", venue.landmarks, _landmark),
                                  ("pois", venue.pois, _poi)):
        if items:
            d[section] = [write(el, lang) for el in items]
    return d


class _Dumper(yaml.SafeDumper):
    """Safe dumper: short scalar lists (coordinate pairs, colors) in flow style, the rest in block."""


def _represent_list(dumper: yaml.SafeDumper, data: list) -> yaml.Node:
    flow = all(not isinstance(v, (list, dict)) for v in data) or all(
        isinstance(v, list) and all(not isinstance(w, (list, dict)) for w in v) for v in data)
    return dumper.represent_sequence("tag:yaml.org,2002:seq", data, flow_style=bool(data) and flow)


_Dumper.add_representer(list, _represent_list)
_Dumper.add_representer(Texts, lambda dumper, data: dumper.represent_mapping("tag:yaml.org,2002:map", data,
                                                                             flow_style=True))

#: YAML line breaks beyond \n and \r: PyYAML writes them raw in plain and single-quoted scalars and
#: reads them back folded to a space, so such strings are written double-quoted (escaped as \N, \L, \P)
_YAML_BREAKS = ("\x85", "\u2028", "\u2029")


def _represent_str(dumper: yaml.SafeDumper, data: str) -> yaml.Node:
    try:
        data.encode("utf-8")
    except UnicodeEncodeError as exc:  # a lone surrogate, e.g. from JSON "\ud800": no file could hold it
        raise VenueError(f"the text {data!r} holds a character that is not valid Unicode "
                         f"({data[exc.start]!r} at position {exc.start})",
                         hint="retype the text or remove that character, then save again") from None
    style = '"' if any(b in data for b in _YAML_BREAKS) else None
    return dumper.represent_scalar("tag:yaml.org,2002:str", data, style=style)


_Dumper.add_representer(str, _represent_str)


def venue_to_yaml(venue: Venue) -> str:
    """The text of ``venue.yaml`` for ``venue``."""
    body = yaml.dump(venue_to_dict(venue), Dumper=_Dumper, sort_keys=False, allow_unicode=True,
                     width=100, default_flow_style=False)
    return f"# ARIANNA venue {venue.id} (format described in venues/README.md)\n{body}"


def save_venue(venue: Venue, path: str | os.PathLike) -> Path:
    """Write ``venue`` to a venue folder or ``venue.yaml`` atomically, keeping ``venue.yaml.bak``.

    Returns:
        The file written.
    """
    p = Path(path)
    dest = p if p.suffix in (".yaml", ".yml") else venue_file(p) if p.is_dir() else p / "venue.yaml"
    return atomic_write_text(dest, venue_to_yaml(venue), backup=True)
