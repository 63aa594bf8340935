"""Junction and corner observations: two or more tape directions in one frame.

When the colour blob is not one straight band (see :mod:`tape_color`), the outline of the tape
blob (morphological gradient of the union of both colour masks) goes through the Hough
transform. Image lines map to floor lines through the camera homography; the strongest line
gives the first direction, the strongest line at least ``MIN_SEPARATION_RAD`` away (as an
undirected line) the second. Each direction's centreline offset is the median cross offset of
the blob's floor points near that line; the crossing point is the intersection of the two
centrelines. A branch exists on a side of the crossing when enough tape lies along the
centreline beyond ``2 w`` from it; each branch direction points away from the crossing.
"""

from __future__ import annotations

import math

import cv2
import numpy as np

from runtime.values import JunctionObservation
from runtime.vision.floorgrid import FloorGrid
from runtime.vision.geometry import angle_of, fold_to_prior, right_normal, wrap_angle
from runtime.vision.stages import hough_lines

__all__ = ["detect_junction", "MIN_SEPARATION_RAD"]

MIN_SEPARATION_RAD = math.radians(25.0)  # [rad] two tape directions must differ by this much
MIN_SECOND_VOTES = 0.3  # [1] the second line needs this share of the first line's votes
MIN_BRANCH_LENGTH_M = 0.1  # [m] tape beyond the crossing needed to call it a branch
_KERNEL = np.ones((3, 3), np.uint8)


def _floor_axis(grid: FloorGrid, rho: float, theta: float) -> float | None:
    """Floor direction (folded to a line, relative to device +y) of an image line."""
    cam = grid.camera
    c, s = math.cos(theta), math.sin(theta)
    foot = np.array([rho * c, rho * s])
    mid = np.array([(cam.width - 1) / 2.0, (cam.height - 1) / 2.0])
    along = np.array([-s, c])
    base = foot + along * float((mid - foot) @ along)
    pts = np.stack([base - 20.0 * along, base + 20.0 * along])
    x, y, hits = cam.unproject(pts[:, 0], pts[:, 1])
    if not hits.all():
        return None
    return fold_to_prior(angle_of(x[1] - x[0], y[1] - y[0]), 0.0)


def _two_axes(grid: FloorGrid, union: np.ndarray) -> tuple[float, float, float] | None:
    edges = cv2.morphologyEx(union, cv2.MORPH_GRADIENT, _KERNEL)
    lines = hough_lines(edges, min_votes=15)
    axes: list[tuple[float, float]] = []
    for rho, theta, votes in lines[:40]:
        a = _floor_axis(grid, rho, theta)
        if a is None:
            continue
        if not axes:
            axes.append((a, votes))
            continue
        sep = abs(wrap_angle(2.0 * (a - axes[0][0]))) / 2.0  # undirected line separation
        if sep >= MIN_SEPARATION_RAD and votes >= MIN_SECOND_VOTES * axes[0][1]:
            axes.append((a, votes))
            break
    if len(axes) < 2:
        return None
    return axes[0][0], axes[1][0], min(1.0, axes[1][1] / axes[0][1])


def _centre_offset(x: np.ndarray, y: np.ndarray, axis: float, w: float, hint: float) -> float:
    n = right_normal(axis)
    o = x * n[0] + y * n[1]
    near = np.abs(o - hint) <= 3.0 * w
    return float(np.median(o[near])) if near.any() else hint


def _intersect(a1: float, o1: float, a2: float, o2: float) -> np.ndarray | None:
    n1, n2 = right_normal(a1), right_normal(a2)
    m = np.array([n1, n2])
    if abs(np.linalg.det(m)) < 1e-6:
        return None
    return np.linalg.solve(m, np.array([o1, o2]))


def detect_junction(t_s: float, fit, grid: FloorGrid, band_width_m: float) -> JunctionObservation | None:
    """A junction/corner observation from a colour fit whose blob is not one straight band."""
    union = cv2.bitwise_or(fit.mask_left, fit.mask_right)
    axes = _two_axes(grid, union)
    if axes is None:
        return None
    a1, a2, vote_ratio = axes
    x, y, area = grid.floor_points(union)
    x, y, area = x.astype(np.float64), y.astype(np.float64), area.astype(np.float64)
    w = band_width_m
    # a first guess of each centreline: the blob's median offset across each axis
    o1 = _centre_offset(x, y, a1, w, float(np.median(x * right_normal(a1)[0] + y * right_normal(a1)[1])))
    o2 = _centre_offset(x, y, a2, w, float(np.median(x * right_normal(a2)[0] + y * right_normal(a2)[1])))
    o1, o2 = _centre_offset(x, y, a1, w, o1), _centre_offset(x, y, a2, w, o2)
    cross = _intersect(a1, o1, a2, o2)
    if cross is None:
        return None
    branches: list[float] = []
    for axis, off in ((a1, o1), (a2, o2)):
        before = len(branches)
        n = right_normal(axis)
        d = np.array([-n[1], n[0]])
        near = np.abs(x * n[0] + y * n[1] - off) <= 1.5 * w
        s = (x[near] - cross[0]) * d[0] + (y[near] - cross[1]) * d[1]
        a_near = area[near]
        for sign in (1.0, -1.0):
            beyond = sign * s > 2.0 * w
            if a_near[beyond].sum() / (2.0 * w) >= MIN_BRANCH_LENGTH_M:
                branches.append(wrap_angle(axis if sign > 0 else axis + math.pi))
        if len(branches) == before:
            return None  # this direction has no tape beyond the crossing: not a junction
    return JunctionObservation(
        t_s, tuple(sorted(branches)), float(cross[1]), float(cross[0]), float(vote_ratio)
    )
