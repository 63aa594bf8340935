"""The authoring toolkit's errors: every one is an :class:`runtime.errors.AriannaError`.

The command line prints them as ``arianna: error: <where>: <what> (<hint>)`` and exits 2; the TUI
shows them in a notification and keeps the venue as it was.
"""

from __future__ import annotations

from runtime.errors import AriannaError

__all__ = ["AuthoringError", "EditError", "DiskConflictError", "DiskWriteError", "GeoJsonError", "MarkerSheetError",
           "disk_error"]


class AuthoringError(AriannaError):
    """Base of the authoring toolkit's errors."""


class EditError(AuthoringError):
    """An edit that cannot be applied (unknown id, a node connected to itself, a bad number)."""


class DiskConflictError(AuthoringError):
    """``venue.yaml`` changed on disk since it was opened; saving would overwrite someone's work."""


class DiskWriteError(AuthoringError):
    """A file could not be written: the disk is full, the folder is read-only, a name is too long."""


def disk_error(exc: OSError, what: str, path: object) -> DiskWriteError:
    """A :class:`DiskWriteError` saying what could not be written, where, why and what to do."""
    from runtime.errors import os_error_hint

    return DiskWriteError(f"cannot write {what}: {exc.strerror or exc}",
                          where=str(exc.filename if exc.filename is not None else path), hint=os_error_hint(exc))


class GeoJsonError(AuthoringError):
    """A GeoJSON file that cannot be imported (not JSON, wrong structure, too large)."""


class MarkerSheetError(AuthoringError):
    """Marker sheets cannot be made (no landmarks, unknown dictionary, bad output name)."""
