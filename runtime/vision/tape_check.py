"""Is it tape? The evidence every tape and junction report must pass (issue 18: no false tape).

The colour and geometric schemes find the pixels of the tape's colours and fit a line; a floor, a
screen, furniture or sensor noise can have pixels of those colours too (wood grain counts as
yellow, a dark screen as black tape, noise as every colour). A real tape is a *band*: along the
fitted centreline, a strip of the tape's width is (nearly) all tape-coloured, and the floor
beside it, on both sides, (nearly) is not. That is tested on the floor, with the floor grid's
per-pixel coordinates and areas (so it means the same at any distance and camera):

* in-band density: the area share of the tape's colours within ``IN_BAND`` x the tape's total
  width ``W`` (both bands for bi-colour tape, the one band seen otherwise) of the centreline,
  over the blob's own along-track extent, at least ``MIN_IN_DENSITY``;
* contrast on both sides: the share in each flank strip (``FLANK_FROM`` .. ``FLANK_TO`` x ``W``
  from the centreline, beside the band) at most ``MAX_FLANK_DENSITY``;
* width in metres within the venue's tolerance: the measured cross-band width within
  ``WIDTH_TOLERANCE`` of the nominal (a factor either way);
* enough of it: the band strip covers at least ``MIN_LENGTH_W`` tape widths along the tape.

Straightness comes with it: a scattered blob does not fill a straight strip. A smoothly curving
tape (an S-path's bend, a marker over it) is tested in pieces ``CHUNK_W`` x W long, each along
its own axis (:func:`curved_ok`): over a short piece a curve is straight. Noise of
the tape's colour fills strip and flanks alike (a low in-band density); a screen, a wall or a
floor of that colour fills both flanks; clutter beside a tape fills one flank only as far as its
own share. A junction (:func:`junction_ok`) needs the same evidence on every branch: a band along
each branch direction beyond the crossing, with clear flanks.
"""

from __future__ import annotations

import math
import weakref
from dataclasses import dataclass

import numpy as np

from runtime.values import JunctionObservation
from runtime.vision.floorgrid import FloorGrid, moments_from_raw
from runtime.vision.geometry import direction

__all__ = ["BandEvidence", "band_evidence", "bent_ok", "branches_ok", "curved_ok", "junction_ok", "least_branch_m",
           "tape_ok"]

IN_BAND = 0.35  # [W] half-width of the strip tested for tape (0.7 W: blur and a few degrees of angle error leave it)
FLANK_FROM, FLANK_TO = 0.85, 1.85  # [W] the flank strips beside the band, each side
MIN_IN_DENSITY = 0.5  # [1] tape-coloured share of the strip (a bi-colour tape's blended middle is in neither colour)
MAX_FLANK_DENSITY = 0.3  # [1] tape-coloured share of either flank
WIDTH_TOLERANCE = 2.0  # [1] measured band width within nominal / this .. nominal x this
MIN_LENGTH_W = 3.0  # [W] the strip must be at least this many tape widths long on the floor (a band, not a spot)
BRANCH_FROM_W = 1.0  # [W] a junction branch's strip starts this far from the crossing (past the other branches)
BRANCH_LENGTH_M = 0.25  # [m] and is looked at this far
MIN_BRANCH_LENGTH_M = 0.1  # [m] of band needed there (as the junction search's own branch test) ...
MIN_BRANCH_VIEW_SHARE = 0.15  # [1] ... or this share of the view's shorter floor extent, when that is less


@dataclass(frozen=True, slots=True)
class BandEvidence:
    """Tape-coloured area shares in the band strip and its two flanks, and the strip's floor length."""

    in_density: float
    flank_left: float
    flank_right: float
    length_m: float

    def ok(self, width_m: float, min_length_m: float | None = None) -> bool:
        """Whether this is a band of tape (see the module's notes); ``min_length_m`` default ``MIN_LENGTH_W`` x W."""
        length = MIN_LENGTH_W * width_m if min_length_m is None else min_length_m
        return (self.in_density >= MIN_IN_DENSITY and max(self.flank_left, self.flank_right) <= MAX_FLANK_DENSITY
                and self.length_m >= length)


EVIDENCE_COL_STEP = 2  # [px] the evidence looks at every 2nd column of a grid
_POINTS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


@dataclass(frozen=True, slots=True)
class _Footprints:
    """The evidence points' pixel footprints on the floor (:attr:`FloorGrid.footprint`: the floor
    vectors of one pixel step along u and along v, float32 (4, N)) and the largest a footprint can
    be along or across any line (the two vectors' lengths summed, over all points) [m]."""

    vectors: np.ndarray
    widest_m: float

    def resolved(self, angle_rad: float, width_m: float, sel: np.ndarray | None = None) -> np.ndarray | None:
        """Whether each point (of ``sel`` when given) resolves a tape ``width_m`` wide along a line of
        direction ``angle_rad``: its footprint at most W across the line and at most the least band
        (``MIN_LENGTH_W`` x W) along it; None when every point of the grid does."""
        if self.widest_m <= width_m:
            return None
        d = direction(angle_rad)
        d0, d1 = np.float32(d[0]), np.float32(d[1])
        f = self.vectors if sel is None else self.vectors[:, sel]
        across = np.abs(f[0] * d1 - f[1] * d0) + np.abs(f[2] * d1 - f[3] * d0)
        along = np.abs(f[0] * d0 + f[1] * d1) + np.abs(f[2] * d0 + f[3] * d1)
        return (across <= np.float32(width_m)) & (along <= np.float32(MIN_LENGTH_W * width_m))


def _points(grid: FloorGrid) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, _Footprints]:
    """(flat indices, right, fwd, area, footprints) of the grid's valid pixels in every
    ``EVIDENCE_COL_STEP``-th column, float32, cached per grid (each point's area is that of the
    pixels it stands for; its footprint is its own pixel's, whose colour the mask holds)."""
    pts = _POINTS.get(grid)
    if pts is None:
        sub = np.zeros_like(grid.valid)
        sub[:, ::EVIDENCE_COL_STEP] = True  # shares are statistics: every 2nd column estimates them at half the cost
        idx = np.flatnonzero(grid.valid & sub)
        f = grid.footprint.reshape(4, -1)[:, idx]
        widest = float((np.hypot(f[0], f[1]) + np.hypot(f[2], f[3])).max()) if idx.size else 0.0
        pts = (idx, grid.right_m.reshape(-1)[idx].astype(np.float32), grid.fwd_m.reshape(-1)[idx].astype(np.float32),
               grid.area_m2.reshape(-1)[idx].astype(np.float32) * np.float32(EVIDENCE_COL_STEP),
               _Footprints(np.ascontiguousarray(f), widest))
        _POINTS[grid] = pts
    return pts


class _Work:
    """Scratch arrays for :func:`_evidence` on up to ``n`` points, its intermediates written into views of them.

    A curved tape's pieces and a junction's disc hold a different number of floor points at almost
    every frame; numpy keeps up to 7 freed data buffers of each byte size under 1 KiB for reuse,
    so arrays of each piece's own size (the boolean ones are a byte a point) filled that cache
    with blocks of ever new sizes for the whole hour of the soak (``arianna eval --soak``:
    most of the runtime's memory growth after its first 10 minutes). These keep one size per grid.
    """

    __slots__ = ("b", "f", "r")

    def __init__(self, n: int) -> None:
        self.f = [np.empty(n, np.float32) for _ in range(6)]  # separate rows: a 1-D slice is the cheapest view
        self.b = [np.empty(n, np.bool_) for _ in range(5)]
        self.r = np.empty(3 * n, np.float32)


def band_evidence(grid: FloorGrid, mask: np.ndarray, origin: tuple[float, float], angle_rad: float,
                  width_m: float, along: tuple[float, float]) -> BandEvidence:
    """Shares of ``mask`` (uint8 on ``grid``) in the strip along a line and its flanks.

    Args:
        origin: a point of the centreline (right, fwd) [m]; angle_rad: its direction (relative to device +y).
        width_m: the tape's total width W [m].
        along: the stretch of the line looked at, (from, to) [m] along the direction from ``origin``.
    """
    idx, x, y, area, foot = _points(grid)
    return _evidence(x, y, area, mask.reshape(-1)[idx] > 0, origin, angle_rad, width_m, along, foot)


def _evidence(x: np.ndarray, y: np.ndarray, area: np.ndarray, on: np.ndarray, origin: tuple[float, float],
              angle_rad: float, width_m: float, along: tuple[float, float], foot: _Footprints | None = None,
              sel: np.ndarray | None = None, work: _Work | None = None) -> BandEvidence:
    """:func:`band_evidence` on given floor points (float32 right, fwd, area and whether each is
    tape-coloured; ``foot`` their grid's footprints, of the points ``sel`` of it when given, None
    for points all resolved; ``work`` scratch arrays for at least ``len(x)`` points).

    The strip counts only the points that resolve the tape (:meth:`_Footprints.resolved`): a pixel
    wider across the line than the tape cannot be all tape (its colour is the tape's and the
    floor's mixed), and a pixel longer along it than the least band is a "band" by itself
    whatever it saw (a speck fills it). Held low and looking ahead (DeepPiCar's camera, 0.2 m up
    at pitch 80 deg) a camera sees the floor 1.6 m off in pixel rows 0.4-0.6 m deep: two such far
    specks of the tape's colour carried a line through the floor between two tapes past the band
    evidence as 48 mm tape. The flanks count every point (tape colour beside the band, however
    coarsely seen, is no clear floor). A phone held 1.1 m up looking down resolves its tape
    everywhere (:attr:`_Footprints.widest_m` says so, and nothing is computed).
    """
    m = len(x)
    if work is None:  # each intermediate a new array (band_evidence: the whole grid's, one size per grid)
        f0 = f1 = f2 = f3 = f4 = f5 = b0 = b1 = b2 = b3 = b4 = None
        regions = np.empty((3, m), np.float32)
    else:
        f0, f1, f2, f3, f4, f5 = (a[:m] for a in work.f)
        b0, b1, b2, b3, b4 = (a[:m] for a in work.b)
        regions = work.r[: 3 * m].reshape(3, m)
    d = direction(angle_rad)
    # every array below is a view of ``work`` when given, written as the ufuncs' out: the same operations, in
    # the same order and dtypes, as the plain expressions in the comments (so the same floats), without new
    # arrays of each piece's own size (see :class:`_Work`)
    dx = np.subtract(x, np.float32(origin[0]), f0)  # x - origin[0]
    dy = np.subtract(y, np.float32(origin[1]), f1)
    t = np.multiply(dx, np.float32(d[0]), f2)  # t = dx d0 + dy d1
    np.add(t, np.multiply(dy, np.float32(d[1]), f3), t)
    c = np.multiply(dx, np.float32(d[1]), f4)  # c = dx d1 - dy d0: + to the right of the direction
    np.subtract(c, np.multiply(dy, np.float32(d[0]), f3), c)
    span = np.greater_equal(t, along[0], b0)  # span = (t >= along[0]) & (t <= along[1])
    np.bitwise_and(span, np.less_equal(t, along[1], b1), span)
    ac = np.abs(c, f5)
    flank = np.bitwise_and(span, np.greater_equal(ac, FLANK_FROM * width_m, b1), b1)
    np.bitwise_and(flank, np.less_equal(ac, FLANK_TO * width_m, b2), flank)
    right = np.bitwise_and(flank, np.greater(c, 0, b2), b2)  # flank & (c > 0)
    # the strip's and the flanks' floor areas and tape-coloured areas: one matrix-vector product each
    # (numpy's per-call cost, not the arithmetic, is what a selection and a sum per region cost)
    regions[0] = np.bitwise_and(span, np.less_equal(ac, IN_BAND * width_m, b3), b3)
    resolved = None if foot is None else foot.resolved(angle_rad, width_m, sel)
    if resolved is not None:  # the strip's resolving points only; the flanks' all
        regions[0] *= resolved
    regions[1] = np.bitwise_xor(flank, right, b4)  # left
    regions[2] = right
    totals = (regions @ area).tolist()
    hits = (regions @ np.multiply(area, on, f3)).tolist()
    shares = [h / a if a > 0 else math.nan for a, h in zip(totals, hits)]
    strip_area = totals[0]
    length = strip_area / (2.0 * IN_BAND * width_m)
    inside, fl, fr = (0.0 if math.isnan(shares[0]) else shares[0]), shares[1], shares[2]
    # a flank wholly out of view says nothing against the tape (the tape runs along the image's edge)
    return BandEvidence(inside, 0.0 if math.isnan(fl) else fl, 0.0 if math.isnan(fr) else fr, length)


def tape_ok(grid: FloorGrid, mask: np.ndarray, angle_rad: float, width_m: float, nominal_width_m: float,
            measured_width_m: float, raw: list[float] | None = None) -> bool:
    """Whether a straight tape fit (its blob ``mask`` of every band on ``grid``, its direction) is a band of tape.

    Args:
        width_m: the tape's total nominal width W seen (both bands, or the one band seen) [m].
        nominal_width_m, measured_width_m: one band's nominal and measured width [m].
        raw: the mask's raw floor moments when the caller has them (:meth:`ColorTapeFit.union_moments`:
            the colour fit made its bands' already), else computed here.
    """
    if not (math.isfinite(measured_width_m)
            and nominal_width_m / WIDTH_TOLERANCE <= measured_width_m <= nominal_width_m * WIDTH_TOLERANCE):
        return False
    ev = _blob_evidence(grid, mask, angle_rad, width_m, raw)
    return ev is not None and ev.ok(width_m)


def _blob_evidence(grid: FloorGrid, mask: np.ndarray, angle_rad: float, width_m: float,
                   raw: list[float] | None = None) -> BandEvidence | None:
    """The band evidence along the blob's own centreline (through its centroid) over its along-track extent."""
    if raw is None:
        raw = grid.raw_moments((mask.reshape(-1) > 0).astype(np.float32)).astype(np.float64).ravel()
    m = moments_from_raw(raw)
    if m is None:
        return None
    d = direction(angle_rad)
    (cxx, cxy), (_, cyy) = m.cov_m2
    var_along = cxx * d[0] * d[0] + 2.0 * cxy * d[0] * d[1] + cyy * d[1] * d[1]
    half = math.sqrt(3.0 * max(var_along, 0.0))  # a uniform band of length L has variance L^2 / 12
    return band_evidence(grid, mask, m.centroid_m, angle_rad, width_m, (-half, half))


def least_branch_m(short_extent_m: float) -> float:
    """The least length [m] of band a junction's branch needs (``MIN_BRANCH_LENGTH_M``, or
    ``MIN_BRANCH_VIEW_SHARE`` of a view ``short_extent_m`` across, when that is less)."""
    return min(MIN_BRANCH_LENGTH_M, MIN_BRANCH_VIEW_SHARE * short_extent_m)


def branches_ok(grid: FloorGrid, mask: np.ndarray, junction: JunctionObservation, width_m: float) -> int:
    """How many branches of a junction are a band of tape leaving the crossing (``mask`` on ``grid``).

    Every branch's strip and flanks lie within ``start + BRANCH_LENGTH_M`` along and ``FLANK_TO`` x W
    across from the crossing, so within that disc around it: the branches are tested on the floor
    points of that disc only (picked once for all branches, in index order: the same points and the
    same sums as over the whole grid, at a third to a half of the cost).
    """
    origin = (junction.right_m, junction.fwd_m)
    start = BRANCH_FROM_W * width_m
    along = (start, start + BRANCH_LENGTH_M)
    min_length = least_branch_m(grid.short_extent_m)
    idx, x, y, area, foot = _points(grid)
    dx, dy = x - np.float32(origin[0]), y - np.float32(origin[1])
    # a margin of 1 % over the disc's radius covers the float32 rounding of the strips' own offsets
    reach = 1.01 * math.hypot(along[1], FLANK_TO * width_m)
    near = np.flatnonzero(dx * dx + dy * dy <= np.float32(reach * reach))
    x, y, area = x[near], y[near], area[near]
    on = mask.reshape(-1)[idx[near]] > 0
    work = _Work(len(idx))  # the grid's size, not the disc's (see _Work)
    return sum(1 for a in junction.angles_rad
               if _evidence(x, y, area, on, origin, a, width_m, along, foot, near, work).ok(width_m, min_length))


def junction_ok(grid: FloorGrid, mask: np.ndarray, junction: JunctionObservation, width_m: float) -> bool:
    """Whether every branch of a junction is a band of tape leaving the crossing (``mask`` on ``grid``)."""
    return len(junction.angles_rad) >= 2 and branches_ok(grid, mask, junction, width_m) == len(junction.angles_rad)


CHUNK_W = 3.0  # [W] a curved tape is tested in pieces this long along its principal axis
MIN_CHUNK_SHARE = 0.6  # [1] area share of the blob in pieces that pass for the whole to pass


# [deg] from the blob's axis: a bend's pieces are cut along one of them. Tried in this order, which
# decides only the cost (any one passing passes): on the 213 bent fits of the bench's 6-min walk
# (first 1200 frames) 90 deg was the first to pass in 157, 0 deg in 19, and none did in 35, so
# 90 deg first took the curved-piece tests 628 -> 337
CUT_DIRECTIONS_DEG = (90.0, 0.0, 45.0, 135.0)


def bent_ok(grid: FloorGrid, mask: np.ndarray, angle_rad: float, width_m: float, nominal_width_m: float) -> bool:
    """Whether a blob is a curving or bent tape: :func:`curved_ok` with the pieces cut along the blob's
    axis or at 45, 90 or 135 deg to it (an L's pieces are bands when cut along one of its branches)."""
    blob = _Blob(grid, mask)
    return blob.any and any(_curved(blob, angle_rad + math.radians(d), width_m, nominal_width_m)
                            for d in CUT_DIRECTIONS_DEG)


def curved_ok(grid: FloorGrid, mask: np.ndarray, angle_rad: float, width_m: float, nominal_width_m: float) -> bool:
    """Whether a blob that is not one straight band is a smoothly curving tape: cut across the
    direction ``angle_rad`` into pieces ``CHUNK_W`` x W long, each piece with its own axis must be a
    band (width in tolerance, the band evidence), for at least ``MIN_CHUNK_SHARE`` of the blob's area.

    A curve is straight over a short piece; noise, a floor or a screen is not a band in any piece.
    The pieces' moments come from one ``bincount`` each; each piece's evidence looks only at the
    floor points of its own slice.
    """
    blob = _Blob(grid, mask)
    return blob.any and _curved(blob, angle_rad, width_m, nominal_width_m)


class _Blob:
    """A mask's floor points on the evidence grid and its tape pixels' moment weights, shared by the
    cut directions of :func:`bent_ok`."""

    __slots__ = ("any", "area", "foot", "on", "piece", "piece_on", "weights", "work", "x", "y")

    def __init__(self, grid: FloorGrid, mask: np.ndarray) -> None:
        idx, self.x, self.y, self.area, self.foot = _points(grid)
        self.on = mask.reshape(-1)[idx] > 0
        self.any = bool(self.on.any())
        if self.any:
            on = self.on
            xo, yo, ao = self.x[on].astype(np.float64), self.y[on].astype(np.float64), self.area[on].astype(np.float64)
            self.weights = (ao, ao * xo, ao * yo, ao * xo * xo, ao * xo * yo, ao * yo * yo)
        self.work = None  # a piece's points gathered and its evidence worked in these: made by the first piece tested


def _curved(blob: _Blob, angle_rad: float, width_m: float, nominal_width_m: float) -> bool:
    """:func:`curved_ok` of a blob with tape pixels."""
    x, y, area, on = blob.x, blob.y, blob.area, blob.on
    d = direction(angle_rad)
    t = x * np.float32(d[0]) + y * np.float32(d[1])
    t_on = t[on]
    t0, t1 = float(t_on.min()), float(t_on.max())
    if t1 - t0 < MIN_LENGTH_W * width_m:  # a spot, not a band
        return False
    step = CHUNK_W * width_m
    bins = np.floor((t - t0) / step).astype(np.int64)
    n = int((t1 - t0) // step) + 1
    b_on = bins[on]
    m = [np.bincount(b_on, w, minlength=n)[:n] for w in blob.weights]
    areas = m[0].tolist()
    counted = [b for b in range(n) if areas[b] >= 0.25 * step * width_m]  # a sliver at the blob's end: not counted
    total = 0.0
    for b in counted:
        total += areas[b]
    if not total > 0:
        return False
    need = MIN_CHUNK_SHARE * total
    passed = 0.0
    for k, b in enumerate(counted):
        sel = np.flatnonzero(bins == b)  # the slice's points in index order (a few slices: no sort)
        if blob.work is None:
            n_all = len(x)
            blob.piece, blob.piece_on, blob.work = np.empty((3, n_all), np.float32), np.empty(n_all, np.bool_), _Work(n_all)
        ns, g = len(sel), blob.piece  # x[sel], y[sel], area[sel], on[sel], into views of the blob's arrays
        if _piece_ok([float(mk[b]) for mk in m], x.take(sel, out=g[0, :ns], mode="clip"),
                     y.take(sel, out=g[1, :ns], mode="clip"), area.take(sel, out=g[2, :ns], mode="clip"),
                     on.take(sel, out=blob.piece_on[:ns], mode="clip"), width_m, nominal_width_m, blob.foot, sel,
                     blob.work):
            passed += areas[b]
            if passed >= need:  # decided: the pieces left can only add to it
                return True
        best = passed  # decided too when even every piece left passing would not be enough (summed in the
        for rest in counted[k + 1:]:  # same order: a float sum of fewer of them is never larger)
            best += areas[rest]
        if best < need:
            return False
    return False


def _piece_ok(m: list[float], x: np.ndarray, y: np.ndarray, area: np.ndarray, on: np.ndarray, width_m: float,
              nominal_width_m: float, foot: _Footprints | None = None, sel: np.ndarray | None = None,
              work: _Work | None = None) -> bool:
    """One piece (raw moments ``m`` of its tape pixels; its slice's floor points, ``sel`` of the grid's
    evidence points with their footprints ``foot``) is a band of tape."""
    m0 = m[0]
    cx, cy = m[1] / m0, m[2] / m0
    cxx, cxy, cyy = m[3] / m0 - cx * cx, m[4] / m0 - cx * cy, m[5] / m0 - cy * cy
    half_tr, det = 0.5 * (cxx + cyy), cxx * cyy - cxy * cxy
    disc = math.sqrt(max(half_tr * half_tr - det, 0.0))
    major, minor = half_tr + disc, max(half_tr - disc, 0.0)
    theta = 0.5 * math.atan2(2.0 * cxy, cxx - cyy)  # the major axis from +right
    angle = math.atan2(-math.cos(theta), math.sin(theta))
    across = math.sqrt(12.0 * minor)
    bands = max(1, round(width_m / nominal_width_m))
    if not nominal_width_m * bands / WIDTH_TOLERANCE <= across <= nominal_width_m * bands * WIDTH_TOLERANCE:
        return False
    half = math.sqrt(3.0 * max(major, 0.0))
    ev = _evidence(x, y, area, on, (cx, cy), angle, width_m, (-half, half), foot, sel, work)
    return ev.ok(width_m, min(2.0 * half, width_m))
