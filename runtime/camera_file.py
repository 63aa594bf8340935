"""``--camera FILE``: a real camera's intrinsics from an OpenCV calibration file or a recording.

Accepted:

* an OpenCV FileStorage file (YAML ``%YAML:1.0`` or XML), as ``cv::calibrateCamera`` samples and
  ``arianna`` itself write: ``camera_matrix`` (3x3), ``distortion_coefficients`` (4, 5, 8, 12 or
  14 values; optional), the image size as ``image_width`` / ``image_height`` (optional: without
  it the calibration is taken to be at the frames' size, when its principal point is near their
  middle), and optionally the phone's hold
  ``height_m`` / ``pitch_deg``;
* a recording folder or its ``meta.yaml`` (the ``camera:`` block, see :mod:`runtime.recording.meta`);
* a plain YAML file with a ``camera:`` block of the same keys.

A calibration is applied to frames of its own aspect ratio only, scaled uniformly
(:meth:`CameraModel.fitted`); anything else is a :class:`UsageError` (exit 2).
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, replace
from pathlib import Path

import cv2
import numpy as np
import yaml

from runtime.camera import CameraModel
from runtime.errors import UsageError

__all__ = ["CameraFile", "device_camera_path", "read_camera_file"]

HINT = ("give an OpenCV calibration file (camera_matrix, distortion_coefficients, image_width, image_height), "
        "a recording folder or its meta.yaml")
MAX_FILE_BYTES = 1_000_000
CENTRE_TOLERANCE = 0.1  # [1] an unsized calibration's principal point is this share of the frame from its middle at most


@dataclass(frozen=True, slots=True)
class CameraFile:
    """A camera read from a file: the model, whether the file gave its image size, where it came from."""

    model: CameraModel
    sized: bool
    source: str

    def for_frames(self, width: int, height: int) -> CameraModel:
        """The model at the frames' size (see the module's notes)."""
        if not self.sized:
            m = self.model
            if abs(m.cx - (width - 1) / 2) > CENTRE_TOLERANCE * width or abs(m.cy - (height - 1) / 2) > CENTRE_TOLERANCE * height:
                raise UsageError(f"the file gives no image size, and its principal point ({m.cx:.0f}, {m.cy:.0f}) px is "
                                 f"far from the middle of the {width}x{height} frames: it was calibrated at another size",
                                 where=self.source, hint="add image_width and image_height to the calibration file")
            return replace(m, width=int(width), height=int(height))
        try:
            return self.model.fitted(width, height)
        except ValueError as exc:
            raise UsageError(str(exc), where=self.source, hint="calibrate the camera at the frames' size and orientation") from exc


def _opencv(path: Path) -> CameraFile:
    fs = cv2.FileStorage(str(path), cv2.FILE_STORAGE_READ)
    try:
        if not fs.isOpened():
            raise UsageError("not an OpenCV FileStorage file", where=str(path), hint=HINT)
        k = _matrix(fs, ("camera_matrix", "cameraMatrix", "K"))
        if k is None or k.shape != (3, 3):
            raise UsageError("no 3x3 camera_matrix in the file", where=str(path), hint=HINT)
        dist = _matrix(fs, ("distortion_coefficients", "dist_coeffs", "distCoeffs", "D"))
        size = _size(fs)
        extra = {key: _real(fs.getNode(key)) for key in ("height_m", "pitch_deg")}
    finally:
        fs.release()
    return _model(path, k, () if dist is None else tuple(float(c) for c in dist.ravel()), size, extra)


def _matrix(fs, names: tuple[str, ...]) -> np.ndarray | None:
    for name in names:
        node = fs.getNode(name)
        if not node.empty():
            m = node.mat()
            return None if m is None else np.asarray(m, np.float64)
    return None


def _real(node) -> float | None:
    return None if node.empty() or not node.isReal() and not node.isInt() else float(node.real())


def _size(fs) -> tuple[int, int] | None:
    w, h = fs.getNode("image_width"), fs.getNode("image_height")
    if not w.empty() and not h.empty():
        return int(w.real()), int(h.real())
    for name in ("image_size", "imageSize"):
        node = fs.getNode(name)
        if not node.empty() and node.isSeq() and node.size() == 2:
            return int(node.at(0).real()), int(node.at(1).real())
    return None


def _model(path: Path, k: np.ndarray, dist: tuple[float, ...], size: tuple[int, int] | None,
           extra: dict[str, float | None]) -> CameraFile:
    fx, fy, cx, cy = float(k[0, 0]), float(k[1, 1]), float(k[0, 2]), float(k[1, 2])
    if not all(math.isfinite(x) for x in (fx, fy, cx, cy, *dist)) or fx <= 0 or fy <= 0:
        raise UsageError(f"camera_matrix has a non-finite or non-positive focal length ({fx}, {fy})", where=str(path), hint=HINT)
    if len(dist) not in (0, 4, 5, 8, 12, 14):
        raise UsageError(f"{len(dist)} distortion coefficients (OpenCV takes 4, 5, 8, 12 or 14)", where=str(path), hint=HINT)
    w, h = size or (max(int(round(2 * cx + 1)), 1), max(int(round(2 * cy + 1)), 1))
    if w <= 0 or h <= 0:
        raise UsageError(f"image size {w}x{h} is not positive", where=str(path), hint=HINT)
    pose = {key: v for key, v in extra.items() if v is not None}
    from runtime.recording.meta import HEIGHT_RANGE_M, PITCH_RANGE_DEG

    for key, (low, high), unit in (("height_m", HEIGHT_RANGE_M, " m"), ("pitch_deg", PITCH_RANGE_DEG, " deg")):
        if key in pose and not low <= pose[key] <= high:  # (NaN fails too)
            raise UsageError(f"{key} is {pose[key]:g}{unit}, outside the physical range {low:g}..{high:g}{unit}",
                             where=str(path), hint=f"fix or remove {key} in the file (the hold a calibration records: height above the floor, tilt)")
    model = CameraModel(w, h, fx, fy, cx, cy, dist=dist, **pose)
    return CameraFile(model, size is not None, str(path))


def _meta(path: Path, raw) -> CameraFile:
    from runtime.recording.meta import camera_from_dict

    errors: list[str] = []
    cam = camera_from_dict(raw.get("camera"), errors)
    if errors:
        raise UsageError("; ".join(errors), where=str(path), hint=HINT)
    return CameraFile(cam, True, str(path))


def cameras_dir() -> Path:
    """Where ``arianna calibrate-camera --device`` keeps intrinsics per phone model:
    ``$ARIANNA_CAMERAS``, else ``~/.config/arianna/cameras``."""
    env = os.environ.get("ARIANNA_CAMERAS")
    return Path(env) if env else Path.home() / ".config" / "arianna" / "cameras"


def device_camera_path(device: str) -> Path:
    """The calibration file of a phone model (``"Pixel 7"`` -> ``.../pixel-7.yml``)."""
    slug = "".join(ch if ch.isalnum() else "-" for ch in device.strip().lower()).strip("-")
    while "--" in slug:
        slug = slug.replace("--", "-")
    if not slug:
        raise UsageError(f"device model {device!r} has no letters or digits", hint='e.g. --device "Pixel 7"')
    return cameras_dir() / f"{slug}.yml"


def read_camera_file(path: str | os.PathLike) -> CameraFile:
    """Read ``--camera FILE`` (see the module's notes); :class:`UsageError` on anything unusable.

    A name that is no file but a phone model calibrated with ``arianna calibrate-camera --device``
    reads that model's file."""
    p = Path(path)
    if not p.exists() and len(p.parts) == 1 and any(ch.isalnum() for ch in str(path)):
        stored = device_camera_path(str(path))
        if stored.is_file():
            p = stored
    if p.is_dir():
        p = p / "meta.yaml"
    if not p.is_file():
        raise UsageError(f"no such camera file: {p}", hint=HINT)
    if p.stat().st_size > MAX_FILE_BYTES:
        raise UsageError(f"the camera file is over {MAX_FILE_BYTES} bytes", where=str(p), hint=HINT)
    head = p.read_bytes()[:200].lstrip()
    if head.startswith(b"%YAML") or head.startswith(b"<?xml") or b"!!opencv-matrix" in p.read_bytes():
        return _opencv(p)
    try:
        raw = yaml.safe_load(p.read_text(encoding="utf-8"))
    except (yaml.YAMLError, UnicodeDecodeError) as exc:
        raise UsageError(f"cannot read the camera file: {exc}", where=str(p), hint=HINT) from exc
    if isinstance(raw, dict) and isinstance(raw.get("camera"), dict):
        return _meta(p, raw)
    raise UsageError("no camera in the file (neither an OpenCV camera_matrix nor a camera: block)", where=str(p), hint=HINT)
