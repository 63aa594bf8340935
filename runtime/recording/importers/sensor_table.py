"""One per-sensor CSV of a phone app (Sensor Logger, phyphox): named header, one time column, values.

The header names are mapped to keys (``"t"``, ``"x"``, ``"y"``, ``"z"``, ...) by a function the
importer gives, so that each app's spelling is handled in one place. The delimiter is sniffed
from the header (``,``, ``;`` or tab; with ``;`` or tab a decimal comma is accepted, as phyphox
writes for some locales). Rows follow the same drop rules as everywhere: a non-finite or
non-numeric used value, a wrong field count, a time that does not increase -> dropped, counted,
first line remembered.
"""

from __future__ import annotations

import zipfile
from collections.abc import Callable
from dataclasses import dataclass
from typing import BinaryIO

import numpy as np

from runtime.errors import RecordingError
from runtime.recording import rows as R

__all__ = ["SensorTable", "read_sensor_table"]


@dataclass
class SensorTable:
    """The valid rows of one sensor CSV.

    Attributes:
        label: where it came from (for messages).
        t_raw: the time column as read (exact ints when the file has ints, e.g. epoch ns).
        values: key -> float array, one value per kept row.
        drops: what was dropped.
        header: the header names.
        time_key: which key was used as the time column.
    """

    label: str
    t_raw: list[int | float]
    values: dict[str, np.ndarray]
    drops: R.DropCounter
    header: list[str]
    time_key: str = "t"

    def __len__(self) -> int:
        return len(self.t_raw)

    def xyz(self, keys: tuple[str, str, str] = ("x", "y", "z")) -> np.ndarray:
        """(N, 3) array of three value columns."""
        return np.column_stack([self.values[k] for k in keys]) if len(self) else np.zeros((0, 3))


def _sniff(header_text: str) -> str:
    counts = {d: header_text.count(d) for d in (",", ";", "\t")}
    return max(counts, key=lambda d: counts[d]) if max(counts.values()) else ","


def read_sensor_table(
    fh: BinaryIO,
    label: str,
    classify: Callable[[str], str | None],
    required: tuple[str, ...],
    time_key: str | tuple[str, ...] = "t",
) -> SensorTable:
    """Read one sensor CSV.

    Args:
        fh: binary file handle (a folder file or a zip member).
        label: name for messages.
        classify: header name -> key, or None for columns to ignore.
        required: value keys that must be in the header.
        time_key: the key of the time column, or alternatives tried in order.

    Raises:
        RecordingError: no header, a header without a required column, an over-long line,
            or a zip member that fails its checksum.
    """
    lines = R.iter_lines(fh, where=label, refuse_long=True)
    try:
        first = next(lines, None)
        if first is None or first.binary or not first.text.strip():
            raise RecordingError("empty or not a text CSV (expected a header line)", where=label)
        delimiter = _sniff(first.text)
        header = R.split_header(first.text, delimiter)
        index: dict[str, int] = {}
        for i, name in enumerate(header):
            key = classify(name)
            if key is not None and key in index:
                raise RecordingError(
                    f"columns {index[key] + 1} ({header[index[key]]!r}) and {i + 1} ({name!r}) are both read as "
                    f"{key!r}; which one is meant is not known", where=f"{label}:1",
                    hint="remove one of them from the export (they may differ in units)")
            if key is not None:
                index[key] = i
        alternatives = (time_key,) if isinstance(time_key, str) else tuple(time_key)
        chosen = next((k for k in alternatives if k in index), None)
        missing = [k for k in required if k not in index] + ([] if chosen else [" or ".join(alternatives)])
        if missing:
            raise RecordingError(
                f"header {first.text[:120]!r} has no column for {', '.join(missing)}", where=f"{label}:1",
                hint="is this the right file of the export?",
            )
        return _read_rows(lines, label, header, index, delimiter, chosen)
    except (zipfile.BadZipFile, EOFError, OSError) as exc:
        raise RecordingError(f"cannot read: {exc}", where=label) from exc


def _read_rows(lines, label: str, header: list[str], index: dict[str, int], delimiter: str,
               time_key: str) -> SensorTable:
    drops = R.DropCounter(label)
    decimal_comma = delimiter != ","
    keys = [k for k in index if k != time_key]
    cols = [index[k] for k in keys]
    t_raw: list[int | float] = []
    vals: list[list[float]] = []
    for line in lines:
        if line.binary:
            drops.drop(R.BINARY, line.number)
            continue
        if not line.text.strip():
            continue
        fields = line.text.split(delimiter)
        bad = R.TRUNCATED if line.last_unterminated else R.NON_NUMERIC
        if len(fields) != len(header):
            drops.drop(R.TRUNCATED if line.last_unterminated else R.FIELD_COUNT, line.number)
            continue
        t_text = fields[index[time_key]]
        t = R.parse_time(t_text.replace(",", ".") if decimal_comma else t_text)
        v = R.parse_floats([fields[i] for i in cols], decimal_comma=decimal_comma)
        if t is None or v is None:
            drops.drop(bad, line.number)
            continue
        if len(t_raw) >= 2 and R.lone_jump(t_raw[-2], t_raw[-1], t):
            t_raw.pop()  # a lone far-future timestamp, not every row after it
            vals.pop()
            drops.drop(R.TIME_JUMP, line.number - 1)
        if t_raw and t <= t_raw[-1]:
            drops.drop(R.TIME_ORDER, line.number)
            continue
        t_raw.append(t)
        vals.append(v)
    arr = np.asarray(vals, dtype=float).reshape(len(vals), len(keys))
    return SensorTable(label, t_raw, {k: arr[:, j] for j, k in enumerate(keys)}, drops, header, time_key)
