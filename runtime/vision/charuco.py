"""Camera intrinsics from photos of a ChArUco sheet (or a plain chessboard): ``arianna calibrate-camera``.

The sheet ``arianna markers --charuco`` prints (:data:`SHEET`: 5 x 7 squares of 30 mm, 5x5 ArUco
markers of 22 mm, on A4) is photographed 10-20 times from different angles and distances, or
filmed while the phone moves over it. Each frame's ChArUco corners (``cv2.aruco.CharucoDetector``:
the markers located first, the chessboard corners between them refined to sub-pixel) give
object-image correspondences; ``cv2.calibrateCamera`` fits the camera matrix and the 5 distortion
coefficients (k1, k2, p1, p2, k3). A chessboard works too (``cv2.findChessboardCorners``), but
every corner must be in view. Frames with too few corners, or whose corners are collinear, are
skipped and counted. The fit's RMS reprojection error is what to judge it by (under ~1 px is a
good calibration); a field of view is derived from it for the report.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass

import cv2
import numpy as np

from runtime.errors import UsageError

__all__ = ["SHEET", "BoardSpec", "CameraCalibration", "calibrate_camera", "corners_in"]

MIN_CORNERS = 6  # [1] ChArUco corners a frame must show to be used
MIN_FRAMES = 4  # [1] frames with corners needed for a fit


@dataclass(frozen=True, slots=True)
class BoardSpec:
    """A calibration target: a ChArUco board (``marker_m`` > 0) or a chessboard (``marker_m`` 0)."""

    cols: int  # squares across
    rows: int  # squares down
    square_m: float
    marker_m: float = 0.0
    dictionary: str = "DICT_5X5_100"

    @property
    def charuco(self) -> bool:
        return self.marker_m > 0

    def board(self):
        """The OpenCV ChArUco board."""
        d = cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, self.dictionary))
        return cv2.aruco.CharucoBoard((self.cols, self.rows), self.square_m, self.marker_m, d)

    def describe(self) -> str:
        kind = f"ChArUco {self.dictionary}, markers {self.marker_m * 1000:.0f} mm" if self.charuco else "chessboard"
        return f"{kind}, {self.cols} x {self.rows} squares of {self.square_m * 1000:.0f} mm"


#: the sheet ``arianna markers --charuco`` prints (fits A4 portrait with margins)
SHEET = BoardSpec(5, 7, 0.030, 0.022, "DICT_5X5_100")


@dataclass(frozen=True, slots=True)
class CameraCalibration:
    """The fitted intrinsics and how well they fit."""

    width: int
    height: int
    camera_matrix: np.ndarray
    dist: np.ndarray
    rms_px: float
    frames_used: int
    frames_skipped: int

    @property
    def diagonal_fov_deg(self) -> float:
        f = math.sqrt(self.camera_matrix[0, 0] * self.camera_matrix[1, 1])
        return math.degrees(2.0 * math.atan(0.5 * math.hypot(self.width, self.height) / f))


def corners_in(gray: np.ndarray, spec: BoardSpec, detector=None) -> tuple[np.ndarray, np.ndarray] | None:
    """(object points (N, 3), image points (N, 2)) of the board's corners found in one grey frame, or None."""
    if spec.charuco:
        det = detector or cv2.aruco.CharucoDetector(spec.board())
        ch_corners, ch_ids, _, _ = det.detectBoard(gray)
        if ch_ids is None or len(ch_ids) < MIN_CORNERS:
            return None
        board = spec.board()
        if board.checkCharucoCornersCollinear(ch_ids):
            return None
        obj, img = board.matchImagePoints(ch_corners, ch_ids)
        return obj.reshape(-1, 3).astype(np.float32), img.reshape(-1, 2).astype(np.float32)
    pattern = (spec.cols - 1, spec.rows - 1)  # inner corners
    ok, corners = cv2.findChessboardCorners(gray, pattern, cv2.CALIB_CB_ADAPTIVE_THRESH | cv2.CALIB_CB_NORMALIZE_IMAGE)
    if not ok:
        return None
    corners = cv2.cornerSubPix(gray, corners, (5, 5), (-1, -1),
                               (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_COUNT, 30, 0.01))
    grid = np.zeros((pattern[0] * pattern[1], 3), np.float32)
    grid[:, :2] = np.mgrid[0:pattern[0], 0:pattern[1]].T.reshape(-1, 2) * spec.square_m
    return grid, corners.reshape(-1, 2)


def calibrate_camera(frames: Iterable[np.ndarray], spec: BoardSpec = SHEET) -> CameraCalibration:
    """Fit the intrinsics of the camera that took ``frames`` (BGR or grey, all one size).

    Raises:
        UsageError: frames of different sizes, or fewer than ``MIN_FRAMES`` frames with the board.
    """
    detector = cv2.aruco.CharucoDetector(spec.board()) if spec.charuco else None
    objs, imgs, size, skipped = [], [], None, 0
    for frame in frames:
        gray = frame if frame.ndim == 2 else cv2.cvtColor(frame, cv2.COLOR_BGR2GRAY)
        here = (gray.shape[1], gray.shape[0])
        if size is None:
            size = here
        elif here != size:
            raise UsageError(f"frames of {here[0]}x{here[1]} and of {size[0]}x{size[1]}: calibrate one camera "
                             "at one size and orientation at a time")
        found = corners_in(gray, spec, detector)
        if found is None:
            skipped += 1
            continue
        objs.append(found[0])
        imgs.append(found[1])
    if len(objs) < MIN_FRAMES:
        raise UsageError(f"the {spec.describe()} was found in {len(objs)} of {len(objs) + skipped} frames; "
                         f"at least {MIN_FRAMES} are needed",
                         hint="photograph the whole sheet flat, sharp and from several angles; check --board")
    rms, k, dist, _, _ = cv2.calibrateCamera(objs, imgs, size, None, None)
    return CameraCalibration(size[0], size[1], k, dist.ravel(), float(rms), len(objs), skipped)


def write_calibration(path, cal: CameraCalibration, device: str = "", spec: BoardSpec = SHEET,
                      height_m: float | None = None, pitch_deg: float | None = None) -> None:
    """The OpenCV FileStorage YAML ``--camera FILE`` reads, written atomically."""
    import tempfile
    from pathlib import Path

    from runtime.fsio import atomic_write_text

    with tempfile.TemporaryDirectory() as tmp:
        scratch = Path(tmp) / "camera.yml"
        fs = cv2.FileStorage(str(scratch), cv2.FILE_STORAGE_WRITE | cv2.FILE_STORAGE_FORMAT_YAML)
        fs.write("image_width", cal.width)
        fs.write("image_height", cal.height)
        fs.write("camera_matrix", cal.camera_matrix)
        fs.write("distortion_coefficients", cal.dist.reshape(1, -1))
        fs.write("rms_reprojection_error_px", cal.rms_px)
        fs.write("frames_used", cal.frames_used)
        fs.write("board", spec.describe())
        if device:
            fs.write("device_model", device)
        if height_m is not None:
            fs.write("height_m", float(height_m))
        if pitch_deg is not None:
            fs.write("pitch_deg", float(pitch_deg))
        fs.release()
        atomic_write_text(path, scratch.read_text(encoding="utf-8"))
