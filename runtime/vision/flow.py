"""Speed from optical flow: floor features tracked between frames, a rigid fit on the floor.

Corners (``cv2.goodFeaturesToTrack``) on the previous frame's floor area are tracked into the
current frame with pyramidal Lucas-Kanade and both ends are mapped to the floor through the
camera model's inverse homography. A floor point fixed in the world, seen at ``p0`` in the
previous floor frame, appears at

    p1 = R(-phi) (p0 - d)

when the phone moves by ``d`` (expressed in the previous floor frame) and turns by ``phi``
(counter-clockwise, as the gyro's yaw). A rigid 2D fit ``p1 = R p0 + t`` (RANSAC for the inliers,
then the least-squares rotation of the inliers' centred points, Kabsch) gives
``phi = -angle(R)`` and ``d = -R^T t``: the floor moves opposite to the phone. The measurement is
dropped (``valid = False``) when ``|phi| / dt`` exceeds ``max_rotation_rad_s`` (the paper found
flow unreliable at corners) or when fewer than ``min_tracks`` inliers remain. Unusable frames
reset the tracker (the next good frame starts a new pair, like the first one).
"""

from __future__ import annotations

import math

import cv2
import numpy as np

from runtime.camera import CameraModel
from runtime.values import FlowObservation
from runtime.vision.stages import to_gray
from runtime.vision.tape import prepare_frame

__all__ = ["FlowEstimator", "rigid_fit", "MAX_ROTATION_RAD_S"]

MAX_ROTATION_RAD_S = math.radians(45.0)  # [rad/s] faster image rotation drops the measurement
MIN_TRACKS = 10  # [1] fewest inlier tracks for a valid measurement
MAX_CORNERS = 60  # [1] features detected per frame
FLOW_RANGE_M = 2.2  # [m] features farther than this on the floor are not used
RANSAC_TOL_M = 0.012  # [m] inlier tolerance of the rigid fit on the floor
LK_WIN = (15, 15)  # [px] Lucas-Kanade window
LK_LEVELS = 2  # [1] pyramid levels above the base image
BORDER_PX = 4  # [px] features this close to the image border are not used


def rigid_fit(p0: np.ndarray, p1: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Least-squares rotation R (2x2) and translation t with p1 ~ R p0 + t (Kabsch)."""
    c0, c1 = p0.mean(axis=0), p1.mean(axis=0)
    h = (p0 - c0).T @ (p1 - c1)
    ang = math.atan2(h[0, 1] - h[1, 0], h[0, 0] + h[1, 1])
    r = np.array([[math.cos(ang), -math.sin(ang)], [math.sin(ang), math.cos(ang)]])
    return r, c1 - r @ c0


class FlowEstimator:
    """Phone displacement over the floor between consecutive frames.

    Args:
        camera: working-size camera model.
        max_rotation_rad_s: rotation rate above which a measurement is dropped.
        min_tracks: fewest inlier tracks for a valid measurement.
    """

    def __init__(
        self, camera: CameraModel, max_rotation_rad_s: float = MAX_ROTATION_RAD_S, min_tracks: int = MIN_TRACKS
    ) -> None:
        self.camera = camera
        self.max_rotation_rad_s = float(max_rotation_rad_s)
        self.min_tracks = int(min_tracks)
        self._g = camera.pixel_to_floor()
        self._mask = self._feature_mask(camera)
        self._prev: tuple[float, np.ndarray] | None = None

    @staticmethod
    def _feature_mask(camera: CameraModel) -> np.ndarray:
        u, v = np.meshgrid(np.arange(camera.width, dtype=float), np.arange(camera.height, dtype=float))
        x, y, hits = camera.unproject(u.ravel(), v.ravel())
        ok = hits & (np.hypot(x, y) <= FLOW_RANGE_M)
        mask = ok.reshape(camera.height, camera.width).astype(np.uint8) * 255
        mask[:BORDER_PX], mask[-BORDER_PX:], mask[:, :BORDER_PX], mask[:, -BORDER_PX:] = 0, 0, 0, 0
        return mask

    def reset(self) -> None:
        """Forget the previous frame."""
        self._prev = None

    def _to_floor(self, pts: np.ndarray) -> np.ndarray:
        p = self._g @ np.vstack([pts[:, 0], pts[:, 1], np.ones(len(pts))])
        return (p[:2] / p[2]).T

    def update(self, t_s: float, image_bgr: object) -> FlowObservation | None:
        """Feed one frame; the displacement since the previous frame, None for the first one."""
        img = prepare_frame(image_bgr, self.camera.width, self.camera.height)
        if img is None:
            self._prev = None
            return None
        gray = to_gray(img)
        prev, self._prev = self._prev, (t_s, gray)
        if prev is None or not t_s > prev[0]:
            return None
        return self._measure(t_s, t_s - prev[0], prev[1], gray)

    def _measure(self, t_s: float, dt_s: float, g0: np.ndarray, g1: np.ndarray) -> FlowObservation:
        bad = FlowObservation(t_s, dt_s, math.nan, math.nan, math.nan, math.nan, False, 0)
        p0 = cv2.goodFeaturesToTrack(g0, MAX_CORNERS, 0.01, 5, mask=self._mask, blockSize=5)
        if p0 is None or len(p0) < self.min_tracks:
            return bad
        p1, status, _ = cv2.calcOpticalFlowPyrLK(g0, g1, p0, None, winSize=LK_WIN, maxLevel=LK_LEVELS)
        ok = status.ravel() == 1
        if ok.sum() < self.min_tracks:
            return bad
        f0, f1 = self._to_floor(p0.reshape(-1, 2)[ok]), self._to_floor(p1.reshape(-1, 2)[ok])
        _, inl = cv2.estimateAffinePartial2D(
            f0, f1, method=cv2.RANSAC, ransacReprojThreshold=RANSAC_TOL_M, maxIters=200, confidence=0.99, refineIters=0
        )
        if inl is None or int(inl.sum()) < self.min_tracks:
            return bad
        sel = inl.ravel() == 1
        r, t = rigid_fit(f0[sel], f1[sel])
        phi = -math.atan2(r[1, 0], r[0, 0])
        d = -r.T @ t
        n = int(sel.sum())
        if abs(phi) / dt_s > self.max_rotation_rad_s:
            return FlowObservation(t_s, dt_s, float(d[1]), float(d[0]), math.nan, phi, False, n)
        return FlowObservation(t_s, dt_s, float(d[1]), float(d[0]), float(math.hypot(*d) / dt_s), phi, True, n)
