"""phyphox CSV exports -> recordings.

phyphox (RWTH Aachen) exports an experiment as a zip (or, unpacked, a folder) with one CSV per
sensor view, e.g. ``Accelerometer.csv`` with ``"Time (s)","Acceleration x (m/s^2)",...`` and
``Gyroscope.csv`` with ``"Time (s)","Gyroscope x (rad/s)",...``; single-sensor experiments write
``Raw Data.csv``; ``meta/device.csv`` holds ``property,value`` rows (deviceModel, deviceBrand).

Headers are matched by meaning, not by exact text: ``<quantity> <axis> (<unit>)`` with the
quantity compared case-insensitively (acceleration, gyroscope / angular velocity / rotation rate,
magnetic field) and the unit normalised (``m/s^2``, ``m/s²``, ``ms^-2``, ``g``; ``rad/s``,
``deg/s``, ``°/s``; ``µT``, ``uT``, ``mT``; ``s``, ``ms``) and converted to SI (m/s^2, rad/s, uT,
s). The delimiter is sniffed (comma, tab, semicolon with decimal comma). "Linear acceleration" (no
gravity) and "absolute acceleration" columns are not specific force and are not used.

phyphox reports acceleration with gravity in the Android convention on every platform (flat
phone: +9.81 on z), as the recording wants. Timeline: the accelerometer's times, relative to its
first sample; the gyroscope is interpolated onto them (samples outside its span are trimmed), the
magnetometer reads NaN outside its span. A ``Pressure.csv`` (``"Time (s)","Pressure (hPa)"``; kPa,
Pa and mbar are converted) becomes the recording's ``pressure.csv`` on the same clock.
"""

from __future__ import annotations

import csv
import io
import math
import os
import re
from pathlib import Path, PurePosixPath

import numpy as np

from runtime.errors import RecordingError
from runtime.recording import rows as R
from runtime.recording.importers.common import (ImportReport, ImuArrays, acc_scale_from_gravity, align, check_out,
                                                check_rate, pressure_samples, write_recording)
from runtime.recording.importers.sensor_table import SensorTable, read_sensor_table
from runtime.recording.meta import RecordingMeta

__all__ = ["import_phyphox", "read_phyphox", "classify_header"]

G0 = 9.80665  # [m/s^2]
_UNITS = {
    "acc": {"m/s^2": 1.0, "m/s2": 1.0, "ms^-2": 1.0, "m*s^-2": 1.0, "m/s/s": 1.0, "g": G0, "": 1.0},
    "gyro": {"rad/s": 1.0, "rads^-1": 1.0, "rad*s^-1": 1.0, "deg/s": math.pi / 180, "°/s": math.pi / 180,
             "dps": math.pi / 180, "": 1.0},
    "mag": {"ut": 1.0, "microtesla": 1.0, "mt": 1000.0, "nt": 1e-3, "t": 1e6, "gauss": 100.0, "g": 100.0, "": 1.0},
    "t": {"s": 1.0, "sec": 1.0, "ms": 1e-3, "": 1.0},
}
_HEADER = re.compile(r"^\s*(?P<q>.*?)\s*(?:[\(\[](?P<unit>[^()\[\]]*)[\)\]])?\s*$")


def _unit(text: str | None) -> str:
    u = (text or "").strip().lower().replace(" ", "")
    for a, b in (("²", "^2"), ("**", "^"), ("µ", "u"), ("μ", "u"), ("⁻¹", "^-1"), ("−", "-"), ("⋅", "*"), ("·", "*")):
        u = u.replace(a, b)
    return u


def _kind(quantity: str) -> str | None:
    q = quantity.lower().strip()
    if q in ("time", "t", "timestamp"):
        return "t"
    if "linear" in q or "absolute" in q:
        return "lin" if "linear" in q else None
    if q.startswith("acceleration") or q.startswith("accelerometer"):
        return "acc"
    if any(w in q for w in ("gyroscope", "gyro", "angular velocity", "rotation rate", "angular rate")):
        return "gyro"
    if any(w in q for w in ("magnetic field", "magnetometer", "magnetic flux")):
        return "mag"
    return None


def classify_header(name: str) -> tuple[str, float] | None:
    """``("acc_x", scale_to_si)`` for one phyphox header name, ``("t", scale)``; None when not used.

    Raises:
        RecordingError: a sensor column with a unit this importer does not know.
    """
    m = _HEADER.match(name.strip().strip('"'))
    if not m:  # pragma: no cover - the pattern matches any text
        return None
    q, unit = m.group("q"), _unit(m.group("unit"))
    axis = ""
    parts = q.rsplit(" ", 1)
    if len(parts) == 2 and parts[1].lower() in ("x", "y", "z"):
        q, axis = parts[0], parts[1].lower()
    kind = _kind(q)
    if kind is None or (kind == "t") == bool(axis):
        return None
    scale = _UNITS.get(kind if kind != "lin" else "acc", {}).get(unit)
    if scale is None:
        known = ", ".join(u for u in _UNITS[kind if kind != "lin" else "acc"] if u)
        raise RecordingError(f"column {name!r}: unknown unit {m.group('unit')!r} (known: {known})")
    return (kind if kind == "t" else f"{kind}_{axis}"), scale


def _read_table(ex, member: str) -> tuple[SensorTable, dict[str, float]]:
    scales: dict[str, float] = {}
    label = ex.where(member)

    def classify(name: str) -> str | None:
        try:
            hit = classify_header(name)
        except RecordingError as exc:
            raise RecordingError(exc.message, where=f"{label}:1") from None
        if hit is None:
            return None
        scales.setdefault(hit[0], hit[1])
        return hit[0]

    with ex.open(member) as fh:
        return read_sensor_table(fh, label, classify, (), "t"), scales


def _device(ex) -> str:
    member = ex.find("device.csv")
    if member is None:
        return ""
    text = ex.read_bytes(member).decode("utf-8", errors="replace").lstrip("\ufeff")
    try:
        props = {row[0].strip().lower(): row[1].strip() for row in csv.reader(io.StringIO(text)) if len(row) >= 2}
    except csv.Error:  # e.g. a field over csv's 131072-character limit: the device name is only informational
        return ""
    return " ".join(p for p in (props.get("devicebrand", ""), props.get("devicemodel", "")) if p)


def _sensor_members(ex) -> list[str]:
    return [m for m in ex.members if PurePosixPath(m).suffix.lower() == ".csv"
            and "meta" not in PurePosixPath(m).parts[:-1] and not PurePosixPath(m).name.startswith("._")]


def _triples(ex, notes: list[str], dropped: dict[str, int]
             ) -> tuple[dict[str, tuple[np.ndarray, np.ndarray, str]], set[str]]:
    """kind -> (raw times [s], (N, 3) SI values, file label); and the kinds seen anywhere."""
    found: dict[str, tuple[np.ndarray, np.ndarray, str]] = {}
    seen: set[str] = set()
    for member in _sensor_members(ex):
        table, scales = _read_table(ex, member)
        if table.drops.message():
            notes.append(table.drops.message())
        for reason, n in table.drops.counts.items():
            dropped[reason] = dropped.get(reason, 0) + n
        if table.time_key not in scales:
            continue
        for kind in ("acc", "gyro", "mag", "lin"):
            keys = tuple(f"{kind}_{a}" for a in "xyz")
            if all(k in table.values for k in keys):
                seen.add(kind)
                if kind not in found:
                    t = np.asarray(table.t_raw, dtype=float) * scales["t"]
                    found[kind] = (t, table.xyz(keys) * np.array([scales[k] for k in keys]), table.label)
    return found, seen


def read_phyphox(ex, notes: list[str]) -> ImuArrays:
    """The IMU part of an opened phyphox export (an :class:`ExportSource`)."""
    dropped: dict[str, int] = {}
    found, seen = _triples(ex, notes, dropped)
    if "acc" not in found or found["acc"][0].size == 0:
        why = ("it has only linear acceleration (without g): record with phyphox's 'Acceleration with g'"
               if "lin" in seen else "no CSV with 'Acceleration x/y/z' columns and a 'Time' column")
        raise RecordingError(f"no usable accelerometer data: {why}", where=str(ex.path),
                             hint="; ".join(notes) or None)
    t_acc, acc, _ = found["acc"]
    check_rate(t_acc, str(ex.path) + " (accelerometer)", column="Time (s)")
    acc = acc * acc_scale_from_gravity(acc, "acceleration", notes)  # the header's unit, checked against |a|
    others = {k: (found[k][0], found[k][1]) for k in ("gyro", "mag") if k in found}
    keep, aligned = align(t_acc, others, trim={"gyro"})
    if not keep.all():
        notes.append(f"{int(np.count_nonzero(~keep))} accelerometer samples outside the gyroscope time span trimmed")
    data = ImuArrays(t_acc - t_acc[0], acc, aligned.get("gyro"), aligned.get("mag"), problems=notes,
                     dropped=dropped).select(keep)
    origin = float(t_acc[np.argmax(keep)]) if keep.any() else float(t_acc[0])
    if data.t_s.size:
        data.t_s = data.t_s - data.t_s[0]
    data.pressure = _pressure(ex, origin, notes)
    return data


_PRESSURE_HEADER = re.compile(r"^\s*(time|pressure)\b\s*(?:[\(\[]\s*([^()\[\]]*?)\s*[\)\]])?", re.I)


def _pressure(ex, origin_s: float, notes: list[str]) -> tuple:
    """The barometer (``Pressure.csv``: ``"Time (s)","Pressure (hPa)"``) on the accelerometer's clock."""
    for member in _sensor_members(ex):
        if "pressure" not in PurePosixPath(member).name.lower():
            continue
        units: dict[str, str] = {}

        def classify(name: str) -> str | None:
            m = _PRESSURE_HEADER.match(name)
            if m is None:
                return None
            key = "t" if m.group(1).lower() == "time" else "p"
            units.setdefault(key, _unit(m.group(2)))
            return key

        with ex.open(member) as fh:
            table = read_sensor_table(fh, ex.where(member), classify, ("p",), "t")
        if table.drops.message():
            notes.append(table.drops.message())
        t_scale = _UNITS["t"].get(units.get("t", ""), None)
        if t_scale is None or not len(table):
            continue
        t = np.asarray(table.t_raw, dtype=float) * t_scale - origin_s
        return pressure_samples(t, table.values["p"], units.get("p", ""), table.label, notes)
    return ()


def import_phyphox(
    src: str | os.PathLike,
    out: str | os.PathLike,
    *,
    overwrite: bool = False,
    device: str = "",
    max_bytes: int = R.MAX_INPUT_BYTES,
) -> ImportReport:
    """Import a phyphox CSV export (zip or folder) as a recording at ``out``."""
    from runtime.recording.importers.source import ExportSource

    out_p = Path(out)
    check_out(out_p, overwrite)
    notes: list[str] = []
    with ExportSource(src, max_bytes=max_bytes, what="phyphox export") as ex:
        data = read_phyphox(ex, notes)
        meta = RecordingMeta(device=device or _device(ex), source="phyphox",
                             extra={"imported_from": Path(src).name})
    return write_recording(out_p, meta, data, fmt="phyphox", source=os.fspath(src))
