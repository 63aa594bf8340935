"""HSV colour models of the tape colours: default intervals per colour name, masks, re-sampling.

OpenCV's 8-bit HSV is used throughout: hue ``H`` in [0, 180) (degrees / 2), saturation ``S`` and
value ``V`` in [0, 255]. A colour is a *union* of boxes ``[h_lo, h_hi] x [s_lo, s_hi] x [v_lo, v_hi]``
(an :class:`HsvInterval`); a box with ``h_lo > h_hi`` wraps through hue 0 (red). The paper's mixed
scheme re-samples these boxes from the pixels inside a tape band delimited by the geometric
scheme (:func:`fit_color_model`): hue is circular, so it is unwrapped around its circular mean
before taking percentiles; when a shadow covers part of the band the value channel is bimodal
(the paper's Fig. 4), which Otsu's split of ``V`` detects -- each mode then gets its own box.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import cv2
import numpy as np

from runtime.errors import UsageError
from runtime.venue.model import TAPE_COLORS
from runtime.vision.orderstats import median

__all__ = [
    "COLOR_PROTOTYPES",
    "DEFAULT_COLOR_MODELS",
    "ColorModel",
    "HsvInterval",
    "color_mask",
    "color_model",
    "venue_color_models",
    "contains",
    "fit_color_model",
    "measured_chromatic",
    "prototype_distance",
    "simplify",
]

HUE_PAD = 4  # [OpenCV hue units, 2 deg] padding around re-sampled hue percentiles
SAT_PAD = 30  # [0..255] padding around re-sampled saturation percentiles
VAL_PAD = 35  # [0..255] padding around re-sampled value percentiles
MIN_MODE_FRACTION = 0.12  # a V mode must hold this share of the band's pixels to get its own box
MIN_MODE_GAP_V = 45.0  # [0..255] minimum distance between the two V mode means to call it bimodal
MIN_SAMPLE_PIXELS = 30  # fewer band pixels than this cannot be re-sampled
MIN_CHROMA_SAT = 50  # [0..255] re-sampled boxes of chromatic colours never go below this saturation
MIN_VALUE = 15  # [0..255] ... nor any box below this value (sensor black)
ACHROMATIC = ("white", "black")
MAX_HUE_SPREAD = 24.0  # [OpenCV hue units] 5..95 percentile hue spread of one paint (48 deg)
MIN_MEASURED_SAT = 25.0  # [0..255] a measured paint with a lower median saturation is grey: its hue is noise
MAX_MODE_HUE_SHIFT = 8.0  # [OpenCV hue units] a shadowed mode keeps the lit mode's hue within this


@dataclass(frozen=True, slots=True)
class HsvInterval:
    """One HSV box; ``h_lo > h_hi`` means the hue range wraps through 0."""

    h_lo: int
    h_hi: int
    s_lo: int = 0
    s_hi: int = 255
    v_lo: int = 0
    v_hi: int = 255

    def boxes(self) -> list[tuple[np.ndarray, np.ndarray]]:
        """(lower, upper) bounds for cv2.inRange; two boxes when the hue wraps."""
        s = (max(self.s_lo, 0), min(self.s_hi, 255))
        v = (max(self.v_lo, 0), min(self.v_hi, 255))
        hues = [(self.h_lo, self.h_hi)] if self.h_lo <= self.h_hi else [(0, self.h_hi), (self.h_lo, 179)]
        return [
            (np.array([h0, s[0], v[0]], np.uint8), np.array([h1, s[1], v[1]], np.uint8)) for h0, h1 in hues
        ]


@dataclass(frozen=True, slots=True)
class ColorModel:
    """A tape colour: its name and the union of HSV boxes that count as that colour."""

    name: str
    intervals: tuple[HsvInterval, ...]
    resampled: bool = False


#: Broad default boxes, good under ordinary indoor light; the mixed scheme narrows or moves them.
DEFAULT_COLOR_MODELS: dict[str, ColorModel] = {
    "blue": ColorModel("blue", (HsvInterval(95, 130, 80, 255, 35, 255),)),
    "yellow": ColorModel("yellow", (HsvInterval(18, 38, 80, 255, 60, 255),)),
    "red": ColorModel("red", (HsvInterval(171, 7, 90, 255, 50, 255),)),
    "green": ColorModel("green", (HsvInterval(40, 85, 70, 255, 35, 255),)),
    "orange": ColorModel("orange", (HsvInterval(8, 17, 110, 255, 70, 255),)),
    "magenta": ColorModel("magenta", (HsvInterval(140, 170, 70, 255, 50, 255),)),
    "white": ColorModel("white", (HsvInterval(0, 179, 0, 40, 190, 255),)),
    "black": ColorModel("black", (HsvInterval(0, 179, 0, 255, 0, 45),)),
}

#: Typical (H, S, V) of each colour: used to tell which band is which colour when the boxes fail.
COLOR_PROTOTYPES: dict[str, tuple[float, float, float]] = {
    "blue": (112.0, 200.0, 160.0),
    "yellow": (28.0, 200.0, 210.0),
    "red": (0.0, 210.0, 170.0),
    "green": (62.0, 180.0, 150.0),
    "orange": (13.0, 220.0, 220.0),
    "magenta": (155.0, 180.0, 180.0),
    "white": (0.0, 10.0, 235.0),
    "black": (0.0, 40.0, 25.0),
}


def _hue_set(iv: HsvInterval) -> set[int]:
    return set(range(iv.h_lo, iv.h_hi + 1)) if iv.h_lo <= iv.h_hi else set(range(iv.h_lo, 180)) | set(range(iv.h_hi + 1))


def contains(outer: HsvInterval, inner: HsvInterval) -> bool:
    """True when every HSV value of ``inner`` is inside ``outer``."""
    return (
        outer.s_lo <= inner.s_lo and inner.s_hi <= outer.s_hi and outer.v_lo <= inner.v_lo
        and inner.v_hi <= outer.v_hi and _hue_set(inner) <= _hue_set(outer)
    )


def simplify(intervals: tuple[HsvInterval, ...]) -> tuple[HsvInterval, ...]:
    """The boxes without those inside another one (fewer ``inRange`` calls per frame)."""
    out: list[HsvInterval] = []
    for k, iv in enumerate(intervals):
        others = intervals[:k] + intervals[k + 1 :]
        if any(contains(o, iv) and (o != iv or j < k) for j, o in enumerate(others)):
            continue
        out.append(iv)
    return tuple(out)


def venue_color_models(tape, left: str, right: str) -> tuple[ColorModel, ColorModel] | None:
    """The (left, right) models a venue's tape style holds calibrated (``arianna calibrate``), each
    colour not calibrated there its named default; None when the venue calibrated neither."""
    cals = [tape.calibration(n) for n in (left, right)]
    if not any(cals):
        return None
    return tuple(color_model(n) if c is None else ColorModel(n, tuple(HsvInterval(*b) for b in c.hsv))
                 for n, c in zip((left, right), cals))  # type: ignore[return-value]


def color_model(name: str) -> ColorModel:
    """The default model of a tape colour name (one of :data:`runtime.venue.model.TAPE_COLORS`)."""
    try:
        return DEFAULT_COLOR_MODELS[name]
    except KeyError:
        raise UsageError(
            f"unknown tape colour {name!r}", hint=f"use one of {', '.join(TAPE_COLORS)}"
        ) from None


@functools.lru_cache(maxsize=64)
def _bounds(model: ColorModel) -> tuple[tuple[np.ndarray, np.ndarray], ...]:
    return tuple(b for iv in model.intervals for b in iv.boxes())


def color_mask(hsv: np.ndarray, model: ColorModel) -> np.ndarray:
    """uint8 mask (0/255) of the pixels of an HSV image inside any box of ``model``."""
    out = None
    for lo, hi in _bounds(model):
        m = cv2.inRange(hsv, lo, hi)
        out = m if out is None else cv2.bitwise_or(out, m, dst=out)
    return out if out is not None else np.zeros(hsv.shape[:2], np.uint8)


def prototype_distance(hsv_pixels: np.ndarray, name: str) -> float:
    """Median distance of HSV pixels (N, 3) to a colour's prototype; hue counts only when saturated.

    The median, so that a marker or a shoe covering part of a band does not decide its colour.
    """
    if hsv_pixels.size == 0:
        return math.inf
    h0, s0, v0 = COLOR_PROTOTYPES[name]
    px = hsv_pixels.astype(np.float32)
    dh = np.abs(px[:, 0] - h0)
    dh = np.minimum(dh, 180.0 - dh) * (255.0 / 90.0)  # hue difference on the 0..255 scale
    chroma = np.minimum(px[:, 1], s0) / 255.0  # hue is meaningless for grey pixels or grey colours
    d = chroma * dh + 0.5 * np.abs(px[:, 1] - s0) + 0.25 * np.abs(px[:, 2] - v0)
    return median(d)


def _otsu_split(values: np.ndarray) -> float:
    """Otsu threshold of 8-bit values."""
    thr, _ = cv2.threshold(values.reshape(-1, 1).astype(np.uint8), 0, 255, cv2.THRESH_BINARY + cv2.THRESH_OTSU)
    return float(thr)


def _percentiles_5_95(values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``np.percentile(values, [5, 95], axis=0)`` (linear interpolation), from one partition.

    The same order statistics and the same interpolation as numpy's (virtual index
    ``q (n - 1)``, ``b - (b - a)(1 - g)`` for ``g >= 0.5``), without its per-call overhead
    (a re-sampling takes up to a dozen of them).
    """
    n = values.shape[0]
    picks = []
    for q in (0.05, 0.95):
        at = (n - 1) * q
        lo = math.floor(at)
        hi = lo + 1 if at < n - 1 else lo
        picks.append((lo, hi, at - lo))
    part = np.partition(values, sorted({k for lo, hi, _ in picks for k in (lo, hi)}), axis=0)
    out = []
    for lo, hi, g in picks:
        a, b = part[lo], part[hi]
        diff = b - a
        out.append(b - diff * (1.0 - g) if g >= 0.5 else a + diff * g)
    return out[0], out[1]


def _hue_stats(px: np.ndarray) -> tuple[float, float, float]:
    """(circular mean hue, 5th and 95th percentile of the hue relative to it) [OpenCV hue units]."""
    hue = px[:, 0].astype(np.float64)
    ang = hue * (math.pi / 90.0)
    n = len(ang)  # sums over n: np.mean's own reduction and division, without its per-call overhead
    mean_h = math.atan2(float(np.sin(ang).sum() / n), float(np.cos(ang).sum() / n)) * (90.0 / math.pi)
    rel = (hue - mean_h + 90.0) % 180.0 - 90.0
    lo, hi = _percentiles_5_95(rel)
    return mean_h, float(lo), float(hi)


def _box(px: np.ndarray, chromatic: bool, hue: tuple[float, float, float] | None = None,
         measured: bool = False) -> HsvInterval:
    """One padded box around the central 90 % of HSV pixels (N, 3), hue unwrapped.

    For a chromatic colour the saturation floor stays at ``MIN_CHROMA_SAT`` at least: worn spots
    and pixels blended with the floor at the band's edges would otherwise open the box to grey.
    ``hue`` is ``_hue_stats(px)`` when the caller has it already. A ``measured`` paint (a calibration's)
    keeps a floor of half its own 5th-percentile saturation instead, when that is lower (a dull paint).
    """
    mean_h, lo_h, hi_h = _hue_stats(px) if hue is None else hue
    (lo_s, lo_v), (hi_s, hi_v) = _percentiles_5_95(px[:, 1:3])
    h_lo = math.floor(mean_h + lo_h - HUE_PAD) % 180
    h_hi = math.ceil(mean_h + hi_h + HUE_PAD) % 180
    if not chromatic or hi_h - lo_h + 2 * HUE_PAD >= 179:
        h_lo, h_hi = 0, 179
    s_floor = (min(MIN_CHROMA_SAT, 0.5 * lo_s) if measured else MIN_CHROMA_SAT) if chromatic else 0
    return HsvInterval(
        h_lo, h_hi,
        int(max(lo_s - SAT_PAD, s_floor)), int(min(hi_s + SAT_PAD, 255)),
        int(max(lo_v - VAL_PAD, MIN_VALUE)), int(min(hi_v + VAL_PAD, 255)),
    )


def measured_chromatic(hsv_pixels: np.ndarray) -> bool:
    """Whether a paint's measured pixels (N, 3) have a hue to count: saturated enough
    (median ``S`` >= ``MIN_MEASURED_SAT``) and one hue (5..95 % spread within ``MAX_HUE_SPREAD``)."""
    px = np.asarray(hsv_pixels).reshape(-1, 3)
    if len(px) < MIN_SAMPLE_PIXELS or median(px[:, 1].astype(np.float64)) < MIN_MEASURED_SAT:
        return False
    return _consistent(_hue_stats(px), True)


def _consistent(hue: tuple[float, float, float], chromatic: bool) -> bool:
    """A band's pixels look like one paint: a narrow hue spread (only checked for chromatic colours).

    ``hue`` is ``_hue_stats`` of the pixels (computed once per pixel set, reused by :func:`_box`).
    """
    _, lo, hi = hue
    return not chromatic or hi - lo <= MAX_HUE_SPREAD


def fit_color_model(name: str, hsv_pixels: np.ndarray, chromatic: bool | None = None) -> ColorModel | None:
    """Re-sample a colour's boxes from the HSV pixels (N, 3) of one tape band.

    Returns one box, or two when the value channel is bimodal (part of the band in shadow) and
    the dark mode keeps the lit mode's hue (a shadow darkens a paint, it does not change its hue;
    dark pixels of another hue are a shoe or a marker and are dropped). None when there are too
    few pixels or their hue is spread too wide to be one paint. ``chromatic`` says whether the
    paint's hue counts (default: by its name, white and black not); a calibration measures it
    (:func:`measured_chromatic`): blue tape under a warm lamp can be nearly grey.
    """
    px = np.asarray(hsv_pixels).reshape(-1, 3)
    if len(px) < MIN_SAMPLE_PIXELS:
        return None
    measured = chromatic is not None
    if chromatic is None:
        chromatic = name not in ACHROMATIC
    v = px[:, 2]
    thr = _otsu_split(v)
    dark_px = v <= thr
    dark, lit = np.compress(dark_px, px, axis=0), np.compress(~dark_px, px, axis=0)  # = px[mask], cheaper
    frac = min(len(dark), len(lit)) / len(px)
    bimodal = (
        frac >= MIN_MODE_FRACTION and len(dark) >= MIN_SAMPLE_PIXELS and len(lit) >= MIN_SAMPLE_PIXELS
        and float(lit[:, 2].sum(dtype=np.float64) / len(lit)) - float(dark[:, 2].sum(dtype=np.float64) / len(dark))
        >= MIN_MODE_GAP_V
    )
    if bimodal:
        hue_lit = _hue_stats(lit)
        if _consistent(hue_lit, chromatic):
            hue_dark = _hue_stats(dark)
            if _consistent(hue_dark, chromatic) and (
                not chromatic or abs(((hue_dark[0] - hue_lit[0]) + 90.0) % 180.0 - 90.0) <= MAX_MODE_HUE_SHIFT
            ):
                boxes = (_box(lit, chromatic, hue_lit, measured), _box(dark, chromatic, hue_dark, measured))
                return ColorModel(name, boxes, resampled=True)
            return ColorModel(name, (_box(lit, chromatic, hue_lit, measured),), resampled=True)
    hue_all = _hue_stats(px)
    if not _consistent(hue_all, chromatic):
        return None
    return ColorModel(name, (_box(px, chromatic, hue_all, measured),), resampled=True)
