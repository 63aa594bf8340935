"""Junction and corner observations: two or more tape directions in one frame.

When every colour blob is too wide to be one straight band (see :mod:`tape_color`), the outline of
the tape blob goes through the Hough transform. The blob is the union of both colour masks
without its specks: 8-connected pieces under ``MIN_PIECE_SHARE`` of the largest piece's area are
floor clutter of a band's colour (on a yellowish wood floor some 50-70 grain specks, which gave
two thirds of the outline's pixels and so of the Hough's cost; the pieces a corner or a shadow
splits the tape into are far larger). The outline is its outer boundary, the 4-neighbour (cross-shaped)
dilation of the blob minus the blob, one pixel wide and 4-connected (the
Hough transform's cost is its pixel count times its angle bins: the two-pixel morphological
gradient cost twice as much, and the 3x3-square dilation's boundary has a staircase of extra
pixels along oblique edges, ~15 % more Hough cost, and on the bundled venues' vision walks put the
crossing farther from the true bend: roma lab RMS 10.9 cm against 9.3 cm with the cross).
Image lines map to floor lines through the camera homography; the strongest line gives the first
direction, the strongest line at least ``MIN_SEPARATION_RAD`` away (as an undirected line) the
second. With lens distortion the outline's points are undistorted and the Hough transform votes on
those (:func:`stages.hough_point_lines`: a straight tape edge is straight again). Each direction's centreline offset is the median cross offset of the blob's floor points
near that line; the crossing point is the intersection of the two centrelines. A branch exists on a
side of the crossing when enough tape lies along the centreline beyond ``2 w`` from it: at least
``MIN_BRANCH_LENGTH_M`` (or ``MIN_BRANCH_VIEW_SHARE`` of the view's shorter floor extent), or, when
the view ends sooner along that side, tape over at least ``MIN_OUT_OF_VIEW_COVER`` of the strip the
view holds there, the strip itself as long as the band evidence's least branch (:mod:`tape_check`).
A branch that leaves the view is judged by what the view can show of it: a close-up camera (a view
4-5 tape widths across) sees a crossing's branches for one or two tape widths before they leave
it, less than the fixed length however much of the strip they fill (two of the real X photos'
branches were dropped so), while a stub ending in view fills little of its strip. Each branch
direction points away from the crossing.
"""

from __future__ import annotations

import functools
import math
import weakref
from collections.abc import Callable, Iterator

import cv2
import numpy as np

from runtime.values import JunctionObservation
from runtime.vision.floorgrid import FloorGrid
from runtime.vision.geometry import angle_of, fold_to_prior, right_normal, wrap_angle
from runtime.vision.orderstats import median
from runtime.vision.stages import hough_lines, hough_point_lines
from runtime.vision.tape_check import least_branch_m

__all__ = ["MIN_SEPARATION_RAD", "detect_junction", "main_blobs"]

MIN_SEPARATION_RAD = math.radians(25.0)  # [rad] two tape directions must differ by this much
MIN_SECOND_VOTES = 0.3  # [1] the second line needs this share of the first line's votes
MIN_BRANCH_LENGTH_M = 0.1  # [m] tape beyond the crossing needed to call it a branch ...
MIN_BRANCH_VIEW_SHARE = 0.2  # [1] ... or this share of the view's shorter floor extent, when that is less
MAX_LINES = 24  # [1] strongest outline lines looked at
MIN_PIECE_SHARE = 0.1  # [1] blob pieces under this share of the largest piece's area are clutter
MIN_VOTES = 15  # [outline pixels] weakest outline line looked at
MIN_OUT_OF_VIEW_COVER = 0.5  # [1] tape share of the strip in view that makes a branch of one that leaves the view
_KERNEL = cv2.getStructuringElement(cv2.MORPH_CROSS, (3, 3))  # 4-neighbour dilation


def _floor_axes(grid: FloorGrid, lines: np.ndarray, ideal: bool = False) -> Iterator[float]:
    """Floor direction (folded to a line, relative to device +y) of each image line, in order; NaN if off the floor.

    Each line (rho, theta) is sampled at two points 20 px either side of its point nearest the
    image centre, and both are mapped to the floor with the nominal homography (all lines at
    once); the directions are folded one by one as the caller asks for them (it usually stops
    at the second or third line). ``ideal``: the lines are in ideal pinhole pixels (found on the
    undistorted outline points), else in the image's (their two points are undistorted).
    """
    cam = grid.camera
    rho, theta = lines[:, 0], lines[:, 1]
    c, s = np.cos(theta), np.sin(theta)
    mid_u, mid_v = (cam.width - 1) / 2.0, (cam.height - 1) / 2.0
    t = (mid_u - rho * c) * -s + (mid_v - rho * s) * c  # along-line coordinate of the centre's foot
    bu, bv = rho * c - s * t, rho * s + c * t
    g = _pixel_to_floor(cam)
    ends = []
    for k in (-1.0, 1.0):
        u, v = bu - k * 20.0 * s, bv + k * 20.0 * c
        if not ideal:
            u, v = cam.undistort_pixels(u, v)  # unchanged without lens distortion
        ends.append(g @ np.vstack([u, v, np.ones(len(bu))]))
    h0, h1 = ends
    ok = (np.abs(h0[2]) > 1e-9) & (np.abs(h1[2]) > 1e-9) & _in_front(grid, ends)
    x0, y0 = h0[0] / np.where(ok, h0[2], 1.0), h0[1] / np.where(ok, h0[2], 1.0)
    x1, y1 = h1[0] / np.where(ok, h1[2], 1.0), h1[1] / np.where(ok, h1[2], 1.0)
    for k in range(len(lines)):
        yield fold_to_prior(angle_of(float(x1[k] - x0[k]), float(y1[k] - y0[k])), 0.0) if ok[k] else math.nan


def _in_front(grid: FloorGrid, ends: list[np.ndarray]) -> np.ndarray:
    """Both homogeneous floor points in front of the camera (the ray hits the floor).

    The homogeneous scale of the inverse homography changes sign at the horizon: a point is in
    front when its sign is the image centre's (which sees the floor at the pitches phones are held).
    """
    g = _pixel_to_floor(grid.camera)
    ref = np.sign((g @ np.array([(grid.camera.width - 1) / 2.0, (grid.camera.height - 1) / 2.0, 1.0]))[2])
    return (np.sign(ends[0][2]) == ref) & (np.sign(ends[1][2]) == ref)


@functools.lru_cache(maxsize=8)
def _pixel_to_floor(camera) -> np.ndarray:
    return camera.pixel_to_floor()


def _two_axes(grid: FloorGrid, union: np.ndarray) -> tuple[float, float, float] | None:
    edges = cv2.subtract(cv2.dilate(union, _KERNEL), union)
    ideal = grid.camera.distorted
    if ideal:  # with lens distortion the outline's points undistorted (points, not the image) vote
        vs, us = np.nonzero(edges)
        lines = hough_point_lines(*grid.camera.undistort_pixels(us.astype(np.float64), vs.astype(np.float64)),
                                  min_votes=MIN_VOTES, max_lines=MAX_LINES)
    else:
        lines = hough_lines(edges, min_votes=MIN_VOTES)[:MAX_LINES]
    if len(lines) < 2:
        return None
    axes = _floor_axes(grid, lines, ideal)
    first = None
    for a, votes in zip(axes, lines[:, 2]):
        if not math.isfinite(a):
            continue
        if first is None:
            first = (float(a), float(votes))
            continue
        sep = abs(wrap_angle(2.0 * (a - first[0]))) / 2.0  # undirected line separation
        if sep >= MIN_SEPARATION_RAD and votes >= MIN_SECOND_VOTES * first[1]:
            return first[0], float(a), min(1.0, float(votes) / first[1])
    return None


def _centre_offset(across: np.ndarray, w: float, hint: float) -> float:
    """Median of the cross offsets ``across`` within ``3 w`` of ``hint`` (``hint`` when none is)."""
    near = np.abs(across - hint) <= 3.0 * w
    return median(across[near]) if near.any() else hint


def _intersect(a1: float, o1: float, a2: float, o2: float) -> np.ndarray | None:
    n1, n2 = right_normal(a1), right_normal(a2)
    m = np.array([n1, n2])
    if abs(np.linalg.det(m)) < 1e-6:
        return None
    return np.linalg.solve(m, np.array([o1, o2]))


_VIEW_POINTS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def _view_points(grid: FloorGrid) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(right, fwd, area) of every floor point of a grid's view, made once per grid."""
    pts = _VIEW_POINTS.get(grid)
    if pts is None:
        pts = _VIEW_POINTS[grid] = grid.floor_points(grid.valid_u8)
    return pts


def _fills_view(view: Callable[[], tuple[np.ndarray, np.ndarray, np.ndarray]], short_extent_m: float, cross: np.ndarray,
                d: np.ndarray, n: np.ndarray, off: float, w: float, tape_m: float) -> bool:
    """Whether ``tape_m`` of tape along direction ``d`` beyond ``2 w`` from the crossing is a branch that
    leaves the view: at least ``MIN_OUT_OF_VIEW_COVER`` of the strip (the same ``1.5 w`` either side of
    the centreline) that the view holds there, that strip at least the band evidence's least branch."""
    least = least_branch_m(short_extent_m)
    if tape_m < MIN_OUT_OF_VIEW_COVER * least:
        return False  # too little tape for any strip the view could hold (an empty side: most of them)
    x, y, area = view()
    strip = (np.abs(x * n[0] + y * n[1] - off) <= 1.5 * w) & ((x - cross[0]) * d[0] + (y - cross[1]) * d[1] > 2.0 * w)
    in_view_m = float(area[strip].sum()) / (3.0 * w)  # the strip's length in view
    return in_view_m >= least and tape_m >= MIN_OUT_OF_VIEW_COVER * in_view_m


def main_blobs(mask: np.ndarray) -> np.ndarray:
    """The mask's 8-connected pieces of at least ``MIN_PIECE_SHARE`` of its largest piece's area
    (the mask itself when nothing is dropped)."""
    n, labels, stats, _ = cv2.connectedComponentsWithStats(mask, connectivity=8, ltype=cv2.CV_16U)
    if n <= 2:
        return mask
    areas = stats[1:, cv2.CC_STAT_AREA]
    kept = np.flatnonzero(areas >= MIN_PIECE_SHARE * areas.max()) + 1
    if len(kept) == n - 1:
        return mask
    out = cv2.compare(labels, int(kept[0]), cv2.CMP_EQ)
    for k in kept[1:]:  # few: the tape's pieces (a shadow or a corner splits it), not the specks
        out = cv2.bitwise_or(out, cv2.compare(labels, int(k), cv2.CMP_EQ), dst=out)
    return out


def detect_junction(t_s: float, fit, grid: FloorGrid, band_width_m: float) -> JunctionObservation | None:
    """A junction/corner observation from a colour fit whose bands are both wider than straight."""
    union = main_blobs(cv2.bitwise_or(fit.mask_left, fit.mask_right))
    axes = _two_axes(grid, union)
    if axes is None:
        return None
    a1, a2, vote_ratio = axes
    x, y, area = grid.floor_points(union)
    if x.size == 0:  # the blob lies off the floor (above the horizon): no crossing on it
        return None
    w = band_width_m
    normals = (right_normal(a1), right_normal(a2))
    across = [x * n[0] + y * n[1] for n in normals]  # each floor point's offset across each axis
    # a first guess of each centreline: the blob's median offset across each axis, then twice
    # the median of the points near it
    offsets = []
    for o in across:
        off = _centre_offset(o, w, median(o))
        offsets.append(_centre_offset(o, w, off))
    o1, o2 = offsets
    cross = _intersect(a1, o1, a2, o2)
    if cross is None:
        return None
    branches: list[float] = []
    min_branch = min(MIN_BRANCH_LENGTH_M, MIN_BRANCH_VIEW_SHARE * grid.short_extent_m)
    view = functools.partial(_view_points, grid)
    for axis, n, o, off in ((a1, normals[0], across[0], o1), (a2, normals[1], across[1], o2)):
        before = len(branches)
        d = np.array([-n[1], n[0]])
        near = np.abs(o - off) <= 1.5 * w
        s = (x[near] - cross[0]) * d[0] + (y[near] - cross[1]) * d[1]
        a_near = area[near]
        for sign in (1.0, -1.0):
            tape_m = a_near[sign * s > 2.0 * w].sum() / (2.0 * w)
            if tape_m < min_branch:  # short: a branch only if it leaves the view and fills what the view holds of it
                if not _fills_view(view, grid.short_extent_m, cross, d * sign, n, off, w, tape_m):
                    continue
            branches.append(wrap_angle(axis if sign > 0 else axis + math.pi))
        if len(branches) == before:
            return None  # this direction has no tape beyond the crossing: not a junction
    return JunctionObservation(
        t_s, tuple(sorted(branches)), float(cross[1]), float(cross[0]), float(vote_ratio)
    )
