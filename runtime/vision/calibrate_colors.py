"""Colour calibration: a site's tape colour models measured from frames of its own tape (issue 18).

The installer films each tape once under the site's light (or hands a survey walk recorded by
``arianna serve --record``); nobody marks where the tape is. :func:`calibrate_colors` finds it:

1. Every frame is brought to the tape detector's working size; the floor pixels (those of the
   camera's floor grid) of all frames are pooled and clustered by colour (k-means in CIE Lab, the
   lightness weighed ``L_WEIGHT``: a shadow changes a paint's lightness far more than its
   chromaticity), seeded.
2. Each cluster is a candidate paint: its HSV pixels give HSV boxes (:func:`colors.fit_color_model`,
   the representation the detector thresholds at ~10 us a frame), and the single-colour tape
   detector with those boxes, with all of its evidence (:mod:`tape_check`: band width in metres,
   a full strip, clear flanks), runs over the frames. A floor, a wall or wood grain fills flanks and
   is not a band; the tape's colour is the cluster whose boxes find a band in the most frames.
3. The boxes are fitted again from the pixels inside the bands found (the cluster's pixels elsewhere
   -- floor grain of a similar colour -- no longer widen them), twice.
4. A tape contrasts with its floor: a colour that takes more than ``MAX_FLOOR_SHARE`` of the floor
   outside the bands found is refused (on the synthetic wood floor the plank seams, on terrazzo the
   chips pass as bands with boxes fitted to them, but those colours are 7-8 % of the floor; the
   real tapes of the labelled set take 0-1.5 %).

For bi-colour tape the two best band clusters are the two colours; which is which comes from the
names: each cluster's mean colour, grey-world white-balanced over the pooled floor (a warm lamp
turns blue tape grey-green; balanced, it is the bluest thing on the floor), is matched to the
named colours' prototypes.

Why HSV boxes and not a Gaussian in Lab: the detector's hot path thresholds HSV boxes
(``cv2.inRange``) at well under the colour scheme's 0.15 ms budget; a per-pixel Mahalanobis
distance costs a Lab conversion and ~10 float operations per pixel. The separation the box needs is
measured here per calibration (``floor_share``: the share of non-tape floor pixels the boxes
accept) and said by ``arianna calibrate``; on the labelled real set the boxes fitted this way reach
the recall targets (see the labels README).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import cv2
import numpy as np

from runtime.camera import CameraModel
from runtime.vision.colors import COLOR_PROTOTYPES, ColorModel, color_mask, fit_color_model, measured_chromatic, prototype_distance
from runtime.vision.tape import TapeDetector, prepare_frame, working_camera

__all__ = ["CalibrationResult", "ColorFit", "calibrate_colors"]

N_CLUSTERS = 12  # [1] colour clusters of the pooled floor pixels (tape, floor's shades, walls, glare, ...)
L_WEIGHT = 0.25  # [1] lightness weight in the clustering (chromaticity counts double)
MAX_PIXELS = 60_000  # [1] pooled pixels clustered at most (seeded subsample)
REFITS = 2  # [1] refits from the pixels inside the bands found
MIN_FRAMES_SHARE = 0.5  # [1] a colour must be found as a band in this share of the frames (the tape is filmed: in most)
NAME_TIE_SHARE = 0.8  # [1] clusters found as bands in this share of the best one's frames are told apart by their names
MAX_FLOOR_SHARE = 0.04  # [1] a tape colour takes at most this share of the floor beside the bands found
REFINED = 4  # [1] best first candidates refitted
MAX_FRAMES = 12  # [1] calibration frames used at most (evenly spaced)
SEED = 18


@dataclass(frozen=True, slots=True)
class ColorFit:
    """One calibrated colour: its model and how it did on the calibration frames.

    Attributes:
        model: the HSV boxes (``resampled=False``: a calibrated start, the run-time re-sampling adapts from it).
        frames_found: frames in which the single-colour detector with it found a band of tape.
        floor_share: share of the floor pixels outside the bands found that it accepts (lower is better).
        mean_bgr: mean colour of its band pixels (for the report).
    """

    model: ColorModel
    frames_found: int
    floor_share: float
    mean_bgr: tuple[float, float, float]


@dataclass(frozen=True, slots=True)
class CalibrationResult:
    """What :func:`calibrate_colors` found: one :class:`ColorFit` per colour name, and the frames used."""

    fits: dict[str, ColorFit]
    frames: int
    band_masks: tuple[np.ndarray, ...]  # per frame used, the bands found (working size, 0/255), for the picture
    images: tuple[np.ndarray, ...] = ()  # the frames used (working size, BGR)


def _working(frames: Sequence[np.ndarray], camera: CameraModel) -> tuple[CameraModel, list[np.ndarray]]:
    cam = working_camera(camera)
    if len(frames) > MAX_FRAMES:
        frames = [frames[round(i)] for i in np.linspace(0, len(frames) - 1, MAX_FRAMES)]
    out = [img for img in (prepare_frame(f, cam.width, cam.height) for f in frames) if img is not None]
    return cam, out


def _features(bgr: np.ndarray) -> np.ndarray:
    lab = cv2.cvtColor(bgr, cv2.COLOR_BGR2LAB).reshape(-1, 3).astype(np.float32)
    lab[:, 0] *= L_WEIGHT
    return lab


def _clusters(imgs: list[np.ndarray], valid: np.ndarray) -> tuple[np.ndarray, list[np.ndarray]]:
    """k-means centres of the pooled floor pixels and each frame's per-pixel cluster label (-1 off the floor)."""
    feats = [_features(img) for img in imgs]
    flat_valid = valid.reshape(-1)
    pooled = np.concatenate([f[flat_valid] for f in feats])
    rng = np.random.default_rng(SEED)
    if len(pooled) > MAX_PIXELS:
        pooled = pooled[rng.choice(len(pooled), MAX_PIXELS, replace=False)]
    cv2.setRNGSeed(SEED)
    k = min(N_CLUSTERS, len(pooled))
    crit = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 30, 0.2)
    _, _, centres = cv2.kmeans(pooled, k, None, crit, 3, cv2.KMEANS_PP_CENTERS)
    labels = []
    for f in feats:
        d = ((f[:, None, :] - centres[None, :, :]) ** 2).sum(axis=2)
        lab = d.argmin(axis=1).astype(np.int16)
        lab[~flat_valid] = -1
        labels.append(lab)
    return centres, labels


class _Probe:
    """The single-colour colour-scheme detector run over the calibration frames with a given model."""

    def __init__(self, cam: CameraModel, name: str, band_width_m: float, imgs: list[np.ndarray]) -> None:
        self.det = TapeDetector(cam, name, name, band_width_m, "color")
        self.imgs = imgs
        self.valid = self.det.grid.valid_u8

    def run(self, model: ColorModel) -> tuple[int, list[np.ndarray | None]]:
        """Frames in which the detector with ``model`` finds tape, and each frame's band mask (the
        model's mask within its main pieces) or None."""
        from runtime.vision.junction import main_blobs

        self.det.defaults = self.det.models = (model, model)
        found, masks = 0, []
        for k, img in enumerate(self.imgs):
            r = self.det.detect(1000.0 * k, img, prepared=True)  # frames apart: no prior carried over
            if r.tape.visible:
                found += 1
                hsv = cv2.cvtColor(img, cv2.COLOR_BGR2HSV)
                masks.append(cv2.bitwise_and(main_blobs(color_mask(hsv, model)), self.valid))
            else:
                masks.append(None)
        return found, masks


def _fit(name: str, hsv_px: np.ndarray) -> ColorModel | None:
    m = fit_color_model(name, hsv_px, chromatic=measured_chromatic(hsv_px))
    return None if m is None else ColorModel(name, m.intervals, resampled=False)


def _first(probe: _Probe, name: str, hsvs: list[np.ndarray], labels: list[np.ndarray],
           k: int) -> tuple[ColorModel, int, list[np.ndarray | None]] | None:
    """Cluster ``k`` as tape of colour ``name``: boxes from all its pixels, and how they do."""
    px = np.concatenate([h.reshape(-1, 3)[lab == k] for h, lab in zip(hsvs, labels)])
    model = _fit(name, px)
    if model is None:
        return None
    return (model, *probe.run(model))


def _refined(probe: _Probe, name: str, imgs: list[np.ndarray], hsvs: list[np.ndarray], labels: list[np.ndarray],
             k: int, valid: np.ndarray, first: tuple[ColorModel, int, list[np.ndarray | None]]
             ) -> tuple[ColorFit, list[np.ndarray | None]]:
    """A first candidate refitted from the pixels inside the bands it found, and its figures."""
    model, found, masks = first
    for _ in range(REFITS):
        if not found:
            break
        inside = [h.reshape(-1, 3)[(m.reshape(-1) > 0) & (lab == k)] for h, m, lab in zip(hsvs, masks, labels)
                  if m is not None]
        refit = _fit(name, np.concatenate(inside)) if inside else None
        if refit is None or refit == model:
            break
        f2, m2 = probe.run(refit)
        if f2 < found:
            break
        model, found, masks = refit, f2, m2
    tape_px = [img.reshape(-1, 3)[m.reshape(-1) > 0] for img, m in zip(imgs, masks) if m is not None]
    pooled = np.concatenate(tape_px) if tape_px else np.zeros((0, 3))
    mean = tuple(float(v) for v in pooled.mean(axis=0)) if len(pooled) else (math.nan,) * 3
    off = floor = 0
    for h, m in zip(hsvs, masks):
        rest = valid & ~(m > 0) if m is not None else valid
        off += int(np.count_nonzero(color_mask(h, model)[rest]))
        floor += int(np.count_nonzero(rest))
    return ColorFit(model, found, off / floor if floor else math.nan, mean), masks


def _balanced_hsv(bgr: tuple[float, float, float], grey: np.ndarray) -> np.ndarray:
    """A mean colour grey-world balanced (each channel scaled so the floor's mean is grey), as HSV."""
    scale = grey.mean() / np.maximum(grey, 1.0)
    c = np.clip(np.asarray(bgr) * scale, 0, 255).astype(np.uint8).reshape(1, 1, 3)
    return cv2.cvtColor(c, cv2.COLOR_BGR2HSV).reshape(1, 3)


def calibrate_colors(frames: Sequence[np.ndarray], camera: CameraModel, left: str, right: str,
                     band_width_m: float) -> CalibrationResult | None:
    """Fit the colour models of a tape (``left`` and ``right`` names; equal for single-colour tape)
    from frames of it. None when no cluster is found as a band of tape in ``MIN_FRAMES_SHARE`` of them.

    Args:
        frames: BGR frames of the tape (any size; the camera's).
        camera: the frames' camera model (intrinsics, height and pitch it was held at).
        band_width_m: one band's width [m] (the tape's, for single-colour tape).
    """
    cam, imgs = _working(frames, camera)
    if not imgs:
        return None
    from runtime.vision.floorgrid import FloorGrid

    valid = FloorGrid(cam).valid
    hsvs = [cv2.cvtColor(img, cv2.COLOR_BGR2HSV) for img in imgs]
    _, labels = _clusters(imgs, valid)
    names = [left] if left == right else [left, right]
    probe_name = names[0]  # the candidates are found under one name; renamed once matched
    probe = _Probe(cam, probe_name, band_width_m, imgs)
    firsts = []
    for k in range(int(max(lab.max() for lab in labels)) + 1):
        c = _first(probe, probe_name, hsvs, labels, k)
        if c is not None and c[1] >= max(1, MIN_FRAMES_SHARE * len(imgs)):
            firsts.append((k, c))
    firsts.sort(key=lambda kc: -kc[1][1])
    found = [_refined(probe, probe_name, imgs, hsvs, labels, k, valid, c) for k, c in firsts[:REFINED]]
    # the tape contrasts with the floor: its colour is rare beside it (plank seams, terrazzo chips
    # and wood grain form bands here and there, but their colour is all over the floor)
    found = [c for c in found if c[0].floor_share <= MAX_FLOOR_SHARE]
    if len(found) < len(names):
        return None
    found.sort(key=lambda c: (-c[0].frames_found, c[0].floor_share))
    best = found[0][0].frames_found
    # the colours: among the clusters found as bands in at least half as many frames as the best,
    # the ones nearest the names (after white balance) -- a skirting board or a rug edge can be a band too
    pool = [c for c in found if c[0].frames_found >= NAME_TIE_SHARE * best] or found[: len(names)]
    if len(pool) < len(names):
        pool = found[: len(names)]
    grey = np.concatenate([img.reshape(-1, 3)[valid.reshape(-1)] for img in imgs]).mean(axis=0)
    dist = {(i, n): prototype_distance(_balanced_hsv(c[0].mean_bgr, grey), n) if n in COLOR_PROTOTYPES else 0.0
            for i, c in enumerate(pool) for n in names}
    if len(names) == 1:
        pick = {names[0]: min(range(len(pool)), key=lambda i: (dist[(i, names[0])], -pool[i][0].frames_found))}
    else:
        pairs = [(i, j) for i in range(len(pool)) for j in range(len(pool)) if i != j]
        i, j = min(pairs, key=lambda p: dist[(p[0], names[0])] + dist[(p[1], names[1])])
        pick = {names[0]: i, names[1]: j}
    fits, bands = {}, []
    for n, i in pick.items():
        f = pool[i][0]
        fits[n] = ColorFit(ColorModel(n, f.model.intervals), f.frames_found, f.floor_share, f.mean_bgr)
    for k in range(len(imgs)):
        m = np.zeros(valid.shape, np.uint8)
        for i in pick.values():
            mk = pool[i][1][k]
            if mk is not None:
                m = cv2.bitwise_or(m, mk)
        bands.append(m)
    return CalibrationResult(fits, len(imgs), tuple(bands), tuple(imgs))
