"""Write a recording folder atomically: staging folder beside the destination, rename on close.

Usage::

    with RecordingWriter(out, meta) as rec:
        rec.add_imu(ImuSample(...))
        rec.add_frame(t_s, image_bgr)
        rec.add_truth(TruthSample(...))

Everything is written into ``.<name>.staging-<pid>-<random>`` next to ``out``; only a clean
:meth:`RecordingWriter.close` moves it into place with :func:`runtime.fsio.atomic_replace_dir`. An
exception inside the ``with`` block (or a kill) never touches an existing recording at ``out``: the
staging folder is removed (after a kill it stays behind as a hidden folder, never as ``out``).

Precision: times are written with 6 decimals (1 us), sensor values with 7 significant digits.
Frames are PNG (``frames/NNNNNN.png``, low compression for speed) or, with ``video=True``, one
MJPG ``frames.avi`` (frame = index). The writer refuses non-finite values and non-increasing times
(:class:`RecordingError`): the reader would drop such rows, so they are a bug of the producer.
"""

from __future__ import annotations

import math
import os
import secrets
import shutil
from collections import deque
from concurrent.futures import Future, ThreadPoolExecutor
from pathlib import Path
from types import TracebackType
from typing import IO

import numpy as np
import yaml

from runtime.errors import RecordingError
from runtime.fsio import atomic_replace_dir, atomic_write_text
from runtime.recording.meta import RecordingMeta, meta_to_dict
from runtime.values import ImuSample, TruthSample

__all__ = ["RecordingWriter", "PNG_COMPRESSION"]

PNG_COMPRESSION = 1  # zlib level 0-9; 1 is ~5x faster than the default 3 at ~10 % more bytes
VIDEO_FPS = 20.0  # [Hz] nominal rate stored in frames.avi (timing comes from frames.csv)
_BUF_BYTES = 1 << 20  # [bytes] write buffer of the CSV files
_PNG_WORKERS = 2  # threads encoding PNG frames (cv2.imencode releases the GIL)
_PNG_PENDING = 32  # frames queued at most before add_frame waits (bounds memory)
_OWN_FILES = {"meta.yaml", "imu.csv", "frames.csv", "truth.csv", "extra.csv", "frames", "frames.avi", "controls.csv"}


class RecordingWriter:
    """Writes one recording; use as a context manager.

    Args:
        path: destination folder (replaced atomically on close if it exists).
        meta: what goes into ``meta.yaml``.
        video: store frames as ``frames.avi`` (MJPG) instead of PNG files.
        magnetometer: add ``mx,my,mz`` columns to ``imu.csv`` (NaN is written as an empty field).
        png_compression: zlib level for PNG frames.
        jpeg_quality: MJPG quality (0-100) for ``video=True``.
    """

    def __init__(
        self,
        path: str | os.PathLike,
        meta: RecordingMeta,
        *,
        video: bool = False,
        magnetometer: bool = False,
        png_compression: int = PNG_COMPRESSION,
        jpeg_quality: int = 90,
    ) -> None:
        self.path = Path(path)
        self.meta = meta
        self.video = video
        self.magnetometer = magnetometer
        self._png_level = int(png_compression)
        self._jpeg_quality = int(jpeg_quality)
        self.staging = self.path.parent / f".{self.path.name}.staging-{os.getpid()}-{secrets.token_hex(3)}"
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            _remove_stale_staging(self.path)
            self.staging.mkdir()
            self._imu: IO[str] = open(self.staging / "imu.csv", "w", encoding="utf-8", newline="\n",
                                      buffering=_BUF_BYTES)
        except OSError as exc:
            shutil.rmtree(self.staging, ignore_errors=True)
            raise RecordingError(f"cannot write a recording here: {exc.strerror or exc}", where=str(self.path),
                                 hint="choose another --out") from exc
        self._closed = False
        self._imu.write("t_s,ax,ay,az,gx,gy,gz" + (",mx,my,mz" if magnetometer else "") + "\n")
        self._frames_csv: IO[str] | None = None
        self._truth: IO[str] | None = None
        self._extra_written = False
        self._extra: IO[str] | None = None
        self._extra_names: list[str] = []
        self._video_writer = None
        self._video_size: tuple[int, int] | None = None
        self._pool: ThreadPoolExecutor | None = None
        self._pending: deque[Future] = deque()
        self._last_imu_t: float = -math.inf
        self._last_frame_t: float = -math.inf
        self._last_truth_t: float = -math.inf
        self.n_imu = 0
        self.n_frames = 0
        self.n_truth = 0
        self.controls: list = []  # RecordedControl, written as controls.csv on close

    # ------------------------------------------------------------------ context manager

    def __enter__(self) -> "RecordingWriter":
        return self

    def __exit__(
        self, exc_type: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        if exc_type is None:
            self.close()
        else:
            self.abort()

    # ------------------------------------------------------------------ streams

    def add_imu(self, s: ImuSample) -> None:
        """Append one IMU sample; its time must be after the previous one (at 1 us resolution)."""
        t = round(s.t_s, 6)
        vals = (s.ax, s.ay, s.az, s.gx, s.gy, s.gz)
        if not (math.isfinite(t) and all(math.isfinite(v) for v in vals)):
            raise RecordingError(f"IMU sample {self.n_imu} at t_s={s.t_s!r} has a non-finite value: {s}")
        if t <= self._last_imu_t:
            raise RecordingError(
                f"IMU sample {self.n_imu} at t_s={s.t_s:.6f} is not after the previous one "
                f"({self._last_imu_t:.6f}); IMU times must increase by at least 1 us"
            )
        self._last_imu_t = t
        line = f"{t:.6f},{s.ax:.7g},{s.ay:.7g},{s.az:.7g},{s.gx:.7g},{s.gy:.7g},{s.gz:.7g}"
        if self.magnetometer:
            line += "," + ",".join(f"{m:.7g}" if math.isfinite(m) else "" for m in (s.mx, s.my, s.mz))
        self._imu.write(line + "\n")
        self.n_imu += 1

    def add_frame(self, t_s: float, image_bgr: np.ndarray) -> int:
        """Append one frame (BGR or gray uint8); returns its index in ``frames.csv``."""
        import cv2

        t = round(float(t_s), 6)
        if not math.isfinite(t) or t <= self._last_frame_t:
            raise RecordingError(f"frame {self.n_frames} at t_s={t_s!r} is not after the previous one ({self._last_frame_t})")
        img = np.asarray(image_bgr)
        if img.dtype != np.uint8 or img.ndim not in (2, 3) or (img.ndim == 3 and img.shape[2] not in (1, 3)):
            raise RecordingError(f"frame {self.n_frames}: expected a uint8 HxW or HxWx3 image, got {img.dtype} {img.shape}")
        if img.ndim == 2 or img.shape[2] == 1:
            img = cv2.cvtColor(img.reshape(img.shape[:2]), cv2.COLOR_GRAY2BGR)
        index = self.n_frames
        if self.video:
            self._write_video_frame(img, index)
            stem = str(index)
        else:
            frames_dir = self.staging / "frames"
            if index == 0:
                frames_dir.mkdir()
            stem = f"{index:06d}"
            self._submit_png(frames_dir / f"{stem}.png", img.copy())
        if self._frames_csv is None:
            self._frames_csv = open(self.staging / "frames.csv", "w", encoding="utf-8", newline="\n", buffering=_BUF_BYTES)
            self._frames_csv.write("t_s,frame\n")
        self._frames_csv.write(f"{t:.6f},{stem}\n")
        self._last_frame_t = t
        self.n_frames += 1
        return index

    def _submit_png(self, dest: Path, img: np.ndarray) -> None:
        """Encode and write a PNG on a worker thread; at most _PNG_PENDING frames wait."""
        if self._pool is None:
            self._pool = ThreadPoolExecutor(max_workers=_PNG_WORKERS, thread_name_prefix="png")
        while len(self._pending) >= _PNG_PENDING or (self._pending and self._pending[0].done()):
            self._pending.popleft().result()  # re-raises a worker's error here
        self._pending.append(self._pool.submit(_write_png, dest, img, self._png_level))

    def _drain_pngs(self, *, wait_errors: bool) -> None:
        while self._pending:
            fut = self._pending.popleft()
            if wait_errors:
                fut.result()
            else:
                fut.cancel() or fut.exception()
        if self._pool is not None:
            self._pool.shutdown(wait=True)
            self._pool = None

    def _write_video_frame(self, img: np.ndarray, index: int) -> None:
        import cv2

        h, w = img.shape[:2]
        if self._video_writer is None:
            fourcc = cv2.VideoWriter_fourcc(*"MJPG")
            vw = cv2.VideoWriter(str(self.staging / "frames.avi"), fourcc, VIDEO_FPS, (w, h))
            if not vw.isOpened():
                raise RecordingError("OpenCV cannot write an MJPG frames.avi here", where=str(self.staging))
            vw.set(cv2.VIDEOWRITER_PROP_QUALITY, self._jpeg_quality)
            self._video_writer, self._video_size = vw, (w, h)
        if (w, h) != self._video_size:
            raise RecordingError(f"frame {index} is {w}x{h}, but the video is {self._video_size[0]}x{self._video_size[1]}")
        self._video_writer.write(img)

    def add_truth(self, s: TruthSample) -> None:
        """Append one ground-truth sample (``truth.csv``: t_s,x,y,heading)."""
        t = round(s.t_s, 6)
        if not all(math.isfinite(v) for v in (t, s.x_m, s.y_m, s.heading_rad)):
            raise RecordingError(f"truth sample at t_s={s.t_s!r} has a non-finite value: {s}")
        if t <= self._last_truth_t:
            raise RecordingError(f"truth sample at t_s={s.t_s:.6f} is not after the previous one ({self._last_truth_t:.6f})")
        if self._truth is None:
            self._truth = open(self.staging / "truth.csv", "w", encoding="utf-8", newline="\n", buffering=_BUF_BYTES)
            self._truth.write("t_s,x,y,heading\n")
        self._truth.write(f"{t:.6f},{s.x_m:.7g},{s.y_m:.7g},{s.heading_rad:.7g}\n")
        self._last_truth_t = t
        self.n_truth += 1

    def write_extra(self, t_s: np.ndarray, columns: dict[str, np.ndarray]) -> None:
        """Write ``extra.csv``: ``t_s`` plus named per-sample columns kept from an import."""
        self.add_extra(t_s, columns)

    def add_extra(self, t_s: np.ndarray, columns: dict[str, np.ndarray]) -> None:
        """Append rows to ``extra.csv`` (``t_s`` plus named per-sample columns kept from an import);
        the first call names the columns, later ones (a streamed import's chunks) must give the same."""
        t = np.asarray(t_s, dtype=float)
        names = list(columns)
        if self._extra is None:
            bad = [n for n in names if not n or any(c in n for c in ',\n"') or n == "t_s"]
            if bad:
                raise RecordingError(f"extra column names must be plain words, got {bad}")
            self._extra = open(self.staging / "extra.csv", "w", encoding="utf-8", newline="\n", buffering=_BUF_BYTES)
            self._extra.write("t_s," + ",".join(names) + "\n")
            self._extra_names = names
        elif names != self._extra_names:
            raise RecordingError(f"extra columns {names} differ from the first rows' {self._extra_names}")
        cols = [np.asarray(columns[n], dtype=float) for n in names]
        if any(c.shape != t.shape for c in cols):
            raise RecordingError("every extra column must have one value per time")
        lists = [c.tolist() for c in cols]
        write = self._extra.write
        for i, ti in enumerate(t.tolist()):
            write(f"{ti:.6f}," + ",".join(f"{c[i]:.10g}" if math.isfinite(c[i]) else "" for c in lists) + "\n")
        self._extra_written = True

    def add_control(self, control) -> None:
        """Note a control of the walk (a :class:`~runtime.recording.controls.RecordedControl`), for
        ``controls.csv``; its position is after everything added so far.

        Raises:
            RecordingError: a control controls.csv cannot hold (checked now, not when the walk ends).
        """
        from runtime.recording.controls import check_control

        check_control(control, where=str(self.path / "controls.csv"))
        self.controls.append(control)

    def write_text(self, name: str, text: str) -> None:
        """Add a side file (e.g. the simulator's ``truth_steps.csv``) to the recording being written."""
        if not name or "/" in name or "\\" in name or name.startswith(".") or name in _OWN_FILES:
            raise RecordingError(f"side file name {name!r} must be a plain file name, not one of {sorted(_OWN_FILES)}")
        atomic_write_text(self.staging / name, text)

    # ------------------------------------------------------------------ finish

    def _close_files(self) -> None:
        self._drain_pngs(wait_errors=True)
        for fh in (self._imu, self._frames_csv, self._truth, self._extra):
            if fh is not None and not fh.closed:
                fh.flush()
                os.fsync(fh.fileno())
                fh.close()
        if self._video_writer is not None:
            self._video_writer.release()
            self._video_writer = None

    def close(self) -> Path:
        """Finish the files, write ``meta.yaml`` and move the recording into place; returns its path."""
        if self._closed:
            return self.path
        try:
            self._close_files()
            if self.controls:
                from runtime.recording.controls import write_controls

                write_controls(self.staging, self.controls)
            text = yaml.safe_dump(meta_to_dict(self.meta), sort_keys=False, allow_unicode=True)
            atomic_write_text(self.staging / "meta.yaml", text)
            atomic_replace_dir(self.staging, self.path)
        except OSError as exc:
            self.abort()
            raise RecordingError(f"could not finish the recording: {exc.strerror or exc}", where=str(self.path),
                                 hint="check free disk space and permissions") from exc
        except BaseException:
            self.abort()
            raise
        self._closed = True
        return self.path

    def abort(self) -> None:
        """Drop everything written so far; an existing recording at ``path`` is left untouched."""
        if self._closed:
            return
        self._closed = True
        self._drain_pngs(wait_errors=False)
        for fh in (self._imu, self._frames_csv, self._truth, self._extra):
            if fh is not None and not fh.closed:
                fh.close()
        if self._video_writer is not None:
            self._video_writer.release()
            self._video_writer = None
        shutil.rmtree(self.staging, ignore_errors=True)


def _write_png(dest: Path, img: np.ndarray, level: int) -> None:
    import cv2

    ok, buf = cv2.imencode(".png", img, [cv2.IMWRITE_PNG_COMPRESSION, level])
    if not ok:
        raise RecordingError("could not encode the frame as PNG", where=str(dest))
    with open(dest, "wb") as fh:
        fh.write(buf.tobytes())


def _remove_stale_staging(dest: Path) -> None:
    """Remove staging folders of ``dest`` left by writers that were killed (their process is gone)."""
    for old in dest.parent.glob(f".{dest.name}.staging-*-*"):
        try:
            pid = int(old.name.rsplit("-", 2)[-2])
        except ValueError:
            continue
        if pid == os.getpid() or _alive(pid):
            continue
        shutil.rmtree(old, ignore_errors=True)


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True
