"""The paper's Table 1 stages as separately callable (and separately timed) functions.

Geometric scheme: Gaussian smoothing with a standard deviation relative to the image resolution
(``sigma_px = sigma_rel * width``; the paper normalises sigma by the resolution so that the same
value defocuses the same share of the scene at any size), Canny edges, and the Hough transform of
the edge map of which only the global maximum (the line with the most votes) is kept, so that the
thin, short grout lines of a tiled floor lose against the long, high-contrast tape edges.
With lens distortion a straight tape edge is curved in the image: the Hough transform then votes
on the edge *points* undistorted (:func:`hough_point_lines`, OpenCV's ``HoughLinesPointSet`` on
the ideal pinhole pixels of the same rays), never on a resampled image.

Colour scheme: HSV conversion and per-colour thresholding (a blob of pixels), and the second-order
moments of the blob (orientation from the principal axis, position from the centroid).
"""

from __future__ import annotations

import math

import cv2
import numpy as np

from runtime.vision.colors import ColorModel, color_mask
from runtime.vision.floorgrid import FloorGrid, FloorMoments

__all__ = [
    "SIGMA_REL",
    "blob_moments",
    "canny_edges",
    "gaussian_smoothing",
    "hough_global_max",
    "hough_lines",
    "hough_point_lines",
    "hsv_threshold",
    "to_gray",
    "to_hsv",
]

SIGMA_REL = 0.0125  # [1] Gaussian sigma as a share of the image width (2.4 px at 192 px)
CANNY_LOW = 30  # [grey levels] Canny hysteresis low threshold at the reference contrast
CANNY_HIGH = 80  # [grey levels] Canny hysteresis high threshold at the reference contrast
REFERENCE_CONTRAST = 150.0  # [grey levels] 2..98 percentile spread the thresholds are set for
MIN_CONTRAST = 12.0  # [grey levels] flatter images than this have no usable edges
HOUGH_RHO_PX = 1.0  # [px] accumulator resolution in rho
HOUGH_THETA_RAD = math.pi / 90.0  # [rad] accumulator resolution in theta (the fit refines it)
HOUGH_MIN_VOTES = 25  # [edge pixels] weakest line reported


def to_hsv(image_bgr: np.ndarray) -> np.ndarray:
    """BGR uint8 -> OpenCV HSV uint8 (H in [0, 180))."""
    return cv2.cvtColor(image_bgr, cv2.COLOR_BGR2HSV)


def to_gray(image_bgr: np.ndarray) -> np.ndarray:
    """BGR uint8 -> grey uint8."""
    return cv2.cvtColor(image_bgr, cv2.COLOR_BGR2GRAY)


def gaussian_smoothing(gray: np.ndarray, sigma_rel: float = SIGMA_REL) -> np.ndarray:
    """Gaussian blur with sigma = ``sigma_rel`` x image width [px]."""
    sigma_px = max(sigma_rel * gray.shape[1], 0.3)
    k = 2 * math.ceil(2.0 * sigma_px) + 1  # kernel out to 2 sigma
    return cv2.GaussianBlur(gray, (k, k), sigma_px)


def canny_edges(smoothed: np.ndarray, low: float | None = None, high: float | None = None) -> np.ndarray:
    """Canny edge map (uint8 0/255).

    Without explicit thresholds they scale with the image contrast (four standard deviations of
    the grey levels, about their 2..98 percentile spread), so that a dark or shadowed frame still
    gives the tape's edges.
    """
    if low is None or high is None:
        _, std = cv2.meanStdDev(smoothed)
        contrast = max(4.0 * float(std[0, 0]), MIN_CONTRAST)  # ~ the 2..98 percentile spread
        k = min(contrast / REFERENCE_CONTRAST, 1.0)
        low, high = CANNY_LOW * k, CANNY_HIGH * k
    return cv2.Canny(smoothed, low, high)


def hough_lines(edges: np.ndarray, min_votes: int = HOUGH_MIN_VOTES) -> np.ndarray:
    """All Hough lines as an (N, 3) array of (rho_px, theta_rad, votes), most votes first."""
    lines = cv2.HoughLinesWithAccumulator(edges, HOUGH_RHO_PX, HOUGH_THETA_RAD, min_votes)
    if lines is None or len(lines) == 0:
        return np.zeros((0, 3))
    out = lines.reshape(-1, 3).astype(np.float64)
    return out[np.argsort(-out[:, 2], kind="stable")]


HOUGH_MAX_POINT_LINES = 64  # [1] strongest lines a point-set Hough transform reports (its callers look at 10-24)


def hough_point_lines(u: np.ndarray, v: np.ndarray, min_votes: int = HOUGH_MIN_VOTES,
                      max_lines: int = HOUGH_MAX_POINT_LINES) -> np.ndarray:
    """:func:`hough_lines` of a point set (pixels, sub-pixel allowed: e.g. edge pixels undistorted), with
    the same accumulator (rho and theta steps, votes above ``min_votes``), (rho_px, theta_rad, votes)
    rows, most votes first; on an image's integer pixels it gives the lines :func:`hough_lines` does."""
    if len(u) == 0:
        return np.zeros((0, 3))
    pts = np.stack([np.asarray(u, np.float32), np.asarray(v, np.float32)], axis=1).reshape(-1, 1, 2)
    reach = float(math.ceil(float(np.abs(pts).max()) * math.sqrt(2.0))) + 1.0  # |rho| <= |(u, v)|
    lines = cv2.HoughLinesPointSet(pts, max_lines, min_votes, -reach, reach, HOUGH_RHO_PX, 0.0, math.pi,
                                   HOUGH_THETA_RAD)
    if lines is None or len(lines) == 0:
        return np.zeros((0, 3))
    out = lines.reshape(-1, 3)[:, [1, 2, 0]].astype(np.float64)  # (votes, rho, theta) -> (rho, theta, votes)
    return out[np.argsort(-out[:, 2], kind="stable")]


def hough_global_max(edges: np.ndarray, min_votes: int = HOUGH_MIN_VOTES) -> tuple[float, float, float] | None:
    """The line with the most votes, (rho_px, theta_rad, votes), or None when no line has enough."""
    lines = hough_lines(edges, min_votes)
    if len(lines) == 0:
        return None
    rho, theta, votes = lines[0]
    return float(rho), float(theta), float(votes)


def hsv_threshold(hsv: np.ndarray, model: ColorModel) -> np.ndarray:
    """Blob of the pixels inside a colour model's HSV boxes (uint8 0/255)."""
    return color_mask(hsv, model)


def blob_moments(grid: FloorGrid, mask: np.ndarray) -> FloorMoments | None:
    """Second-order moments of a blob on the floor (area-weighted; see :mod:`floorgrid`)."""
    return grid.moments(mask)
