"""Sensor Logger (tszheichoi/awesome-sensor-logger) exports -> recordings.

An export is a folder or a zip of one CSV per sensor, each with columns ``time`` (epoch ns),
optionally ``seconds_elapsed`` (s), then ``z, y, x`` (matched by name, so order does not matter),
plus ``Metadata.csv`` (one row: ``device name``, ``platform``, ``appVersion``, ...). ``Barometer.csv``
(``time``, ``seconds_elapsed``, ``relativeAltitude``, ``pressure``), when there is one, becomes the
recording's ``pressure.csv`` on the same clock (the unit told from the values: hPa or kPa).

Acceleration. The recording needs specific force with gravity (Android ``TYPE_ACCELEROMETER``):
``TotalAcceleration.csv`` is that; otherwise ``Accelerometer.csv`` (Sensor Logger's is *without*
gravity) plus ``Gravity.csv`` interpolated onto its times, ``a = a_lin + g``.

Platforms. Android files are in m/s^2 with a flat, screen-up phone reading +9.81 on z. iOS files
(CoreMotion) have the opposite sign (flat phone: z < 0), so iOS acceleration is negated unless
``Metadata.csv`` says the export was standardised. The unit is decided from the data on every
platform, never from the platform: older iOS exports are in g, recent ones already in m/s^2 (their
Gravity.csv reads 9.807), so the median ``|a|`` (gravity included) says which, and a file in g is
multiplied by ``G0 = 9.80665 m/s^2`` (:func:`~runtime.recording.importers.common.acc_scale_from_gravity`).
Without a platform in ``Metadata.csv`` it is inferred from the magnitude (median ``|a|`` under 3
means units of g, i.e. an old iOS export). Gyroscope (rad/s) and magnetometer (uT) use the same
axes and signs on both. The accelerometer's rate must be 10-1000 Hz (else exit 2).

Timeline: the accelerometer's times; gyroscope and gravity are linearly interpolated onto them
and the accelerometer samples outside their span are trimmed; the magnetometer reads NaN outside
its span. A camera video in the export (``*.mp4``/``*.mov`` whose name is not the microphone's) is
decoded into ``frames.avi``; its frame ``k`` is put at its own timestamp measured from the first
accelerometer sample (Sensor Logger gives no finer sync; the report says so).
"""

from __future__ import annotations

import csv
import io
import os
import tempfile
from pathlib import Path, PurePosixPath

import numpy as np

from runtime.errors import RecordingError
from runtime.recording import rows as R
from runtime.recording.importers.common import (G0, ImportReport, ImuArrays, acc_scale_from_gravity, align,
                                                check_out, check_rate, pressure_samples, write_recording)
from runtime.recording.importers.sensor_table import SensorTable, read_sensor_table
from runtime.recording.importers.video import iter_video_frames
from runtime.recording.meta import RecordingMeta

__all__ = ["import_sensorlogger", "read_sensorlogger", "G0"]

_VIDEO_SUFFIXES = (".mp4", ".mov", ".m4v", ".avi")
_TIME_SCALE = {"time": 1e-9, "seconds_elapsed": 1.0}  # [s per unit]


def _classify(name: str) -> str | None:
    n = name.strip().lower()
    if n in ("time", "seconds_elapsed", "x", "y", "z"):
        return n
    return None


def _classify_baro(name: str) -> str | None:
    n = name.strip().lower()
    return n if n in ("time", "seconds_elapsed", "pressure") else None


def _table(ex, member: str) -> SensorTable:
    with ex.open(member) as fh:
        return read_sensor_table(fh, ex.where(member), _classify, ("x", "y", "z"), ("time", "seconds_elapsed"))


def _metadata(ex) -> dict[str, str]:
    member = ex.find("Metadata.csv")
    if member is None:
        return {}
    text = ex.read_bytes(member).decode("utf-8", errors="replace").lstrip("\ufeff")
    try:
        rows = list(csv.reader(io.StringIO(text)))
    except csv.Error:  # e.g. a field over csv's 131072-character limit: the metadata is only informational
        return {}
    if len(rows) < 2:
        return {}
    return {k.strip().lower(): v.strip() for k, v in zip(rows[0], rows[1])}


def _clock(tables: list[SensorTable]) -> str:
    """The time column every table has: ``time`` (ns) if all have it, else ``seconds_elapsed``."""
    if all(t.time_key == "time" for t in tables):
        return "time"
    if all(t.time_key == "seconds_elapsed" or "seconds_elapsed" in t.values for t in tables):
        return "seconds_elapsed"
    raise RecordingError("the sensor files do not share a time column (time or seconds_elapsed)",
                         where=", ".join(t.label for t in tables))


def _times(table: SensorTable, clock: str, t0: int | float) -> np.ndarray:
    raw = table.t_raw if table.time_key == clock else table.values[clock].tolist()
    return np.array([r - t0 for r in raw], dtype=float) * _TIME_SCALE[clock]


def _platform(meta: dict[str, str], acc: np.ndarray, notes: list[str]) -> str:
    platform = meta.get("platform", "").lower()
    if platform in ("ios", "android"):
        return platform
    guess = "ios" if acc.size and float(np.median(np.linalg.norm(acc, axis=1))) < 3.0 else "android"
    notes.append(f"Metadata.csv gives no platform; guessed {guess} from the acceleration magnitude")
    return guess


def _android_acc(acc: np.ndarray, keep: np.ndarray, meta: dict[str, str], notes: list[str]
                 ) -> tuple[np.ndarray, str]:
    """Acceleration in the Android convention, and the platform it came from."""
    platform = _platform(meta, acc[keep], notes)
    standardised = meta.get("standardisation", meta.get("standardised", "")).lower() in ("true", "yes", "1")
    scale = acc_scale_from_gravity(acc[keep], "acceleration", notes)
    if platform == "ios" and not standardised:
        unit = "g" if scale != 1.0 else "m/s^2"
        notes.append(f"iOS export: acceleration in {unit} (iOS sign) converted to m/s^2 (Android sign)")
        return -scale * acc, platform
    return scale * acc, platform


def read_sensorlogger(ex, notes: list[str]) -> tuple[ImuArrays, dict[str, str]]:
    """Read the IMU part of an opened export (an :class:`ExportSource`); ``notes`` collects remarks."""
    meta = _metadata(ex)
    total, lin = ex.find("TotalAcceleration.csv"), ex.find("Accelerometer.csv")
    grav, gyro_m = ex.find("Gravity.csv"), ex.find("Gyroscope.csv")
    mag_m = ex.find("Magnetometer.csv")
    if total is None and (lin is None or grav is None):
        have = ", ".join(PurePosixPath(m).name for m in ex.members[:12]) or "nothing"
        raise RecordingError(
            "no acceleration with gravity: need TotalAcceleration.csv, or Accelerometer.csv plus Gravity.csv "
            f"(found: {have})", where=str(ex.path),
            hint="enable TotalAcceleration (or Accelerometer and Gravity) in Sensor Logger and export again")
    acc_t = _table(ex, total or lin)
    others = {"gravity": _table(ex, grav)} if total is None else {}
    if gyro_m:
        others["gyro"] = _table(ex, gyro_m)
    if mag_m:
        others["mag"] = _table(ex, mag_m)
    tables = [acc_t, *others.values()]
    for t in tables:
        if t.drops.message():
            notes.append(t.drops.message())
    if len(acc_t) == 0:
        raise RecordingError("no usable accelerometer rows", where=acc_t.label, hint="; ".join(notes) or None)
    clock = _clock(tables)
    t0 = acc_t.t_raw[0] if acc_t.time_key == clock else acc_t.values[clock][0]
    t_s = _times(acc_t, clock, t0)
    check_rate(t_s, acc_t.label, column=clock)
    keep, aligned = align(t_s, {k: (_times(v, clock, t0), v.xyz()) for k, v in others.items()},
                          trim={"gravity", "gyro"})
    acc, platform = _android_acc(acc_t.xyz() + aligned.get("gravity", 0.0), keep, meta, notes)
    if not keep.all():
        notes.append(f"{int(np.count_nonzero(~keep))} accelerometer samples outside the gyroscope/gravity "
                     "time span trimmed")
    data = ImuArrays(t_s, acc, aligned.get("gyro"), aligned.get("mag"))
    data = data.select(keep)  # times stay on the first accelerometer sample's clock (the video's too)
    baro = ex.find("Barometer.csv")
    if baro is not None:  # time, seconds_elapsed, relativeAltitude, pressure: on the same clock
        with ex.open(baro) as fh:
            bt = read_sensor_table(fh, ex.where(baro), _classify_baro, ("pressure",), ("time", "seconds_elapsed"))
        if bt.drops.message():
            notes.append(bt.drops.message())
        if len(bt) and (bt.time_key == clock or clock in bt.values):
            data.pressure = pressure_samples(_times(bt, clock, t0), bt.values["pressure"], "", bt.label, notes)
        elif len(bt):
            notes.append(f"{bt.label}: no {clock} column like the other sensors'; the barometer is left out")
    data.problems = list(notes)
    data.dropped = {}
    for t in tables:
        for reason, n in t.drops.counts.items():
            data.dropped[reason] = data.dropped.get(reason, 0) + n
    return data, {**meta, "platform": platform}


def _video_member(ex) -> str | None:
    videos = [m for m in ex.members if PurePosixPath(m).suffix.lower() in _VIDEO_SUFFIXES
              and not any(w in PurePosixPath(m).name.lower() for w in ("microphone", "audio"))]
    return min(videos, key=lambda m: (m.count("/"), m)) if videos else None


def import_sensorlogger(
    src: str | os.PathLike,
    out: str | os.PathLike,
    *,
    overwrite: bool = False,
    device: str = "",
    frame_width: int | None = None,
    max_bytes: int = R.MAX_INPUT_BYTES,
) -> ImportReport:
    """Import a Sensor Logger export (folder or zip) as a recording at ``out``.

    Args:
        src: the export folder or zip.
        out: recording folder to write (refused if it exists, unless ``overwrite``).
        device: phone model for ``meta.yaml`` (default: Metadata.csv's device name).
        frame_width: downscale video frames to this width [px] (aspect kept); None keeps them.
        max_bytes: largest file accepted.
    """
    from runtime.recording.importers.source import ExportSource

    out_p = Path(out)
    check_out(out_p, overwrite)
    notes: list[str] = []
    with ExportSource(src, max_bytes=max_bytes, what="Sensor Logger export") as ex, \
            tempfile.TemporaryDirectory(prefix="arianna-import-") as tmp:
        data, info = read_sensorlogger(ex, notes)
        video = _video_member(ex)
        frames = None
        if video is not None:
            frames = iter_video_frames(ex.local_path(video, Path(tmp)), ex.where(video), frame_width, data.problems)
            data.problems.append(f"video {PurePosixPath(video).name}: frames timed from the first accelerometer "
                                 "sample (the export has no finer sync)")
        meta = RecordingMeta(
            device=device or info.get("device name", "") or info.get("model", ""), source="sensorlogger",
            extra={"imported_from": Path(src).name, "platform": info.get("platform", ""),
                   "app_version": info.get("appversion", "")},
        )
        return write_recording(out_p, meta, data, fmt="sensorlogger", source=os.fspath(src), frames=frames)
