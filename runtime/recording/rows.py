"""Line-level CSV reading shared by the recording reader and the importers.

Text files from phones and from other people's data sets are read defensively: bytes are read
line by line with a length cap (a binary file or a file without newlines never lands in memory
whole), decoded as UTF-8 with replacement, split on a delimiter and converted to floats. A row that
cannot be used is *dropped and counted* by reason, with the line number of the first occurrence,
so that the user hears e.g.::

    imu.csv: 12 rows dropped: 7 with NaN/non-numeric values (first at line 1045),
    5 with time going backwards or repeating (first at line 2002)

Nothing here raises for a bad data row; only an unreadable file or an over-long line in a file
that must be refused (``refuse_long=True``) raises :class:`~runtime.errors.RecordingError`.
"""

from __future__ import annotations

import math
import os
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import BinaryIO

from runtime.errors import RecordingError

__all__ = [
    "MAX_LINE_CHARS",
    "MAX_INPUT_BYTES",
    "DropCounter",
    "Line",
    "iter_lines",
    "parse_floats",
    "parse_time",
    "check_size",
    "split_header",
    "repeated_names",
    "open_binary",
]

MAX_LINE_CHARS = 10_000  # [chars] longest line accepted in any CSV
MAX_INPUT_BYTES = 2 * 1024**3  # [bytes] largest input file accepted by default (2 GiB)

# drop reasons, in the order they are reported
NON_NUMERIC = "with NaN/non-numeric values"
FIELD_COUNT = "with the wrong number of fields"
TIME_ORDER = "with time going backwards or repeating"
TIME_JUMP = "with a lone timestamp far ahead of the rows around it (a clock glitch)"
JUMP_S = 1.0  # [s] a forward step this large is held until the next row shows whether it was a glitch
ZERO_TIME = "with a zero timestamp"
ZERO_ACCEL = "with an all-zero accelerometer (sensor not started)"
TOO_LONG = f"longer than {MAX_LINE_CHARS} characters"
TRUNCATED = "cut short at the end of the file (truncated last line)"
BINARY = "with binary (non-text) bytes"
MISSING_FRAME = "listing a frame file that does not exist"
UNREADABLE = "that could not be decoded"


@dataclass
class DropCounter:
    """Counts dropped rows per reason and remembers the first line number of each.

    Attributes:
        label: file name used in messages, e.g. ``"imu.csv"``.
        unit: what is counted ("rows", "frames").
    """

    label: str
    unit: str = "rows"
    counts: dict[str, int] = field(default_factory=dict)
    first_line: dict[str, int] = field(default_factory=dict)

    def drop(self, reason: str, line: int) -> None:
        """Count one dropped row for ``reason`` found at 1-based ``line``."""
        self.counts[reason] = self.counts.get(reason, 0) + 1
        self.first_line.setdefault(reason, line)

    @property
    def total(self) -> int:
        """Number of rows dropped for any reason."""
        return sum(self.counts.values())

    def reset(self) -> None:
        """Forget every count (a new pass over the file starts)."""
        self.counts.clear()
        self.first_line.clear()

    def message(self) -> str | None:
        """The one-line summary, or None when nothing was dropped."""
        if not self.counts:
            return None
        parts = [
            f"{n} {reason} (first at line {self.first_line[reason]})"
            for reason, n in sorted(self.counts.items(), key=lambda kv: self.first_line[kv[0]])
        ]
        noun = self.unit if self.total != 1 else self.unit.rstrip("s")
        return f"{self.label}: {self.total} {noun} dropped: " + ", ".join(parts)

    def as_dict(self) -> dict[str, int]:
        """Reason -> count, for JSON summaries."""
        return dict(self.counts)


def lone_jump(before: float, jumped: float, t: float, min_jump: float = 0.0) -> bool:
    """True when ``jumped`` was a lone sample far in the future: the next time ``t`` came back below it.

    One glitched timestamp (t = 1e9 on one line) must cost that one row, not every row after it
    as "going backwards". ``before`` is the last time kept before the jump; the jump must be over
    ``min_jump`` and ten times the step from ``before`` to ``t`` (so that, in any unit, two rows
    merely swapped are not taken for a glitch).
    """
    if not (math.isfinite(before) and before < t < jumped):
        return False
    return jumped - before > max(min_jump, 10 * (t - before))


@dataclass(frozen=True, slots=True)
class Line:
    """One physical line of a text file.

    Attributes:
        number: 1-based line number.
        text: decoded text without the line ending ("" for a too-long line).
        too_long: the line exceeded :data:`MAX_LINE_CHARS` (its text is not kept).
        last_unterminated: this is the last line and it has no newline (maybe truncated).
        binary: the raw bytes held NUL or undecodable bytes.
    """

    number: int
    text: str
    too_long: bool = False
    last_unterminated: bool = False
    binary: bool = False


def check_size(path: Path, max_bytes: int = MAX_INPUT_BYTES) -> int:
    """Refuse a file bigger than ``max_bytes``; returns its size [bytes]."""
    try:
        size = path.stat().st_size
    except OSError as exc:
        raise RecordingError(f"cannot read the file: {exc.strerror}", where=str(path)) from exc
    if size > max_bytes:
        raise RecordingError(
            f"file is {size / 1e6:.0f} MB, over the limit of {max_bytes / 1e6:.0f} MB",
            where=str(path),
            hint="split it, or raise the limit (arianna import --max-mb)",
        )
    return size


def iter_lines(
    fh: BinaryIO, *, where: str, refuse_long: bool = False, max_chars: int = MAX_LINE_CHARS
) -> Iterator[Line]:
    """Yield the lines of a binary file handle, never holding more than one capped line.

    Args:
        fh: file opened in binary mode.
        where: name for error messages.
        refuse_long: raise RecordingError on a line over ``max_chars`` instead of flagging it.
        max_chars: longest accepted line [bytes, ~chars].
    """
    number = 0
    while True:
        raw = fh.readline(max_chars + 1)
        if not raw:
            return
        number += 1
        if len(raw) > max_chars and not raw.endswith(b"\n"):
            if refuse_long:
                raise RecordingError(
                    f"line {number} is longer than {max_chars} characters",
                    where=where,
                    hint="this does not look like a sensor CSV; check the file and the --columns map",
                )
            while raw and not raw.endswith(b"\n"):  # skip the rest of the long line
                raw = fh.readline(max_chars + 1)
            yield Line(number, "", too_long=True)
            continue
        unterminated = not raw.endswith(b"\n")
        body = raw.rstrip(b"\r\n")
        binary = b"\x00" in body
        try:
            text = body.decode("utf-8")
        except UnicodeDecodeError:
            text, binary = body.decode("utf-8", errors="replace"), True
        yield Line(number, text, last_unterminated=unterminated, binary=binary)


def split_header(text: str, delimiter: str = ",") -> list[str]:
    """Header names: split (a quoted name may hold the delimiter), strip whitespace, quotes and a BOM."""
    import csv

    text = text.lstrip("\ufeff")
    try:
        names = next(csv.reader([text], delimiter=delimiter, skipinitialspace=True), [])
    except csv.Error:
        names = text.split(delimiter)
    if not names:
        names = [""]
    return [name.strip().strip('"').strip("'").strip() for name in names]


def repeated_names(names: list[str], wanted: object) -> str | None:
    """A message for the first name of ``wanted`` that the header gives twice, or None."""
    first: dict[str, int] = {}
    for i, name in enumerate(names):
        if name in wanted:  # type: ignore[operator]
            if name in first:
                return (f"column {name!r} is given twice (columns {first[name] + 1} and {i + 1}); "
                        "keep one, or rename the other")
            first[name] = i
    return None


def parse_floats(fields: list[str], decimal_comma: bool = False) -> list[float] | None:
    """Convert fields to finite floats; None when any is empty, non-numeric, NaN or infinite."""
    out = []
    for f in fields:
        s = f.strip().strip('"')
        if decimal_comma:
            s = s.replace(",", ".")
        try:
            v = float(s)
        except ValueError:
            return None
        if not math.isfinite(v):
            return None
        out.append(v)
    return out


def parse_time(text: str) -> int | float | None:
    """A timestamp field: an exact int when it is one (epoch nanoseconds exceed float precision), else a finite float."""
    s = text.strip().strip('"')
    try:
        return int(s)
    except ValueError:
        v = parse_floats([s])
        return v[0] if v else None


def open_binary(path: Path, *, where: str | None = None) -> BinaryIO:
    """Open a file for reading, turning OS errors into RecordingError."""
    try:
        return open(path, "rb")  # noqa: SIM115 - caller closes
    except OSError as exc:
        raise RecordingError(f"cannot open: {exc.strerror or exc}", where=where or os.fspath(path)) from exc
