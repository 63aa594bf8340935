"""The runtime's one exception hierarchy.

Every user-facing error says what was wrong, where (file, line, element id) and what to do.
The command line maps :class:`AriannaError` to exit code 2 (bad usage or unreadable input);
validation problems that were found by work that ran are reported and give exit code 1.
"""

from __future__ import annotations

import errno
from dataclasses import dataclass

__all__ = [
    "AriannaError",
    "UsageError",
    "VenueError",
    "Problem",
    "RecordingError",
    "VisionError",
    "FileAccessError",
    "os_error_hint",
    "file_access_error",
]


class AriannaError(Exception):
    """Base of every error the project raises on purpose.

    Args:
        message: what was wrong.
        where: the file (and line, element id) it was found in, if any.
        hint: what the user can do about it.
    """

    def __init__(self, message: str, *, where: str | None = None, hint: str | None = None) -> None:
        self.message = message
        self.where = where
        self.hint = hint
        super().__init__(self.__str__())

    def __str__(self) -> str:
        text = f"{self.where}: {self.message}" if self.where else self.message
        if self.hint:
            text += f" ({self.hint})"
        return text


class UsageError(AriannaError):
    """The command was called wrongly (unknown option value, missing argument)."""


@dataclass(frozen=True)
class Problem:
    """One validation finding.

    Attributes:
        severity: ``"error"`` or ``"warning"``.
        file: path of the file the problem is in.
        line: 1-based line number in that file, or ``None`` when it has no line.
        element: id of the element concerned (node, edge, landmark, poi), or a key path.
        message: what is wrong and how to fix it.
        code: a short stable rule name, e.g. ``"duplicate-id"``.
    """

    severity: str
    file: str
    line: int | None
    element: str
    message: str
    code: str

    def __str__(self) -> str:
        loc = f"{self.file}:{self.line}" if self.line is not None else self.file
        tag = f"[{self.element}] " if self.element and self.element != "(file)" else ""  # the file itself: loc says it
        return f"{loc}: {self.severity}: {tag}{self.message} ({self.code})"


class VenueError(AriannaError):
    """A venue could not be loaded; ``problems`` lists every problem found in one pass."""

    def __init__(self, message: str, problems: list[Problem] | tuple[Problem, ...] = (), **kw: str | None) -> None:
        self.problems = tuple(problems)
        super().__init__(message, **kw)

    def __str__(self) -> str:
        head = super().__str__()
        if not self.problems:
            return head
        return head + "\n" + "\n".join(str(p) for p in self.problems)


class RecordingError(AriannaError):
    """A recording (or a phone export being imported) is unreadable or inconsistent."""


class VisionError(AriannaError):
    """An image or video given to the vision stage could not be read."""


class FileAccessError(AriannaError):
    """A file or folder could not be read or written (disk full, read-only, no permission, bad name)."""


_OS_HINTS = {
    errno.ENOSPC: "the disk is full: free some space (or write somewhere else) and try again",
    errno.EDQUOT: "the disk quota is used up: free some space and try again",
    errno.EROFS: "that disk is mounted read-only: write to a writable place instead",
    errno.EACCES: "you may not write or read there: check the permissions, or use another place",
    errno.EPERM: "you may not write or read there: check the permissions, or use another place",
    errno.ENAMETOOLONG: "a file name is too long for the file system: give a shorter one",
    errno.ENOENT: "check the path",
    errno.ENOTDIR: "a part of the path is a file, not a folder: check the path",
    errno.EISDIR: "the path is a folder: give a file name",
    errno.EEXIST: "something is already there: remove it or choose another name",
}


def os_error_hint(exc: OSError) -> str:
    """What the user can do about an OS error, by its errno."""
    return _OS_HINTS.get(exc.errno or 0, "check the disk and the path, then try again")


def file_access_error(exc: OSError, what: str = "") -> FileAccessError:
    """An OS error as a user-facing error: what could not be done, where, why, what to do."""
    where = exc.filename if exc.filename is not None else None
    why = exc.strerror or str(exc)
    message = f"cannot {what}: {why}" if what else why
    if exc.filename2 is not None:
        message += f" (with {exc.filename2})"
    return FileAccessError(message, where=None if where is None else str(where), hint=os_error_hint(exc))
