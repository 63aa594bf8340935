"""Save a venue into the author's own ``venue.yaml`` text, changing only what changed.

:func:`patch_venue_text` takes the file's text, the venue it held and the venue to save, and
splices the difference into the text line by line: an element that changed is re-emitted in
its own style (a one-line ``{id: ...}`` stays one flow mapping; only the keys that changed get
new values, through ruamel.yaml's round-trip mode), a deleted element's lines go, a new one is
inserted after the element that precedes it, in the style of its neighbours, without default
values. Everything else (comments, blank lines, order, quoting, hand-wrapped lines) is kept
byte for byte. The result is read back with the runtime's own loader and must give the venue
to save; when it does not (or the file cannot be patched, e.g. repeated ids), the caller gets
``None`` and writes the whole file with :func:`~runtime.venue.writer.venue_to_yaml`.
"""

from __future__ import annotations

from io import StringIO
from typing import Any

from ruamel.yaml import YAML
from ruamel.yaml.comments import CommentedMap, CommentedSeq
from ruamel.yaml.util import load_yaml_guess_indent

from runtime.venue.model import Venue
from runtime.venue.writer import Texts, element_dict, header_dict

__all__ = ["patch_venue_text"]

SECTIONS = ("levels", "nodes", "edges", "connectors", "landmarks", "pois")
#: values a new element does not write out (the loader's defaults)
DEFAULTS = {"edges": {"environment": "indoor"}, "pois": {"destination": False},
            "levels": {"height_m": 0.0}, "connectors": {"door": "behind", "wait_s": 30.0}}
HEADER_KEYS = ("format", "id", "name", "description", "language", "languages", "units", "geo", "tape", "underlays")


def _yaml(sequence: int, offset: int) -> YAML:
    y = YAML(typ="rt")
    y.preserve_quotes = True
    y.width = 4096  # a changed or new element is one line in flow style, as hand-written ones mostly are
    y.indent(mapping=2, sequence=sequence, offset=offset)
    return y


def _plain(value: Any, flow: bool) -> Any:
    """Writer data -> ruamel data: lists of scalars (points, colors) always in flow style."""
    if isinstance(value, dict):
        m = CommentedMap((k, _plain(v, flow)) for k, v in value.items())
        if flow or isinstance(value, Texts):  # a text's languages: {it: Caffè, en: Cafe}
            m.fa.set_flow_style()
        return m
    if isinstance(value, list):
        s = CommentedSeq(_plain(v, True) for v in value)
        if not (value and all(isinstance(v, dict) for v in value)):  # a list of mappings: one `- {...}` line each
            s.fa.set_flow_style()
        return s
    return value


def _dump(y: YAML, data: Any) -> list[str]:
    out = StringIO()
    y.dump(data, out)
    return out.getvalue().splitlines()


class _Text:
    """The file's lines and where each top-level key and each section item starts and ends."""

    def __init__(self, text: str) -> None:
        _, seq_indent, offset = load_yaml_guess_indent(text)
        self.y = _yaml(seq_indent or 2, offset or 0)
        self.doc = self.y.load(text)
        if not isinstance(self.doc, CommentedMap):
            raise ValueError("not a mapping")
        self.lines = text.splitlines()
        self.newline_at_end = text.endswith("\n")
        keys = list(self.doc.keys())
        self.key_line = {k: self.doc.lc.key(k)[0] for k in keys}
        starts = sorted(self.key_line.values())
        self.key_end = {k: self._end(self.key_line[k], next((s for s in starts if s > self.key_line[k]), len(self.lines))) for k in keys}

    def _end(self, start: int, stop: int) -> int:
        """The last line of a block that starts at ``start`` (trailing blank and comment lines excluded)."""
        end = stop - 1
        while end > start and (not self.lines[end].strip() or self.lines[end].lstrip().startswith("#")):
            end -= 1
        return end

    def items(self, section: str) -> list[tuple[str, int, int]]:
        """(id, first line, last line) of each item of a section, in file order."""
        seq = self.doc.get(section)
        if not isinstance(seq, CommentedSeq) or seq.fa.flow_style():
            return []
        starts = [seq.lc.item(i)[0] for i in range(len(seq))]
        stop = self.key_end[section] + 1
        out = []
        for i, item in enumerate(seq):
            if not isinstance(item, CommentedMap) or not isinstance(item.get("id"), str):
                raise ValueError("an item without an id")
            nxt = starts[i + 1] if i + 1 < len(starts) else stop
            out.append((item["id"], starts[i], self._end(starts[i], nxt)))
        return out


def _indent_like(lines: list[str], column: int) -> list[str]:
    """Shift dumped ``- ...`` lines so that the dash is at ``column``."""
    have = len(lines[0]) - len(lines[0].lstrip())
    shift = column - have
    if shift >= 0:
        return [" " * shift + s if s.strip() else s for s in lines]
    return [s[-shift:] if s[: -shift].strip() == "" else s for s in lines]


def _update_map(m: CommentedMap, old: dict[str, Any], new: dict[str, Any], defaults: dict[str, Any]) -> None:
    """Set the keys whose value changed, drop the keys no longer written; nested maps likewise."""
    flow = m.fa.flow_style()
    for key, value in new.items():
        if key in old and old[key] == value:
            continue
        if key not in m and defaults.get(key, object()) == value:
            continue
        if isinstance(value, dict) and isinstance(m.get(key), CommentedMap):
            _update_map(m[key], old.get(key) or {}, value, {})
        else:
            m[key] = _plain(value, flow)
    for key in [k for k in old if k not in new and k in m]:
        del m[key]


def _new_map(data: dict[str, Any], defaults: dict[str, Any], flow: bool) -> CommentedMap:
    return _plain({k: v for k, v in data.items() if k == "id" or defaults.get(k, object()) != v}, flow)


def _patch_section(t: _Text, section: str, old: Venue, new: Venue, edits: list[tuple[int, int, list[str]]]) -> None:
    """Collect line edits (first, last, replacement; first > last inserts) for one section."""
    olds = {e.id: element_dict(section, e, old.language) for e in getattr(old, section)}
    news = [(e.id, element_dict(section, e, new.language)) for e in getattr(new, section)]
    items = t.items(section)
    where = {eid: (a, b) for eid, a, b in items}
    if len(where) != len(items) or set(where) != set(olds):
        raise ValueError("the file and the venue it held disagree")
    seq = t.doc[section]
    by_id = {item["id"]: item for item in seq}
    flow = any(item.fa.flow_style() for item in seq) if len(seq) else True
    dash = len(t.lines[items[0][1]]) - len(t.lines[items[0][1]].lstrip()) if items else 2
    kept = {eid for eid, _ in news}
    old_order = [e.id for e in getattr(old, section)]
    for k, (eid, data) in enumerate(news):  # a renamed element keeps its place: patch it, do not delete and add
        was = old_order[k] if k < len(old_order) else None
        if (eid not in where and was is not None and was not in kept and was in where
                and _but_id(olds[was]) == _but_id(data)):  # (the same element under a new id, not a new one in a deleted one's place)
            where[eid], olds[eid], by_id[eid] = where.pop(was), olds.pop(was), by_id.pop(was)
    for eid, first, last in items:
        if eid not in kept and eid in where:
            edits.append((first, last, []))
    previous = None
    for eid, data in news:
        if eid in where:
            if data != olds[eid]:
                first, last = where[eid]
                _update_map(by_id[eid], olds[eid], data, DEFAULTS.get(section, {}))
                edits.append((first, last, _indent_like(_dump(t.y, [by_id[eid]]), dash)))
            previous = eid
            continue
        after = where[previous][1] if previous else (items[0][1] - 1 if items else None)
        if after is None:
            raise ValueError("no place for the first item")  # an empty section: the whole key is re-emitted
        edits.append((after + 1, after, _indent_like(_dump(t.y, [_new_map(data, DEFAULTS.get(section, {}), flow)]), dash)))


def _but_id(data: dict[str, Any]) -> dict[str, Any]:
    return {k: v for k, v in data.items() if k != "id"}


def _patch_key(t: _Text, key: str, old: Any, new: Any, edits: list[tuple[int, int, list[str]]]) -> None:
    """Re-emit one top-level key whose value changed (or add it before the sections, or drop it)."""
    if old == new:
        return
    body = [] if new is None else _dump(t.y, {key: _plain(new, False)})
    if key in t.key_line:
        edits.append((t.key_line[key], t.key_end[key], body))
    elif body:
        at = min((t.key_line[s] for s in SECTIONS if s in t.key_line), default=len(t.lines))
        edits.append((at, at - 1, body))


def _splice(lines: list[str], edits: list[tuple[int, int, list[str]]]) -> list[str]:
    out = list(lines)
    order = sorted(range(len(edits)), key=lambda k: (edits[k][0], edits[k][1], k), reverse=True)
    for first, last, body in (edits[k] for k in order):  # insertions at one place keep the order they were made in
        out[first : last + 1] = body
    return out


def patch_venue_text(text: str, old: Venue, new: Venue) -> str | None:
    """The text of ``venue.yaml`` holding ``new``, made by changing only what differs from ``old`` in ``text``.

    Returns None when the text cannot be patched faithfully (the caller then writes the whole file).
    """
    from runtime.venue.loader import parse_venue

    try:
        t = _Text(text)
        edits: list[tuple[int, int, list[str]]] = []
        old_head, new_head = header_dict(old), header_dict(new)
        for key in HEADER_KEYS:
            _patch_key(t, key, old_head.get(key), new_head.get(key), edits)
        for section in SECTIONS:
            if section not in t.key_line or not t.items(section):
                _patch_key(t, section, [element_dict(section, e, old.language) for e in getattr(old, section)] or None,
                           [_clean(section, element_dict(section, e, new.language)) for e in getattr(new, section)] or None,
                           edits)
            else:
                _patch_section(t, section, old, new, edits)
    except Exception:  # noqa: BLE001 - any surprise in a hand-written file: the caller rewrites it whole
        return None
    lines = _splice(t.lines, edits)
    result = "\n".join(lines) + ("\n" if t.newline_at_end or lines else "")
    built, problems, _ = parse_venue(result, new.source or "venue.yaml")
    if built is None or any(p.code in ("yaml-syntax", "unknown-key", "wrong-type") for p in problems) or built != new:
        return None
    return result


def _clean(section: str, data: dict[str, Any]) -> dict[str, Any]:
    defaults = DEFAULTS.get(section, {})
    return {k: v for k, v in data.items() if k == "id" or defaults.get(k, object()) != v}

