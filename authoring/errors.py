"""The authoring toolkit's errors: every one is an :class:`runtime.errors.AriannaError`.

The command line prints them as ``arianna: error: <where>: <what> (<hint>)`` and exits 2; the TUI
shows them in a notification and keeps the venue as it was.
"""

from __future__ import annotations

from runtime.errors import AriannaError

__all__ = ["AuthoringError", "EditError", "DiskConflictError", "GeoJsonError", "MarkerSheetError"]


class AuthoringError(AriannaError):
    """Base of the authoring toolkit's errors."""


class EditError(AuthoringError):
    """An edit that cannot be applied (unknown id, a node connected to itself, a bad number)."""


class DiskConflictError(AuthoringError):
    """``venue.yaml`` changed on disk since it was opened; saving would overwrite someone's work."""


class GeoJsonError(AuthoringError):
    """A GeoJSON file that cannot be imported (not JSON, wrong structure, too large)."""


class MarkerSheetError(AuthoringError):
    """Marker sheets cannot be made (no landmarks, unknown dictionary, bad output name)."""
