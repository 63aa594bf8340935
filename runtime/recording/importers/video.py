"""Decode a phone video into timed frames for a recording.

Frame times come from the container (``CAP_PROP_POS_MSEC`` of each decoded frame); when the
container gives none or they do not increase, frame ``k`` is put at ``k / fps``. Frames that fail
to decode are skipped and counted into the import's notes.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import numpy as np

from runtime.errors import RecordingError

__all__ = ["iter_video_frames"]

DEFAULT_FPS = 30.0  # [Hz] assumed when the container does not say


def iter_video_frames(path: Path, where: str, width: int | None, notes: list[str],
                      t_offset_s: float = 0.0) -> Iterator[tuple[float, np.ndarray]]:
    """Yield ``(t_s, image_bgr)`` of every decodable frame, optionally downscaled to ``width``."""
    import cv2

    cap = cv2.VideoCapture(str(path))
    if not cap.isOpened():
        cap.release()
        raise RecordingError("cannot be opened as a video", where=where,
                             hint="remove it from the export to import the IMU data alone")
    fps = cap.get(cv2.CAP_PROP_FPS)
    fps = fps if fps and 1.0 <= fps <= 1000.0 else DEFAULT_FPS
    k, last_t, failed = 0, -np.inf, 0
    try:
        while True:
            ok, image = cap.read()
            if not ok:
                break
            pos_s = cap.get(cv2.CAP_PROP_POS_MSEC) / 1000.0
            t = pos_s if pos_s > last_t and (pos_s > 0 or k == 0) else k / fps
            k += 1
            if image is None or not image.size or t <= last_t:
                failed += 1
                continue
            last_t = t
            if width and image.shape[1] != width:
                h = max(1, round(image.shape[0] * width / image.shape[1]))
                image = cv2.resize(image, (int(width), h), interpolation=cv2.INTER_AREA)
            yield t + t_offset_s, image
    finally:
        cap.release()
    if failed:
        notes.append(f"{where}: {failed} video frames could not be decoded or had no time, skipped")
    if k == 0:
        notes.append(f"{where}: the video has no decodable frame")
