"""Generic CSV of IMU data with a column map, e.g. the Oxford step counter files.

The column map names each input column from a fixed vocabulary:

* time: ``t_ns``, ``t_ms`` or ``t_s`` (at most one); times are made relative to the first valid
  row (nanosecond integers are subtracted exactly before scaling). Without a time column the
  rate must be given: row ``k`` (counting every data row, dropped or not) is at ``k / rate_hz``;
* sensors: ``ax ay az`` [m/s^2, gravity included], ``gx gy gz`` [rad/s], ``mx my mz`` [uT], each
  triple complete or absent;
* ``_`` or ``skip``: ignore the column; any other lower-case word names a column that is ignored
  unless listed in ``keep`` (then it is stored in ``extra.csv``).

Units and time are checked against the data, not assumed: the median rate must be a phone's
10-1000 Hz, else the import stops (exit 2) naming the time column, the rate found and the unit
that would fit (nanosecond times read as ``t_s`` give ~1e-7 Hz: use ``t_ns``); the median ``|a|``
decides m/s^2 from g (~9.8 or ~1: a file in g is converted, with a note). With ``header=True`` a
first line made only of numbers is data, not a header (a note says so).

A row is dropped (and counted, with the line of the first one) when a used field is empty,
non-numeric, NaN or infinite, when its timestamp is 0 or its accelerometer reads exactly 0 on all
axes (a sensor that has not started: no real accelerometer reads 0 with gravity), when its field
count differs from the file's, or when its time does not increase. A sensor the file lacks is
written as zeros and listed in ``meta.extra["missing"]`` (so ``imu.csv`` never holds NaN).
"""

from __future__ import annotations

import itertools
import os
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from runtime.errors import RecordingError, UsageError
from runtime.recording import rows as R
from runtime.recording.importers.common import (ImportReport, ImuArrays, acc_scale_from_gravity, check_out,
                                                check_rate, write_recording)
from runtime.recording.meta import RecordingMeta
from runtime.values import ImuSample

__all__ = ["ColumnMap", "parse_column_map", "read_csv_arrays", "read_csv_imu", "import_csv", "TIME_SCALES"]

TIME_SCALES = {"t_ns": 1e-9, "t_ms": 1e-3, "t_s": 1.0}  # [s per unit]
_TRIPLES = {"acc": ("ax", "ay", "az"), "gyro": ("gx", "gy", "gz"), "mag": ("mx", "my", "mz")}
_SKIP = {"_", "skip"}
_LABEL = re.compile(r"^[a-z][a-z0-9_]*$")


@dataclass(frozen=True)
class ColumnMap:
    """Column positions of a CSV (0-based).

    Attributes:
        time: (index, seconds per unit) of the time column, or None.
        acc, gyro, mag: indices of the x, y, z columns, or None.
        extra: kept column name -> index.
        width: number of columns the map describes.
    """

    time: tuple[int, float] | None
    acc: tuple[int, int, int] | None
    gyro: tuple[int, int, int] | None
    mag: tuple[int, int, int] | None
    extra: dict[str, int]
    width: int


def parse_column_map(columns: list[str], keep: tuple[str, ...] | list[str] = ()) -> ColumnMap:
    """Check a column map against the vocabulary; raises UsageError with every mistake."""
    names = [c.strip().lower() for c in columns]
    errors: list[str] = []
    seen: dict[str, int] = {}
    for i, name in enumerate(names):
        if name in _SKIP:
            continue
        if not _LABEL.match(name):
            errors.append(f"column {i + 1} name {columns[i]!r} is not a word (use _ to skip a column)")
        elif name in seen:
            errors.append(f"column name {name!r} is used twice (columns {seen[name] + 1} and {i + 1})")
        seen.setdefault(name, i)
    times = [n for n in TIME_SCALES if n in seen]
    if len(times) > 1:
        errors.append(f"more than one time column: {', '.join(times)}")
    triples: dict[str, tuple[int, int, int] | None] = {}
    for key, axes in _TRIPLES.items():
        present = [a for a in axes if a in seen]
        if present and len(present) < 3:
            errors.append(f"{', '.join(present)} given without {', '.join(a for a in axes if a not in seen)}: "
                          f"a sensor needs all three axes")
        triples[key] = tuple(seen[a] for a in axes) if len(present) == 3 else None  # type: ignore[assignment]
    if triples["acc"] is None and triples["gyro"] is None:
        errors.append("the map has neither ax,ay,az nor gx,gy,gz")
    bad_keep = [k for k in keep if k.strip().lower() not in seen]
    if bad_keep:
        errors.append(f"--keep names {', '.join(bad_keep)} not in the column map {','.join(names)}")
    if errors:
        raise UsageError("bad column map: " + "; ".join(errors),
                         hint="vocabulary: t_ns t_ms t_s ax ay az gx gy gz mx my mz, _ to skip, other words to --keep")
    return ColumnMap(
        time=(seen[times[0]], TIME_SCALES[times[0]]) if times else None,
        acc=triples["acc"], gyro=triples["gyro"], mag=triples["mag"],
        extra={k.strip().lower(): seen[k.strip().lower()] for k in keep}, width=len(names),
    )


class _Rows:
    """Accumulates valid rows of a CSV."""

    def __init__(self, cmap: ColumnMap) -> None:
        self.cmap = cmap
        self.t_raw: list[int | float] = []
        self.sensors: dict[str, list[list[float]]] = {k: [] for k in _TRIPLES if getattr(cmap, k) is not None}
        self.extra: dict[str, list[float]] = {k: [] for k in cmap.extra}

    def add(self, line: R.Line, fields: list[str], k: int, rate_hz: float | None, drops: R.DropCounter) -> None:
        cmap = self.cmap
        bad = R.TRUNCATED if line.last_unterminated else R.NON_NUMERIC
        if cmap.time is not None:
            t = R.parse_time(fields[cmap.time[0]])
            if t is None:
                drops.drop(bad, line.number)
                return
            if t == 0:
                drops.drop(R.ZERO_TIME, line.number)
                return
        else:
            t = k / rate_hz  # type: ignore[operator]
        values = {}
        for key in self.sensors:
            v = R.parse_floats([fields[i] for i in getattr(cmap, key)])
            if v is None:
                drops.drop(bad, line.number)
                return
            values[key] = v
        if "acc" in values and values["acc"] == [0.0, 0.0, 0.0]:
            drops.drop(R.ZERO_ACCEL, line.number)
            return
        if len(self.t_raw) >= 2 and R.lone_jump(self.t_raw[-2], self.t_raw[-1], t):
            self._pop_last()  # a lone far-future timestamp, not every row after it
            drops.drop(R.TIME_JUMP, line.number - 1)
        if self.t_raw and t <= self.t_raw[-1]:
            drops.drop(R.TIME_ORDER, line.number)
            return
        self.t_raw.append(t)
        for key, v in values.items():
            self.sensors[key].append(v)
        for name, i in cmap.extra.items():
            v = R.parse_floats([fields[i]])
            self.extra[name].append(v[0] if v else np.nan)

    def _pop_last(self) -> None:
        self.t_raw.pop()
        for values in (*self.sensors.values(), *self.extra.values()):
            values.pop()

    def arrays(self, scale: float) -> ImuArrays:
        if self.t_raw:
            t0 = self.t_raw[0]
            t_s = np.array([(t - t0) for t in self.t_raw], dtype=float) * scale
        else:
            t_s = np.zeros(0)
        get = (lambda key: np.asarray(self.sensors[key], dtype=float).reshape(-1, 3) if key in self.sensors else None)
        return ImuArrays(t_s, get("acc"), get("gyro"), get("mag"),
                         {k: np.asarray(v, dtype=float) for k, v in self.extra.items()})


def _read_data(lines, src: Path, cmap: ColumnMap, expected: int | None, delimiter: str, rate_hz: float | None,
               drops: R.DropCounter) -> _Rows:
    """Parse the data lines into valid rows, counting the dropped ones."""
    rows = _Rows(cmap)
    k = -1  # data row number, for times from the rate
    for line in lines:
        if line.binary:
            drops.drop(R.BINARY, line.number)
            k += 1
            continue
        if not line.text.strip():
            continue
        k += 1
        fields = line.text.split(delimiter)
        if expected is None:
            expected = len(fields)
        if cmap.width > expected:
            raise RecordingError(f"the column map names {cmap.width} columns but the file has {expected}",
                                 where=f"{src}:{line.number}", hint="check --columns against the file")
        if len(fields) != expected:
            drops.drop(R.TRUNCATED if line.last_unterminated else R.FIELD_COUNT, line.number)
            continue
        rows.add(line, fields, k, rate_hz, drops)
    return rows


def _is_numbers(text: str, delimiter: str) -> bool:
    """Every field of a line is a number (then it is data, not a header)."""
    fields = [f.strip().strip('"') for f in text.split(delimiter)]
    return bool(fields) and all(f and R.parse_time(f) is not None for f in fields)


def _map_and_width(lines, src: Path, columns: list[str] | None, header: bool, delimiter: str,
                   keep: tuple[str, ...] | list[str], notes: list[str]):
    """Consume the header (if any): the column map, the header's field count (None without
    header) and the remaining lines. A first line of numbers is data, not a header."""
    if not header:
        return parse_column_map(list(columns or []), keep), None, lines
    first = next(lines, None)
    if first is None or first.binary or not first.text.strip():
        raise RecordingError("line 1 is not a text CSV header", where=str(src),
                             hint="pass --no-header if the file starts with data")
    if _is_numbers(first.text, delimiter):
        if columns is None:
            raise RecordingError("line 1 is numbers, not column names: the file has no header", where=f"{src}:1",
                                 hint="name the columns with --columns (e.g. t_ns,ax,ay,az)")
        notes.append(f"{src.name}: line 1 is numbers, read as data (the file has no header)")
        return parse_column_map(list(columns), keep), None, itertools.chain([first], lines)
    names = R.split_header(first.text, delimiter)
    if columns is not None:
        return parse_column_map(list(columns), keep), len(names), lines
    derived = [n.lower() if n.lower() in _all_vocab() or _LABEL.match(n.lower()) else "_" for n in names]
    try:
        return parse_column_map(derived, keep), len(names), lines
    except UsageError as exc:
        raise RecordingError(f"the header does not give a usable column map: {exc.message}",
                             where=f"{src}:1", hint="name the columns with --columns") from None


def read_csv_arrays(
    path: str | os.PathLike,
    columns: list[str] | None,
    header: bool = True,
    *,
    rate_hz: float | None = None,
    delimiter: str = ",",
    keep: tuple[str, ...] | list[str] = (),
    max_bytes: int = R.MAX_INPUT_BYTES,
) -> ImuArrays:
    """Read a CSV of IMU data into arrays (see the module docstring for the rules).

    Args:
        path: the CSV file.
        columns: the column map; None takes the header's names (needs ``header=True``).
        header: the first line is a header (skipped, or used as the map).
        rate_hz: sampling rate [Hz], required when there is no time column.
        delimiter: field separator.
        keep: column names to store as extra columns.
        max_bytes: refuse files larger than this.
    """
    src = Path(path)
    R.check_size(src, max_bytes)
    if columns is None and not header:
        raise UsageError("a file without a header needs a column map (--columns)")
    if rate_hz is not None and not rate_hz > 0:
        raise UsageError(f"the rate must be positive, got {rate_hz}")
    drops = R.DropCounter(src.name)
    notes: list[str] = []
    with R.open_binary(src) as fh:
        lines = R.iter_lines(fh, where=str(src), refuse_long=True)
        cmap, expected, lines = _map_and_width(lines, src, columns, header, delimiter, keep, notes)
        if cmap.time is None and rate_hz is None:
            if columns is None:  # the map came from the file's own header: the file is at fault
                raise RecordingError(f"the header of {src} names no time column (t_ns, t_ms or t_s)",
                                     where=str(src), hint="give a column map with --columns, or the rate with --rate HZ")
            raise UsageError("the column map has no time column (t_ns, t_ms or t_s): give the rate with --rate HZ")
        rows = _read_data(lines, src, cmap, expected, delimiter, rate_hz, drops)
    data = rows.arrays(cmap.time[1] if cmap.time else 1.0)
    time_name = next((n for n, sc in TIME_SCALES.items() if cmap.time and sc == cmap.time[1]), None)
    check_rate(data.t_s, str(src), column=time_name, units=TIME_SCALES)
    scale = acc_scale_from_gravity(data.acc, src.name, notes)
    if data.acc is not None and scale != 1.0:
        data.acc = data.acc * scale
    if drops.message():
        data.problems.append(drops.message())
    data.problems.extend(notes)
    data.dropped = {reason: n for reason, n in drops.counts.items()}
    return data


def _all_vocab() -> set[str]:
    return set(TIME_SCALES) | {a for axes in _TRIPLES.values() for a in axes}


def read_csv_imu(path: str | os.PathLike, columns: list[str] | None, header: bool = True, *,
                 rate_hz: float | None = None, delimiter: str = ",") -> tuple[list[ImuSample], list[str]]:
    """IMU samples of a CSV without writing anything; a missing sensor reads 0 (see module docstring).

    Returns:
        (samples, problems): time-ordered samples from t_s = 0, and what was dropped.
    """
    data = read_csv_arrays(path, columns, header, rate_hz=rate_hz, delimiter=delimiter)
    n = data.t_s.size
    zeros = np.zeros((n, 3))
    acc = data.acc if data.acc is not None else zeros
    gyro = data.gyro if data.gyro is not None else zeros
    out = []
    for i in range(n):
        extra = tuple(float(x) for x in data.mag[i]) if data.mag is not None else ()
        out.append(ImuSample(float(data.t_s[i]), *map(float, acc[i]), *map(float, gyro[i]), *extra))
    problems = list(data.problems)
    if data.missing:
        problems.append(f"{src_name(path)}: no {' or '.join(data.missing)} columns; they read 0")
    return out, problems


def src_name(path: str | os.PathLike) -> str:
    """File name for messages."""
    return Path(path).name


def import_csv(
    src: str | os.PathLike,
    out: str | os.PathLike,
    columns: list[str] | None,
    header: bool = True,
    rate_hz: float | None = None,
    delimiter: str = ",",
    *,
    keep: tuple[str, ...] | list[str] = (),
    overwrite: bool = False,
    device: str = "",
    max_bytes: int = R.MAX_INPUT_BYTES,
) -> ImportReport:
    """Import a CSV of IMU data as a recording at ``out`` (refuses an existing ``out`` unless ``overwrite``)."""
    out_p = Path(out)
    check_out(out_p, overwrite)
    data = read_csv_arrays(src, columns, header, rate_hz=rate_hz, delimiter=delimiter, keep=keep, max_bytes=max_bytes)
    meta = RecordingMeta(device=device, source="csv",
                         extra={"imported_from": src_name(src), "columns": list(columns or [])})
    return write_recording(out_p, meta, data, fmt="csv", source=os.fspath(src), rate_hz=rate_hz)
