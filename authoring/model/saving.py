"""How the editor writes ``venue.yaml``: into the author's own text, with backups git ignores.

* **Small diffs**: the file is patched by :func:`runtime.venue.roundtrip.patch_venue_text` (only
  the elements that changed change; comments, order, flow style and blank lines stay); a file
  that cannot be patched faithfully is written whole by the runtime writer.
* **Backups and conflict copies** live in ``<venue>/.arianna/`` (``venue.yaml.bak``,
  ``venue.theirs-<UTC>.yaml``), a folder with its own ``.gitignore`` so that ``git status`` in a
  venue repository shows only ``venue.yaml``.
"""

from __future__ import annotations

from datetime import datetime, timezone
from pathlib import Path

from runtime.fsio import atomic_write_bytes, atomic_write_text
from runtime.venue.model import Venue
from runtime.venue.roundtrip import patch_venue_text
from runtime.venue.writer import venue_to_yaml

__all__ = ["PRIVATE_DIR", "private_dir", "venue_text", "write_venue", "copy_aside"]

PRIVATE_DIR = ".arianna"  # backups and conflict copies, ignored by git
GITIGNORE = "# written by arianna author: backups and conflict copies, not part of the venue\n*\n"


def private_dir(folder: Path) -> Path:
    """``<folder>/.arianna``, created with a ``.gitignore`` that ignores everything in it."""
    d = folder / PRIVATE_DIR
    if not (d / ".gitignore").exists():
        atomic_write_text(d / ".gitignore", GITIGNORE)
    return d


def venue_text(path: Path) -> str | None:
    """The text of a venue file, None when it is missing or not UTF-8."""
    try:
        return path.read_bytes().decode("utf-8")
    except (FileNotFoundError, UnicodeDecodeError):
        return None


def write_venue(path: Path, base_text: str | None, base: Venue, venue: Venue) -> tuple[str, Path | None]:
    """Write ``venue`` to ``path`` as a patch of ``base_text`` (which held ``base``); returns (text, backup or None)."""
    text = patch_venue_text(base_text, base, venue) if base_text is not None else None
    if text is None:
        text = venue_to_yaml(venue)
    backup = copy_aside(path, "venue.yaml.bak")
    atomic_write_text(path, text)
    return text, backup


def copy_aside(path: Path, name: str | None = None) -> Path | None:
    """Copy ``path`` into the private folder (as ``name``, default ``venue.theirs-<UTC time>.yaml``); None if absent."""
    try:
        data = path.read_bytes()
    except FileNotFoundError:
        return None
    stamp = datetime.now(timezone.utc).strftime("%Y%m%dT%H%M%SZ")
    return atomic_write_bytes(private_dir(path.parent) / (name or f"venue.theirs-{stamp}.yaml"), data)
