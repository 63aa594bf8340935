"""Open and read a recording folder (format ``arianna-recording/1``).

:func:`open_recording` checks the whole folder up front and raises one :class:`RecordingError`
listing *everything* fatal: missing ``meta.yaml``/``imu.csv``, an unknown format version, bad
headers, frames listed but missing, an ``imu.csv`` without a single usable row. What is not fatal
is collected in :attr:`Recording.problems` and kept up to date while the iterators run: dropped
IMU rows (NaN/inf/non-numeric, wrong field count, time going backwards or repeating, truncated
last line), unreadable frames.

Streams are read lazily: :meth:`Recording.imu` reads ``imu.csv`` line by line,
:meth:`Recording.frames` decodes one image at a time, :meth:`Recording.stream` merges both in time
order (at equal times the IMU sample comes first).
"""

from __future__ import annotations

import heapq
import os
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import yaml

from runtime.errors import RecordingError
from runtime.recording import rows as R
from runtime.recording.frames import FrameIndex
from runtime.recording.meta import RecordingMeta, meta_from_dict
from runtime.recording.table import Table, read_tail_time
from runtime.values import FrameSample, ImuSample, TruthSample

__all__ = ["Recording", "open_recording", "IMU_COLUMNS", "MAG_COLUMNS", "TRUTH_COLUMNS"]

IMU_COLUMNS = ("t_s", "ax", "ay", "az", "gx", "gy", "gz")
MAG_COLUMNS = ("mx", "my", "mz")
TRUTH_COLUMNS = ("t_s", "x", "y", "heading")
MAX_META_BYTES = 1_000_000  # [bytes] a meta.yaml larger than this is not a meta.yaml


class Recording:
    """An opened, validated recording. Create with :func:`open_recording`.

    Attributes:
        path: the recording folder.
        meta: its ``meta.yaml``.
    """

    def __init__(self, path: Path, meta: RecordingMeta, imu: Table, frames: FrameIndex, truth: Table | None,
                 notes: list[str]) -> None:
        self.path = path
        self.meta = meta
        self._imu = imu
        self._frames = frames
        self._truth = truth
        self._notes = notes
        self._imu_drops = R.DropCounter("imu.csv")
        self._truth_drops = R.DropCounter("truth.csv")
        self._imu_last_t: float | None = None

    # ------------------------------------------------------------------ problems

    @property
    def problems(self) -> list[str]:
        """Non-fatal problems found so far (updated while the iterators run)."""
        out = list(self._notes) + list(self._frames.problems)
        for counter in (self._imu_drops, self._frames.decode_drops, self._truth_drops):
            msg = counter.message()
            if msg:
                out.append(msg)
        return out

    def controls(self) -> list:
        """The walker's controls of a live walk (``controls.csv``, :mod:`runtime.recording.controls`), [] when none.

        Raises:
            RecordingError: a bad ``controls.csv`` (file and line say where).
        """
        from runtime.recording.controls import read_controls

        return read_controls(self.path)

    # ------------------------------------------------------------------ IMU

    def _imu_rows(self) -> Iterator[list[float]]:
        last = None
        for _, values in self._imu.rows(self._imu_drops):
            last = values[0]
            yield values
        self._imu_last_t = last

    def imu(self) -> Iterator[ImuSample]:
        """IMU samples in time order, streamed from ``imu.csv``; bad rows are dropped and counted."""
        if self._imu.has:
            for v in self._imu_rows():
                yield ImuSample(*v)
        else:
            for v in self._imu_rows():
                yield ImuSample(v[0], v[1], v[2], v[3], v[4], v[5], v[6])

    def imu_array(self) -> np.ndarray:
        """All IMU samples as an (N, 7) float array of ``t_s, ax, ay, az, gx, gy, gz``."""
        rows = [v[:7] for v in self._imu_rows()]
        return np.asarray(rows, dtype=float).reshape(-1, 7)

    @property
    def has_magnetometer(self) -> bool:
        """``imu.csv`` has ``mx,my,mz`` columns."""
        return bool(self._imu.has)

    # ------------------------------------------------------------------ frames

    @property
    def has_frames(self) -> bool:
        """The recording has at least one listed frame."""
        return bool(self._frames.t_s.size)

    def frames(self, width: int | None = None, height: int | None = None) -> Iterator[FrameSample]:
        """Frames in time order, decoded lazily; optional resize (one of width/height keeps aspect)."""
        return self._frames.iter_frames(width, height)

    @property
    def frame_drops(self) -> R.DropCounter:
        """Frames dropped while decoding so far (unreadable, too large)."""
        return self._frames.decode_drops

    @property
    def imu_drops(self) -> R.DropCounter:
        """IMU rows dropped so far by the last pass over ``imu.csv``."""
        return self._imu_drops

    def frame_times(self) -> np.ndarray:
        """Times [s] of the listed frames."""
        return self._frames.t_s.copy()

    # ------------------------------------------------------------------ truth

    @property
    def has_truth(self) -> bool:
        """The recording has a ``truth.csv``."""
        return self._truth is not None

    def truth(self) -> list[TruthSample]:
        """Ground truth samples, or an empty list when there is no ``truth.csv``."""
        if self._truth is None:
            return []
        return [TruthSample(*v) for _, v in self._truth.rows(self._truth_drops)]

    # ------------------------------------------------------------------ whole

    @property
    def duration_s(self) -> float:
        """Time [s] of the last IMU sample or frame, whichever is later (0 for an empty recording)."""
        last = self._imu_last_t
        if last is None:
            last = read_tail_time(self._imu.path, len(self._imu.columns))
        ends = [x for x in (last, float(self._frames.t_s[-1]) if self._frames.t_s.size else None) if x is not None]
        return max(ends) if ends else 0.0

    def stream(self, width: int | None = None, height: int | None = None) -> Iterator[ImuSample | FrameSample]:
        """IMU samples and frames merged in time order (IMU first at equal times)."""
        return heapq.merge(self.imu(), self.frames(width, height), key=lambda s: s.t_s)

    def __repr__(self) -> str:
        return f"Recording({os.fspath(self.path)!r}, source={self.meta.source!r})"


def _load_meta(path: Path, errors: list[str]) -> RecordingMeta:
    meta_path = path / "meta.yaml"
    if not meta_path.is_file():
        errors.append("meta.yaml is missing")
        return RecordingMeta()
    try:
        if meta_path.stat().st_size > MAX_META_BYTES:
            errors.append(f"meta.yaml is over {MAX_META_BYTES} bytes: not a recording's meta.yaml")
            return RecordingMeta()
        raw = yaml.safe_load(meta_path.read_bytes().decode("utf-8"))
    except UnicodeDecodeError:
        errors.append("meta.yaml is not UTF-8 text")
        return RecordingMeta()
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}" if mark is not None else ""
        errors.append(f"meta.yaml is not valid YAML{where}: {getattr(exc, 'problem', None) or exc}")
        return RecordingMeta()
    except (OSError, RecursionError, ValueError) as exc:
        errors.append(f"meta.yaml cannot be read: {exc}")
        return RecordingMeta()
    meta, meta_errors = meta_from_dict(raw)
    errors.extend(meta_errors)
    return meta


def open_recording(path: str | os.PathLike, *, max_pixels: int | None = None) -> Recording:
    """Open and check a recording folder; frames over ``max_pixels`` pixels are never decoded.

    Raises:
        RecordingError: with every fatal problem of the folder in one message.
    """
    folder = Path(path)
    if not folder.is_dir():
        what = "does not exist" if not folder.exists() else "is a file, not a recording folder"
        raise RecordingError(what, where=str(folder),
                             hint="a recording is a folder with meta.yaml and imu.csv; turn phone exports into one with 'arianna import'")
    errors: list[str] = []
    notes: list[str] = []
    meta = _load_meta(folder, errors)
    imu = Table(folder / "imu.csv", IMU_COLUMNS, MAG_COLUMNS)
    if not imu.path.is_file():
        errors.append("imu.csv is missing")
    else:
        errors.extend(imu.errors)
        if imu.unknown:
            notes.append(f"imu.csv: unknown column(s) ignored: {', '.join(imu.unknown)}")
    frames = FrameIndex(folder, max_pixels=max_pixels)
    errors.extend(frames.errors)
    truth = None
    if (folder / "truth.csv").is_file():
        truth = Table(folder / "truth.csv", TRUTH_COLUMNS)
        errors.extend(truth.errors)
    if not errors:
        _check_has_imu(imu, errors)
    if errors:
        _raise(folder, errors)
    return Recording(folder, meta, imu, frames, truth, notes)


def _check_has_imu(imu: Table, errors: list[str]) -> None:
    """Fatal when ``imu.csv`` has no usable row; reads only up to the first one."""
    drops = R.DropCounter("imu.csv")
    rows = imu.rows(drops)
    if next(rows, None) is None:
        why = drops.message()
        errors.append("imu.csv has no usable IMU sample" + (f" ({why})" if why else " (no data rows)"))
    rows.close()


def _raise(folder: Path, errors: list[str]) -> None:
    n = len(errors)
    head = "cannot use this recording" if n == 1 else f"cannot use this recording, {n} problems"
    raise RecordingError(
        head + ":\n  - " + "\n  - ".join(errors),
        where=str(folder),
        hint="fix or re-export the files listed; 'arianna import' writes valid recordings",
    )
