"""Colour-based tape detection (every frame): HSV blobs of the two band colours, floor moments.

Each band colour gives a blob; its area-weighted floor moments (:mod:`floorgrid`) give a
centroid ``c`` and a covariance ``C``. The tape direction is the major axis of the *pooled*
covariance ``(A_l C_l + A_r C_r) / (A_l + A_r)`` (pooling within-band covariances keeps the axis
along the bands even when one band is seen longer than the other). The 180 degree ambiguity is
resolved by the colour order: the left colour's centroid must lie on the left, ``(c_l - c_r) . n_r
< 0``. Along the right normal ``n_r`` a band of width ``w`` has its centroid at ``w / 2`` from the
centreline, so

    offset = ((c_l + c_r) / 2) . n_r,

independent of how much of each band is in view (pixels blended at a colour boundary shift both
centroids the same way, so they cancel in the offset). The band width is measured from each
band's spread across the tape, ``sqrt(12 n_r^T C n_r)`` (area-weighted mean of the two bands),
which such a shift leaves unchanged. With one colour only the offset is
``c . n_r -+ w / 2`` with the nominal width and the direction is folded towards a prior (the
last resolved angle, else straight ahead), flagged ``order_resolved = False``. The observation carries the offset in the device sense
(:func:`geometry.device_offset`). A straight band of
width ``w`` has a cross-band standard deviation of ``w / sqrt(12)``; a blob much wider than that is
not one straight tape (a corner, a junction, or clutter) and lowers the confidence. A corner or
junction widens *both* colour blobs (the tape is bi-coloured on every branch), floor clutter of
one band's colour (yellowish wood, a blue mat) only that band's: only when both bands (or the
one band seen) are wider than straight is a second direction possible (``ColorTapeFit.branching``,
what the junction search waits for).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

from runtime.values import TapeObservation
from runtime.vision.colors import ColorModel, color_mask
from runtime.vision.floorgrid import FloorGrid, FloorMoments, moments_from_raw
from runtime.vision.geometry import (
    device_offset,
    fold_to_prior,
    principal_axis,
    wrap_angle,
)

__all__ = ["MIN_BAND_LENGTH_M", "ColorTapeFit", "detect_color_tape"]

MIN_BAND_LENGTH_M = 0.12  # [m] a band must show at least this much length (as area / width)
MIN_VIEW_SHARE = 0.5  # [1] ... or this share of the view's shorter floor extent, when that is less
STRAIGHT_WIDTH_FACTOR = 2.0  # [1] cross-band spread above this x nominal means "not one straight band"
FULL_CONFIDENCE_LENGTH_M = 0.5  # [m] visible tape length at which coverage confidence saturates
NOT_STRAIGHT_CONFIDENCE = 0.25  # [1] shape factor of a blob that is not one straight band


@dataclass(frozen=True, slots=True)
class ColorTapeFit:
    """Result of the colour scheme on one frame.

    Attributes:
        observation: the tape observation (``visible=False`` for "no tape").
        mask_left, mask_right: the two colour blobs (uint8 0/255) on the grid the scheme ran on.
        straight: False when a blob is too wide to be one straight band.
        branching: True when every band seen is too wide to be straight (a corner or junction
            is possible; see the module docstring).
        band_moments: the raw floor moments ``[m0, mx, my, mxx, mxy, myy]`` of ``mask_left`` and
            ``mask_right`` on that grid (:meth:`FloorGrid.raw_moments`), as the fit computed them;
            None when not known (masks replaced after the fit).
    """

    observation: TapeObservation
    mask_left: np.ndarray
    mask_right: np.ndarray
    straight: bool
    branching: bool = False
    band_moments: tuple[tuple[float, ...], tuple[float, ...]] | None = None

    def union_moments(self) -> list[float] | None:
        """Raw floor moments of ``mask_left | mask_right`` from the bands' own (their sum, when the two
        masks share no pixel); None when not known or when they overlap (the caller computes them)."""
        if self.band_moments is None or cv2.countNonZero(cv2.bitwise_and(self.mask_left, self.mask_right)):
            return None
        left, right = self.band_moments
        return [a + b for a, b in zip(left, right)]


def _band_ok(m: FloorMoments | None, band_width_m: float, grid: FloorGrid) -> bool:
    return m is not None and m.area_m2 >= band_width_m * min_band_length(grid)


def min_band_length(grid: FloorGrid) -> float:
    """Band length a blob must show [m]: ``MIN_BAND_LENGTH_M``, or ``MIN_VIEW_SHARE`` of the view's
    shorter floor extent when the view is smaller (a camera a few centimetres above the floor)."""
    return min(MIN_BAND_LENGTH_M, MIN_VIEW_SHARE * grid.short_extent_m)


def _spread_width(m: FloorMoments, angle_rad: float) -> float:
    """Equivalent width sqrt(12 var) of a blob across the direction ``angle``.

    ``var = n^T C n`` with ``n = (cos angle, sin angle)``, written out on floats (called a few
    times per frame: 2x2 numpy products cost more in call overhead than in arithmetic).
    """
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    (cxx, cxy), (_, cyy) = m.cov_m2
    return math.sqrt(max(12.0 * (cxx * c * c + 2.0 * cxy * c * s + cyy * s * s), 0.0))


def _along_normal(point: tuple[float, float], angle_rad: float) -> float:
    """``point . n_r(angle)`` on floats."""
    return point[0] * math.cos(angle_rad) + point[1] * math.sin(angle_rad)


def _confidence(length_m: float, width_ratio: float, both: bool, straight: bool) -> float:
    """Coverage x width plausibility x colour order; a blob that is not one straight band
    (a corner seen as the average of its branches) gets ``NOT_STRAIGHT_CONFIDENCE`` instead of
    the width factor."""
    cover = min(1.0, length_m / FULL_CONFIDENCE_LENGTH_M)
    if straight:
        shape = math.exp(-(((width_ratio - 1.0) / 0.5) ** 2)) if math.isfinite(width_ratio) else 0.3
    else:
        shape = NOT_STRAIGHT_CONFIDENCE
    return float(cover * shape * (1.0 if both else 0.6))


def _fit_two(ml: FloorMoments, mr: FloorMoments, w: float) -> tuple[float, float, float, float, float, float]:
    """(angle, offset, band width, length, left spread width, right spread width) from both band blobs."""
    al, ar = ml.area_m2, mr.area_m2
    pooled = [
        [(al * ml.cov_m2[i][j] + ar * mr.cov_m2[i][j]) / (al + ar) for j in range(2)] for i in range(2)
    ]
    axis, _, _ = principal_axis(np.asarray(pooled))
    cl, cr = ml.centroid_m, mr.centroid_m
    diff = (cl[0] - cr[0], cl[1] - cr[1])
    angle = axis if _along_normal(diff, axis) < 0.0 else wrap_angle(axis + math.pi)
    ol, orr = _along_normal(cl, angle), _along_normal(cr, angle)
    wl, wr = _spread_width(ml, angle), _spread_width(mr, angle)
    width = (al * wl + ar * wr) / (al + ar)
    return angle, 0.5 * (ol + orr), width, (al + ar) / (2.0 * w), wl, wr


def detect_color_tape(
    t_s: float,
    hsv: np.ndarray,
    grid: FloorGrid,
    left: ColorModel,
    right: ColorModel,
    band_width_m: float,
    prior_angle_rad: float | None = None,
    scheme: str = "color",
    masks: tuple[np.ndarray, np.ndarray] | None = None,
    single: bool = False,
) -> ColorTapeFit:
    """Run the colour scheme on one working-size HSV frame.

    Args:
        t_s: frame time [s].
        hsv: OpenCV HSV image of the size of ``grid``'s camera.
        grid: floor coordinates of that camera's pixels.
        left, right: colour models of the left and right bands.
        band_width_m: nominal width of one band [m].
        prior_angle_rad: direction to fold towards when only one colour is seen.
        scheme: name written into the observation.
        masks: ``(color_mask(hsv, left), color_mask(hsv, right))`` when the caller has them already.
        single: single-colour tape (one band, ``band_width_m`` wide, in the left mask): its centroid
            is the tape's centreline (not half a band beside it, as for one band of a bi-colour tape).
    """
    mask_l, mask_r = (color_mask(hsv, left), color_mask(hsv, right)) if masks is None else masks
    stacked = np.empty((2, mask_l.size), np.float32)
    stacked[0], stacked[1] = mask_l.reshape(-1), mask_r.reshape(-1)  # 0/255: scaled back below
    raw = (grid.raw_moments(stacked).astype(np.float64) * (1.0 / 255.0)).T.tolist()  # floats, read per band
    ml, mr = moments_from_raw(raw[0]), moments_from_raw(raw[1])
    raw = (tuple(raw[0]), tuple(raw[1]))
    ok_l, ok_r = _band_ok(ml, band_width_m, grid), _band_ok(mr, band_width_m, grid)
    if not (ok_l or ok_r):
        return ColorTapeFit(TapeObservation(t_s, False, scheme=scheme), mask_l, mask_r, True, band_moments=raw)
    w = band_width_m
    if ok_l and ok_r:
        angle, offset, width, length, wl, wr = _fit_two(ml, mr, w)
        wide = [wl > STRAIGHT_WIDTH_FACTOR * w, wr > STRAIGHT_WIDTH_FACTOR * w]
        straight = not any(wide)
        conf = _confidence(length, width / w, True, straight)
        obs = TapeObservation(t_s, True, angle, device_offset(offset, angle), width, conf, scheme, True)
        return ColorTapeFit(obs, mask_l, mask_r, straight, all(wide), raw)
    m, is_left = (ml, True) if ok_l else (mr, False)
    axis, _, _ = principal_axis(m.cov())
    angle = fold_to_prior(axis, 0.0 if prior_angle_rad is None else prior_angle_rad)
    c = _along_normal(m.centroid_m, angle)
    offset = c if single else c + w / 2.0 if is_left else c - w / 2.0
    width = _spread_width(m, angle)
    straight = width <= STRAIGHT_WIDTH_FACTOR * w
    conf = _confidence(m.area_m2 / w, width / w, False, straight)
    obs = TapeObservation(t_s, True, angle, device_offset(offset, angle), width, conf, scheme, False)
    return ColorTapeFit(obs, mask_l, mask_r, straight, not straight, raw)
