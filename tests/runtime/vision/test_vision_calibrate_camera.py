"""``arianna calibrate-camera`` (issue 18): intrinsics from photos of the ChArUco sheet, kept per phone model.

The photos are made exactly: the sheet's board image seen by a known camera (focal length,
principal point, a wide lens's barrel distortion) from eight poses, each output pixel's ray
(undistorted through the known lens) intersected with the sheet's plane.
"""

from __future__ import annotations

import functools
import math
from dataclasses import replace

import cv2
import numpy as np
import pytest

from runtime.camera import CameraModel
from runtime.camera_file import read_camera_file
from runtime.cli import main
from runtime.vision.charuco import SHEET, calibrate_camera

TRUE = CameraModel(640, 480, 520.0, 520.0, 322.0, 236.0, dist=(-0.28, 0.09, 0.0, 0.0, 0.0))
PX_PER_M = 4000.0  # board bitmap resolution


@functools.lru_cache(maxsize=1)
def _setup() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The board bitmap with the sheet's white margin, and every recorded pixel's ideal pinhole position."""
    w_m, h_m = SHEET.cols * SHEET.square_m, SHEET.rows * SHEET.square_m
    board = SHEET.board().generateImage((round(w_m * PX_PER_M), round(h_m * PX_PER_M)), marginSize=0, borderBits=1)
    board = cv2.copyMakeBorder(board, 400, 400, 400, 400, cv2.BORDER_CONSTANT, value=255)
    v, u = np.mgrid[0:TRUE.height, 0:TRUE.width].astype(np.float64)
    ui, vi = TRUE.undistort_pixels(u, v)
    return board, ui, vi


def _photo(rvec, tvec) -> np.ndarray:
    board, ui, vi = _setup()
    cam = TRUE
    r, _ = cv2.Rodrigues(np.asarray(rvec, np.float64))
    h = cam.K @ np.column_stack([r[:, 0], r[:, 1], np.asarray(tvec, np.float64)])  # plane (X, Y) -> ideal pixel
    p = np.linalg.inv(h) @ np.vstack([ui.ravel(), vi.ravel(), np.ones(ui.size)])
    mx = (p[0] / p[2] * PX_PER_M + 400).reshape(ui.shape).astype(np.float32)
    my = (p[1] / p[2] * PX_PER_M + 400).reshape(ui.shape).astype(np.float32)
    img = cv2.remap(board, mx, my, cv2.INTER_LINEAR, borderValue=255)
    return cv2.cvtColor(img, cv2.COLOR_GRAY2BGR)


def _poses(n: int = 12, seed: int = 3) -> list[tuple[np.ndarray, np.ndarray]]:
    """Seeded poses: tilts up to ~35 deg each way, the sheet in different parts of the frame, 28-40 cm away."""
    rng = np.random.default_rng(seed)
    return [(rng.uniform(-0.6, 0.6, 3) * np.array([1.0, 1.0, 0.5]),
             np.array([-0.075 + rng.uniform(-0.06, 0.06), -0.105 + rng.uniform(-0.05, 0.05), rng.uniform(0.28, 0.4)]))
            for _ in range(n)]


POSES = _poses()


@pytest.fixture(scope="module")
def photos(tmp_path_factory):
    folder = tmp_path_factory.mktemp("sheet")
    paths = []
    for k, (rv, tv) in enumerate(POSES):
        paths.append(folder / f"sheet{k}.png")
        cv2.imwrite(str(paths[-1]), _photo(rv, tv))
    return paths


def test_the_intrinsics_and_the_lens_are_measured(photos) -> None:
    cal = calibrate_camera([cv2.imread(str(p)) for p in photos])
    k = cal.camera_matrix
    assert cal.frames_used == len(POSES) and cal.rms_px < 0.5
    assert abs(k[0, 0] - TRUE.fx) / TRUE.fx < 0.01 and abs(k[1, 1] - TRUE.fy) / TRUE.fy < 0.01
    assert abs(k[0, 2] - TRUE.cx) < 3 and abs(k[1, 2] - TRUE.cy) < 3  # 12 views: ~1-2 px
    # the lens: where the fitted model puts rays the sheet covered matches the true lens within a pixel or so
    # (the extreme corners, which no photo's sheet reached, are extrapolation)
    fitted = replace(TRUE, fx=k[0, 0], fy=k[1, 1], cx=k[0, 2], cy=k[1, 2], dist=tuple(float(c) for c in cal.dist))
    u, v = np.array([120.0, 520.0, 320.0, 60.0]), np.array([90.0, 390.0, 40.0, 240.0])
    tu, tv = TRUE.undistort_pixels(u, v)
    fu, fv = fitted.undistort_pixels(u, v)
    assert np.max(np.hypot(tu - fu, tv - fv)) < 1.5


def test_the_command_keeps_it_per_device_and_camera_finds_it(photos, tmp_path, monkeypatch, capsys) -> None:
    monkeypatch.setenv("ARIANNA_CAMERAS", str(tmp_path / "cameras"))
    assert main(["calibrate-camera", *map(str, photos), "--device", "Test Phone 7"]) == 0
    out = capsys.readouterr().out
    assert "reprojection error" in out and "(good)" in out
    stored = tmp_path / "cameras" / "test-phone-7.yml"
    cam = read_camera_file("Test Phone 7")  # --camera NAME
    assert stored.is_file() and cam.sized and abs(cam.model.fx - TRUE.fx) / TRUE.fx < 0.01 and cam.model.distorted
    assert main(["calibrate-camera", str(photos[0]), "--out", str(tmp_path / "one.yml")]) == 2  # too few frames
    assert main(["calibrate-camera", str(photos[0])]) == 2  # nowhere to write
    assert main(["calibrate-camera", *map(str, photos), "--out", str(tmp_path / "b.yml"), "--board", "charuco:5x7"]) == 2


def test_the_printed_sheet_is_the_board_it_calibrates_with(tmp_path) -> None:
    assert main(["markers", "--charuco", "--out", str(tmp_path / "sheet.png"), "--dpi", "150"]) == 0
    page = cv2.imread(str(tmp_path / "sheet.png"), cv2.IMREAD_GRAYSCALE)
    detector = cv2.aruco.CharucoDetector(SHEET.board())
    corners, ids, _, _ = detector.detectBoard(page)
    assert ids is not None and len(ids) == (SHEET.cols - 1) * (SHEET.rows - 1)
    # true size: neighbouring corners 30 mm apart at 150 dpi
    pts = corners.reshape(-1, 2)[np.argsort(ids.ravel())]
    assert math.isclose(float(np.linalg.norm(pts[1] - pts[0])), 30 / 25.4 * 150, rel_tol=0.02)
