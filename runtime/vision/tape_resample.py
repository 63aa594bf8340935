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

All of it runs on the colour pass's sampled grid (see :mod:`tape`).
"""

from __future__ import annotations

import math
from dataclasses import replace

import cv2
import numpy as np

from runtime.vision.colors import ColorModel, color_mask, fit_color_model, simplify
from runtime.vision.floorgrid import FloorGrid, mask_indices
from runtime.vision.tape_geometric import GeometricTapeFit

__all__ = ["MAX_FLOOR_COVER", "MAX_OTHER_BAND_COVER", "MIN_OWN_BAND_COVER", "RESAMPLE_EXTEND_M", "resample_models"]

MIN_OWN_BAND_COVER = 0.7  # [1] a re-sampled colour must cover this share of its own band
MAX_OTHER_BAND_COVER = 0.1  # [1] ... and at most this share of the other band
MAX_FLOOR_COVER = 0.02  # [1] ... and at most this share of the floor outside the tape
RESAMPLE_EXTEND_M = 0.6  # [m] bands are sampled this far beyond the delimited edge (into shadow)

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
