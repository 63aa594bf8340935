"""Speed from optical flow: floor features tracked between frames, camera motion over a plane.

Corners (``cv2.goodFeaturesToTrack``) on the previous frame's floor area are tracked into the
current frame with pyramidal Lucas-Kanade. The rigid-fit inliers' ends are tracked on into the
next frame while at least ``MIN_KEPT_TRACKS`` of them remain on the floor mask (corner detection
is ~30% of the flow's cost; with fewer carried tracks the speed error grew on the farm recording). A camera translating by ``T`` and rotating by a small
``W`` (both in camera axes) moves the normalised image point ``(x, y)`` of a static point at
depth ``Z`` by the motion field (Longuet-Higgins and Prazdny)

    du = (-T_x + x T_z) / Z + x y W_x - (1 + x^2) W_y + y W_z
    dv = (-T_y + y T_z) / Z + (1 + y^2) W_x - x y W_y - x W_z

and for floor points the inverse depth is linear in the image point: with ``n`` the floor's up
direction in camera axes and the camera ``h`` above the floor, ``1 / Z = -(n . (x, y, 1)) / h``.
So every track gives two equations linear in the six unknowns, written in the floor axes as
``T = C^T T_f``, ``W = C^T W_f`` (``C``: camera axes in the floor frame, columns). They are solved
by least squares with coefficients at the midpoint of each track (the finite-step error is then
second order) and a weak prior ``PRIOR_WEIGHT`` pulling vertical motion, pitch and roll changes
to zero, which keeps the solution rigid-like when the tracks cluster in a small part of the image
(a featureless floor) and lets the data decide when they spread. Which tracks to use is decided
first by RANSAC of a rigid 2D motion of the tracks mapped to the floor (the shoes and a wrong
track are not floor); residual outliers are then dropped once more. Unlike the rigid fit itself,
this separates the hand's pitch and roll tremor from the translation, which a fixed floor mapping
reads as motion (in the simulator: 1 cm of false motion per frame while standing still).

The phone's floor displacement is the camera centre's horizontal motion ``(T_f,right, T_f,fwd)``;
the yaw change is ``W_f,up`` (CCW positive, as the gyro's yaw). A measurement is dropped (``valid = False``) when the yaw rate
exceeds ``max_rotation_rad_s`` (the paper found flow unreliable at corners) or fewer than
``min_tracks`` tracks remain. Unusable frames reset the tracker.
"""

from __future__ import annotations

import functools
import math

import cv2
import numpy as np

from runtime.camera import CameraModel, nominal_geometry
from runtime.values import FlowObservation
from runtime.vision.stages import to_gray
from runtime.vision.tape import prepare_frame

__all__ = ["MAX_ROTATION_RAD_S", "FlowEstimator", "rigid_inliers", "solve_floor_motion"]

MAX_ROTATION_RAD_S = math.radians(45.0)  # [rad/s] faster yaw drops the measurement
MIN_TRACKS = 10  # [1] fewest inlier tracks for a valid measurement
MAX_CORNERS = 50  # [1] features detected per frame
MIN_KEPT_TRACKS = 46  # [1] fewer inlier tracks than this carried over: detect features afresh
FLOW_RANGE_M = 2.2  # [m] features farther than this on the floor are not used
LK_WIN = (13, 13)  # [px] Lucas-Kanade window
LK_LEVELS = 2  # [1] pyramid levels above the base image
BORDER_PX = 4  # [px] features this close to the image border are not used
OUTLIER_FACTOR = 3.0  # [1] residuals above this x the median are left out
OUTLIER_FLOOR = 2e-3  # [normalised image units] ... but never below this (~0.3 px at fx = 150)
RANSAC_TOL_M = 0.012  # [m] inlier tolerance of the rigid floor fit that picks the tracks
PRIOR_WEIGHT = 0.1  # [1] (track noise / prior sigma)^2 on vertical motion, pitch and roll changes
PRIOR = np.diag([0.0, 0.0, PRIOR_WEIGHT, PRIOR_WEIGHT, PRIOR_WEIGHT, 0.0]) + 1e-12 * np.eye(6)


def _floor_points(camera: CameraModel, px: np.ndarray) -> np.ndarray:
    g = nominal_geometry(camera).pixel_to_floor
    q = g[:, :2] @ px.T.astype(np.float64) + g[:, 2:3]
    return (q[:2] / q[2]).T


def rigid_inliers(camera: CameraModel, p0_px: np.ndarray, p1_px: np.ndarray) -> np.ndarray:
    """Tracks consistent with one rigid motion of the floor (RANSAC on the nominal floor mapping)."""
    _, inl = cv2.estimateAffinePartial2D(
        _floor_points(camera, p0_px), _floor_points(camera, p1_px), method=cv2.RANSAC,
        ransacReprojThreshold=RANSAC_TOL_M, maxIters=200, confidence=0.99, refineIters=0,
    )
    return np.zeros(len(p0_px), bool) if inl is None else inl.ravel() == 1


@functools.lru_cache(maxsize=16)
def _to_floor(camera: CameraModel) -> np.ndarray:
    """(6, 6) block-diagonal map of (T, W) in floor axes to camera axes (computed once per camera)."""
    axes = nominal_geometry(camera).axes
    to_floor = np.zeros((6, 6))
    to_floor[:3, :3], to_floor[3:, 3:] = axes.T, axes.T
    to_floor.flags.writeable = False
    return to_floor


def solve_floor_motion(
    camera: CameraModel, p0_px: np.ndarray, p1_px: np.ndarray, keep: np.ndarray | None = None, passes: int = 2
) -> tuple[np.ndarray, np.ndarray, int]:
    """Camera motion between two frames of the floor from tracked pixels (N, 2) -> (N, 2).

    Args:
        keep: tracks to use (default all); residual outliers are removed from them.

    Returns:
        (translation (right, fwd, up) [m], rotation (about right, fwd, up) [rad], inliers), both
        in the previous frame's floor axes.
    """
    x0 = (p0_px[:, 0] - camera.cx) / camera.fx
    y0 = (p0_px[:, 1] - camera.cy) / camera.fy
    x1 = (p1_px[:, 0] - camera.cx) / camera.fx
    y1 = (p1_px[:, 1] - camera.cy) / camera.fy
    x, y = 0.5 * (x0 + x1), 0.5 * (y0 + y1)
    up = nominal_geometry(camera).up_cam
    invz = -(up[0] * x + up[1] * y + up[2]) / camera.height_m
    n = len(x)
    a = np.zeros((2 * n, 6))
    a[:n, 0], a[:n, 2], a[:n, 3], a[:n, 4], a[:n, 5] = -invz, x * invz, x * y, -(1.0 + x * x), y
    a[n:, 1], a[n:, 2], a[n:, 3], a[n:, 4], a[n:, 5] = -invz, y * invz, 1.0 + y * y, -x * y, -x
    a = a @ _to_floor(camera)  # unknowns in floor axes: (T_right, T_fwd, T_up, W_right, W_fwd, W_up)
    b = np.concatenate([x1 - x0, y1 - y0])
    keep = np.ones(n, bool) if keep is None else keep.copy()
    sol = np.zeros(6)
    for _ in range(passes):
        if keep.sum() < 3:
            break
        w = np.concatenate([keep, keep])
        aw = a[w]
        sol = np.linalg.solve(aw.T @ aw + PRIOR, aw.T @ b[w])
        r = a @ sol - b
        rr = np.hypot(r[:n], r[n:])
        keep &= rr <= max(OUTLIER_FACTOR * _median(rr[keep]), OUTLIER_FLOOR)
    return sol[:3], sol[3:], int(keep.sum())


def _median(values: np.ndarray) -> float:
    """``np.median`` of a short 1-D array without its per-call overhead (same value)."""
    s = np.sort(values)
    k = len(s) // 2
    return float(s[k]) if len(s) % 2 else 0.5 * (float(s[k - 1]) + float(s[k]))


class FlowEstimator:
    """Phone displacement over the floor between consecutive frames.

    Args:
        camera: working-size camera model.
        max_rotation_rad_s: yaw rate above which a measurement is dropped.
        min_tracks: fewest inlier tracks for a valid measurement.
    """

    def __init__(
        self, camera: CameraModel, max_rotation_rad_s: float = MAX_ROTATION_RAD_S, min_tracks: int = MIN_TRACKS
    ) -> None:
        self.camera = camera
        self.max_rotation_rad_s = float(max_rotation_rad_s)
        self.min_tracks = int(min_tracks)
        self._mask = self._feature_mask(camera)
        self._prev: tuple[float, np.ndarray] | None = None
        self._carried: np.ndarray | None = None  # inlier track ends of the last pair, (N, 1, 2) float32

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
        self._carried = None

    def update(self, t_s: float, image_bgr: object) -> FlowObservation | None:
        """Feed one frame; the displacement since the previous frame, None for the first one."""
        img = prepare_frame(image_bgr, self.camera.width, self.camera.height)
        if img is None:
            self.reset()
            return None
        gray = to_gray(img)
        prev, self._prev = self._prev, (t_s, gray)
        if prev is None or not t_s > prev[0]:
            self._carried = None
            return None
        carried, self._carried = self._carried, None
        return self._measure(t_s, t_s - prev[0], prev[1], gray, carried)

    def _features(self, g0: np.ndarray, carried: np.ndarray | None) -> np.ndarray | None:
        """The last pair's inlier tracks still inside the mask, else fresh corners of ``g0``."""
        if carried is not None:
            u = np.clip(np.rint(carried[:, 0, 0]).astype(int), 0, self.camera.width - 1)
            v = np.clip(np.rint(carried[:, 0, 1]).astype(int), 0, self.camera.height - 1)
            kept = carried[self._mask[v, u] > 0]
            if len(kept) >= MIN_KEPT_TRACKS:
                return kept
        return cv2.goodFeaturesToTrack(g0, MAX_CORNERS, 0.01, 5, mask=self._mask, blockSize=5)

    def _measure(
        self, t_s: float, dt_s: float, g0: np.ndarray, g1: np.ndarray, carried: np.ndarray | None = None
    ) -> FlowObservation:
        bad = FlowObservation(t_s, dt_s, math.nan, math.nan, math.nan, math.nan, False, 0)
        p0 = self._features(g0, carried)
        if p0 is None or len(p0) < self.min_tracks:
            return bad
        p1, status, _ = cv2.calcOpticalFlowPyrLK(g0, g1, p0, None, winSize=LK_WIN, maxLevel=LK_LEVELS)
        ok = status.ravel() == 1
        if ok.sum() < self.min_tracks:
            return bad
        a, b = p0.reshape(-1, 2)[ok], p1.reshape(-1, 2)[ok]
        inliers = rigid_inliers(self.camera, a, b)
        move, turn, n = solve_floor_motion(self.camera, a, b, inliers)
        self._carried = b[inliers].reshape(-1, 1, 2).astype(np.float32)
        if n < self.min_tracks:
            return bad
        right, fwd, yaw = float(move[0]), float(move[1]), float(turn[2])
        if abs(yaw) / dt_s > self.max_rotation_rad_s:
            return FlowObservation(t_s, dt_s, fwd, right, math.nan, yaw, False, n)
        return FlowObservation(t_s, dt_s, fwd, right, math.hypot(right, fwd) / dt_s, yaw, True, n)
