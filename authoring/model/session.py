"""The open venue: edits with undo/redo, save with the on-disk change guard, autosave and recovery.

Pure Python (no Textual), driven by the TUI and by unit tests alike.

* **History**: venues are frozen values, so the history is a stack of ``(label, venue)``; undo
  pops one, redo pushes it back; a new edit clears the redo stack.
* **Dirty**: the venue differs from the one last saved or loaded (value equality; ``source`` and
  ``lines`` do not count).
* **On-disk guard**: the SHA-256 of ``venue.yaml`` is kept from open/save; if the file on disk
  no longer matches, :meth:`EditSession.save` raises :class:`DiskConflictError` instead of
  overwriting. The user then reloads (an undoable edit, nothing lost), or keeps theirs: their
  file is copied to ``.arianna/venue.theirs-<UTC time>.yaml`` and ours is saved.
* **Saving** patches the author's own text (see :mod:`authoring.model.saving`): only what
  changed changes; the previous file is kept as ``.arianna/venue.yaml.bak``.
* **Autosave**: after every edit the venue is written atomically to its own
  ``.autosave/venue.<token>.yaml`` (one per editor process, so that two editors on one folder
  never remove each other's); the live editor holds an ``flock`` on ``venue.<token>.lock`` beside
  it, which the kernel drops when the process dies. A clean save or quit removes the editor's own
  autosave. When an editor starts, every autosave whose lock is free (its editor crashed or was
  killed) and that differs from ``venue.yaml`` is offered for restore, newest first.
* **Disk trouble**: a folder that cannot be written opens read-only (:attr:`EditSession.read_only`,
  with the reason); a failed save raises :class:`DiskWriteError` (the edits stay in the editor);
  a failed autosave is reported through :attr:`EditSession.report` and retried at the next edit.
"""

from __future__ import annotations

import fcntl
import hashlib
import os
import re
import secrets
import tempfile
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path
from typing import Any

from authoring.errors import DiskConflictError, DiskWriteError, EditError, disk_error
from runtime.errors import Problem, VenueError
from runtime.fsio import atomic_write_text
from runtime.venue.loader import read_venue
from runtime.venue.model import Venue
from runtime.venue.validate import validate_venue
from runtime.venue.writer import venue_to_yaml
from authoring.model.saving import copy_aside, venue_text, write_venue

__all__ = ["VENUE_FILE", "AUTOSAVE_DIR", "EditSession", "open_session", "new_venue_id"]

VENUE_FILE = "venue.yaml"
AUTOSAVE_DIR = ".autosave"
HISTORY_LIMIT = 500  # [edits] kept for undo


def new_venue_id(folder: Path) -> str:
    """A venue id from a folder name: lower case letters, digits, ``-`` and ``_``."""
    slug = re.sub(r"[^a-z0-9_-]+", "-", folder.resolve().name.lower()).strip("-")
    return slug or "venue"


def _digest(path: Path) -> str | None:
    try:
        return hashlib.sha256(path.read_bytes()).hexdigest()
    except FileNotFoundError:
        return None


def _unwritable(folder: Path) -> str | None:
    """Why nothing can be written in ``folder`` (or the nearest existing parent), or None when it can."""
    target = folder
    while not target.exists() and target != target.parent:
        target = target.parent
    try:
        with tempfile.TemporaryFile(dir=target):
            pass
    except OSError as exc:
        return exc.strerror or str(exc)
    return None


def _lock_is_free(lock: Path) -> bool:
    """True when no live process holds ``lock`` (or it does not exist): its editor has ended."""
    try:
        fd = os.open(lock, os.O_RDONLY)
    except OSError:
        return True
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        return False
    finally:
        os.close(fd)  # closing drops the probe's lock at once
    return True


def _read(path: Path) -> Venue:
    """Load a venue for editing: structural errors refuse, validation errors are for the editor to show."""
    venue, problems = read_venue(path)
    if venue is None:
        errors = [p for p in problems if p.severity == "error"]
        raise VenueError(f"cannot open {path} for editing", errors or problems, hint="fix these lines in a text editor, then open it again")
    return venue


class EditSession:
    """One venue folder opened for editing.

    Attributes:
        folder: the venue folder; ``path`` is its ``venue.yaml``.
        venue: the current state.
        saved: the venue as last loaded from or saved to disk.
        is_new: True when ``venue.yaml`` did not exist when opened.
    """

    def __init__(self, folder: Path, venue: Venue, *, is_new: bool) -> None:
        self.folder = folder
        self.path = folder / VENUE_FILE
        self.venue = venue
        self.saved = venue
        self.is_new = is_new
        self._disk_digest = _digest(self.path)
        self._text = venue_text(self.path)  # the text ``saved`` came from: saves patch it
        self._undo: list[tuple[str, Venue]] = []
        self._redo: list[tuple[str, Venue]] = []
        self._checked: tuple[Venue, list[Problem]] | None = None  # last venue validated, its problems
        self.autosave_enabled = True
        self.level = ""  # a venue with levels: the level new nodes, markers and POIs are put on (the one shown)
        self.last_backup: Path | None = None  # the copy of the previous file made by the last save
        self.read_only: str | None = _unwritable(folder)  # why the folder cannot be written, or None
        self.report: Callable[[str], None] = lambda message: None  # the TUI shows autosave trouble here
        self.autosave_problem: str | None = None  # the last autosave failure, None once one works again
        self._token = f"{os.getpid()}-{secrets.token_hex(4)}"
        self._lock: Any = None  # the open, flock'ed lock file while this editor has an autosave

    # -- history -------------------------------------------------------------------------------
    @property
    def dirty(self) -> bool:
        """True when there are unsaved changes."""
        return self.venue != self.saved

    @property
    def can_undo(self) -> bool:
        return bool(self._undo)

    @property
    def can_redo(self) -> bool:
        return bool(self._redo)

    def apply(self, label: str, edit: Callable[..., Any], *args: Any, **kwargs: Any) -> Any:
        """Run a pure edit ``edit(venue, *args, **kwargs)`` and record it for undo.

        The edit returns a Venue or ``(Venue, value)``; ``value`` (e.g. a new id) is returned.
        An :class:`EditError` leaves the venue and history unchanged.
        """
        result = edit(self.venue, *args, **kwargs)
        new, value = result if isinstance(result, tuple) else (result, None)
        if not isinstance(new, Venue):
            raise EditError(f"edit {label!r} did not return a venue")
        if self.level and new.levels:
            new = _on_level(self.venue, new, self.level)
        if new != self.venue:
            self._undo.append((label, self.venue))
            del self._undo[:-HISTORY_LIMIT]
            self._redo.clear()
            self.venue = new
            self.write_autosave()
        return value

    def undo(self) -> str | None:
        """Undo the last edit; returns its label, or None when there is nothing to undo."""
        if not self._undo:
            return None
        label, previous = self._undo.pop()
        self._redo.append((label, self.venue))
        self.venue = previous
        self.write_autosave()
        return label

    def redo(self) -> str | None:
        """Redo the last undone edit; returns its label, or None."""
        if not self._redo:
            return None
        label, following = self._redo.pop()
        self._undo.append((label, self.venue))
        self.venue = following
        self.write_autosave()
        return label

    def problems(self) -> list[Problem]:
        """Every problem the runtime's validator finds in the current venue, errors first (cached per state)."""
        if self._checked is None or self._checked[0] is not self.venue:
            found = validate_venue(self.venue)
            self._checked = (self.venue, sorted(found, key=lambda p: (p.severity != "error", p.line or 0)))
        return list(self._checked[1])

    # -- disk ------------------------------------------------------------------------------------
    def disk_changed(self) -> bool:
        """True when ``venue.yaml`` on disk differs from what was opened or last saved."""
        return _digest(self.path) != self._disk_digest

    def save(self, *, force: bool = False) -> Path:
        """Save atomically (a patch of the file as opened, the previous one in ``.arianna/``); refuses if the file changed on disk.

        Raises:
            DiskConflictError: the file changed since it was opened (unless ``force``).
        """
        if self.read_only is not None:
            raise DiskWriteError(f"the venue folder is read-only ({self.read_only}): nothing can be saved there",
                                 where=str(self.folder), hint="copy the folder to a writable place and open the copy; "
                                 "your edits stay in this editor until you quit")
        if self.disk_changed() and not force:
            raise DiskConflictError(
                "venue.yaml changed on disk since it was opened",
                where=str(self.path),
                hint="reload it (your edits stay undoable), or keep yours and save theirs as a copy",
            )
        try:
            self.folder.mkdir(parents=True, exist_ok=True)
            self._text, self.last_backup = write_venue(self.path, self._text, self.saved, self.venue)
        except OSError as exc:
            raise disk_error(exc, "venue.yaml (it is unchanged on disk; your edits are still here)", self.path) from None
        self._disk_digest = _digest(self.path)
        self.saved = self.venue
        self.is_new = False
        self.discard_autosave()
        return self.path

    def keep_mine(self) -> Path | None:
        """Copy the changed file on disk to ``.arianna/venue.theirs-<UTC>.yaml``, then save ours; returns the copy."""
        try:
            copy = copy_aside(self.path)
        except OSError as exc:
            raise disk_error(exc, "the copy of their file in .arianna/ (nothing was saved)", self.path) from None
        self.save(force=True)
        return copy

    def reload(self) -> None:
        """Replace the venue with the file on disk, as an undoable edit."""
        theirs = _read(self.path)
        self._disk_digest = _digest(self.path)
        self._text = venue_text(self.path)
        self.saved = theirs
        self.apply("reload from disk", lambda _v: theirs)

    # -- autosave ----------------------------------------------------------------------------
    @property
    def autosave_path(self) -> Path:
        """This editor's own autosave file."""
        return self.folder / AUTOSAVE_DIR / f"venue.{self._token}.yaml"

    def _take_lock(self) -> None:
        if self._lock is not None:
            return
        lock = self.autosave_path.with_suffix(".lock")
        lock.parent.mkdir(parents=True, exist_ok=True)
        fh = open(lock, "a+b")  # noqa: SIM115 - held open (and locked) while the autosave exists
        fcntl.flock(fh.fileno(), fcntl.LOCK_EX)
        self._lock = fh

    def write_autosave(self) -> None:
        """Write the current venue to this editor's autosave (atomically); removes it when clean.

        A failure (disk full, folder gone read-only) never loses the edit, which is in memory: it
        is reported once through :attr:`report` and the next edit tries again.
        """
        if not self.autosave_enabled or self.read_only is not None:
            return
        if not self.dirty:
            self.discard_autosave()
            return
        try:
            self._take_lock()
            atomic_write_text(self.autosave_path, venue_to_yaml(self.venue))
        except OSError as exc:
            problem = str(disk_error(exc, "the autosave (your edits are kept in the editor; save when there is room)",
                                     self.autosave_path))
            if problem != self.autosave_problem:
                self.report(problem)
            self.autosave_problem = problem
            return
        self.autosave_problem = None

    def discard_autosave(self) -> None:
        """Remove this editor's autosave and its lock (after a save, a clean quit, or when clean)."""
        self._remove(self.autosave_path)
        if self._lock is not None:
            self._lock.close()
            self._lock = None

    def _remove(self, autosave: Path) -> None:
        for path in (autosave, autosave.with_suffix(".lock")):
            try:
                path.unlink(missing_ok=True)
            except OSError:
                pass  # a read-only folder: nothing was written there by this editor either
        try:
            autosave.parent.rmdir()
        except OSError:
            pass

    def abandoned_autosaves(self) -> list[tuple[Path, Venue]]:
        """Every autosave of this venue left by an editor that ended without saving, newest first.

        An autosave whose lock a live editor holds is that editor's, and is left alone; one equal to
        the saved venue holds nothing to recover; one that cannot be read is skipped.
        """
        folder = self.folder / AUTOSAVE_DIR
        try:
            files = [p for p in folder.glob("venue*.yaml") if p != self.autosave_path]
            files.sort(key=lambda p: p.stat().st_mtime_ns, reverse=True)
        except OSError:
            return []
        found = []
        for path in files:
            if not _lock_is_free(path.with_suffix(".lock")):
                continue
            try:
                venue = replace(_read(path), source=str(self.path))
            except (VenueError, OSError):
                continue
            if venue != self.saved:
                found.append((path, venue))
        return found

    def recovery(self) -> Venue | None:
        """The newest autosaved venue left by a crash, when it differs from the file; None otherwise."""
        found = self.abandoned_autosaves()
        return found[0][1] if found else None

    def discard_abandoned(self, path: Path | None = None) -> None:
        """Remove one abandoned autosave (``path``), or every one when ``path`` is None."""
        for found, _ in self.abandoned_autosaves():
            if path is None or found == path:
                self._remove(found)

    def restore(self, venue: Venue, path: Path | None = None) -> None:
        """Take the recovered venue as an undoable edit (the saved file is untouched until saving).

        The abandoned autosave it came from (``path``, else the newest) is removed once this
        editor's own autosave holds the venue.
        """
        if path is None:
            found = self.abandoned_autosaves()
            path = next((p for p, v in found if v == venue), None)
        self.apply("restore autosave", lambda _v: venue)
        if path is not None and (self.autosave_problem is None and self.autosave_path.exists()):
            self._remove(path)


def open_session(folder: str | Path) -> EditSession:
    """Open a venue folder (or its venue.yaml) for editing; an empty or missing folder starts a new venue.

    Raises:
        EditError: the folder holds other files but no venue.yaml.
        VenueError: venue.yaml cannot be parsed.
    """
    folder = Path(folder)
    if folder.name == VENUE_FILE:
        folder = folder.parent
    path = folder / VENUE_FILE
    if path.exists():
        return EditSession(folder, _read(path), is_new=False)
    if folder.exists() and not folder.is_dir():
        raise EditError(f"{folder} is a file, not a venue folder", hint="give the folder that holds venue.yaml")
    others = [p.name for p in folder.iterdir() if p.name not in (AUTOSAVE_DIR, "plans", ".arianna")] if folder.exists() else []
    if others:
        raise EditError(
            f"{folder} has files but no {VENUE_FILE}",
            hint="give an empty or new folder to start a venue, or the folder that holds venue.yaml",
        )
    name = folder.resolve().name
    return EditSession(folder, Venue(id=new_venue_id(folder), name=name, source=str(path)), is_new=True)


def _on_level(old: Venue, new: Venue, level: str) -> Venue:
    """``new`` with every node, marker and free-standing POI that ``old`` did not have, and that names
    no level, put on ``level`` (what an author adds while a level is shown is on that level)."""
    from dataclasses import replace

    changes = {}
    for section in ("nodes", "landmarks", "pois"):
        before = {el.id for el in getattr(old, section)}
        items = getattr(new, section)
        fixed = tuple(replace(el, level=level) if el.id not in before and not el.level
                      and not (section == "pois" and el.edge) else el for el in items)
        if fixed != items:
            changes[section] = fixed
    nodes = {n.id: n for n in changes.get("nodes", new.nodes)}
    pois = changes.get("pois", new.pois)
    placed = tuple(replace(p, level=nodes[new.edge(p.edge).from_node].level) if p.edge and not p.level
                   and p.edge in {e.id for e in new.edges} and new.edge(p.edge).from_node in nodes else p for p in pois)
    if placed != new.pois:
        changes["pois"] = placed
    return replace(new, **changes) if changes else new
