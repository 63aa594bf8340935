"""Line-per-sample logfiles of the indoor-positioning data sets, with position truth.

Two formats, one line per sensor reading, all sensors of a walk interleaved in one text file:

* **Indoor Location Competition** (Microsoft / location-competition, 2020; ``indoor-location``):
  tab-separated ``unix_ms TYPE values...``; ``#`` lines are the header (phone, sensors). Used:
  ``TYPE_ACCELEROMETER x y z`` [m/s^2], ``TYPE_GYROSCOPE x y z`` [rad/s], ``TYPE_MAGNETIC_FIELD
  x y z`` [uT] and ``TYPE_WAYPOINT x y`` (the walk's truth, metres in the floor's frame). The
  uncalibrated forms, rotation vector, Wi-Fi and beacon lines are ignored (counted).
* **GetSensorData** (the Android app of the IPIN indoor localisation competitions;
  ``getsensordata``): ``;``-separated ``TYPE;AppTimestamp(s);SensorTimestamp(s);values...``,
  ``%`` lines are comments. Used: ``ACCE;t_app;t_sensor;x;y;z;accuracy`` [m/s^2], ``GYRO``
  [rad/s], ``MAGN`` [uT], and ``POSI;t_app;counter;latitude;longitude;floor;building`` (the
  truth points the walker marked, WGS84 degrees). PRES, LIGH, AHRS, GNSS, WIFI, BLUE, SOUN, ... are
  ignored (counted). The layout was checked against the app's own logfile writer and the LOPSI
  group's MATLAB reader (public sources; no real logfile is in this repository, the test builds
  its fixture from that layout): data lines have single ``;`` even where the app's header comment
  shows ``Mag_X(uT);;Mag_Y``, and a POSI line at latitude 0, longitude 0 is a mark whose position
  was never filled in (the app writes the walker's button press; the position is assigned
  afterwards), skipped and counted, never a truth point in the Gulf of Guinea. Sensor lines are timed by their own sensor clock
  moved onto the app clock (the median ``t_app - t_sensor`` of that sensor), so jitter of the app
  timestamps does not reach the IMU; POSI has only the app clock. Positions are turned into metres
  east/north of the first POSI point (equirectangular, exact to millimetres over a building).

Both: the IMU timeline is the accelerometer's (from its first sample); the gyroscope is
interpolated onto it (samples outside its span trimmed), the magnetometer too (NaN outside) and
kept as the ``mx,my,mz`` stream of ``imu.csv``. Truth points become ``truth.csv`` on the same clock,
with the heading of the leg to the next point (the last point: of the leg before; a point repeated
at the same place keeps the previous heading). Units and rate are checked as for every import
(:func:`~runtime.recording.importers.common.check_rate`, ``acc_scale_from_gravity``). Lines that do
not parse are dropped and counted with the first line number, as everywhere.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from runtime.errors import RecordingError
from runtime.recording import rows as R
from runtime.recording.importers.common import (ImportReport, ImuArrays, acc_scale_from_gravity, align, check_out,
                                                check_rate, write_recording)
from runtime.recording.meta import RecordingMeta
from runtime.values import TruthSample

__all__ = ["read_indoor_location", "read_getsensordata", "import_logfile", "LOGFILE_FORMATS", "LogStreams"]

EARTH_RADIUS_M = 6_371_008.8  # [m] mean Earth radius (IUGG)
_ILC_TYPES = {"TYPE_ACCELEROMETER": "acc", "TYPE_GYROSCOPE": "gyro", "TYPE_MAGNETIC_FIELD": "mag"}
_GSD_TYPES = {"ACCE": "acc", "GYRO": "gyro", "MAGN": "mag"}


@dataclass
class LogStreams:
    """What a logfile held: per sensor (times [s], (N, 3) values), truth points (t [s], x [m], y [m])."""

    sensors: dict[str, tuple[list[float], list[list[float]]]] = field(
        default_factory=lambda: {"acc": ([], []), "gyro": ([], []), "mag": ([], [])})
    truth: list[tuple[float, float, float]] = field(default_factory=list)
    ignored: dict[str, int] = field(default_factory=dict)
    device: str = ""

    def add(self, kind: str, t: float, xyz: list[float]) -> None:
        ts, vs = self.sensors[kind]
        ts.append(t)
        vs.append(xyz)


def _lines(path: Path, max_bytes: int):
    R.check_size(path, max_bytes)
    with R.open_binary(path) as fh:
        yield from R.iter_lines(fh, where=str(path))


def read_indoor_location(path: str | os.PathLike, drops: R.DropCounter, *, max_bytes: int = R.MAX_INPUT_BYTES
                         ) -> LogStreams:
    """The streams of an Indoor Location Competition path file (times in s from the epoch)."""
    out = LogStreams()
    for line in _lines(Path(path), max_bytes):
        text = line.text.strip()
        if line.binary or line.too_long:
            drops.drop(R.BINARY, line.number)
            continue
        if not text:
            continue
        if text.startswith("#"):
            if "Model:" in text:
                fields = dict(f.split(":", 1) for f in text[1:].split("\t") if ":" in f)
                out.device = " ".join(v.strip() for k, v in fields.items() if k.strip() in ("Brand", "Model"))
            continue
        fields = text.split("\t")
        kind = fields[1] if len(fields) > 1 else ""
        if kind in _ILC_TYPES or kind == "TYPE_WAYPOINT":
            n = 3 if kind in _ILC_TYPES else 2
            t_ms = R.parse_time(fields[0])
            v = R.parse_floats(fields[2:2 + n]) if len(fields) >= 2 + n else None
            if t_ms is None or v is None:
                drops.drop(R.NON_NUMERIC, line.number)
                continue
            if kind == "TYPE_WAYPOINT":
                out.truth.append((t_ms * 1e-3, v[0], v[1]))
            else:
                out.add(_ILC_TYPES[kind], t_ms * 1e-3, v)
        else:
            out.ignored[kind or "?"] = out.ignored.get(kind or "?", 0) + 1
    return out


def read_getsensordata(path: str | os.PathLike, drops: R.DropCounter, *, max_bytes: int = R.MAX_INPUT_BYTES
                       ) -> LogStreams:
    """The streams of a GetSensorData logfile (times in s on the app clock; truth in metres)."""
    out = LogStreams()
    raw: dict[str, list[tuple[float, float, list[float]]]] = {"acc": [], "gyro": [], "mag": []}
    posi: list[tuple[float, float, float]] = []
    for line in _lines(Path(path), max_bytes):
        text = line.text.strip()
        if line.binary or line.too_long:
            drops.drop(R.BINARY, line.number)
            continue
        if not text or text.startswith("%"):
            continue
        fields = text.split(";")
        kind = fields[0].strip()
        if kind in _GSD_TYPES:
            v = R.parse_floats(fields[1:6]) if len(fields) >= 6 else None
            if v is None:
                drops.drop(R.NON_NUMERIC, line.number)
                continue
            raw[_GSD_TYPES[kind]].append((v[0], v[1], v[2:5]))
        elif kind == "POSI":
            v = R.parse_floats(fields[1:5]) if len(fields) >= 5 else None
            if v is None or not (-90.0 <= v[2] <= 90.0 and -180.0 <= v[3] <= 180.0):
                drops.drop(R.NON_NUMERIC, line.number)
                continue
            if v[2] == 0.0 and v[3] == 0.0:  # a mark whose position was never filled in (see the module doc)
                out.ignored["POSI without a position (0, 0)"] = out.ignored.get("POSI without a position (0, 0)", 0) + 1
                continue
            posi.append((v[0], v[2], v[3]))
        else:
            out.ignored[kind or "?"] = out.ignored.get(kind or "?", 0) + 1
    for kind, rows in raw.items():
        if rows:
            offset = float(np.median([app - sensor for app, sensor, _ in rows]))  # sensor clock -> app clock
            for _, sensor, xyz in rows:
                out.add(kind, sensor + offset, xyz)
    if posi:
        lat0, lon0 = math.radians(posi[0][1]), math.radians(posi[0][2])
        for t, lat, lon in posi:
            x = EARTH_RADIUS_M * math.cos(lat0) * (math.radians(lon) - lon0)
            y = EARTH_RADIUS_M * (math.radians(lat) - lat0)
            out.truth.append((t, x, y))
    return out


def _sorted(ts: list[float], vs: list[list[float]], kind: str, notes: list[str]) -> tuple[np.ndarray, np.ndarray]:
    """Time-ordered samples with strictly increasing times (repeats dropped, noted)."""
    t = np.asarray(ts, dtype=float)
    v = np.asarray(vs, dtype=float).reshape(-1, 3)
    order = np.argsort(t, kind="stable")
    t, v = t[order], v[order]
    keep = np.ones(t.size, dtype=bool)
    keep[1:] = t[1:] > t[:-1]
    if not keep.all():
        notes.append(f"{int(np.count_nonzero(~keep))} {kind} lines dropped: same time as the one before")
    return t[keep], v[keep]


def truth_samples(points: list[tuple[float, float, float]], t0: float) -> list[TruthSample]:
    """Truth points as samples on the recording clock, heading along the legs (see module doc)."""
    pts = sorted(points)
    pts = [p for i, p in enumerate(pts) if i == 0 or p[0] > pts[i - 1][0]]
    out: list[TruthSample] = []
    heading = 0.0
    for i, (t, x, y) in enumerate(pts):
        nxt = pts[i + 1] if i + 1 < len(pts) else None
        prv = pts[i - 1] if i > 0 else None
        a, b = ((x, y), nxt[1:]) if nxt is not None else ((prv[1], prv[2]), (x, y)) if prv else ((x, y), (x, y))
        if math.hypot(b[0] - a[0], b[1] - a[1]) > 1e-6:
            heading = math.atan2(b[1] - a[1], b[0] - a[0])
        out.append(TruthSample(t - t0, x, y, heading))
    return out


def to_arrays(streams: LogStreams, where: str, notes: list[str]) -> tuple[ImuArrays, float]:
    """The IMU arrays on the accelerometer's timeline, and its first time (the recording's zero) [s]."""
    t_acc, acc = _sorted(*streams.sensors["acc"], "accelerometer", notes)
    if t_acc.size == 0:
        raise RecordingError("no usable accelerometer lines", where=where,
                             hint="is this the right format? see arianna import --help")
    check_rate(t_acc, where + " (accelerometer)", column="timestamp")
    acc = acc * acc_scale_from_gravity(acc, "acceleration", notes)
    others = {k: _sorted(*streams.sensors[k], k, notes) for k in ("gyro", "mag")}
    series = {k: v for k, v in others.items() if v[0].size}
    keep, aligned = align(t_acc, series, trim={"gyro"})
    if not keep.all():
        notes.append(f"{int(np.count_nonzero(~keep))} accelerometer samples outside the gyroscope time span trimmed")
    t0 = float(t_acc[keep][0]) if keep.any() else float(t_acc[0])
    data = ImuArrays(t_acc - t0, acc, aligned.get("gyro"), aligned.get("mag")).select(keep)
    return data, t0


def import_logfile(fmt: str, src: str | os.PathLike, out: str | os.PathLike, *, overwrite: bool = False,
                   device: str = "", max_bytes: int = R.MAX_INPUT_BYTES) -> ImportReport:
    """Import an ``indoor-location`` or ``getsensordata`` logfile (with its truth) as a recording."""
    if fmt not in LOGFILE_FORMATS:
        raise RecordingError(f"unknown logfile format {fmt!r}", where=os.fspath(src))
    out_p, src_p = Path(out), Path(src)
    check_out(out_p, overwrite)
    drops = R.DropCounter(src_p.name)
    streams = LOGFILE_FORMATS[fmt](src_p, drops, max_bytes=max_bytes)
    notes: list[str] = []
    data, t0 = to_arrays(streams, str(src_p), notes)
    truth = truth_samples(streams.truth, t0)
    if drops.message():
        notes.insert(0, drops.message())
    if streams.ignored:
        notes.append("lines of other sensors ignored: " + ", ".join(f"{k} {n}" for k, n in sorted(streams.ignored.items())))
    notes.append(f"{len(truth)} truth points written to truth.csv" if truth else "no truth points in the file")
    data.problems = notes
    data.dropped = dict(drops.counts)
    meta = RecordingMeta(device=device or streams.device, source=fmt,
                         extra={"imported_from": src_p.name, "truth": "waypoints" if fmt == "indoor-location" else "POSI"})
    return write_recording(out_p, meta, data, fmt=fmt, source=os.fspath(src), truth=truth)


LOGFILE_FORMATS = {"indoor-location": read_indoor_location, "getsensordata": read_getsensordata}
