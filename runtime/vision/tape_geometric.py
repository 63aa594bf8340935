"""Geometric tape detection (periodic): smoothing, Canny, Hough global maximum, cross profile.

1. Grey image, Gaussian smoothing (sigma relative to the width), Canny, Hough; the global maximum
   is the strongest straight edge, which on a bi-coloured tape is one of its three parallel edges
   (outer left, middle, outer right), as the paper notes. With lens distortion the Canny pixels
   are undistorted first (points, not the image: a straight edge is straight again) and the Hough
   transform votes on those points (:func:`stages.hough_point_lines`); the lines and the pixels
   near them are then in ideal pinhole pixels.
2. The Canny pixels within ``REFINE_PX`` of that line are mapped to the floor and fitted by their
   principal axis: the floor direction ``d`` (heading is not quantised to the Hough bin) and a
   point ``q`` on the edge, plus the visible extent along it -- the longest unbroken run of edge
   pixels, since at a bend the infinite line also crosses the edges of the other pieces.
3. Which of the three edges it is: the image is sampled on floor lines parallel to ``d`` at
   offsets ``o`` across it (the *cross profile*). For a centreline candidate ``c`` in
   ``{-w, 0, +w}`` the two strips ``[c - w, c]`` and ``[c, c + w]`` must each be uniform, differ
   from each other, and differ from the floor just outside -- compared at each position along
   the tape (same light) and reduced by the median over the positions, so a shadow across the
   tape does not spoil it; the best-scoring candidate wins.
4. Which band is which colour: the strips' pixels are compared with the colour prototypes
   (:func:`colors.prototype_distance`); the cheaper assignment orients ``d``. When neither
   assignment brings both strips within ``COLOR_MATCH_MAX`` of their colours, the line is not the
   tape (a QR sheet, a door sill, a shadow edge) and the next line is tried.

The result also *delimits* the bands (:class:`TapeBands`) so the mixed scheme can re-sample the
HSV intervals from the pixels inside them.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import cv2
import numpy as np

from runtime.camera import CameraModel
from runtime.values import TapeObservation
from runtime.vision.colors import prototype_distance
from runtime.vision.floorgrid import FloorGrid
from runtime.vision.geometry import (
    angle_of,
    device_offset,
    fold_to_prior,
    right_normal,
    wrap_angle,
)
from runtime.vision.orderstats import median
from runtime.vision.stages import canny_edges, gaussian_smoothing, hough_lines, hough_point_lines, to_gray

__all__ = ["GeometricTapeFit", "TapeBands", "detect_geometric_tape"]

REFINE_PX = 2.0  # [px] Canny pixels this close to the Hough line refine it
PROFILE_STEPS_PER_BAND = 8  # [1] cross-profile samples per band width
PROFILE_ALONG = 16  # [1] samples along the tape per cross offset
MIN_EDGE_PIXELS = 12  # [px] fewer refined edge pixels than this: no line
MIN_EDGE_LENGTH_M = 0.15  # [m] shortest floor extent of the edge
MAX_GAP_M = 0.05  # [m] a longer gap between edge pixels along the line ends a run
ORDER_MARGIN = 8.0  # [prototype distance] colour assignments closer than this leave the order open
COLOR_MATCH_MAX = 75.0  # [prototype distance] a strip farther than this from its colour is not tape
MIN_TAPE_SCORE = 60.0  # [BGR distance] cross-profile score of a bi-coloured tape (a shadow edge: ~20)
MIN_PROFILE_COLUMNS = 4  # [1] along samples where both strips are seen, fewest to score a line
MAX_LINES_TRIED = 10
DUPLICATE_RHO_PX = 3.0  # [px] Hough lines closer than this in rho ...
DUPLICATE_THETA_RAD = math.radians(3.0)  # [rad] ... and in theta are the same edge  # [1] Hough lines (strongest first) tried before giving up


@dataclass(frozen=True, slots=True)
class TapeBands:
    """The tape delimited on the floor: centreline through ``point`` along ``angle``, extent along.

    Attributes:
        angle_rad: tape direction relative to device +y (left colour on the left when resolved).
        offset_m: centreline offset along the right normal [m].
        along_min_m, along_max_m: visible extent along the direction, from the foot point [m].
        band_width_m: width of one band [m].
    """

    angle_rad: float
    offset_m: float
    along_min_m: float
    along_max_m: float
    band_width_m: float

    def across_m(self, grid: FloorGrid) -> np.ndarray:
        """Signed distance of every pixel's floor point from the centreline (+ right) [m]."""
        n = right_normal(self.angle_rad)
        return grid.right_m * n[0] + grid.fwd_m * n[1] - self.offset_m

    def band_masks(
        self, grid: FloorGrid, margin_frac: float = 0.2, across: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """Pixel masks (uint8 0/255) of the interior of the left and right bands (edges trimmed).

        ``across`` is :meth:`across_m` of these bands when the caller has it already. The
        interval tests are ``cv2.inRange`` on the float64 coordinates (inclusive bounds, as
        ``lo <= x <= hi``), one pass each.
        """
        n = right_normal(self.angle_rad)
        d = np.array([-n[1], n[0]])
        o = self.across_m(grid) if across is None else across
        s = grid.right_m * d[0] + grid.fwd_m * d[1]
        m = margin_frac * self.band_width_m
        w = self.band_width_m
        along = cv2.bitwise_and(cv2.inRange(s, self.along_min_m, self.along_max_m), grid.valid_u8)
        left = cv2.bitwise_and(cv2.inRange(o, -w + m, -m), along)
        right = cv2.bitwise_and(cv2.inRange(o, m, w - m), along)
        return left, right

    def floor_mask(self, grid: FloorGrid, beyond_m: float, across: np.ndarray | None = None) -> np.ndarray:
        """Pixel mask (uint8 0/255) of the floor farther than ``beyond_m`` from the centreline."""
        o = self.across_m(grid) if across is None else across
        return cv2.bitwise_and(cv2.bitwise_not(cv2.inRange(o, -beyond_m, beyond_m)), grid.valid_u8)


@dataclass(frozen=True, slots=True)
class GeometricTapeFit:
    """Result of the geometric scheme: the observation and, when visible, the delimited bands."""

    observation: TapeObservation
    bands: TapeBands | None
    votes: float = 0.0


class _EdgePixels:
    """The Canny pixels of a frame that see the floor: image (u, v) and floor (x, y) coordinates; with
    ``ideal`` the image coordinates are the ideal pinhole pixels of the same rays (lens undone)."""

    def __init__(self, edges: np.ndarray, grid: FloorGrid, ideal: bool = False) -> None:
        vs, us = np.nonzero(edges)
        ok = grid.valid[vs, us]
        vs, us = vs[ok], us[ok]
        self.u, self.v = us.astype(np.float64), vs.astype(np.float64)
        if ideal:
            self.u, self.v = grid.camera.undistort_pixels(self.u, self.v)
        self.x, self.y = grid.right_m[vs, us], grid.fwd_m[vs, us]  # (the grid's maps are float64)


def _refine(pix: _EdgePixels, rho: float, theta: float):
    """Floor PCA of the Canny pixels near a Hough line: (axis angle, point, along min, along max)."""
    near = np.abs(pix.u * math.cos(theta) + pix.v * math.sin(theta) - rho) <= REFINE_PX
    x, y = pix.x[near], pix.y[near]
    if len(x) < MIN_EDGE_PIXELS:
        return None
    for _ in range(2):  # fit, keep the longest unbroken run of edge pixels, fit again
        q = np.array([x.mean(), y.mean()])
        dx, dy = x - q[0], y - q[1]
        cov = np.array([[dx @ dx, dx @ dy], [dx @ dy, dy @ dy]])
        d = np.linalg.eigh(cov)[1][:, 1]
        s = (x - q[0]) * d[0] + (y - q[1]) * d[1]
        run = _longest_run(s)
        if run.sum() < MIN_EDGE_PIXELS:
            return None
        if run.all():
            break
        x, y = x[run], y[run]
    s_run = s[run]
    if s_run.max() - s_run.min() < MIN_EDGE_LENGTH_M:
        return None
    return fold_to_prior(angle_of(d[0], d[1]), 0.0), q, float(s_run.min()), float(s_run.max())


def _longest_run(s: np.ndarray) -> np.ndarray:
    """Mask of the along-line positions in the run with the most pixels and no gap over MAX_GAP_M.

    Where the tape bends, the infinite Hough line also crosses the edges of the other pieces;
    only the unbroken run belongs to the straight piece that was found.
    """
    order = np.argsort(s)
    breaks = np.nonzero(np.diff(s[order]) > MAX_GAP_M)[0]
    starts = np.concatenate([[0], breaks + 1])
    ends = np.concatenate([breaks + 1, [len(s)]])
    k = int(np.argmax(ends - starts))
    mask = np.zeros(len(s), bool)
    mask[order[starts[k] : ends[k]]] = True
    return mask


@functools.lru_cache(maxsize=8)
def _floor_to_pixel(camera: CameraModel) -> np.ndarray:
    return camera.floor_to_pixel()


def _sample_profile(images, camera: CameraModel, q, d, n, s_lo, s_hi, offsets):
    """Pixels (K, J, C) of each image sampled at floor points q + s d + o n, and a validity mask (K, J)."""
    s = np.linspace(s_lo, s_hi, PROFILE_ALONG)
    px = q[0] + s[None, :] * d[0] + offsets[:, None] * n[0]
    py = q[1] + s[None, :] * d[1] + offsets[:, None] * n[1]
    h = _floor_to_pixel(camera)
    w = h[2, 0] * px + h[2, 1] * py + h[2, 2]
    wpos = w > 1e-9
    wsafe = np.where(wpos, w, 1.0)
    u = (h[0, 0] * px + h[0, 1] * py + h[0, 2]) / wsafe
    v = (h[1, 0] * px + h[1, 1] * py + h[1, 2]) / wsafe
    if camera.distorted:  # the floor points where the lens puts them (points, not the image)
        u, v = camera.distort_pixels(u, v)
    ok = wpos & (u >= 0) & (u <= camera.width - 1) & (v >= 0) & (v <= camera.height - 1)
    ui = np.where(ok, u + 0.5, 0).astype(np.intp)
    vi = np.where(ok, v + 0.5, 0).astype(np.intp)
    return [img[vi, ui].astype(np.float32) for img in images], ok


def _strip(vals, ok, offsets, lo, hi):
    """The valid samples (N, C) of the cross offsets in [lo, hi] (offsets ascending)."""
    i, j = _index_range(offsets, lo, hi)
    return vals[i:j][ok[i:j]]


def _index_range(offsets: np.ndarray, lo: float, hi: float) -> tuple[int, int]:
    """Slice [i, j) of the evenly spaced ``offsets`` that lie in [lo, hi]."""
    step = float(offsets[1] - offsets[0])
    o0 = float(offsets[0])
    i = max(math.ceil((lo - o0) / step - 1e-6), 0)
    j = min(math.floor((hi - o0) / step + 1e-6) + 1, len(offsets))
    return i, max(j, i)


class _Profile:
    """Cumulative sums of a cross profile (offsets x along samples), for strip statistics.

    Strips are compared *per along sample* (the same position along the tape, so the same light)
    and the per-sample scores are reduced by their median: a shadow across the tape or the part
    of the line beyond a bend spoils a few samples, not the score.
    """

    def __init__(self, vals: np.ndarray, ok: np.ndarray, offsets: np.ndarray) -> None:
        okf = ok.astype(np.float32)
        self.offsets = offsets
        wv = vals * okf[:, :, None]
        zero = np.zeros((1, ok.shape[1]))
        self._cnt = np.concatenate([zero, np.cumsum(okf, axis=0)])
        self._s1 = np.concatenate([np.zeros((1,) + vals.shape[1:]), np.cumsum(wv, axis=0)])
        self._s2 = np.concatenate([zero, np.cumsum(np.einsum("kjc,kjc->kj", wv, vals), axis=0)])
        cnt = okf.sum(axis=1)
        self.mean = wv.sum(axis=1) / np.maximum(cnt, 1.0)[:, None]
        self.mean[cnt == 0] = np.nan

    def strip(self, lo: float, hi: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Per along sample: mean colour (J, C), RMS spread (J) and sample count (J) in [lo, hi]."""
        i, j = _index_range(self.offsets, lo, hi)
        n = self._cnt[j] - self._cnt[i]
        nn = np.maximum(n, 1.0)
        mu = (self._s1[j] - self._s1[i]) / nn[:, None]
        var = (self._s2[j] - self._s2[i]) / nn - np.einsum("jc,jc->j", mu, mu)
        return mu, np.sqrt(np.maximum(var, 0.0)), n


def _choose_centre(prof: _Profile, w: float) -> tuple[float, float]:
    """(centre offset relative to the edge line, score) of the best of the three candidates.

    The candidates' strips are the six band-wide slices ``[k w, (k + 1) w]``, k = -3..2, each
    trimmed by 15 %; candidate ``c = m w`` uses slices m-1, m (its bands) and m-2, m+1 (outside).
    """
    inner = 0.15 * w
    slices = [prof.strip(k * w + inner, (k + 1) * w - inner) for k in range(-3, 3)]
    best = (0.0, -math.inf)
    for m in (-1, 0, 1):
        (a_mu, a_sd, a_n), (b_mu, b_sd, b_n) = slices[m + 2], slices[m + 3]
        (oa_mu, _, oa_n), (ob_mu, _, ob_n) = slices[m + 1], slices[m + 4]
        cols = (a_n >= 2) & (b_n >= 2)
        if cols.sum() < MIN_PROFILE_COLUMNS:
            continue
        score = np.linalg.norm(a_mu - b_mu, axis=1) - 2.0 * (a_sd + b_sd)
        score += np.where(oa_n >= 2, np.linalg.norm(a_mu - oa_mu, axis=1), 0.0)
        score += np.where(ob_n >= 2, np.linalg.norm(b_mu - ob_mu, axis=1), 0.0)
        med = median(score[cols])
        if med > best[1]:
            best = (m * w, med)
    return best


def _band_width(prof: _Profile, c: float, w: float) -> float:
    """Band width from the cross-profile gradient peaks near the two outer edges [m]."""
    grad = np.linalg.norm(np.diff(prof.mean, axis=0), axis=1)
    offsets = prof.offsets
    mid = 0.5 * (offsets[1:] + offsets[:-1])
    edges = []
    for centre in (c - w, c + w):
        sel = (np.abs(mid - centre) <= 0.5 * w) & np.isfinite(grad)
        if not sel.any():
            return w
        edges.append(mid[sel][int(np.argmax(grad[sel]))])
    return 0.5 * float(edges[1] - edges[0])


def _fit_line(image_bgr, hsv, grid, pix, line, left_name, right_name, w, prior, t_s, scheme):
    """Tape fit around one Hough line, or None when the line is not a tape edge."""
    rho, theta, votes = line
    fit = _refine(pix, rho, theta)
    if fit is None:
        return None
    axis, q, s_lo, s_hi = fit
    n = right_normal(axis)
    d = np.array([-n[1], n[0]])
    offsets = np.arange(-3 * PROFILE_STEPS_PER_BAND, 3 * PROFILE_STEPS_PER_BAND + 1) * (w / PROFILE_STEPS_PER_BAND)
    (bgr_vals, hsv_vals), ok = _sample_profile((image_bgr, hsv), grid.camera, q, d, n, s_lo, s_hi, offsets)
    prof = _Profile(bgr_vals, ok, offsets)
    c, score = _choose_centre(prof, w)
    if not score >= MIN_TAPE_SCORE:
        return None
    left_px = _strip(hsv_vals, ok, offsets, c - 0.85 * w, c - 0.15 * w)
    right_px = _strip(hsv_vals, ok, offsets, c + 0.15 * w, c + 0.85 * w)
    d_ll, d_rr = prototype_distance(left_px, left_name), prototype_distance(right_px, right_name)
    d_lr, d_rl = prototype_distance(left_px, right_name), prototype_distance(right_px, left_name)
    if min(max(d_ll, d_rr), max(d_lr, d_rl)) > COLOR_MATCH_MAX:
        return None  # two uniform strips, but not in the tape's colours (a sheet, a door sill)
    keep, flip = d_ll + d_rr, d_lr + d_rl
    width = _band_width(prof, c, w)
    offset = float(q @ n) + c
    foot = offset * n
    s_min, s_max = float((q - foot) @ d) + s_lo, float((q - foot) @ d) + s_hi
    angle, resolved = axis, abs(flip - keep) >= ORDER_MARGIN
    if (resolved and flip < keep) or (
        not resolved and prior is not None and fold_to_prior(axis, prior) != axis
    ):
        angle, offset, s_min, s_max = wrap_angle(axis + math.pi), -offset, -s_max, -s_min
    conf = float(min(1.0, (s_max - s_min) / 0.5) * (1.0 if resolved else 0.6) * min(1.0, score / (3 * MIN_TAPE_SCORE)))
    obs = TapeObservation(t_s, True, angle, device_offset(offset, angle), width, conf, scheme, resolved)
    return GeometricTapeFit(obs, TapeBands(angle, offset, s_min, s_max, w), float(votes))


def _same_line(line, other: tuple[float, float]) -> bool:
    """Two Hough lines within ``DUPLICATE_RHO_PX`` and ``DUPLICATE_THETA_RAD`` of each other."""
    d_theta = abs(math.remainder(float(line[1]) - other[1], math.pi))
    flipped = abs(abs(float(line[1]) - other[1]) - math.pi) < DUPLICATE_THETA_RAD  # theta wraps at pi, rho flips
    d_rho = abs(float(line[0]) + other[0]) if flipped else abs(float(line[0]) - other[0])
    return d_theta < DUPLICATE_THETA_RAD and d_rho < DUPLICATE_RHO_PX


def detect_geometric_tape(
    t_s: float,
    image_bgr: np.ndarray,
    hsv: np.ndarray,
    grid: FloorGrid,
    left_name: str,
    right_name: str,
    band_width_m: float,
    prior_angle_rad: float | None = None,
    scheme: str = "geometric",
    region: np.ndarray | None = None,
) -> GeometricTapeFit:
    """Run the geometric scheme on one working-size frame (BGR and its HSV).

    The Hough global maximum is tried first; when its cross profile does not look like a
    bi-coloured tape in the expected colours (a shadow boundary, a wall edge), the next strongest
    lines are tried, up to ``MAX_LINES_TRIED``; failing that, the first tape-like line whose colour
    order stays open is returned. ``region`` (uint8 0/255, the image's size) is where the tape is
    expected: Canny pixels outside it take no part in the Hough transform and the line fits (the
    mixed scheme passes the neighbourhood of its colour blobs; the edge thresholds still come from
    the whole image).
    """
    edges = canny_edges(gaussian_smoothing(to_gray(image_bgr)))
    if region is not None:
        edges = cv2.bitwise_and(edges, region)
    if grid.camera.distorted:  # the Hough transform of the edge points undistorted (module doc, 1.)
        pix = _EdgePixels(edges, grid, ideal=True)
        lines = hough_point_lines(pix.u, pix.v)
    else:
        lines = hough_lines(edges)
        pix = _EdgePixels(edges, grid) if len(lines) else None
    fallback = None
    tried: list[tuple[float, float]] = []
    for line in lines[:MAX_LINES_TRIED]:
        if any(_same_line(line, t) for t in tried):
            continue  # a neighbouring accumulator cell of a line already tried: the same fit
        tried.append((float(line[0]), float(line[1])))
        fit = _fit_line(
            image_bgr, hsv, grid, pix, line, left_name, right_name, band_width_m, prior_angle_rad, t_s, scheme
        )
        if fit is not None and fit.observation.order_resolved:
            return fit
        fallback = fallback or fit
    return fallback or GeometricTapeFit(TapeObservation(t_s, False, scheme=scheme), None)
