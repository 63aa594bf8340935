"""What every importer shares: the report, resampling onto one timeline, writing the recording.

Resampling. Phones log each sensor on its own clock ticks. The recording has one IMU timeline:
the accelerometer's. Another sensor (gyroscope, gravity, magnetometer) with samples
``(t_k, v_k)`` is linearly interpolated onto each accelerometer time ``t``,
``v(t) = v_k + (v_{k+1} - v_k) (t - t_k) / (t_{k+1} - t_k)``; accelerometer samples outside the
other sensor's time span are trimmed (counted in the report), never extrapolated.
"""

from __future__ import annotations

import math
import os
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from runtime.errors import RecordingError
from runtime.recording.meta import RecordingMeta
from runtime.recording.writer import RecordingWriter
from runtime.values import ImuSample

__all__ = ["ImportReport", "ImuArrays", "interp_onto", "align", "estimate_rate_hz", "write_recording", "check_out",
           "check_rate", "rate_problem", "acc_scale_from_gravity", "acc_unit_from_median",
           "write_recording_stream", "MIN_RATE_HZ", "MAX_RATE_HZ", "G0"]

G0 = 9.80665  # [m/s^2] standard gravity
MIN_RATE_HZ, MAX_RATE_HZ = 10.0, 1000.0  # [Hz] plausible IMU rates of a phone; outside: wrong time unit
_G_UNITS = (0.5, 1.6)  # a median |a| in this range [input units] means the file is in units of g
_MPS2_UNITS = (6.0, 14.0)  # and in this one, m/s^2 with gravity
_SLICE = 4096  # [rows] converted to Python values at a time when writing


@dataclass
class ImuArrays:
    """IMU data of an import on one timeline, before it is written.

    Attributes:
        t_s: times [s] from the first sample, strictly increasing.
        acc: (N, 3) specific force [m/s^2] (Android convention), or None when not recorded.
        gyro: (N, 3) angular rate [rad/s], or None.
        mag: (N, 3) magnetic field [uT], or None.
        extra: named per-sample columns kept for ``extra.csv``.
        problems: what was dropped or changed, one line each.
        dropped: reason -> rows dropped.
    """

    t_s: np.ndarray
    acc: np.ndarray | None = None
    gyro: np.ndarray | None = None
    mag: np.ndarray | None = None
    extra: dict[str, np.ndarray] = field(default_factory=dict)
    problems: list[str] = field(default_factory=list)
    dropped: dict[str, int] = field(default_factory=dict)
    pressure: tuple = ()  # PressureSample values on the same clock (the barometer, when the export has one)

    @property
    def missing(self) -> list[str]:
        """Sensors absent from the source ("accel", "gyro")."""
        return [name for name, v in (("accel", self.acc), ("gyro", self.gyro)) if v is None]

    def select(self, mask: np.ndarray) -> "ImuArrays":
        """The rows where ``mask`` is True (sharing this one's ``problems`` and ``dropped``)."""
        pick = (lambda a: None if a is None else a[mask])
        return ImuArrays(self.t_s[mask], pick(self.acc), pick(self.gyro), pick(self.mag),
                         {k: v[mask] for k, v in self.extra.items()}, self.problems, self.dropped, self.pressure)


@dataclass
class ImportReport:
    """Summary of one import, printed by ``arianna import``.

    Attributes:
        format: importer name; source: input path; out: recording written.
        n_imu: IMU samples written; n_frames: frames written.
        duration_s: time of the last IMU sample [s]; rate_hz: median IMU rate [Hz].
        dropped: reason -> number of input rows dropped.
        problems: human-readable notes (drops, trims, conversions).
        missing: sensors the source lacked (written as 0).
        kept: names of the columns stored in ``extra.csv``.
    """

    format: str
    source: str
    out: str
    n_imu: int
    n_frames: int
    duration_s: float
    rate_hz: float
    dropped: dict[str, int] = field(default_factory=dict)
    problems: list[str] = field(default_factory=list)
    missing: tuple[str, ...] = ()
    kept: tuple[str, ...] = ()

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict."""
        return {
            "format": self.format, "source": self.source, "out": self.out, "n_imu": self.n_imu,
            "n_frames": self.n_frames, "duration_s": round(self.duration_s, 6), "rate_hz": round(self.rate_hz, 3),
            "dropped": dict(self.dropped), "problems": list(self.problems), "missing": list(self.missing),
            "kept": list(self.kept),
        }


def interp_onto(t_s: np.ndarray, src_t_s: np.ndarray, src_v: np.ndarray) -> np.ndarray:
    """Linear interpolation of (M, k) samples ``src_v`` at ``src_t_s`` onto times ``t_s``."""
    return np.column_stack([np.interp(t_s, src_t_s, src_v[:, j]) for j in range(src_v.shape[1])])


def align(t_s: np.ndarray, series: dict[str, tuple[np.ndarray, np.ndarray]], trim: set[str]
          ) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """Interpolate other sensors onto the timeline ``t_s``.

    Args:
        t_s: the timeline (accelerometer times) [s].
        series: name -> (times [s], (M, 3) values) of each other sensor.
        trim: names whose time span limits the timeline (outside it the sample is dropped);
            the others read NaN outside their span.

    Returns:
        (keep, values): mask of timeline samples kept, and name -> (N, 3) values on all of ``t_s``.
    """
    keep = np.ones(t_s.size, dtype=bool)
    out: dict[str, np.ndarray] = {}
    for name, (src_t, src_v) in series.items():
        if src_t.size == 0:
            keep[:] = keep & (name not in trim)
            out[name] = np.full((t_s.size, 3), np.nan)
            continue
        inside = (t_s >= src_t[0]) & (t_s <= src_t[-1])
        v = interp_onto(t_s, src_t, src_v) if src_t.size > 1 else np.repeat(src_v[:1], t_s.size, axis=0)
        if name in trim:
            keep &= inside
        else:
            v[~inside] = np.nan
        out[name] = v
    return keep, out


def estimate_rate_hz(t_s: np.ndarray) -> float:
    """Median sampling rate [Hz] (0 with fewer than two samples)."""
    if t_s.size < 2:
        return 0.0
    dt = float(np.median(np.diff(t_s)))
    return 1.0 / dt if dt > 0 else 0.0


def check_rate(t_s: np.ndarray, where: str, *, column: str | None = None, units: dict[str, float] | None = None
               ) -> float:
    """The median rate of ``t_s`` [Hz]; RecordingError (exit 2) when it is not 10-1000 Hz.

    A phone IMU logs at 10-1000 Hz; anything else means the time column was read in the wrong unit
    (nanoseconds read as seconds gives ~1e-7 Hz). ``units`` maps the ``--columns`` time names to
    seconds per unit (e.g. ``{"t_ns": 1e-9, "t_ms": 1e-3, "t_s": 1.0}``) and ``column`` is the one
    used: the message then names the unit that would give a plausible rate.
    """
    if t_s.size < 3:
        return estimate_rate_hz(t_s)
    rate = estimate_rate_hz(t_s)
    problem = rate_problem(rate, where, column=column, units=units)
    if problem is not None:
        raise problem
    return rate


def rate_problem(rate: float, where: str, *, column: str | None = None, units: dict[str, float] | None = None,
                 whole: str = "") -> RecordingError | None:
    """The error for a median rate outside 10-1000 Hz (see :func:`check_rate`), or None when it is plausible.
    ``whole`` says over what the rate was found (e.g. "over its 10000000 rows")."""
    if MIN_RATE_HZ <= rate <= MAX_RATE_HZ:
        return None
    found = f"{rate:.3g} Hz" if rate > 0 else "no rate (the times do not increase)"
    what = f"time column {column!r}" if column else "the time column"
    hint = "check the time column's unit"
    if column and units and column in units and rate > 0:
        fits = [name for name, scale in units.items()
                if MIN_RATE_HZ <= rate * units[column] / scale <= MAX_RATE_HZ]
        if fits:
            hint = f"the times look like {fits[0][2:]} units: use {fits[0]} in --columns instead of {column}"
    return RecordingError(f"{what} gives a sample rate of {found}{' ' + whole if whole else ''}, "
                          f"not a phone's {MIN_RATE_HZ:g}-{MAX_RATE_HZ:g} Hz", where=where, hint=hint)


def acc_scale_from_gravity(acc: np.ndarray | None, where: str, notes: list[str]) -> float:
    """The factor that puts ``acc`` in m/s^2, decided from the median magnitude (gravity included).

    Standing or walking, the median ``|a|`` is gravity: ~1 in units of g, ~9.8 in m/s^2. A file in g
    gets the factor ``G0`` (with a note); one in m/s^2 gets 1; anything else gets 1 and a note (it
    may be acceleration without gravity, which step detection cannot use as is).
    """
    if acc is None or acc.shape[0] == 0:
        return 1.0
    norm = np.linalg.norm(acc, axis=1)
    norm = norm[np.isfinite(norm)]
    if norm.size == 0:
        return 1.0
    scale, note = acc_unit_from_median(float(np.median(norm)), where)
    if note:
        notes.append(note)
    return scale


def acc_unit_from_median(med: float, where: str) -> tuple[float, str | None]:
    """(factor to m/s^2, note or None) for a median ``|a|`` of ``med`` (see :func:`acc_scale_from_gravity`)."""
    if _G_UNITS[0] <= med <= _G_UNITS[1]:
        return G0, f"{where}: median |a| is {med:.3f}: acceleration in units of g, converted to m/s^2"
    if not _MPS2_UNITS[0] <= med <= _MPS2_UNITS[1]:
        return 1.0, (f"{where}: median |a| is {med:.3g}, neither 1 g nor 9.8 m/s^2: is gravity missing "
                     "or the unit unusual? kept as m/s^2")
    return 1.0, None


def check_out(out: Path, overwrite: bool) -> None:
    """Refuse to replace an existing recording (or any file) unless ``overwrite``."""
    if out.exists() and not overwrite:
        raise RecordingError("already exists", where=str(out), hint="choose another --out or pass --force to replace it")
    if out.exists() and not out.is_dir():
        raise RecordingError("exists and is not a folder", where=str(out), hint="choose another --out")


def _unique_times(data: ImuArrays) -> ImuArrays:
    """Drop samples whose time repeats at the writer's 1 us resolution."""
    r = np.round(data.t_s, 6)
    keep = np.ones(r.size, dtype=bool)
    keep[1:] = r[1:] > r[:-1]
    if keep.all():
        return data
    n = int(np.count_nonzero(~keep))
    out = data.select(keep)
    out.problems.append(f"{n} samples dropped: closer than 1 us to the previous one")
    out.dropped["repeated time at 1 us"] = out.dropped.get("repeated time at 1 us", 0) + n
    return out


class _ImuOut:
    """Writes IMU chunks to a :class:`RecordingWriter`, dropping times that repeat at its 1 us resolution
    (also across chunks) and counting them."""

    def __init__(self, writer: RecordingWriter) -> None:
        self.w = writer
        self.last = -math.inf  # [s] last time written, rounded to 1 us
        self.repeated = 0
        self.n = 0
        self.first_t = math.nan
        self.last_t = math.nan

    def add(self, data: ImuArrays) -> None:
        if data.t_s.size == 0:
            return
        r = np.round(data.t_s, 6)
        keep = np.empty(r.size, dtype=bool)
        keep[0] = r[0] > self.last
        keep[1:] = r[1:] > r[:-1]
        if not keep.all():  # times increase, so rounded ones never decrease: a False is a repeat at 1 us
            self.repeated += int(np.count_nonzero(~keep))
            data = data.select(keep)
            r = r[keep]
            if data.t_s.size == 0:
                return
        n = data.t_s.size
        add = self.w.add_imu
        for lo in range(0, n, _SLICE):  # Python floats for a slice at a time: the peak stays small
            sl = slice(lo, lo + _SLICE)
            for sample in slice_samples(data, sl):
                add(sample)
            if data.extra:
                self.w.add_extra(data.t_s[sl], {k: v[sl] for k, v in data.extra.items()})
        if self.n == 0:
            self.first_t = float(data.t_s[0])
        self.n += n
        self.last = float(r[-1])
        self.last_t = float(data.t_s[-1])


def write_recording(out: str | os.PathLike, meta: RecordingMeta, data: ImuArrays, *, fmt: str, source: str,
                    frames=None, video: bool = True, rate_hz: float | None = None, truth=()) -> ImportReport:
    """Write an import as a recording (atomically) and return the report.

    Args:
        out: destination folder (callers check overwriting with :func:`check_out`).
        meta: meta to write; ``extra["missing"]`` is set from ``data``.
        data: the IMU arrays; a sensor that is None is written as zeros.
        frames: optional iterable of ``(t_s, image_bgr)``.
        video: store frames as ``frames.avi`` (MJPG) rather than PNG files.
        rate_hz: nominal IMU rate for ``meta.yaml``; default: the median rate of ``data``.
        truth: :class:`~runtime.values.TruthSample` values for ``truth.csv`` (increasing times).
    """
    pressure = data.pressure
    data = _unique_times(data)
    if data.t_s.size == 0:
        raise RecordingError("no usable IMU samples in the input", where=source,
                             hint="; ".join(data.problems) or "check the file and the column map")
    n = data.t_s.size
    meta = _final_meta(meta, data.missing, rate_hz, estimate_rate_hz(data.t_s))
    n_frames = 0
    with RecordingWriter(out, meta, video=video, magnetometer=data.mag is not None) as w:
        _ImuOut(w).add(data)
        for t_s, image in frames or ():
            w.add_frame(t_s, image)
        for sample in truth:
            w.add_truth(sample)
        if pressure:
            from runtime.recording.pressure import PRESSURE_FILE, pressure_csv

            w.write_text(PRESSURE_FILE, pressure_csv(pressure))
        n_frames = w.n_frames
    return ImportReport(
        format=fmt, source=source, out=os.fspath(out), n_imu=n, n_frames=n_frames,
        duration_s=float(data.t_s[-1]), rate_hz=estimate_rate_hz(data.t_s), dropped=dict(data.dropped),
        problems=list(data.problems), missing=tuple(data.missing), kept=tuple(data.extra),
    )


def _final_meta(meta: RecordingMeta, missing: list[str], rate_hz: float | None, median_rate_hz: float) -> RecordingMeta:
    """``meta`` with the missing sensors and the nominal rate (``rate_hz`` if given, else the median rate)."""
    extra = dict(meta.extra)
    if missing:
        extra["missing"] = list(missing)
    rate = rate_hz if rate_hz and math.isfinite(rate_hz) and rate_hz > 0 else median_rate_hz
    rate = rate if rate > 0 else 100.0  # a single sample has no rate; keep the format's default
    return RecordingMeta(format=meta.format, device=meta.device, source=meta.source, imu_rate_hz=rate,
                         camera=meta.camera, venue_id=meta.venue_id, route=meta.route, extra=extra)


def write_recording_stream(out: str | os.PathLike, meta: RecordingMeta, stream, *, fmt: str, source: str,
                           rate_hz: float | None = None) -> ImportReport:
    """Write an import streamed chunk by chunk (a :class:`~runtime.recording.importers.csv_import.CsvStream`)
    as a recording, atomically, in memory that does not grow with the input; returns the report.

    The first chunk is read (and its units checked) before anything is created; an error later in
    the input (a unit that changes part way) abandons the staging folder, leaving ``out`` as it was.
    """
    chunks = stream.chunks()
    first = next(chunks)
    if first.t_s.size == 0:
        for _ in chunks:  # an empty first chunk is the only one; let the stream finish its report
            pass
        raise RecordingError("no usable IMU samples in the input", where=source,
                             hint="; ".join(stream.problems) or "check the file and the column map")
    kept = tuple(first.extra)
    with RecordingWriter(out, meta, video=True, magnetometer=first.mag is not None) as w:
        imu = _ImuOut(w)
        imu.add(first)
        for chunk in chunks:
            imu.add(chunk)
        problems, dropped = list(stream.problems), dict(stream.dropped)
        if imu.repeated:
            problems.append(f"{imu.repeated} samples dropped: closer than 1 us to the previous one")
            dropped["repeated time at 1 us"] = imu.repeated
        w.meta = _final_meta(meta, stream.missing, rate_hz, stream.rate_hz)
    return ImportReport(
        format=fmt, source=source, out=os.fspath(out), n_imu=imu.n, n_frames=0, duration_s=imu.last_t,
        rate_hz=stream.rate_hz, dropped=dropped, problems=problems, missing=tuple(stream.missing), kept=kept,
    )


#: pressure units a barometer file may use -> hPa per unit
PRESSURE_UNITS = {"hpa": 1.0, "mbar": 1.0, "millibar": 1.0, "kpa": 10.0, "pa": 0.01}


def slice_samples(data: ImuArrays, sl: slice) -> Iterator[ImuSample]:
    """The samples of ``data[sl]`` as Python values (converted a slice at a time: the peak stays small)."""
    t_s = data.t_s[sl]
    zeros = np.zeros((t_s.size, 3))
    acc = (data.acc[sl] if data.acc is not None else zeros).tolist()
    gyro = (data.gyro[sl] if data.gyro is not None else zeros).tolist()
    mag = data.mag[sl].tolist() if data.mag is not None else None
    for i, t in enumerate(t_s.tolist()):
        yield ImuSample(t, *acc[i], *gyro[i], *(mag[i] if mag is not None else ()))


def pressure_samples(t_s: np.ndarray, values: np.ndarray, unit: str, label: str, notes: list[str]) -> tuple:
    """Barometer readings -> :class:`~runtime.values.PressureSample` values in hPa, in time order.

    ``unit``: the file's unit (one of :data:`PRESSURE_UNITS`), or "" to decide from the values
    (a median of 30-110 is kPa, 300-1100 hPa, 30 000-110 000 Pa). Rows out of time order,
    repeated, non-finite or outside 300-1100 hPa are dropped and counted in ``notes``; a file
    whose unit cannot be told is left out with a note (the recording then has no barometer).
    """
    from runtime.values import PressureSample

    t, v = np.asarray(t_s, dtype=float), np.asarray(values, dtype=float)
    ok = np.isfinite(t) & np.isfinite(v)
    if not ok.any():
        return ()
    scale = PRESSURE_UNITS.get(unit.strip().lower())
    if scale is None:
        med = float(np.median(v[ok]))
        scale = next((k for lo, hi, k in ((30.0, 110.0, 10.0), (300.0, 1100.0, 1.0), (30000.0, 110000.0, 0.01))
                      if lo <= med <= hi), None)
        if scale is None:
            notes.append(f"{label}: pressure readings around {med:g} in no known unit (hPa, kPa, Pa); "
                         "the barometer is left out")
            return ()
    out, last, dropped = [], -math.inf, 0
    for ti, vi, good in zip(t.tolist(), (v * scale).tolist(), ok.tolist()):
        if not good or ti <= last or not 300.0 <= vi <= 1100.0:
            dropped += 1
            continue
        out.append(PressureSample(ti, vi))
        last = ti
    if dropped:
        notes.append(f"{label}: {dropped} barometer rows dropped (out of order, repeated or implausible)")
    return tuple(out)
