"""Frames for the ``arianna vision`` command: a still image, a video file or a recording folder.

A recording brings its camera model (``meta.yaml``); a still image or a video gets the default
camera model scaled to its size (nominal height 1.1 m, pitch 20 deg), which is right for the
markers' decoding and close enough for a look at the tape.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import cv2

from runtime.camera import DEFAULT_CAMERA, CameraModel
from runtime.errors import UsageError, VisionError
from runtime.values import FrameSample

__all__ = ["IMAGE_SUFFIXES", "VIDEO_SUFFIXES", "FrameSource", "open_frames"]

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


def _image(path: Path) -> FrameSource:
    img = cv2.imread(str(path), cv2.IMREAD_COLOR)
    if img is None:
        raise VisionError("cannot read the image (corrupt, or a format OpenCV does not know)", where=str(path))
    cam = DEFAULT_CAMERA.scaled(img.shape[1], img.shape[0])
    return FrameSource("image", path, cam, iter([FrameSample(0.0, 0, img)]))


def _video(path: Path) -> FrameSource:
    cap = cv2.VideoCapture(str(path))
    if not cap.isOpened():
        raise VisionError("cannot open the video", where=str(path), hint="try converting it to mp4 (H.264)")
    fps = cap.get(cv2.CAP_PROP_FPS) or 0.0
    w, h = int(cap.get(cv2.CAP_PROP_FRAME_WIDTH)), int(cap.get(cv2.CAP_PROP_FRAME_HEIGHT))
    if w <= 0 or h <= 0:
        cap.release()
        raise VisionError("the video has no frames", where=str(path))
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

    return FrameSource("video", path, DEFAULT_CAMERA.scaled(w, h), frames())


def _recording(path: Path) -> FrameSource:
    from runtime.recording import open_recording

    rec = open_recording(path)
    if not rec.has_frames:
        raise VisionError("the recording has no camera frames", where=str(path), hint="frames.csv lists none")
    return FrameSource("recording", path, rec.meta.camera, rec.frames(), rec, rec.meta.venue_id or "")


def open_frames(path: str | os.PathLike) -> FrameSource:
    """Open an image, a video or a recording folder for the vision stage."""
    p = Path(path)
    if not p.exists():
        raise UsageError(f"no such file or folder: {p}", hint="give an image, a video or a recording folder")
    if p.is_dir():
        return _recording(p)
    suffix = p.suffix.lower()
    if suffix in IMAGE_SUFFIXES:
        return _image(p)
    if suffix in VIDEO_SUFFIXES:
        return _video(p)
    raise UsageError(
        f"{p.name}: unknown kind of file {suffix or '(no suffix)'}",
        hint=f"images: {' '.join(IMAGE_SUFFIXES)}; videos: {' '.join(VIDEO_SUFFIXES)}; or a recording folder",
    )
