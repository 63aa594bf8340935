"""The mixed scheme's re-sampling: new HSV boxes for both tape colours from the delimited bands.

The geometric pass delimits the tape (:class:`tape_geometric.TapeBands`); the bands, extended by
``RESAMPLE_EXTEND_M`` along the tape (into a shadow the colour boxes may not reach yet), give each
colour's pixels, and :func:`colors.fit_color_model` fits its boxes (two when a shadow makes the
value channel bimodal). A new model is accepted only if it is *plausible* in this frame: its mask
covers at least ``MIN_OWN_BAND_COVER`` of its own band's pixels, at most ``MAX_OTHER_BAND_COVER``
of the other band's and at most ``MAX_FLOOR_COVER`` of the floor farther than three band widths
from the centreline -- otherwise a grout line mistaken for the tape would teach the detector the
floor's colour. A share is ``count(mask & region) / count(region)``, counted by OpenCV. Each new
model keeps the default boxes too when they are themselves plausible here (it then only gains the
modes the light calls for, e.g. the shadowed part), and drops them when they match the floor or
the other band; the joined model's mask is the OR of both masks (a pixel is in a union of boxes
when it is in one of them).

Single-colour tape (:func:`resample_single`) has no second band for the geometric pass to find, so
its pixels are delimited by *contrast* instead: the colour blob seen with the current boxes grows
into the pixels connected to it whose colour lies nearer the tape's mean colour than the floor's
median (half way or more along the line from the floor's colour to the tape's: hysteresis, as a
tape is one piece of one paint however the light falls on it); the boxes are fitted on the grown
blob and accepted under the same plausibility (its own pixels covered, little of the floor beyond
it). A tape lit unevenly (vignetting, one piece in brighter light: the real L photo's second branch
is V 83-112 where the calibrated boxes stop at 82, the floor 190-220) is then one blob again.

All of it runs on the colour pass's sampled grid (see :mod:`tape`).
"""

from __future__ import annotations

import math
from dataclasses import replace

import cv2
import numpy as np

from runtime.vision.colors import ColorModel, color_mask, fit_color_model, simplify
from runtime.vision.floorgrid import FloorGrid, mask_indices
from runtime.vision.junction import main_blobs
from runtime.vision.tape_geometric import GeometricTapeFit

__all__ = ["MAX_FLOOR_COVER", "MAX_OTHER_BAND_COVER", "MIN_OWN_BAND_COVER", "RESAMPLE_EXTEND_M", "resample_models",
           "resample_single"]

MIN_OWN_BAND_COVER = 0.7  # [1] a re-sampled colour must cover this share of its own band
MAX_OTHER_BAND_COVER = 0.1  # [1] ... and at most this share of the other band
MAX_FLOOR_COVER = 0.02  # [1] ... and at most this share of the floor outside the tape
RESAMPLE_EXTEND_M = 0.6  # [m] bands are sampled this far beyond the delimited edge (into shadow)

SINGLE_MIN_CONTRAST = 40.0  # [BGR distance] the tape's mean against the floor's median: less, no contrast to grow by
SINGLE_MIN_GAIN = 0.05  # [1] the grown blob must be this much larger than the seen one (else nothing to learn)
SINGLE_MAX_ELSEWHERE = 0.1  # [1] the new boxes' pixels beyond the grown blob, at most this share of the blob's
SINGLE_FLOOR_MARGIN_PX = 2  # [sampled px] the floor's colour is measured this far from the blob and beyond
_MARGIN_KERNEL = np.ones((2 * SINGLE_FLOOR_MARGIN_PX + 1, 2 * SINGLE_FLOOR_MARGIN_PX + 1), np.uint8)

Models = tuple[ColorModel, ColorModel]
Masks = tuple[np.ndarray, np.ndarray]


def resample_models(hsv: np.ndarray, geo: GeometricTapeFit, grid: FloorGrid, defaults: Models) -> tuple[Models, Masks] | None:
    """Both colours' re-sampled models and their masks of ``hsv``; None when the bands are not
    resolved or a model is not plausible.

    Args:
        hsv: the frame's HSV on ``grid`` (the sampled grid of the colour pass).
        geo: the geometric pass of this frame (its bands, delimited on the floor).
        grid: floor coordinates of ``hsv``'s pixels.
        defaults: the default models of the left and right colours (their names name the colours).
    """
    if geo.bands is None or not geo.observation.order_resolved:
        return None
    bands = replace(
        geo.bands,
        along_min_m=geo.bands.along_min_m - RESAMPLE_EXTEND_M,
        along_max_m=geo.bands.along_max_m + RESAMPLE_EXTEND_M,
    )
    across = geo.bands.across_m(grid)  # the extension along leaves it as it is
    in_l, in_r = bands.band_masks(grid, across=across)
    pixels = hsv.reshape(-1, 3)
    fitted = (  # the pixels inside each band in image order, gathered by index (cheaper than np.compress)
        fit_color_model(defaults[0].name, pixels.take(mask_indices(in_l), axis=0)),
        fit_color_model(defaults[1].name, pixels.take(mask_indices(in_r), axis=0)),
    )
    if fitted[0] is None or fitted[1] is None:
        return None
    regions = _Regions(in_l, in_r, geo.bands.floor_mask(grid, 3.0 * geo.bands.band_width_m, across))
    chosen, masks = [], []
    for new, default, own, other in ((fitted[0], defaults[0], 0, 1), (fitted[1], defaults[1], 1, 0)):
        mask = color_mask(hsv, new)
        default_mask = color_mask(hsv, default)
        if regions.plausible(default_mask, own, other, need_own=0.0):
            new = ColorModel(new.name, simplify(new.intervals + default.intervals), resampled=True)
            mask = cv2.bitwise_or(mask, default_mask)  # the union of the boxes' masks is the joined model's
        if not regions.plausible(mask, own, other, need_own=MIN_OWN_BAND_COVER):
            return None
        chosen.append(new)
        masks.append(mask)
    return (chosen[0], chosen[1]), (masks[0], masks[1])


class _Regions:
    """The left band, the right band and the floor of one re-sampling (0/255 masks) with pixel counts."""

    __slots__ = ("counts", "masks")

    def __init__(self, *regions: np.ndarray) -> None:
        self.masks = list(regions)
        self.counts = [cv2.countNonZero(m) for m in self.masks]

    def share(self, mask: np.ndarray, k: int) -> float:
        """Share of region ``k``'s pixels inside ``mask`` (NaN for an empty region)."""
        n = self.counts[k]
        return cv2.countNonZero(cv2.bitwise_and(mask, self.masks[k])) / n if n else math.nan

    def plausible(self, m: np.ndarray, own: int, other: int, need_own: float) -> bool:
        """A colour model's mask ``m`` covers ``need_own`` of its band (region ``own``) and little of
        the other band and of the floor."""
        if self.counts[own] and self.share(m, own) < need_own:
            return False
        if self.counts[other] and self.share(m, other) > MAX_OTHER_BAND_COVER:
            return False
        return not (self.counts[2] and self.share(m, 2) > MAX_FLOOR_COVER)


def _chromatic(model: ColorModel) -> bool:
    """Whether a model's paint has a hue (a calibration found none when its boxes take every hue)."""
    return not all(iv.h_lo == 0 and iv.h_hi == 179 for iv in model.intervals)


def resample_single(hsv: np.ndarray, bgr: np.ndarray, seen: np.ndarray, grid: FloorGrid, current: ColorModel,
                    default: ColorModel) -> tuple[ColorModel, np.ndarray] | None:
    """Single-colour tape's re-sampled model and its mask of ``hsv`` (module doc); None when there is no
    clear contrast, nothing to grow, or the fitted boxes are not plausible.

    Args:
        hsv, bgr: the frame on ``grid`` (the colour pass's sampled grid), HSV and BGR.
        seen: the colour fit's blob with the ``current`` boxes (uint8 0/255).
        default: the detector's starting boxes (calibrated or named), kept when still plausible here.
    """
    seed = main_blobs(seen)
    on = seed.reshape(-1) > 0
    valid = grid.valid.reshape(-1)
    n_seed = int(np.count_nonzero(on))
    if n_seed < 30:
        return None
    px = bgr.reshape(-1, 3).astype(np.float32)
    beyond = (cv2.dilate(seed, _MARGIN_KERNEL).reshape(-1) == 0) & valid
    if np.count_nonzero(beyond) < n_seed:
        return None
    tape, floor = px[on].mean(axis=0), np.median(px[beyond], axis=0)
    d = tape - floor
    c2 = float(d @ d)
    if c2 < SINGLE_MIN_CONTRAST**2:
        return None
    near_tape = ((px - floor) @ d >= 0.5 * c2) & valid  # half way or more from the floor's colour to the tape's
    cand = (near_tape | on).reshape(seed.shape).astype(np.uint8)
    n, labels = cv2.connectedComponents(cand, connectivity=8)
    keep = np.zeros(n, bool)
    keep[labels.reshape(-1)[on]] = True
    keep[0] = False
    grown = keep[labels]
    n_grown = int(np.count_nonzero(grown))
    if n_grown < (1.0 + SINGLE_MIN_GAIN) * n_seed:
        return None
    model = fit_color_model(current.name, hsv[grown], chromatic=_chromatic(current))
    if model is None:
        return None
    grown_u8 = grown.astype(np.uint8) * np.uint8(255)
    far = cv2.bitwise_and(cv2.bitwise_not(cv2.dilate(grown_u8, _MARGIN_KERNEL)), grid.valid_u8)
    regions = _Regions(grown_u8, np.zeros_like(grown_u8), far)
    mask = color_mask(hsv, model)
    default_mask = color_mask(hsv, default)
    if regions.plausible(default_mask, 0, 1, need_own=0.0):
        model = ColorModel(model.name, simplify(model.intervals + default.intervals), resampled=True)
        mask = cv2.bitwise_or(mask, default_mask)
    else:
        model = replace(model, resampled=True)
    if not regions.plausible(mask, 0, 1, need_own=MIN_OWN_BAND_COVER):
        return None
    if cv2.countNonZero(cv2.bitwise_and(mask, far)) > SINGLE_MAX_ELSEWHERE * n_grown:
        return None  # the boxes also take a pattern of the floor (grout, grain): thin, but much of it
    return model, mask
