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

The file is streamed (:class:`CsvStream`): rows are parsed, checked and written
:data:`CHUNK_ROWS` at a time, so memory does not grow with its length. The units are decided on
the first chunk and checked against the whole file's medians at its end.
"""

from __future__ import annotations

import itertools
import math
import os
import re
from array import array
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from runtime.errors import RecordingError, UsageError
from runtime.recording import rows as R
from runtime.recording.importers.common import (slice_samples, ImportReport, ImuArrays, acc_scale_from_gravity, acc_unit_from_median,
                                                check_out, check_rate, rate_problem, write_recording_stream)
from runtime.recording.meta import RecordingMeta
from runtime.values import ImuSample

__all__ = ["ColumnMap", "CsvStream", "MedianSketch", "parse_column_map", "read_csv_arrays", "read_csv_imu", "iter_csv_imu",
           "csv_column_ends", "import_csv", "TIME_SCALES", "CHUNK_ROWS"]

TIME_SCALES = {"t_ns": 1e-9, "t_ms": 1e-3, "t_s": 1.0}  # [s per unit]
_TRIPLES = {"acc": ("ax", "ay", "az"), "gyro": ("gx", "gy", "gz"), "mag": ("mx", "my", "mz")}
_SKIP = {"_", "skip"}
_LABEL = re.compile(r"^[a-z][a-z0-9_]*$")
CHUNK_ROWS = 1 << 15  # [rows] read, checked and written at a time (~3 MB): memory does not grow with the file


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
    """Accumulates the valid rows of a CSV, handed out in chunks (:meth:`take`).

    The values are kept in flat ``array('d')`` buffers (8 bytes a value) and the raw times in a list
    (nanosecond integers stay exact); :meth:`take` hands out every row but the last, which stays
    until the next row shows whether its time was a lone glitch. ``history`` holds the raw times of
    the last two rows handed out, so that the glitch test sees across chunk boundaries.
    """

    def __init__(self, cmap: ColumnMap) -> None:
        self.cmap = cmap
        self.t_raw: list[int | float] = []
        self.sensors: dict[str, array] = {k: array("d") for k in _TRIPLES if getattr(cmap, k) is not None}
        self.extra: dict[str, array] = {k: array("d") for k in cmap.extra}
        self.history: list[int | float] = []  # raw times of the last rows taken out (at most 2)

    def __len__(self) -> int:
        return len(self.t_raw)

    def _time(self, back: int) -> int | float | None:
        """The raw time ``back`` rows from the end (1: the last row kept), across taken chunks."""
        if back <= len(self.t_raw):
            return self.t_raw[-back]
        back -= len(self.t_raw)
        return self.history[-back] if back <= len(self.history) else None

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
        before, last = self._time(2), self._time(1)
        if self.t_raw and before is not None and R.lone_jump(before, last, t):
            self._pop_last()  # a lone far-future timestamp, not every row after it
            drops.drop(R.TIME_JUMP, line.number - 1)
            last = self._time(1)
        if last is not None and t <= last:
            drops.drop(R.TIME_ORDER, line.number)
            return
        self.t_raw.append(t)
        for key, v in values.items():
            self.sensors[key].extend(v)
        for name, i in cmap.extra.items():
            v = R.parse_floats([fields[i]])
            self.extra[name].append(v[0] if v else np.nan)

    def _pop_last(self) -> None:
        self.t_raw.pop()
        for values in self.sensors.values():
            del values[-3:]
        for values in self.extra.values():
            values.pop()

    def take(self, t0: int | float | None, scale: float, *, everything: bool) -> ImuArrays:
        """The rows kept so far as arrays (times from ``t0``, None: this chunk's first), then forget them.

        Without ``everything`` the last row stays (the next one may show it was a glitch)."""
        n = len(self.t_raw) if everything else max(len(self.t_raw) - 1, 0)
        if n == 0:
            return ImuArrays(np.zeros(0), *(np.zeros((0, 3)) if k in self.sensors else None for k in _TRIPLES),
                             {k: np.zeros(0) for k in self.extra})
        base = self.t_raw[0] if t0 is None else t0
        t_s = np.array([t - base for t in self.t_raw[:n]], dtype=float) * scale
        out = {}
        for key, values in self.sensors.items():
            out[key] = np.frombuffer(values, dtype=float, count=3 * n).reshape(n, 3).copy()
            del values[:3 * n]
        extra = {}
        for key, values in self.extra.items():
            extra[key] = np.frombuffer(values, dtype=float, count=n).copy()
            del values[:n]
        self.history = (self.history + self.t_raw[:n])[-2:]
        del self.t_raw[:n]
        return ImuArrays(t_s, out.get("acc"), out.get("gyro"), out.get("mag"), extra)


def _data_lines(lines, src: Path, cmap: ColumnMap, expected: int | None, delimiter: str, rate_hz: float | None,
                drops: R.DropCounter, rows: _Rows, chunk_rows: int):
    """Parse the data lines into ``rows``, counting the dropped ones; yields when ``rows`` holds a chunk."""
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
        if len(rows) > chunk_rows:
            yield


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


class CsvStream:
    """The valid rows of an IMU CSV, chunk by chunk, in memory that does not grow with the file.

    Use as a context manager and iterate :meth:`chunks` once. Made, it has read the header and
    checked the column map, the file's size and the options (errors are raised here). The time
    unit (the rate check) and the acceleration unit (g or m/s^2) are decided on the first chunk,
    before any row is handed out, so a wrong unit stops at once; at the end of the file both are
    checked again on the whole file's medians (:class:`MedianSketch`) and a file whose unit
    changes part way is refused. A file of one chunk (up to ``chunk_rows`` rows, 5.5 min at
    100 Hz by default) is decided on its exact medians. After the last chunk, ``problems``,
    ``dropped``, ``rate_hz`` (the median rate), ``n`` and ``duration_s`` describe the whole file.

    Args: as :func:`read_csv_arrays`, plus ``chunk_rows``: rows per chunk.
    """

    def __init__(self, path: str | os.PathLike, columns: list[str] | None, header: bool = True, *,
                 rate_hz: float | None = None, delimiter: str = ",", keep: tuple[str, ...] | list[str] = (),
                 max_bytes: int = R.MAX_INPUT_BYTES, chunk_rows: int = CHUNK_ROWS) -> None:
        src = Path(path)
        R.check_size(src, max_bytes)
        if columns is None and not header:
            raise UsageError("a file without a header needs a column map (--columns)")
        if rate_hz is not None and not rate_hz > 0:
            raise UsageError(f"the rate must be positive, got {rate_hz}")
        self.src, self.rate_given, self.delimiter, self.chunk_rows = src, rate_hz, delimiter, max(int(chunk_rows), 3)
        self.drops = R.DropCounter(src.name)
        self._notes: list[str] = []
        self._fh = R.open_binary(src)
        try:
            lines = R.iter_lines(self._fh, where=str(src), refuse_long=True)
            self.cmap, self._expected, self._lines = _map_and_width(lines, src, columns, header, delimiter, keep,
                                                                    self._notes)
            if self.cmap.time is None and rate_hz is None:
                if columns is None:  # the map came from the file's own header: the file is at fault
                    raise RecordingError(f"the header of {src} names no time column (t_ns, t_ms or t_s)",
                                         where=str(src),
                                         hint="give a column map with --columns, or the rate with --rate HZ")
                raise UsageError("the column map has no time column (t_ns, t_ms or t_s): give the rate with --rate HZ")
        except BaseException:
            self._fh.close()
            raise
        self.time_name = next((n for n, sc in TIME_SCALES.items() if self.cmap.time and sc == self.cmap.time[1]), None)
        self.acc_scale = 1.0
        self.problems: list[str] = []
        self.dropped: dict[str, int] = {}
        self.rate_hz = 0.0
        self.n = 0
        self.duration_s = 0.0
        self.finished = False

    @property
    def missing(self) -> list[str]:
        """Sensors the map does not have ("accel", "gyro"): they read 0."""
        return [name for name, key in (("accel", "acc"), ("gyro", "gyro")) if getattr(self.cmap, key) is None]

    def close(self) -> None:
        self._fh.close()

    def __enter__(self) -> "CsvStream":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def chunks(self) -> Iterator[ImuArrays]:
        """The valid rows, in order, as arrays of at most ``chunk_rows`` rows (times [s] from the first row,
        acceleration in m/s^2); the first chunk may be empty, the others never are."""
        cmap, src = self.cmap, self.src
        scale = cmap.time[1] if cmap.time else 1.0
        rows = _Rows(cmap)
        dt_sketch, acc_sketch = MedianSketch(), MedianSketch()
        t0: int | float | None = None
        last_t: float | None = None
        chunks = 0
        first_rate = 0.0
        first_notes: list[str] = []

        def prepare(chunk: ImuArrays) -> ImuArrays:
            nonlocal last_t, first_rate, chunks
            if chunks == 0:
                first_rate = check_rate(chunk.t_s, str(src), column=self.time_name, units=TIME_SCALES)
                self.acc_scale = acc_scale_from_gravity(chunk.acc, src.name, first_notes)
            chunks += 1
            if chunk.t_s.size:
                dt_sketch.add(np.diff(chunk.t_s, prepend=chunk.t_s[0] if last_t is None else last_t)[
                    0 if last_t is not None else 1:])
                last_t = float(chunk.t_s[-1])
            if chunk.acc is not None:
                acc_sketch.add(np.linalg.norm(chunk.acc, axis=1))
                if self.acc_scale != 1.0:
                    chunk.acc = chunk.acc * self.acc_scale
            self.n += chunk.t_s.size
            return chunk

        for _ in _data_lines(self._lines, src, cmap, self._expected, self.delimiter, self.rate_given, self.drops,
                             rows, self.chunk_rows):
            if t0 is None:
                t0 = rows.t_raw[0]
            yield prepare(rows.take(t0, scale, everything=False))
        if t0 is None and len(rows):
            t0 = rows.t_raw[0]
        last = rows.take(t0, scale, everything=True)
        if last.t_s.size or chunks == 0:
            yield prepare(last)
        notes = first_notes
        if chunks == 1:
            self.rate_hz = first_rate
        else:  # decided on the first chunk: the whole file must agree
            self.rate_hz = 1.0 / dt_sketch.median() if dt_sketch.n else 0.0
            problem = rate_problem(self.rate_hz, str(src), column=self.time_name, units=TIME_SCALES,
                                   whole=f"over its {self.n} rows")
            if problem is not None:
                raise problem
            med = acc_sketch.median()
            if math.isfinite(med):
                whole_scale, note = acc_unit_from_median(med, src.name)
                if whole_scale != self.acc_scale:
                    raise RecordingError(
                        f"the acceleration unit changes part way: the first {self.chunk_rows} rows read as "
                        f"{'g' if self.acc_scale != 1.0 else 'm/s^2'}, the whole file's median |a| is {med:.3g}",
                        where=str(src), hint="split the file where the unit changes and import each part")
                notes = [note] if note else []
        self.duration_s = last_t if last_t is not None else 0.0
        message = self.drops.message()
        self.problems = ([message] if message else []) + notes + self._notes
        self.dropped = dict(self.drops.counts)
        self.finished = True


class MedianSketch:
    """The median of a stream of positive numbers in bounded memory.

    Values are counted exactly while there are at most ``MAX_EXACT`` distinct ones (the time steps
    of a clock that ticks in whole units: the median is then exact); past that, counts go per bin
    of ``log(v)`` 0.05 % wide, and the median is within 0.05 % of the exact one.
    """

    RESOLUTION = 2000.0  # bins per unit of log(v)
    MAX_EXACT = 4096  # distinct values counted exactly

    def __init__(self) -> None:
        self.exact: dict[float, int] | None = {}
        self.binned: dict[int, int] = {}
        self.n = 0

    def add(self, values: np.ndarray) -> None:
        v = np.asarray(values, dtype=float)
        v = v[np.isfinite(v) & (v > 0)]
        if v.size == 0:
            return
        self.n += int(v.size)
        if self.exact is not None:
            keys, counts = np.unique(v, return_counts=True)
            for key, count in zip(keys.tolist(), counts.tolist()):
                self.exact[key] = self.exact.get(key, 0) + count
            if len(self.exact) <= self.MAX_EXACT:
                return
            exact, self.exact = self.exact, None
            v, weights = np.array(list(exact)), np.array(list(exact.values()))
        else:
            weights = np.ones(v.size, dtype=np.int64)
        keys = np.round(np.log(v) * self.RESOLUTION).astype(np.int64)
        uniq, inverse = np.unique(keys, return_inverse=True)
        for key, count in zip(uniq.tolist(), np.bincount(inverse, weights=weights).tolist()):
            self.binned[key] = self.binned.get(key, 0) + int(count)

    def median(self) -> float:
        """The median (NaN when nothing was added); of an even count, the mean of the two middle ones."""
        if not self.n:
            return math.nan
        if self.exact is not None:
            items = sorted(self.exact.items())
            value = (lambda key: key)
        else:
            items = sorted(self.binned.items())
            value = (lambda key: math.exp(key / self.RESOLUTION))
        lo, hi = (self.n - 1) // 2, self.n // 2  # 0-based ranks of the middle value(s)
        seen, low = 0, None
        for key, count in items:
            if low is None and seen + count > lo:
                low = value(key)
            if seen + count > hi:
                return 0.5 * (low + value(key))
            seen += count
        return math.nan  # not reached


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
    """Read a CSV of IMU data into arrays (see the module docstring for the rules), all in memory:
    for a file of unbounded size use :class:`CsvStream`.

    Args:
        path: the CSV file.
        columns: the column map; None takes the header's names (needs ``header=True``).
        header: the first line is a header (skipped, or used as the map).
        rate_hz: sampling rate [Hz], required when there is no time column.
        delimiter: field separator.
        keep: column names to store as extra columns.
        max_bytes: refuse files larger than this.
    """
    with CsvStream(path, columns, header, rate_hz=rate_hz, delimiter=delimiter, keep=keep,
                   max_bytes=max_bytes) as stream:
        parts = list(stream.chunks())
    cat = (lambda key: None if getattr(parts[0], key) is None else np.concatenate([getattr(p, key) for p in parts]))
    data = ImuArrays(np.concatenate([p.t_s for p in parts]), cat("acc"), cat("gyro"), cat("mag"),
                     {k: np.concatenate([p.extra[k] for p in parts]) for k in parts[0].extra})
    data.problems.extend(stream.problems)
    data.dropped = dict(stream.dropped)
    return data


def _all_vocab() -> set[str]:
    return set(TIME_SCALES) | {a for axes in _TRIPLES.values() for a in axes}


def _samples(chunk: ImuArrays, slice_rows: int = 4096) -> Iterator[ImuSample]:
    """The samples of a chunk, converted to Python values a slice at a time (the peak stays small)."""
    for lo in range(0, chunk.t_s.size, slice_rows):
        yield from slice_samples(chunk, slice(lo, lo + slice_rows))


def iter_csv_imu(path: str | os.PathLike, columns: list[str] | None, header: bool = True, *,
                 rate_hz: float | None = None, delimiter: str = ",") -> tuple[Iterator[ImuSample], list[str]]:
    """IMU samples of a CSV streamed (memory does not grow with the file); a missing sensor reads 0.

    Returns:
        (samples, problems): the time-ordered samples from t_s = 0, and a list that holds what was
        dropped or converted once the samples are exhausted. The file's header and map are checked
        at once, its units when the first sample is asked for.
    """
    stream = CsvStream(path, columns, header, rate_hz=rate_hz, delimiter=delimiter)
    problems: list[str] = []

    def generate() -> Iterator[ImuSample]:
        with stream:
            for chunk in stream.chunks():
                yield from _samples(chunk)
        problems.extend(stream.problems)
        if stream.missing:
            problems.append(f"{src_name(path)}: no {' or '.join(stream.missing)} columns; they read 0")

    return generate(), problems


def read_csv_imu(path: str | os.PathLike, columns: list[str] | None, header: bool = True, *,
                 rate_hz: float | None = None, delimiter: str = ",") -> tuple[list[ImuSample], list[str]]:
    """IMU samples of a CSV as a list, without writing anything (see :func:`iter_csv_imu` to stream).

    Returns:
        (samples, problems): time-ordered samples from t_s = 0, and what was dropped.
    """
    samples, problems = iter_csv_imu(path, columns, header, rate_hz=rate_hz, delimiter=delimiter)
    return list(samples), problems


def csv_column_ends(path: str | os.PathLike, columns: list[str], name: str, header: bool = True
                    ) -> tuple[float, float] | None:
    """The first and the last number of the kept column ``name`` (e.g. a cumulative true step
    count), read in one streamed pass; None when the column holds no number."""
    first = last = math.nan
    with CsvStream(path, columns, header, keep=[name]) as stream:
        key = name.strip().lower()
        for chunk in stream.chunks():
            col = chunk.extra[key]
            col = col[~np.isnan(col)]
            if col.size:
                if math.isnan(first):
                    first = float(col[0])
                last = float(col[-1])
    return None if math.isnan(first) else (first, last)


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
    chunk_rows: int = CHUNK_ROWS,
) -> ImportReport:
    """Import a CSV of IMU data as a recording at ``out`` (refuses an existing ``out`` unless ``overwrite``).

    The rows are streamed from the file to the recording chunk by chunk: memory does not grow with
    the file's length (a 10 M row file took 5 GB when it was read whole)."""
    out_p = Path(out)
    check_out(out_p, overwrite)
    meta = RecordingMeta(device=device, source="csv",
                         extra={"imported_from": src_name(src), "columns": list(columns or [])})
    with CsvStream(src, columns, header, rate_hz=rate_hz, delimiter=delimiter, keep=keep, max_bytes=max_bytes,
                   chunk_rows=chunk_rows) as stream:
        return write_recording_stream(out_p, meta, stream, fmt="csv", source=os.fspath(src), rate_hz=rate_hz)
