"""Validate once per venue content: the rule results of a ``venue.yaml``, cached by its hash.

Every command that loads a venue validates it in full, and on a big campus that costs seconds
(50 000 tapes: ~5 s). The rules depend on the file's text alone, except whether the asset files
it names (POI audio) are in the venue folder. So the cache keeps, per content, the problems the
text-only rules found, in the order found, with a mark where each asset file is looked up; a hit
replays them and looks up the asset files on disk again, then sorts exactly as
:func:`~runtime.venue.validate.validate_venue` does: the same list, problem for problem.

The key is the SHA-256 of the file's bytes together with a fingerprint of the validator: the
source of the modules that read and check a venue and the versions of the libraries they use
(shapely, networkx, numpy, OpenCV for the ArUco dictionaries, Python). Any edit of the file or of
the validator is a different key, so an old result is never used for it.

Where: ``$ARIANNA_CACHE_DIR/venue-checks/`` when set, else ``$XDG_CACHE_HOME/arianna/...``, else
``~/.cache/arianna/...``: the user's own cache, never the venue folder (a venue folder shipped
by someone else could carry a forged "no problems" result for its own hash). Each result is a
small JSON file written atomically; at most :data:`MAX_ENTRIES` are kept (the oldest go). A cache
that cannot be read or written (read-only home, full disk, a damaged file) is skipped: the venue
is then validated in full, as without a cache. ``ARIANNA_CACHE_DIR=off`` turns it off.
"""

from __future__ import annotations

import hashlib
import json
import os
import sys
from functools import lru_cache
from pathlib import Path
from typing import Any, Collection

from runtime.errors import Problem
from runtime.venue.model import Venue

__all__ = ["CACHE_FORMAT", "MAX_ENTRIES", "cache_dir", "validator_fingerprint", "cached_problems"]

CACHE_FORMAT = 1
MAX_ENTRIES = 64  # results kept; a cache entry is ~1 KB per problem found
#: the modules whose code decides what validation finds (any edit changes the key)
_VALIDATOR_MODULES = ("validate", "checks_geometry", "checks_levels", "levels", "geometry", "model", "fields",
                      "loader", "yamlsrc", "checkcache")
_LIBRARIES = ("shapely", "networkx", "numpy", "opencv-contrib-python-headless", "PyYAML")


def cache_dir() -> Path | None:
    """The folder of cached results, or None when caching is off."""
    env = os.environ.get("ARIANNA_CACHE_DIR")
    if env is not None:
        if env.strip().lower() in ("", "off", "0", "none"):
            return None
        return Path(env) / "venue-checks"
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "arianna" / "venue-checks"


@lru_cache(maxsize=1)
def validator_fingerprint() -> str:
    """A hash of the validator's source and of the library versions it depends on ("" when a
    module's source cannot be read, e.g. an install of compiled files only: then no cache)."""
    from importlib import metadata

    h = hashlib.sha256(f"format {CACHE_FORMAT}; python {sys.version}\n".encode())
    here = Path(__file__).resolve().parent
    for name in _VALIDATOR_MODULES:
        try:
            source = (here / f"{name}.py").read_bytes()
        except OSError:
            return ""
        h.update(name.encode() + b"\0" + source + b"\0")
    for lib in _LIBRARIES:
        try:
            version = metadata.version(lib)
        except metadata.PackageNotFoundError:
            version = "absent"
        h.update(f"{lib}={version}\n".encode())
    return h.hexdigest()


def _key(data: bytes) -> str:
    return hashlib.sha256(validator_fingerprint().encode() + b"\0" + data).hexdigest()


def cached_problems(venue: Venue, data: bytes, broken: Collection[str] = (), *,
                    refresh: bool = False) -> list[Problem]:
    """:func:`~runtime.venue.validate.validate_venue` of ``venue`` (built from the bytes ``data``),
    from the cache when this content was validated before by this validator, else in full (and
    then stored). ``refresh``: always in full, and stored."""
    from runtime.venue.validate import validate_venue

    folder = cache_dir()
    if folder is None or not validator_fingerprint():
        return validate_venue(venue, broken=broken)
    key = _key(data)
    entry = folder / f"{key}.json"
    found = None if refresh else _read(entry, key)
    if found is not None:
        replayed = _replay(venue, broken, found)
        if replayed is not None:
            return replayed
    from runtime.venue.validate import find_problems

    order = find_problems(venue, broken=broken, defer_disk=True)
    items = _encode(venue, order)
    _write(folder, entry, key, venue, items)
    replayed = _replay(venue, broken, items)
    return replayed if replayed is not None else validate_venue(venue, broken=broken)


def _encode(venue: Venue, order: list) -> list[list[Any]]:
    from runtime.venue.validate import DiskCheck

    index: dict[str, dict[int, int]] = {}
    out: list[list[Any]] = []
    for item in order:
        if isinstance(item, DiskCheck) and item.element is None:  # a venue-level file (an underlay)
            out.append(["disk", item.section, None, item.field, item.rel])
        elif isinstance(item, DiskCheck):
            where = index.get(item.section)
            if where is None:
                where = index[item.section] = {id(el): i for i, el in enumerate(getattr(venue, item.section))}
            out.append(["disk", item.section, where[id(item.element)], item.field, item.rel])
        else:
            out.append(["problem", item.severity, item.line, item.element, item.message, item.code])
    return out


def _replay(venue: Venue, broken: Collection[str], items: list) -> list[Problem] | None:
    """The sorted problems of cached ``items``, asset files looked up now; None if malformed."""
    from runtime.venue.validate import Checker, DiskCheck, run_disk_check, sort_problems

    c = Checker(venue, broken)
    try:
        for item in items:
            if item[0] == "disk":
                _, section, i, field, rel = item
                if not (isinstance(rel, str) and isinstance(field, str)):
                    return None
                if i is None:  # a venue-level file
                    run_disk_check(c, DiskCheck(section, None, field, rel))
                    continue
                elements = getattr(venue, section) if section in ("nodes", "edges", "landmarks", "pois") else ()
                if not (isinstance(i, int) and 0 <= i < len(elements)):
                    return None
                run_disk_check(c, DiskCheck(section, elements[i], field, rel))
            elif item[0] == "problem":
                _, severity, line, element, message, code = item
                if not (isinstance(line, int) or line is None) or not all(
                        isinstance(x, str) for x in (severity, element, message, code)):
                    return None
                c.problems.append(Problem(severity, c.file, line, element, message, code))
            else:
                return None
    except (ValueError, TypeError, AttributeError, IndexError):
        return None
    return sort_problems(c.problems)  # type: ignore[arg-type]


def _read(entry: Path, key: str) -> list | None:
    try:
        doc = json.loads(entry.read_bytes())
    except (OSError, ValueError):
        return None
    if not isinstance(doc, dict) or doc.get("format") != CACHE_FORMAT or doc.get("key") != key:
        return None
    items = doc.get("items")
    if not isinstance(items, list) or not all(isinstance(x, list) and x for x in items):
        return None
    try:
        os.utime(entry)  # recently used: kept longest
    except OSError:
        pass
    return items


def _write(folder: Path, entry: Path, key: str, venue: Venue, items: list) -> None:
    from runtime.fsio import atomic_write_bytes

    doc = {"format": CACHE_FORMAT, "key": key, "venue": venue.id, "items": items}
    try:
        atomic_write_bytes(entry, json.dumps(doc, ensure_ascii=False).encode("utf-8"))
        _prune(folder)
    except OSError:
        pass  # a cache that cannot be written only costs the next command a full validation


def _prune(folder: Path) -> None:
    def mtime(p: Path) -> float:
        try:
            return p.stat().st_mtime
        except OSError:  # pruned by another command meanwhile
            return 0.0

    try:
        entries = sorted(folder.glob("*.json"), key=mtime, reverse=True)
    except OSError:
        return
    for old in entries[MAX_ENTRIES:]:
        old.unlink(missing_ok=True)
