"""Frames for the ``arianna vision`` command: a still image, a video file or a recording folder.

A recording brings its camera model (``meta.yaml``). A camera file (``--camera FILE``,
:mod:`runtime.camera_file`) replaces it, fitted to the frames' size. A still image or a video
without one gets :func:`runtime.camera.camera_from_fov` at its own size: square pixels and the
default's diagonal field of view, never intrinsics stretched to the frame (a 368x656 portrait
video gets fx = fy = 470 px, not 287.5 and 683.3), held at the nominal 1.1 m and 20 deg unless
the caller gives a height or pitch.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import cv2

from runtime.camera import CameraModel, camera_from_fov
from runtime.camera_file import CameraFile
from runtime.errors import UsageError, VisionError
from runtime.imagesize import DEFAULT_MAX_PIXELS, check_pixels
from runtime.values import FrameSample

__all__ = ["IMAGE_SUFFIXES", "VIDEO_SUFFIXES", "FrameSource", "open_frames", "with_hold"]

IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".bmp", ".webp", ".tif", ".tiff", ".pgm", ".ppm")
VIDEO_SUFFIXES = (".mp4", ".avi", ".mov", ".mkv", ".m4v", ".webm")


@dataclass
class FrameSource:
    """Where frames come from: ``kind`` is "image", "video" or "recording"."""

    kind: str
    path: Path
    camera: CameraModel
    frames: Iterator[FrameSample]
    recording: object | None = None
    venue_id: str = ""
    announced_frames: int = 0  # a video: the frame count its header gives (0 when it gives none)

    def dropped(self, delivered: int, stopped_early: bool = False) -> tuple[int, list[str]]:
        """Frames lost so far (undecodable, too large, cut off) and the problems to report, after ``delivered``."""
        if self.recording is not None:
            rec = self.recording
            return rec.frame_drops.total, list(rec.problems)
        if self.kind == "video" and not stopped_early and self.announced_frames > delivered:
            lost = self.announced_frames - delivered
            return lost, [f"{self.path.name}: {lost} of {self.announced_frames} frames could not be decoded "
                          f"(the file is truncated or damaged after frame {delivered})"]
        return 0, []


def _camera(camera: CameraFile | None, width: int, height: int) -> CameraModel:
    return camera_from_fov(width, height) if camera is None else camera.for_frames(width, height)


def _image(path: Path, camera: CameraFile | None, max_pixels: int) -> FrameSource:
    check_pixels(path, max_pixels)  # from the header, before a single pixel is decoded
    img = cv2.imread(str(path), cv2.IMREAD_COLOR)
    if img is None:
        raise VisionError("cannot read the image (corrupt, or a format OpenCV does not know)", where=str(path))
    cam = _camera(camera, img.shape[1], img.shape[0])
    return FrameSource("image", path, cam, iter([FrameSample(0.0, 0, img)]))


def _video(path: Path, camera: CameraFile | None, max_pixels: int) -> FrameSource:
    cap = cv2.VideoCapture(str(path))
    if not cap.isOpened():
        raise VisionError("cannot open the video", where=str(path), hint="try converting it to mp4 (H.264)")
    fps = cap.get(cv2.CAP_PROP_FPS) or 0.0
    announced = max(0, int(cap.get(cv2.CAP_PROP_FRAME_COUNT) or 0))
    w, h = int(cap.get(cv2.CAP_PROP_FRAME_WIDTH)), int(cap.get(cv2.CAP_PROP_FRAME_HEIGHT))
    if w <= 0 or h <= 0:
        cap.release()
        raise VisionError("the video has no frames", where=str(path))
    if w * h > max_pixels:
        cap.release()
        raise VisionError(f"the video's frames are {w}x{h} = {w * h:,} pixels, more than the {max_pixels:,} allowed",
                          where=str(path), hint="scale it down, or raise the limit with --max-pixels")
    period = 1.0 / fps if fps > 0 else 0.05

    def frames() -> Iterator[FrameSample]:
        k = 0
        try:
            while True:
                ok, img = cap.read()
                if not ok:
                    return
                yield FrameSample(k * period, k, img)
                k += 1
        finally:
            cap.release()

    try:
        cam = _camera(camera, w, h)
    except UsageError:
        cap.release()
        raise
    return FrameSource("video", path, cam, frames(), announced_frames=announced)


def _recording(path: Path, camera: CameraFile | None, max_pixels: int) -> FrameSource:
    from runtime.recording import open_recording

    rec = open_recording(path, max_pixels=max_pixels)
    if not rec.has_frames:
        raise VisionError("the recording has no camera frames", where=str(path), hint="frames.csv lists none")
    cam = rec.meta.camera if camera is None else camera.for_frames(rec.meta.camera.width, rec.meta.camera.height)
    return FrameSource("recording", path, cam, rec.frames(), rec, rec.meta.venue_id or "")


def with_hold(camera: CameraModel, height_m: float | None, pitch_deg: float | None) -> CameraModel:
    """The camera held at another height / pitch (None keeps the model's); bad values are a UsageError."""
    if height_m is not None and not 0.05 <= height_m <= 3.0:
        raise UsageError(f"--camera-height must be between 0.05 and 3 m, got {height_m}")
    if pitch_deg is not None and not -10.0 <= pitch_deg <= 80.0:
        raise UsageError(f"--camera-pitch must be between -10 and 80 deg, got {pitch_deg}")
    return camera.with_pose(height_m=height_m, pitch_deg=pitch_deg)


def open_frames(path: str | os.PathLike, camera: CameraFile | None = None, *,
                max_pixels: int = DEFAULT_MAX_PIXELS) -> FrameSource:
    """Open an image, a video or a recording folder for the vision stage (``camera``: ``--camera FILE``).

    Images and video frames over ``max_pixels`` pixels are refused from their header, undecoded.
    """
    p = Path(path)
    if not p.exists():
        raise UsageError(f"no such file or folder: {p}", hint="give an image, a video or a recording folder")
    if p.is_dir():
        return _recording(p, camera, max_pixels)
    suffix = p.suffix.lower()
    if suffix in IMAGE_SUFFIXES:
        return _image(p, camera, max_pixels)
    if suffix in VIDEO_SUFFIXES:
        return _video(p, camera, max_pixels)
    raise UsageError(
        f"{p.name}: unknown kind of file {suffix or '(no suffix)'}",
        hint=f"images: {' '.join(IMAGE_SUFFIXES)}; videos: {' '.join(VIDEO_SUFFIXES)}; or a recording folder",
    )
