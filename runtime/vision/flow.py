"""Speed from optical flow: floor features tracked between frames, camera motion over a plane.

Corners on the previous frame's floor area are tracked into the current frame with pyramidal
Lucas-Kanade. The corners are FAST corners (``cv2.FastFeatureDetector``), the strongest by FAST
score, at most one per ``CORNER_CELL_PX`` cell; the FAST threshold follows the floor's contrast so
that a detection finds 1.5 to 3 times ``MAX_CORNERS`` candidates (each one is a Python KeyPoint,
so fewer would cost less: 1 to 1.6 times saved ~12 us per call but cost the q-path's fused along
RMS 2-5 mm over 3 seeds). A detection cost ~60 us (at 1 to 1.6 times; see "Cost" below for now)
against ~180 us for ``cv2.goodFeaturesToTrack`` (minimum-eigenvalue corners, quality 0.01, 5 px apart), whose full-image eigenvalue map was the
flow's costliest step after Lucas-Kanade; on the four simulated walks the speed RMS came out the
same or lower (bench demo walk 0.045 -> 0.042 m/s, lab 0.054 -> 0.049, farm 0.039 -> 0.039, demo
0.051 -> 0.047) and the bias smaller (+0.011 -> +0.004 m/s on the bench walk). Without the cells
(FAST's own 3x3 suppression only) the RMS grew by 9-13% on three of the walks; 8 px cells were
better on three of four walks (-1% to -18%) but need ~15% more detections. Tried and left out: topping the carried tracks up with corners detected only in the
image bands that lost tracks (the tracks leave at the bottom and the top, so the bands covered
most of the image, and the extra tracks cost more Lucas-Kanade than the detection saved), and
48 instead of 60 corners (RMS +15%). (Corners of the half-size image cost a third, but on the lab
floor's fine speckle they overestimated the distance by ~1% more and the q-path's fused end error
grew from 0.01 to 0.12 m.) The rigid-fit inliers' ends are tracked on into the next
frame while at least ``MIN_KEPT_TRACKS`` of them, or ``KEPT_SHARE`` of the corners the last
detection found (a plain floor has fewer), remain on the floor mask (with fewer, clustered
tracks the speed error grows: a share of 0.75 instead of 0.85 gave +10% on the farm walk).
Lucas-Kanade starts every track where the last pair's floor motion, scaled to the new frame gap,
would carry it (constant velocity: with the nominal floor homography ``H`` and the last pair's
rigid floor motion ``M``, ``p1 ~ H M H^-1 p0``). It then only has to find the change of motion
since the last pair, so one pyramid level and a 9x9 window do, and on a repeating floor (paving
bricks ~10 px apart) a displacement of 20-25 px between frames 0.1 s apart does not snap to the
wrong brick row. Without a last pair (first pair, after a dropped measurement) tracks start in
place with ``LK_LEVELS_COLD`` levels. Started at the prediction (median 3 px, 90th percentile 7 px
off on the demo walk), a track stops after ``LK_STOP`` (15 iterations or a step under 0.05 px
instead of OpenCV's 30 and 0.01): with 0.02 px Lucas-Kanade took 126 -> 115 us per pair, the end
points 0.1 px or less apart for 95% of the tracks, the speed RMS unchanged; 0.02 -> 0.05 px took
the flow 325 -> 316 us per call in the vision pipeline on the bench walk (A/B, best of 4) with
the speed RMS of ``vision --eval`` on four simulated walks (s-path, q-path, outdoor, demo; seed 1)
0.061/0.087/0.047/0.057 -> 0.059/0.088/0.047/0.057 m/s and ``eval --quick`` unchanged. A track
stopped early is left short of its end, towards the prediction, by less than its last step
(0.05 px, ~0.5 mm of floor near the phone), which the 50-odd tracks average down further.

A camera translating by ``T`` and rotating by a small ``W`` (both in camera axes) moves the
normalised image point ``(x, y)`` of a static point at depth ``Z`` by the motion field
(Longuet-Higgins and Prazdny)

    du = (-T_x + x T_z) / Z + x y W_x - (1 + x^2) W_y + y W_z
    dv = (-T_y + y T_z) / Z + (1 + y^2) W_x - x y W_y - x W_z

and for floor points the inverse depth is linear in the image point: with ``n`` the floor's up
direction in camera axes and the camera ``h`` above the floor, ``1 / Z = -(n . (x, y, 1)) / h``.
So every track gives two equations ``a_u . s = du``, ``a_v . s = dv`` linear in the six unknowns
``s``, written in the floor axes as ``T = C^T T_f``, ``W = C^T W_f`` (``C``: camera axes in the
floor frame, columns). They are solved by least squares with coefficients at the midpoint of each
track (the finite-step error is then second order) and a weak prior ``P`` (``PRIOR_WEIGHT``)
pulling vertical motion, pitch and roll changes to zero, through the 6x6 normal equations
``(A^T A + P) s = A^T b`` (Cholesky), which keeps the solution rigid-like when the tracks cluster
in a small part of the image (a featureless floor) and lets the data decide when they spread.
A track's two rows are quadratic polynomials of its midpoint (``1 / Z`` is linear in it), and the
normalised midpoint is affine in the pixel sum ``(u0 + u1, v0 + v1)``, so all rows are one product
``vec(e e^T) K`` of each track's monomials ``e = (1, u0 + u1, v0 + v1)`` with a (9, 12) map ``K``
fixed per camera (:func:`_row_map`): a few array operations per pair instead of one per entry
(the solve 55 -> 47 us per call on the bench walk, same solution to 1e-14 m).
Which tracks to use is decided first by RANSAC of a rigid 2D motion of the tracks mapped to the
floor (the shoes and a wrong track are not floor); tracks whose residual exceeds
``OUTLIER_FACTOR`` x the median are then dropped and the system solved once more (not when none
was dropped). Unlike the rigid fit itself, this separates the hand's pitch and roll tremor from
the translation, which a fixed floor mapping reads as motion (in the simulator: 1 cm of false
motion per frame while standing still).

The phone's floor displacement is the camera centre's horizontal motion ``(T_f,right, T_f,fwd)``;
the yaw change is ``W_f,up`` (CCW positive, as the gyro's yaw). A measurement is dropped
(``valid = False``) when the yaw rate exceeds ``max_rotation_rad_s`` (the paper found flow
unreliable at corners) or fewer than ``min_tracks`` tracks remain. Unusable frames reset the
tracker.

Cost (issue 8; flow alone on the bench walk's 599 pairs, ~260 us per call): Lucas-Kanade ~125 us
(~37 us of it building both pyramids and the first frame's derivatives, which cannot be shared
between pairs from Python: ``calcOpticalFlowPyrLK`` does not take ``buildOpticalFlowPyramid``'s
output there, opencv issues 4777 and 7236), a detection ~110 us on half the pairs, the solve ~45,
the grey conversion ~15-20, RANSAC ~12. Tried and left out: a 7x7 window (265 -> 318 us per
call, and less accurate); no pyramid level with 9-13 px windows (pairs off by up to 6-9 cm);
RANSAC of a pixel homography (``findHomography``, exact for a plane: ~580 us); a 2 cm RANSAC
tolerance (-8 us, q-path speed RMS +6%; the tracks RANSAC drops, ~7 of 55 per pair, are true
outliers, median residual 8 px against 0.13 px); carrying tracks down to a share of 0.80 / 47
(no saving, RMS +3-13%); the prior as six extra rows of one ``cv2.solve(DECOMP_NORMAL)`` (no faster).
"""

from __future__ import annotations

import functools
import math

import cv2
import numpy as np

from runtime.camera import CameraModel, nominal_geometry
from runtime.values import FlowObservation
from runtime.vision.orderstats import median
from runtime.vision.stages import to_gray
from runtime.vision.tape import prepare_frame

__all__ = ["MAX_ROTATION_RAD_S", "FlowEstimator", "rigid_inliers", "solve_floor_motion"]

MAX_ROTATION_RAD_S = math.radians(45.0)  # [rad/s] faster yaw drops the measurement
MIN_TRACKS = 10  # [1] fewest inlier tracks for a valid measurement
MAX_CORNERS = 60  # [1] features detected per frame (50: speed RMS 0.049 instead of 0.045 m/s on the farm walk)
MIN_KEPT_TRACKS = 50  # [1] fewer inlier tracks than this carried over: detect features afresh ...
KEPT_SHARE = 0.85  # [1] ... or fewer than this share of the corners the last detection found
FLOW_RANGE_M = 2.2  # [m] features farther than this on the floor are not used
FAST_START = 12  # [grey levels] FAST threshold of a new estimator ...
FAST_THRESHOLDS = (6, 40)  # [grey levels] ... kept within these bounds ...
FAST_STEP = 2  # [grey levels] ... and moved by this after a detection ...
FAST_WANT = (1.5, 3.0)  # [1] ... that found fewer / more than these multiples of MAX_CORNERS candidates
CORNER_CELL_PX = 5  # [px] side of the cells of which each gives at most one corner (the strongest)
LK_WIN = (9, 9)  # [px] Lucas-Kanade window
LK_LEVELS = 1  # [1] pyramid levels above the base image, tracks started at the predicted place
LK_LEVELS_COLD = 2  # [1] ... tracks started in place (no last pair to predict from)
LK_STOP = (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 15, 0.05)  # [1, px] most iterations, least step
BORDER_PX = 4  # [px] features this close to the image border are not used
OUTLIER_FACTOR = 3.0  # [1] residuals above this x the median are left out
OUTLIER_FLOOR = 2e-3  # [normalised image units] ... but never below this (~0.3 px at fx = 150)
RANSAC_TOL_M = 0.012  # [m] inlier tolerance of the rigid floor fit that picks the tracks
PRIOR_WEIGHT = 0.1  # [1] (track noise / prior sigma)^2 on vertical motion, pitch and roll changes
PRIOR = np.diag([0.0, 0.0, PRIOR_WEIGHT, PRIOR_WEIGHT, PRIOR_WEIGHT, 0.0]) + 1e-12 * np.eye(6)


def rigid_inliers(camera: CameraModel, p0_px: np.ndarray, p1_px: np.ndarray) -> np.ndarray:
    """Tracks consistent with one rigid motion of the floor (RANSAC on the nominal floor mapping)."""
    ends = np.concatenate([p0_px, p1_px]).reshape(-1, 1, 2).astype(np.float64)
    return _rigid_inliers(nominal_geometry(camera).pixel_to_floor, ends, len(p0_px))


def _rigid_inliers(pixel_to_floor: np.ndarray, ends_px: np.ndarray, n: int) -> np.ndarray:
    """:func:`rigid_inliers` of ``ends_px`` (2N, 1, 2) float64: the N start points, then their N end points."""
    q = cv2.perspectiveTransform(ends_px, pixel_to_floor)
    _, inl = cv2.estimateAffinePartial2D(
        q[:n], q[n:], method=cv2.RANSAC,
        ransacReprojThreshold=RANSAC_TOL_M, maxIters=200, confidence=0.99, refineIters=0,
    )
    return np.zeros(n, bool) if inl is None else inl.ravel() == 1


@functools.lru_cache(maxsize=16)
def _row_map(camera: CameraModel) -> tuple[np.ndarray, np.ndarray]:
    """(the (9, 12) map ``K`` from a track's pixel monomials to its u and v rows in floor axes, 1 / focal lengths [1/px]).

    A track's rows are polynomials of its normalised midpoint ``(x, y)`` (see the module
    docstring); ``x = ((u0 + u1) / 2 - cx) / fx`` is affine in the pixel sum, so they are linear
    in the monomials ``e e^T`` of ``e = (1, u0 + u1, v0 + v1)`` too: ``rows = vec(e e^T) K``.
    """
    geo = nominal_geometry(camera)
    a, b, c = -geo.up_cam / camera.height_m  # 1 / Z = a x + b y + c [1/m]
    one, x, y, xx, xy, yy = 0, 1, 2, 4, 5, 8  # places in vec(m m^T) of m = (1, x, y)
    rows_u, rows_v = np.zeros((9, 6)), np.zeros((9, 6))  # monomial x camera-axes unknown (T_x..z, W_x..z)
    rows_u[[one, x, y], 0] = -c, -a, -b  # -1/Z
    rows_u[[x, xx, xy], 2] = c, a, b  # x/Z
    rows_u[xy, 3] = 1.0
    rows_u[[one, xx], 4] = -1.0
    rows_u[y, 5] = 1.0
    rows_v[[one, x, y], 1] = -c, -a, -b
    rows_v[[y, xy, yy], 2] = c, a, b  # y/Z
    rows_v[[one, yy], 3] = 1.0
    rows_v[xy, 4] = -1.0
    rows_v[x, 5] = -1.0
    to_floor = np.zeros((6, 6))  # camera-axes unknowns from floor-axes ones: T = C^T T_f, W = C^T W_f
    to_floor[:3, :3], to_floor[3:, 3:] = geo.axes.T, geo.axes.T
    norm = np.array([[1.0, 0.0, 0.0],  # (1, x, y) from (1, u0 + u1, v0 + v1)
                     [-camera.cx / camera.fx, 0.5 / camera.fx, 0.0],
                     [-camera.cy / camera.fy, 0.0, 0.5 / camera.fy]])
    k = np.kron(norm, norm).T @ np.hstack([rows_u @ to_floor, rows_v @ to_floor])
    inv_f = np.array([1.0 / camera.fx, 1.0 / camera.fy])
    for arr in (k, inv_f):
        arr.flags.writeable = False
    return k, inv_f


def _motion_rows(camera: CameraModel, p0_px: np.ndarray, p1_px: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The motion-field equations of the tracks (N, 2) float64: ``(A (N, 2, 6), b (N, 2))``, (u, v) of each track."""
    k, inv_f = _row_map(camera)
    n = len(p0_px)
    e = np.empty((n, 3))
    e[:, 0] = 1.0
    np.add(p0_px, p1_px, out=e[:, 1:])
    rows = (e[:, :, None] * e[:, None, :]).reshape(n, 9) @ k
    return rows.reshape(n, 2, 6), (p1_px - p0_px) * inv_f


def solve_floor_motion(
    camera: CameraModel, p0_px: np.ndarray, p1_px: np.ndarray, keep: np.ndarray | None = None, passes: int = 2
) -> tuple[np.ndarray, np.ndarray, int]:
    """Camera motion between two frames of the floor from tracked pixels (N, 2) -> (N, 2).

    Args:
        keep: tracks to use (default all); residual outliers are removed from them between passes.
        passes: most solves (a pass that would drop no track is not repeated).

    Returns:
        (translation (right, fwd, up) [m], rotation (about right, fwd, up) [rad], tracks used in
        the last solve), both in the previous frame's floor axes.
    """
    p0_px, p1_px = np.asarray(p0_px, np.float64).reshape(-1, 2), np.asarray(p1_px, np.float64).reshape(-1, 2)
    if keep is not None:
        keep = np.asarray(keep, bool)
        p0_px, p1_px = p0_px[keep], p1_px[keep]
    return _solve(camera, p0_px, p1_px, passes)


def _solve(camera: CameraModel, p0_px: np.ndarray, p1_px: np.ndarray, passes: int = 2) -> tuple[np.ndarray, np.ndarray, int]:
    """:func:`solve_floor_motion` on the tracks kept (N, 2) float64."""
    rows, b = _motion_rows(camera, p0_px, p1_px)
    sol, used = np.zeros(6), 0
    for k in range(passes):
        used = len(rows)
        if used < 3:
            break
        a = rows.reshape(-1, 6)
        a_t = a.T
        _, s = cv2.solve(a_t @ a + PRIOR, a_t @ b.reshape(-1, 1), flags=cv2.DECOMP_CHOLESKY)
        sol = s.ravel()
        if k == passes - 1:
            break
        r = rows @ sol - b
        rr = np.einsum("ij,ij->i", r, r)  # squared residual of each track
        limit = max(OUTLIER_FACTOR * math.sqrt(median(rr)), OUTLIER_FLOOR)
        kept = rr <= limit * limit
        if np.count_nonzero(kept) == used:
            break
        rows, b = rows[kept], b[kept]
    return sol[:3], sol[3:], used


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
        self._on_floor = self._mask > 0  # the mask as booleans, for the carried tracks' test
        self._last_px = np.array([camera.width - 1, camera.height - 1])  # [px] last column and row
        self._fast = cv2.FastFeatureDetector_create(FAST_START)  # its threshold adapts (see _corners)
        geo = nominal_geometry(camera)
        self._pixel_to_floor = geo.pixel_to_floor
        self._motion_basis = self._pixel_motion_basis(geo.floor_to_pixel, geo.pixel_to_floor)
        self._prev: tuple[float, np.ndarray] | None = None
        self._carried: np.ndarray | None = None  # inlier track ends of the last pair, (N, 1, 2) float32
        self._detected = 0  # corners the last detection found
        self._last: tuple[float, float, float, float] | None = None  # last pair: dt [s], right, fwd [m], yaw [rad]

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
        self._last = None

    def update(self, t_s: float, image_bgr: object, prepared: bool = False) -> FlowObservation | None:
        """Feed one frame; the displacement since the previous frame, None for the first one.

        ``prepared``: the frame is already :func:`prepare_frame`'s result (or None), as the vision
        pipeline hands it on.
        """
        img = image_bgr if prepared else prepare_frame(image_bgr, self.camera.width, self.camera.height)
        if img is None:
            self.reset()
            return None
        gray = to_gray(img)
        prev, self._prev = self._prev, (t_s, gray)
        if prev is None or not t_s > prev[0]:
            self._carried = self._last = None
            return None
        carried, self._carried = self._carried, None
        last, self._last = self._last, None
        return self._measure(t_s, t_s - prev[0], prev[1], gray, carried, last)

    def _features(self, g0: np.ndarray, carried: np.ndarray | None) -> np.ndarray | None:
        """The last pair's inlier tracks still inside the mask while enough remain, else fresh corners of ``g0``."""
        if carried is not None:
            uv = np.rint(carried.reshape(-1, 2)).astype(np.intp)
            # np.maximum/np.minimum in place: np.clip's per-call checks cost more than the clipping here
            np.minimum(np.maximum(uv, 0, out=uv), self._last_px, out=uv)
            kept = carried[self._on_floor[uv[:, 1], uv[:, 0]]]
            if len(kept) >= max(self.min_tracks, min(MIN_KEPT_TRACKS, math.ceil(KEPT_SHARE * self._detected))):
                return kept
        corners = self._corners(g0)
        self._detected = 0 if corners is None else len(corners)
        return corners

    def _corners(self, g0: np.ndarray) -> np.ndarray | None:
        """The ``MAX_CORNERS`` strongest FAST corners of ``g0`` on the floor mask, one per cell at most: (N, 1, 2).

        The FAST threshold follows the floor's contrast: a detection with too few (too many) candidates
        lowers (raises) it for the next one.
        """
        kps = self._fast.detect(g0, self._mask)
        n = len(kps)
        thr = self._fast.getThreshold()
        if n < FAST_WANT[0] * MAX_CORNERS and thr > FAST_THRESHOLDS[0]:
            self._fast.setThreshold(max(thr - FAST_STEP, FAST_THRESHOLDS[0]))
        elif n > FAST_WANT[1] * MAX_CORNERS and thr < FAST_THRESHOLDS[1]:
            self._fast.setThreshold(min(thr + FAST_STEP, FAST_THRESHOLDS[1]))
        if not n:
            return None
        resp = np.array([k.response for k in kps], np.float32)
        pts = cv2.KeyPoint.convert(kps)[np.argsort(-resp, kind="stable")]  # strongest first
        cell_xy = (pts // CORNER_CELL_PX).astype(np.intp)
        cell = cell_xy[:, 1] * self.camera.width + cell_xy[:, 0]
        by_cell = np.argsort(cell, kind="stable")  # within a cell still strongest first ...
        first = np.empty(n, bool)
        first[0] = True
        cell = cell[by_cell]
        np.not_equal(cell[1:], cell[:-1], out=first[1:])
        best = by_cell[first]  # ... so the strongest corner of each cell
        best.sort()  # strongest first
        return pts[best[:MAX_CORNERS]].reshape(-1, 1, 2)

    @staticmethod
    def _pixel_motion_basis(floor_to_pixel: np.ndarray, pixel_to_floor: np.ndarray) -> np.ndarray:
        """(5, 9): ``H E_i H^-1`` flattened for the rigid floor motion's terms ``E_i`` (cos, sin, x shift, y shift, 1).

        ``H R H^-1`` is linear in ``R``'s entries, so a pixel mapping is one (5,) @ (5, 9) product.
        """
        terms = np.zeros((5, 3, 3))
        terms[0, 0, 0] = terms[0, 1, 1] = 1.0  # cos
        terms[1, 0, 1], terms[1, 1, 0] = 1.0, -1.0  # sin
        terms[2, 0, 2] = terms[3, 1, 2] = terms[4, 2, 2] = 1.0
        basis = (floor_to_pixel @ terms @ pixel_to_floor).reshape(5, 9)
        basis.flags.writeable = False
        return basis

    def _predicted(self, p0: np.ndarray, dt_s: float, last: tuple[float, float, float, float]) -> np.ndarray:
        """Where the last pair's floor motion, scaled to ``dt_s``, carries the pixels ``p0`` (N, 1, 2)."""
        last_dt_s, right_m, fwd_m, yaw_rad = last
        k = dt_s / last_dt_s
        right_m, fwd_m, yaw_rad = k * right_m, k * fwd_m, k * yaw_rad
        c, s = math.cos(yaw_rad), math.sin(yaw_rad)
        # a floor point q (previous frame) is at R(-yaw) (q - d) in the next one:
        # R = [[c, s, -(c right + s fwd)], [-s, c, s right - c fwd], [0, 0, 1]], in pixels H R H^-1
        terms = np.array([c, s, -(c * right_m + s * fwd_m), s * right_m - c * fwd_m, 1.0])
        return cv2.perspectiveTransform(p0, (terms @ self._motion_basis).reshape(3, 3))

    def _track(
        self, g0: np.ndarray, g1: np.ndarray, p0: np.ndarray, dt_s: float, last: tuple[float, float, float, float] | None
    ) -> tuple[np.ndarray, np.ndarray]:
        """Lucas-Kanade from ``p0`` in ``g0`` into ``g1``: (end points (N, 1, 2), tracked (N,) bool)."""
        if last is None:
            p1, status, _ = cv2.calcOpticalFlowPyrLK(g0, g1, p0, None, winSize=LK_WIN, maxLevel=LK_LEVELS_COLD)
        else:
            p1, status, _ = cv2.calcOpticalFlowPyrLK(g0, g1, p0, self._predicted(p0, dt_s, last), winSize=LK_WIN,
                                                     maxLevel=LK_LEVELS, flags=cv2.OPTFLOW_USE_INITIAL_FLOW,
                                                     criteria=LK_STOP)
        return p1, status.ravel() == 1

    def _measure(
        self, t_s: float, dt_s: float, g0: np.ndarray, g1: np.ndarray, carried: np.ndarray | None = None,
        last: tuple[float, float, float, float] | None = None,
    ) -> FlowObservation:
        p0 = self._features(g0, carried)
        if p0 is None or len(p0) < self.min_tracks:
            return _unmeasured(t_s, dt_s)
        p1, ok = self._track(g0, g1, p0, dt_s, last)
        n = int(np.count_nonzero(ok))
        if n < self.min_tracks:
            return _unmeasured(t_s, dt_s)
        ends = np.concatenate((p0, p1))  # (2N, 1, 2) float32: the starts, then the ends
        if n < len(p0):
            ends = ends[np.concatenate((ok, ok))]
        ends_px = ends.astype(np.float64)
        if self.camera.distorted:  # the tracked points through the lens model (points, not the frames)
            u, v = self.camera.undistort_pixels(ends_px[:, 0, 0], ends_px[:, 0, 1])
            ends_px = np.stack([u, v], axis=1).reshape(-1, 1, 2)
        inliers = _rigid_inliers(self._pixel_to_floor, ends_px, n)
        flat = ends_px.reshape(-1, 2)
        move, turn, used = _solve(self.camera, flat[:n][inliers], flat[n:][inliers])
        self._carried = ends[n:][inliers]
        if used < self.min_tracks:
            return _unmeasured(t_s, dt_s)
        right, fwd, yaw = float(move[0]), float(move[1]), float(turn[2])
        self._last = (dt_s, right, fwd, yaw)
        if abs(yaw) / dt_s > self.max_rotation_rad_s:
            return FlowObservation(t_s, dt_s, fwd, right, math.nan, yaw, False, used)
        return FlowObservation(t_s, dt_s, fwd, right, math.hypot(right, fwd) / dt_s, yaw, True, used)


def _unmeasured(t_s: float, dt_s: float) -> FlowObservation:
    """The observation of a pair that could not be measured (too few features or tracks)."""
    return FlowObservation(t_s, dt_s, math.nan, math.nan, math.nan, math.nan, False, 0)
