"""The frames of a recording: ``frames.csv`` (t_s, frame) plus PNG files or one video, decoded lazily.

Two layouts (``../shared/DESIGN.md``):

* ``frames/NNNNNN.png``: ``frame`` is the file stem (a whole number, the frame's index);
* ``frames.mp4`` or ``frames.avi``: ``frame`` is the 0-based index of the frame in the video.

The index (``frames.csv``) is small and read whole when the recording is opened; frames listed
there that do not exist (missing PNG files, indices past the end of the video) are fatal and
reported with the rest. Images are decoded only while iterating; an unreadable or corrupt image is
skipped and counted (``frames.csv: 1 frame dropped: 1 that could not be decoded (first at line 7)``).
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import numpy as np

from runtime.imagesize import DEFAULT_MAX_PIXELS, image_size
from runtime.recording import rows as R
from runtime.recording.table import Table
from runtime.values import FrameSample

__all__ = ["FrameIndex", "VIDEO_NAMES"]

VIDEO_NAMES = ("frames.mp4", "frames.avi")
MAX_FRAME_INDEX = 2**31 - 1  # frame ids are 6-digit file stems or video positions: 2 G is absurd
_NOT_INCREASING = "with a frame index that does not increase"
_INDEX_TOO_LARGE = f"with a frame index over {MAX_FRAME_INDEX}"


class FrameIndex:
    """Times and frame ids of a recording, and the lazy decoder.

    Attributes:
        errors: fatal problems (missing frames, unreadable video, bad header).
        problems: non-fatal problems found when reading the index.
        t_s: frame times [s]; frame: frame ids; line: ``frames.csv`` line of each.
        video: path of the video, or None for PNG frames.
    """

    def __init__(self, folder: Path, *, max_pixels: int | None = None) -> None:
        self.folder = folder
        self.errors: list[str] = []
        self.problems: list[str] = []
        self.t_s = np.zeros(0)
        self.frame = np.zeros(0, dtype=np.int64)
        self.line = np.zeros(0, dtype=np.int64)
        self.video: Path | None = None
        self.max_pixels = max_pixels or DEFAULT_MAX_PIXELS  # [pixels] larger frames are never decoded
        self.decode_drops = R.DropCounter("frames.csv", unit="frames")
        csv = folder / "frames.csv"
        png_dir = folder / "frames"
        videos = [folder / n for n in VIDEO_NAMES if (folder / n).is_file()]
        if not csv.is_file():
            if png_dir.is_dir() or videos:
                self.problems.append("frames.csv is missing, so the frames have no times and are ignored")
            return
        if not png_dir.is_dir() and not videos:
            self.errors.append("frames.csv lists frames, but there is neither a frames/ folder nor frames.mp4/frames.avi")
            return
        if not png_dir.is_dir():
            self.video = videos[0]
        self._read_index(Table(csv, ("t_s", "frame")))

    def _read_index(self, table: Table) -> None:
        if table.errors:
            self.errors.extend(table.errors)
            return
        drops = R.DropCounter("frames.csv")
        t, f, ln = [], [], []
        last_frame = -1
        for number, (t_s, frame) in table.rows(drops):
            if frame != int(frame) or frame < 0:
                drops.drop(R.NON_NUMERIC, number)
                continue
            if frame > MAX_FRAME_INDEX:
                drops.drop(_INDEX_TOO_LARGE, number)
                continue
            if self.video is not None and frame <= last_frame:
                drops.drop(_NOT_INCREASING, number)
                continue
            last_frame = int(frame)
            t.append(t_s)
            f.append(int(frame))
            ln.append(number)
        if drops.message():
            self.problems.append(drops.message())
        self.t_s = np.asarray(t, dtype=float)
        self.frame = np.asarray(f, dtype=np.int64)
        self.line = np.asarray(ln, dtype=np.int64)
        if self.video is None:
            self._check_pngs()
        else:
            self._check_video()

    def _png(self, frame: int) -> Path:
        return self.folder / "frames" / f"{frame:06d}.png"

    def _check_pngs(self) -> None:
        missing = [(int(n), int(fr)) for n, fr in zip(self.line, self.frame) if not self._png(int(fr)).is_file()]
        if missing:
            shown = ", ".join(f"frames/{fr:06d}.png (line {n})" for n, fr in missing[:5])
            more = f" and {len(missing) - 5} more" if len(missing) > 5 else ""
            self.errors.append(f"frames.csv lists {len(missing)} frame(s) that do not exist: {shown}{more}")

    def _check_video(self) -> None:
        import cv2

        cap = cv2.VideoCapture(str(self.video))
        try:
            if not cap.isOpened():
                self.errors.append(f"{self.video.name} cannot be opened as a video")
                return
            count = int(cap.get(cv2.CAP_PROP_FRAME_COUNT))
            w, h = int(cap.get(cv2.CAP_PROP_FRAME_WIDTH)), int(cap.get(cv2.CAP_PROP_FRAME_HEIGHT))
        finally:
            cap.release()
        if w * h > self.max_pixels:
            self.errors.append(f"{self.video.name}: frames of {w}x{h} = {w * h:,} pixels, more than the "
                               f"{self.max_pixels:,} allowed (scale the video down, or raise --max-pixels)")
        if count > 0 and self.frame.size and int(self.frame.max()) >= count:
            past = int(np.count_nonzero(self.frame >= count))
            first = int(self.line[np.argmax(self.frame >= count)])
            self.errors.append(
                f"frames.csv lists {past} frame(s) past the end of {self.video.name} "
                f"({count} frames), first at line {first}"
            )

    # ------------------------------------------------------------------ decoding

    def iter_frames(self, width: int | None = None, height: int | None = None) -> Iterator[FrameSample]:
        """Decode the listed frames in order; unreadable ones are skipped and counted."""
        self.decode_drops.reset()
        source = self._iter_png() if self.video is None else self._iter_video()
        for i, image in source:
            if isinstance(image, str):
                self.decode_drops.drop(image, int(self.line[i]))
                continue
            if image is None:
                self.decode_drops.drop(R.UNREADABLE, int(self.line[i]))
                continue
            yield FrameSample(float(self.t_s[i]), int(self.frame[i]), _resize(image, width, height))

    def _iter_png(self) -> Iterator[tuple[int, np.ndarray | str | None]]:
        """Decoded PNG frames; a frame whose header gives no size, or too many pixels, is never decoded."""
        import cv2

        too_large = f"larger than {self.max_pixels:,} pixels (not decoded)"
        for i, fr in enumerate(self.frame):
            path = self._png(int(fr))
            size = image_size(path)
            if size is None:
                yield i, None
                continue
            if size[0] * size[1] > self.max_pixels:
                yield i, too_large
                continue
            image = cv2.imread(str(path), cv2.IMREAD_COLOR)
            yield i, (image if image is not None and image.size else None)

    def _iter_video(self) -> Iterator[tuple[int, np.ndarray | None]]:
        import cv2

        cap = cv2.VideoCapture(str(self.video))
        pos = 0  # index of the next frame the capture will return
        try:
            for i, fr in enumerate(self.frame):
                while pos < fr and cap.grab():
                    pos += 1
                if pos < fr:
                    yield i, None
                    continue
                ok, image = cap.read()
                pos += 1
                yield i, (image if ok and image is not None else None)
        finally:
            cap.release()


def _resize(image: np.ndarray, width: int | None, height: int | None) -> np.ndarray:
    """Downscale (INTER_AREA) to ``width`` x ``height``; one of them alone keeps the aspect ratio."""
    if width is None and height is None:
        return image
    import cv2

    h, w = image.shape[:2]
    if width is None:
        width = max(1, round(w * height / h))
    if height is None:
        height = max(1, round(h * width / w))
    if (w, h) == (width, height):
        return image
    interp = cv2.INTER_AREA if width < w else cv2.INTER_LINEAR
    return cv2.resize(image, (int(width), int(height)), interpolation=interp)
