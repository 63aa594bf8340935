"""Read ``venue.yaml`` into a :class:`~runtime.venue.model.Venue`, collecting every problem.

:func:`read_venue` checks structure: YAML syntax, the shape of the document, required keys,
unknown keys and value types. It never stops at the first problem: an element with a broken
required field is left out (and remembered, so references to it are not reported again) and the rest is
still built. :func:`check_venue` adds :func:`~runtime.venue.validate.validate_venue` (ranges,
references, geometry, markers, connectivity); :func:`load_venue` raises
:class:`~runtime.errors.VenueError` with every problem when there is any error.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path
from typing import Any

from runtime.errors import Problem, UsageError, VenueError
from runtime.gcpause import without_gc
from runtime.venue import fields as F
from runtime.venue.model import SECTIONS, VENUE_FORMAT, Venue, line_key
from runtime.venue.yamlsrc import MAX_BYTES, KeyPath, parse_yaml

__all__ = ["VENUE_FILE", "find_venue", "venue_file", "read_venue", "check_venue", "load_venue", "parse_venue"]

VENUE_FILE = "venue.yaml"
UNITS = ("metres", "meters", "m")


def venue_file(path: str | os.PathLike) -> Path:
    """The ``venue.yaml`` of a venue folder, or ``path`` itself when it names a file."""
    p = Path(path)
    return p / VENUE_FILE if p.is_dir() else p


def venue_roots() -> tuple[Path, ...]:
    """Folders searched for a venue given by id, in order (see :func:`find_venue`)."""
    return (Path.cwd() / "venues", Path(__file__).resolve().parents[2] / "venues",
            Path(sys.prefix) / "share" / "arianna" / "venues")


def find_venue(ref: str | os.PathLike) -> Path:
    """The venue.yaml a command-line VENUE argument names.

    ``ref`` is a venue folder, its ``venue.yaml``, or a plain venue id looked up under
    ``./venues``, then under the bundled ``venues/`` of this checkout (an editable install), then
    under ``<prefix>/share/arianna/venues`` (where a wheel install puts the bundled venues).

    Raises:
        UsageError: nothing of that name exists.
    """
    p = Path(ref)
    if p.exists():
        return venue_file(p)
    tried = [p]
    if len(p.parts) == 1:
        for root in venue_roots():
            tried.append(root / p)
            if (root / p / VENUE_FILE).is_file():
                return root / p / VENUE_FILE
    raise UsageError(f"no venue {str(ref)!r} (looked at {', '.join(map(str, tried))})",
                     hint="give a venue folder, its venue.yaml, or the id of a venue under venues/")


def read_venue(path: str | os.PathLike) -> tuple[Venue | None, list[Problem]]:
    """Parse a venue folder or ``venue.yaml`` and check its structure.

    Returns:
        (venue, problems): ``venue`` is None when nothing could be built (bad YAML, a document
        that is not a mapping); otherwise it holds every element that could be built (a broken
        optional field falls back to its default; the problem is reported either way).
    """
    venue, problems, _, _ = _read_data(path)
    return venue, problems


def check_venue(path: str | os.PathLike, *, cache: bool | str = True) -> tuple[Venue | None, list[Problem]]:
    """:func:`read_venue` plus every validation rule, in one pass: errors, then warnings, by line.

    With ``cache`` the rules' results for this exact content are taken from the user's cache when
    this validator found them before (:mod:`runtime.venue.checkcache`: the same problems; asset
    files are looked up again), else found in full and stored; ``cache="refresh"``: found in full
    and stored; ``cache=False``: found in full, nothing stored.
    """
    venue, problems, broken, data = _read_data(path)
    if venue is not None:
        if cache:
            from runtime.venue.checkcache import cached_problems

            problems = problems + cached_problems(venue, data, broken, refresh=cache == "refresh")
        else:
            from runtime.venue.validate import validate_venue

            problems = problems + validate_venue(venue, broken=broken)
    rank = {"error": 0, "warning": 1}
    return venue, sorted(problems, key=lambda p: (rank.get(p.severity, 2), p.line or 0))


def load_venue(path: str | os.PathLike, *, cache: bool | str = True) -> Venue:
    """Read and validate a venue (the rules' results cached per content, see :func:`check_venue`);
    raise :class:`VenueError` listing every problem on any error."""
    venue, problems = check_venue(path, cache=cache)
    errors = [p for p in problems if p.severity == "error"]
    if venue is None or errors:
        raise VenueError(f"the venue has {len(errors)} error(s)", problems,
                         where=str(venue_file(path)),
                         hint="fix them (`arianna validate` lists them all) and load it again")
    return venue


@without_gc  # a million objects that all live on: the collector would walk them again and again
def parse_venue(data: bytes | str, file: str = "<venue>") -> tuple[Venue | None, list[Problem], frozenset[str]]:
    """Build a venue from the text of a ``venue.yaml``.

    Returns:
        (venue, problems, broken): ``broken`` holds the line keys (``"nodes.n1"``) of elements
        that were left out because a field was broken.
    """
    raw = data.encode("utf-8") if isinstance(data, str) else data
    doc, lines, problems = parse_yaml(raw, file)
    if problems:
        return None, problems, frozenset()
    builder = _Builder(F.Reader(file, lines))
    venue = builder.build(doc)
    return venue, builder.r.problems, frozenset(builder.broken)


def _read_data(path: str | os.PathLike) -> tuple[Venue | None, list[Problem], frozenset[str], bytes]:
    """(venue, problems, broken, the file's bytes)."""
    file = venue_file(path)
    try:
        size = file.stat().st_size
        if size > MAX_BYTES:
            return None, [Problem("error", str(file), None, "(file)",
                                  f"the file is {size} bytes, more than the {MAX_BYTES} a venue "
                                  "may have; split it or remove unused data", "file-too-large")], frozenset(), b""
        data = file.read_bytes()
    except FileNotFoundError:
        raise UsageError(f"no venue at {file}", hint="give a venue folder holding venue.yaml, or its "
                         "venue.yaml (bundled venues are under venues/)") from None
    except OSError as exc:
        raise UsageError(f"cannot read {file}: {exc.strerror or exc}") from None
    return (*parse_venue(data, str(file)), data)


class _Builder:
    """Turns the parsed document into a Venue, reporting through a :class:`fields.Reader`."""

    def __init__(self, reader: F.Reader) -> None:
        self.r = reader
        self.broken: set[str] = set()
        self.venue_lines: dict[str, int] = {}
        self._by_element: dict[KeyPath, list[tuple[KeyPath, int]]] | None = None

    def build(self, doc: Any) -> Venue | None:
        r = self.r
        if not isinstance(doc, dict):
            got = "an empty file" if doc is None else f"a {F.type_name(doc)}"
            r.error((), "(file)", f"a venue file must be a mapping of keys (format, id, name, nodes, "
                    f"edges, ...), but this is {got}; see venues/README.md", "not-a-mapping")
            return None
        r.known_keys(doc, F.TOP_KEYS, (), "(venue)")
        self._header(doc)
        r.language, langs = F.languages(r, doc)  # before the elements: their plain texts are in it
        top = {k: v for k, v in self.r.lines.items() if k and (k[0] not in SECTIONS or len(k) == 1)}
        self.venue_lines.update({".".join(map(str, k)): v for k, v in top.items()})
        elements = {s: self._section(doc, s) for s in SECTIONS}
        nodes = {n.id: n for n in elements["nodes"]}
        edges = {e.id: e for e in elements["edges"]}
        pois = tuple(F.place_poi(p, nodes, edges) for p in elements["pois"])
        vid = r.text(doc, "id", ("id",), "id", required=True)
        i18n: list = []
        name = r.texts(doc, "name", (), "name", required=True, i18n=i18n)
        self.broken.update(k for k, v in (("id", vid), ("name", name)) if v is None)
        return Venue(
            id=vid or "",
            name=name or "",
            description=r.texts(doc, "description", (), "(venue)", i18n=i18n) or "",
            geo=F.geo(r, doc.get("geo")),
            tape=F.tape(r, doc.get("tape")),
            underlays=F.underlays(r, doc.get("underlays")),
            nodes=tuple(elements["nodes"]), edges=tuple(elements["edges"]),
            landmarks=tuple(elements["landmarks"]), pois=pois,
            levels=tuple(elements["levels"]), connectors=tuple(elements["connectors"]),
            language=r.language, languages=langs, i18n=tuple(sorted(i18n)),
            source=r.file, lines=self.venue_lines,
        )

    def _header(self, doc: dict) -> None:
        r = self.r
        fmt = doc.get("format")
        if fmt is None:
            r.error(("format",), "format", f"missing `format: {VENUE_FORMAT}` at the top; add it",
                    "missing-field")
        elif fmt != VENUE_FORMAT:
            r.error(("format",), "format", f"format is {fmt!r}, but this version reads {VENUE_FORMAT!r}"
                    "; write `format: arianna-venue/1` (or upgrade arianna)", "bad-format")
        units = doc.get("units")
        if units is not None and units not in UNITS:
            r.error(("units",), "units", f"units is {units!r}; coordinates must be in metres: write "
                    "`units: metres`", "bad-units")

    def _section(self, doc: dict, section: str) -> list:
        r = self.r
        items = doc.get(section)
        if items is None:
            return []
        if not isinstance(items, list):
            r.error((section,), section, f"{section} must be a list of mappings (`- id: ...`), "
                    f"not a {F.type_name(items)}", "wrong-type")
            return []
        out, seen = [], {}
        for i, item in enumerate(items):
            path = (section, i)
            eid = item.get("id") if isinstance(item, dict) else None
            label = eid if isinstance(eid, str) and eid else f"{section}[{i}]"
            value = F.BUILDERS[section](r, item, path, label)
            if isinstance(eid, str) and eid:
                k = seen[eid] = seen.get(eid, -1) + 1
                key = line_key(section, eid, k)
                self._record_lines(path, key)
                if value is None:
                    self.broken.add(key)
            if value is not None:
                out.append(value)
        return out

    def _record_lines(self, path: KeyPath, key: str) -> None:
        if self._by_element is None:  # group once: (section, index) -> [(rest of path, line)]
            self._by_element = {}
            for p, line in self.r.lines.items():
                if len(p) >= 2 and p[0] in SECTIONS:
                    self._by_element.setdefault(p[:2], []).append((p[2:], line))
        for rest, line in self._by_element.get(path, ()):
            self.venue_lines[".".join([key, *map(str, rest)])] = line

