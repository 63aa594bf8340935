"""Per-pixel floor coordinates of the working image, and area-weighted floor moments of masks.

The camera model's inverse homography ``G = H^-1`` maps a pixel ``(u, v, 1)`` to homogeneous floor
coordinates ``(X, Y, W)``; the floor point is ``(right, fwd) = (X / W, Y / W)``. The floor area seen
by one pixel is the Jacobian determinant of that map, which for a homography is

    |d(right, fwd) / d(u, v)| = |det G| / |W|^3.

Moments of a blob *on the floor* weight every mask pixel by that area, so near pixels (many per
square metre) and far pixels (few) count in proportion to the floor they cover:

    m = sum_i a_i [1, x_i, y_i, x_i^2, x_i y_i, y_i^2]        (x = right, y = fwd)

which is one matrix-vector product with a precomputed (6, N) weight matrix. Centroid and
covariance follow as ``c = (m1, m2) / m0`` and ``C = [[m3, m4], [m4, m5]] / m0 - c c^T``.
Pixels whose ray misses the floor or lands farther than ``max_range_m`` get weight 0. With lens
distortion in the camera model, each pixel's position is undistorted first (points, not the
image: the grid is computed once per camera) and its area gets the lens's Jacobian too.

A *sampled* grid (:func:`sampled_camera`) holds every ``col_step``-th pixel of every ``step``-th row
of the image, ``img[::step, ::col_step]``: sample row ``i``, column ``j`` is pixel row ``step i``,
column ``col_step j``, so its camera has ``fx, cx / col_step`` and ``fy, cy / step`` (not the area-downscaling convention of
:meth:`CameraModel.scaled`), and each sample's area weight is that of the pixels it stands for (the
Jacobian of the sampled camera is ``step x col_step`` times the full one's). Moments on the sampled
grid estimate the full grid's from a share of the pixels.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import cv2
import numpy as np

from runtime.camera import CameraModel

__all__ = ["FloorGrid", "FloorMoments", "mask_indices", "sampled_camera"]

MAX_RANGE_M = 3.5  # [m] floor points farther than this from the camera's floor point are ignored


def sampled_camera(camera: CameraModel, step: int, col_step: int | None = None) -> CameraModel:
    """The camera model of ``img[::step, ::col_step]`` of ``camera``'s images (pose kept; ``col_step``
    defaults to ``step``)."""
    col_step = step if col_step is None else col_step
    if step < 1 or col_step < 1:
        raise ValueError(f"sampling steps must be >= 1, got {step}, {col_step}")
    return replace(
        camera,
        width=len(range(0, camera.width, col_step)),
        height=len(range(0, camera.height, step)),
        fx=camera.fx / col_step,
        fy=camera.fy / step,
        cx=camera.cx / col_step,
        cy=camera.cy / step,
    )


def mask_indices(mask: np.ndarray) -> np.ndarray:
    """Flat indices of a 2-D mask's non-zero pixels in image order (``np.flatnonzero(mask)``).

    A uint8 mask is scanned by ``cv2.findNonZero`` (row by row, left to right: the same indices
    in the same order), ~10x cheaper than numpy's scan of a 192x72 mask with a few hundred pixels.
    """
    if mask.dtype != np.uint8 or mask.ndim != 2:
        return np.flatnonzero(mask)
    pts = cv2.findNonZero(mask)
    if pts is None:
        return np.zeros(0, np.intp)
    pts = pts.reshape(-1, 2).astype(np.intp)
    return pts[:, 1] * mask.shape[1] + pts[:, 0]


@dataclass(frozen=True, slots=True)
class FloorMoments:
    """Area-weighted floor moments of one mask.

    Attributes:
        area_m2: floor area of the mask [m^2].
        centroid_m: (right, fwd) [m].
        cov_m2: 2x2 covariance of (right, fwd) over the blob [m^2].
    """

    area_m2: float
    centroid_m: tuple[float, float]
    cov_m2: tuple[tuple[float, float], tuple[float, float]]

    def cov(self) -> np.ndarray:
        """The covariance as a 2x2 array."""
        return np.array(self.cov_m2)


class FloorGrid:
    """Floor coordinates, pixel areas and moment weights of every pixel of a camera's image.

    Args:
        camera: the working-size camera model (its nominal height and pitch are used).
        max_range_m: pixels farther than this on the floor are ignored.
    """

    def __init__(self, camera: CameraModel, max_range_m: float = MAX_RANGE_M) -> None:
        self.camera = camera
        h, w = camera.height, camera.width
        u, v = np.meshgrid(np.arange(w, dtype=np.float64), np.arange(h, dtype=np.float64))
        u, v, lens = _ideal_pixels(camera, u, v)
        g = camera.pixel_to_floor()
        hom = g @ np.vstack([u.ravel(), v.ravel(), np.ones(u.size)])
        wz = hom[2]
        x, y, hits = camera.unproject(u.ravel(), v.ravel())
        ok = hits & (np.abs(wz) > 1e-12)
        with np.errstate(divide="ignore", invalid="ignore"):
            area = np.abs(np.linalg.det(g)) / np.abs(wz) ** 3 * lens
        ok &= np.hypot(x, y) <= max_range_m
        x = np.where(ok, x, 0.0)
        y = np.where(ok, y, 0.0)
        area = np.where(ok, area, 0.0)
        # float32-rounded coordinates held as float64 (widened once, exactly): the values a float32 grid
        # has, without widening them at every use (a re-sampling's cross and along offsets per pixel)
        self.right_m = x.reshape(h, w).astype(np.float32).astype(np.float64)
        self.fwd_m = y.reshape(h, w).astype(np.float32).astype(np.float64)
        self.area_m2 = area.reshape(h, w).astype(np.float32)
        # each pixel's floor footprint: the floor vectors one pixel step right (along u) and one down
        # (along v) span, (4, H, W) float32 [m]: d(right, fwd)/du then d(right, fwd)/dv
        self.footprint = _footprint(camera, g, hom, u, v, ok).reshape(4, h, w)
        self.valid = ok.reshape(h, w)
        self.valid_u8 = self.valid.astype(np.uint8) * np.uint8(255)  # the same as a 0/255 mask, for OpenCV
        self._weights = np.vstack([area, area * x, area * y, area * x * x, area * x * y, area * y * y]).astype(
            np.float64
        )
        self._weights32 = self._weights.astype(np.float32)
        self._valid_flat = self.valid.reshape(-1)
        self._all_valid = bool(self._valid_flat.all())
        xs, ys = x[ok], y[ok]
        # the view's shorter floor extent [m] (inf when nothing is floor): how much tape can be in view at most
        self.short_extent_m = float(min(np.ptp(xs), np.ptp(ys))) if xs.size else math.inf
        # the float32 area widened once (exactly) for floor_points
        self._points64 = (self.right_m.reshape(-1), self.fwd_m.reshape(-1), self.area_m2.reshape(-1).astype(np.float64))

    def raw_moments(self, masks: np.ndarray) -> np.ndarray:
        """Raw moments (6, K) of K masks given as a (K, H*W) or (H*W,) 0/1 float32 array ((6,) for one).

        One matrix-vector product per mask: OpenBLAS's ``sgemm`` for a (6, N) x (N, 2) product
        took ~150 us at 192x72 where two ``sgemv`` take ~25 us each (the floats differ in the
        last bits, the summation order being BLAS's either way).
        """
        masks = masks.astype(np.float32, copy=False)
        if masks.ndim == 1:
            return self._weights32 @ masks
        out = np.empty((6, masks.shape[0]), np.float32)
        for k in range(masks.shape[0]):
            out[:, k] = self._weights32 @ masks[k]
        return out

    def moments(self, mask: np.ndarray) -> FloorMoments | None:
        """Floor moments of a uint8/bool mask (H, W); None when it covers no floor."""
        m = self.raw_moments((mask.reshape(-1) > 0).astype(np.float32))
        return moments_from_raw(np.asarray(m, dtype=np.float64).ravel())

    def floor_points(self, mask: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(right_m, fwd_m, area_m2) of the valid pixels of a mask, in image order, as float64 arrays."""
        idx = mask_indices(mask)
        if not self._all_valid:
            idx = idx[self._valid_flat[idx]]
        return self._points64[0][idx], self._points64[1][idx], self._points64[2][idx]


def _ideal_pixels(camera: CameraModel, u: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Each pixel's ideal pinhole position and the lens's area factor |d(u', v') / d(u, v)| (1 without distortion)."""
    if not camera.distorted:
        return u, v, np.ones(u.size)
    ui, vi = camera.undistort_pixels(u, v)
    du_dv, du_du = np.gradient(ui)
    dv_dv, dv_du = np.gradient(vi)
    return ui, vi, np.abs(du_du * dv_dv - du_dv * dv_du).ravel()


def _footprint(camera: CameraModel, g: np.ndarray, hom: np.ndarray, u: np.ndarray, v: np.ndarray,
               ok: np.ndarray) -> np.ndarray:
    """The floor Jacobian d(right, fwd)/d(u, v) of every pixel (rows: dright/du, dfwd/du, dright/dv,
    dfwd/dv), 0 where the pixel sees no floor: the homography's own derivative, through the lens's
    (ideal pixel per measured pixel) when the model has distortion."""
    wz = np.where(ok, hom[2], 1.0)
    x, y = hom[0] / wz, hom[1] / wz
    # d(x, y)/d(ideal u, v) of x = (g0 . p) / (g2 . p), y = (g1 . p) / (g2 . p)
    dx_du, dy_du = (g[0, 0] - x * g[2, 0]) / wz, (g[1, 0] - y * g[2, 0]) / wz
    dx_dv, dy_dv = (g[0, 1] - x * g[2, 1]) / wz, (g[1, 1] - y * g[2, 1]) / wz
    if camera.distorted:  # the chain through the lens: d(ideal)/d(measured) by central differences
        ui_v, ui_u = np.gradient(u)
        vi_v, vi_u = np.gradient(v)
        ui_u, ui_v, vi_u, vi_v = ui_u.ravel(), ui_v.ravel(), vi_u.ravel(), vi_v.ravel()
        dx_du, dy_du, dx_dv, dy_dv = (dx_du * ui_u + dx_dv * vi_u, dy_du * ui_u + dy_dv * vi_u,
                                      dx_du * ui_v + dx_dv * vi_v, dy_du * ui_v + dy_dv * vi_v)
    out = np.vstack([dx_du, dy_du, dx_dv, dy_dv])
    return np.where(ok, out, 0.0).astype(np.float32)


def moments_from_raw(m: np.ndarray | list[float]) -> FloorMoments | None:
    """Centroid and covariance from raw moments ``[m0, mx, my, mxx, mxy, myy]`` (an array or a list of floats)."""
    m0 = float(m[0])
    if m0 <= 1e-12:
        return None
    cx, cy = float(m[1]) / m0, float(m[2]) / m0
    cxx = max(float(m[3]) / m0 - cx * cx, 0.0)
    cyy = max(float(m[5]) / m0 - cy * cy, 0.0)
    cxy = float(m[4]) / m0 - cx * cy
    return FloorMoments(m0, (cx, cy), ((cxx, cxy), (cxy, cyy)))
