"""A header-checked numeric CSV of a recording (``imu.csv``, ``frames.csv``, ``truth.csv``), streamed.

The header is checked when the table is opened (bad headers are fatal, reported by the caller in
one message with everything else). Rows are read lazily, one line at a time; a row is kept when
its required columns are finite numbers, it has as many fields as the header, and its time (the
first required column) is strictly after the last kept row's time; a row that jumps more than
:data:`~runtime.recording.rows.JUMP_S` ahead is held for one row, and dropped as a clock glitch
when the next row's time comes back between the two. Optional columns (the
magnetometer) may be empty or non-numeric: they become NaN and the row is kept.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from pathlib import Path

from runtime.errors import RecordingError
from runtime.recording import rows as R

__all__ = ["Table", "read_tail_time"]


class Table:
    """One CSV file with named columns.

    Args:
        path: the file.
        required: column names that must be in the header; the first one is the time [s].
        optional: column names that may be in the header.

    Attributes:
        errors: fatal problems found in the header (empty when it is fine).
        columns: the header names as found.
        has: which optional columns are present.
    """

    def __init__(self, path: Path, required: tuple[str, ...], optional: tuple[str, ...] = ()) -> None:
        self.path = path
        self.label = path.name
        self.required = required
        self.optional = optional
        self.errors: list[str] = []
        self.columns: list[str] = []
        self.index: dict[str, int] = {}
        self.unknown: list[str] = []
        self._read_header()

    def _read_header(self) -> None:
        try:
            with open(self.path, "rb") as fh:
                first = next(R.iter_lines(fh, where=self.label), None)
        except OSError as exc:
            self.errors.append(f"{self.label}: cannot be read ({exc.strerror or exc})")
            return
        expected = ",".join(self.required)
        if first is None or not first.text.strip():
            self.errors.append(f"{self.label}: empty file (expected a header line '{expected}')")
            return
        if first.binary or first.too_long:
            self.errors.append(f"{self.label}: line 1 is not a text CSV header (expected '{expected}')")
            return
        self.columns = [c.lower() for c in R.split_header(first.text)]
        repeated = R.repeated_names(self.columns, {*self.required, *self.optional})
        if repeated:
            self.errors.append(f"{self.label}: line 1: {repeated}")
        for i, name in enumerate(self.columns):
            self.index.setdefault(name, i)
        missing = [c for c in self.required if c not in self.index]
        if missing:
            self.errors.append(
                f"{self.label}: line 1: bad header {first.text[:80]!r}: missing column(s) "
                f"{', '.join(missing)} (expected '{expected}')"
            )
        self.unknown = [c for c in self.columns if c not in self.required and c not in self.optional]

    @property
    def has(self) -> set[str]:
        """Optional columns present in the header."""
        return {c for c in self.optional if c in self.index}

    def rows(self, counter: R.DropCounter) -> Iterator[tuple[int, list[float]]]:
        """Yield ``(line_number, values)`` of valid rows: required then present optional columns.

        Dropped rows are counted into ``counter`` (which is reset first).
        """
        counter.reset()
        req = [self.index[c] for c in self.required]
        opt = [self.index[c] for c in self.optional if c in self.index]
        n_fields = len(self.columns)
        last_t = -math.inf
        try:
            fh = open(self.path, "rb")  # noqa: SIM115 - closed below
        except OSError as exc:
            raise RecordingError(f"cannot be read any more ({exc.strerror or exc})", where=str(self.path)) from exc
        pending: tuple[int, list[float]] | None = None  # a row far ahead of the last, until the next one shows
        with fh:
            lines = R.iter_lines(fh, where=self.label)
            next(lines, None)  # header
            for line in lines:
                values = self._parse(line, req, opt, n_fields, counter)
                if values is None:
                    continue
                if pending is not None:
                    if R.lone_jump(last_t, pending[1][0], values[0], R.JUMP_S):
                        counter.drop(R.TIME_JUMP, pending[0])
                    else:
                        last_t = pending[1][0]
                        yield pending
                    pending = None
                if values[0] <= last_t:
                    counter.drop(R.TIME_ORDER, line.number)
                    continue
                if math.isfinite(last_t) and values[0] - last_t > R.JUMP_S:
                    pending = (line.number, values)
                    continue
                last_t = values[0]
                yield line.number, values
            if pending is not None:
                yield pending

    @staticmethod
    def _parse(
        line: R.Line, req: list[int], opt: list[int], n_fields: int, counter: R.DropCounter
    ) -> list[float] | None:
        if line.too_long:
            counter.drop(R.TOO_LONG, line.number)
            return None
        if line.binary:
            counter.drop(R.BINARY, line.number)
            return None
        if not line.text.strip():
            return None  # blank line: nothing lost
        fields = line.text.split(",")
        if len(fields) != n_fields:
            counter.drop(R.TRUNCATED if line.last_unterminated else R.FIELD_COUNT, line.number)
            return None
        values = R.parse_floats([fields[i] for i in req])
        if values is None:
            counter.drop(R.TRUNCATED if line.last_unterminated else R.NON_NUMERIC, line.number)
            return None
        for i in opt:
            v = R.parse_floats([fields[i]])
            values.append(v[0] if v else math.nan)
        return values


def read_tail_time(path: Path, n_fields: int, tail_bytes: int = 65536) -> float | None:
    """Time (first column) of the last complete parseable row, reading only the end of the file."""
    try:
        with open(path, "rb") as fh:
            fh.seek(0, 2)
            size = fh.tell()
            fh.seek(max(0, size - tail_bytes))
            chunk = fh.read()
    except OSError:
        return None
    # the first line of the chunk is the header or a partial line: skip it
    for raw in reversed(chunk.splitlines()[1:]):
        fields = raw.split(b",")
        if len(fields) != n_fields:
            continue
        try:
            v = float(fields[0])
        except ValueError:
            continue
        if math.isfinite(v):
            return v
    return None
