"""Text for a terminal: control and bidirectional-override characters escaped.

Venue names, descriptions, QR payloads and file contents come from outside. Printed raw, an ESC
starts a terminal escape sequence (retitle the window, move the cursor, hide text), a BEL rings,
and U+202E (RIGHT-TO-LEFT OVERRIDE) makes ``exit_1`` read as ``1_tixe``. Every such character is
shown as its ``\\uXXXX`` escape instead: readable, copyable, and inside a JSON string the very
same character, so ``--json`` output stays valid and means the same. Line feeds and tabs are
kept (they are the output's own layout).

>>> escape_controls("Caf\\u00e9 \\x1b[2J\\u202eevil\\n")
'Café \\\\u001b[2J\\\\u202eevil\\n'
"""

from __future__ import annotations

import io
import re
from typing import TextIO

__all__ = ["escape_controls", "SafeTextStream", "install"]

#: C0 controls but tab and line feed, DEL and C1 controls, the bidi embeddings, overrides,
#: isolates and marks, and the line/paragraph separators
_UNSAFE = re.compile("[\x00-\x08\x0b-\x1f\x7f-\x9f\u061c\u200e\u200f\u2028\u2029\u202a-\u202e\u2066-\u2069]")


def escape_controls(text: str) -> str:
    """``text`` with every control or bidi character replaced by its ``\\uXXXX`` escape."""
    return _UNSAFE.sub(lambda m: f"\\u{ord(m.group()):04x}", text)


class SafeTextStream(io.TextIOBase):
    """A text stream that escapes control and bidi characters before passing text on."""

    def __init__(self, inner: TextIO) -> None:
        super().__init__()
        self.inner = inner

    def write(self, text: str) -> int:
        self.inner.write(escape_controls(text))
        return len(text)

    def flush(self) -> None:
        self.inner.flush()

    def isatty(self) -> bool:
        return self.inner.isatty()

    def fileno(self) -> int:
        return self.inner.fileno()

    def writable(self) -> bool:
        return True

    @property
    def encoding(self) -> str:  # type: ignore[override]
        return getattr(self.inner, "encoding", "utf-8")

    @property
    def errors(self) -> str | None:  # type: ignore[override]
        return getattr(self.inner, "errors", None)


def install(stdout: TextIO, stderr: TextIO) -> tuple[TextIO, TextIO]:
    """Wrapped stdout and stderr for a command's printed output (not for a full-screen TUI)."""
    wrap = (lambda s: s if isinstance(s, SafeTextStream) else SafeTextStream(s))
    return wrap(stdout), wrap(stderr)
