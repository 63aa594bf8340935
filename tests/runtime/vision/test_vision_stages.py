"""The Table-1 stages one by one, the floor grid, and the colour models."""

from __future__ import annotations

import math

import cv2
import numpy as np
import pytest

from runtime.camera import CameraModel
from runtime.errors import UsageError
from runtime.vision.colors import (
    ColorModel,
    HsvInterval,
    color_mask,
    color_model,
    fit_color_model,
)
from runtime.vision.floorgrid import FloorGrid
from runtime.vision.stages import (
    blob_moments,
    canny_edges,
    gaussian_smoothing,
    hough_global_max,
    hsv_threshold,
    to_gray,
    to_hsv,
)

from .synth import Scene, TapeRay, render

CAM = CameraModel()


def test_pixel_areas_match_finite_differences_of_the_floor_map() -> None:
    grid = FloorGrid(CAM)
    v, u = 100, 60
    dx_du = grid.right_m[v, u + 1] - grid.right_m[v, u - 1]
    dy_du = grid.fwd_m[v, u + 1] - grid.fwd_m[v, u - 1]
    dx_dv = grid.right_m[v + 1, u] - grid.right_m[v - 1, u]
    dy_dv = grid.fwd_m[v + 1, u] - grid.fwd_m[v - 1, u]
    assert grid.area_m2[v, u] == pytest.approx(abs(dx_du * dy_dv - dx_dv * dy_du) / 4.0, rel=1e-3)
    assert grid.valid.all()  # at 20 deg pitch the whole image is floor within range
    steep = FloorGrid(CAM.with_pose(pitch_deg=70.0))  # the top rows look above the horizon
    assert not steep.valid[0].any() and steep.valid[-1].all() and steep.area_m2[0].max() == 0.0


def test_blob_moments_of_a_floor_rectangle() -> None:
    grid = FloorGrid(CAM)
    mask = ((np.abs(grid.right_m - 0.1) <= 0.05) & (np.abs(grid.fwd_m - 0.6) <= 0.2) & grid.valid).astype(np.uint8) * 255
    m = blob_moments(grid, mask)
    assert m.area_m2 == pytest.approx(0.1 * 0.4, rel=0.05)
    assert m.centroid_m[0] == pytest.approx(0.1, abs=0.004) and m.centroid_m[1] == pytest.approx(0.6, abs=0.004)
    cov = m.cov()
    assert cov[1, 1] == pytest.approx(0.4**2 / 12, rel=0.08) and cov[0, 0] == pytest.approx(0.1**2 / 12, rel=0.15)
    assert blob_moments(grid, np.zeros_like(mask)) is None


def test_hough_global_maximum_is_the_tape_not_the_grout() -> None:
    img = render(CAM, Scene([TapeRay(0.0, 0.0, math.pi / 2 + 0.35)], tiles=True), 0.0, 0.0, math.pi / 2)
    edges = canny_edges(gaussian_smoothing(to_gray(img)))
    _rho, theta, votes = hough_global_max(edges)
    # the tape's image direction: project two points of its centreline
    d = np.array([-math.sin(0.35), math.cos(0.35)])
    u, v, _ = CAM.project(np.array([0.2 * d[0], 0.9 * d[0]]), np.array([0.2 * d[1], 0.9 * d[1]]))
    normal = math.atan2(u[1] - u[0], -(v[1] - v[0]))  # Hough theta is the normal's direction
    diff = abs(math.remainder(theta - normal, math.pi))
    assert diff < math.radians(4.0) and votes > 40


def test_smoothing_sigma_is_relative_to_the_resolution() -> None:
    rng = np.random.default_rng(2)
    small = rng.integers(0, 255, (144, 192), dtype=np.uint8)
    big = cv2.resize(small, (384, 288), interpolation=cv2.INTER_NEAREST)
    a = gaussian_smoothing(small).astype(float)
    b = cv2.resize(gaussian_smoothing(big), (192, 144), interpolation=cv2.INTER_AREA).astype(float)
    assert np.corrcoef(a.ravel(), b.ravel())[0, 1] > 0.9  # the same share of the scene is blurred


def test_hsv_threshold_and_red_wrapping_through_zero() -> None:
    img = np.zeros((4, 6, 3), np.uint8)
    img[:, 0] = (0, 0, 220)  # red, hue 0
    img[:, 1] = (40, 20, 220)  # red, hue ~176
    img[:, 2] = (220, 90, 20)  # blue
    img[:, 3] = (30, 210, 235)  # yellow
    img[:, 4] = (128, 128, 128)  # grey
    hsv = to_hsv(img)
    red = hsv_threshold(hsv, color_model("red")) > 0
    assert red[:, 0].all() and red[:, 1].all() and not red[:, 2:].any()
    assert (hsv_threshold(hsv, color_model("blue")) > 0)[:, 2].all()
    assert (color_mask(hsv, color_model("yellow")) > 0)[:, 3].all()
    assert not (color_mask(hsv, color_model("white")) > 0)[:, 4].any()
    with pytest.raises(UsageError):
        color_model("chartreuse")


def test_fit_color_model_finds_a_shadowed_mode_and_rejects_mixed_paint() -> None:
    rng = np.random.default_rng(4)
    lit = np.column_stack([rng.normal(108, 2, 300), rng.normal(210, 10, 300), rng.normal(190, 8, 300)])
    dark = np.column_stack([rng.normal(109, 2, 200), rng.normal(205, 10, 200), rng.normal(60, 6, 200)])
    px = np.clip(np.vstack([lit, dark]), 0, 255).astype(np.uint8)
    model = fit_color_model("blue", px)
    assert model is not None and model.resampled and len(model.intervals) == 2
    hsv = px.reshape(-1, 1, 3)
    assert (color_mask(hsv, model) > 0).mean() > 0.95
    mixed = np.clip(np.column_stack([rng.uniform(0, 180, 300), rng.normal(200, 5, 300), rng.normal(150, 5, 300)]), 0, 255)
    assert fit_color_model("blue", mixed.astype(np.uint8)) is None  # not one paint
    assert fit_color_model("blue", px[:5]) is None  # too few pixels


def test_interval_boxes() -> None:
    assert len(HsvInterval(170, 10).boxes()) == 2 and len(HsvInterval(10, 20).boxes()) == 1
    empty = ColorModel("blue", ())
    assert not color_mask(np.zeros((2, 2, 3), np.uint8), empty).any()


def test_simplify_drops_boxes_inside_others() -> None:
    from runtime.vision.colors import contains, simplify

    big, small, other, wrap = HsvInterval(18, 38, 80), HsvInterval(20, 30, 120, 250, 100, 240), HsvInterval(100, 120), HsvInterval(170, 5)
    assert contains(big, small) and not contains(small, big) and contains(HsvInterval(160, 10), wrap)
    assert simplify((small, big, other)) == (big, other)
    assert simplify((big, big)) == (big,)


@pytest.mark.parametrize("n", [30, 31, 57, 200, 1001])
def test_re_sampling_percentiles_are_numpys(n: int) -> None:
    from runtime.vision.colors import _percentiles_5_95

    rng = np.random.default_rng(n)
    for values in (rng.integers(0, 256, (n, 2)).astype(np.uint8), rng.normal(0.0, 9.0, n)):
        lo, hi = _percentiles_5_95(values)
        ref = np.percentile(values, [5.0, 95.0], axis=0)
        assert np.array_equal(lo, ref[0]) and np.array_equal(hi, ref[1])


@pytest.mark.parametrize("n", [1, 2, 7, 8, 301])
@pytest.mark.parametrize("dtype", [np.float64, np.float32])
def test_median_is_numpys(n: int, dtype) -> None:
    from runtime.vision.orderstats import median

    values = np.random.default_rng(n).normal(0.0, 1.0, n).astype(dtype)
    assert median(values) == float(np.median(values))  # float32 pairs are averaged in float32, as numpy does


def _through_lens(img: np.ndarray, lens: CameraModel) -> np.ndarray:
    """What a camera with ``lens``'s distortion records of the ideal pinhole frame ``img`` (each recorded
    pixel shows the ideal pixel its ray goes through)."""
    v, u = np.mgrid[0:img.shape[0], 0:img.shape[1]].astype(np.float64)
    ui, vi = lens.undistort_pixels(u, v)
    return cv2.remap(img, ui.astype(np.float32), vi.astype(np.float32), cv2.INTER_LINEAR, borderMode=cv2.BORDER_REFLECT)


LENS = CameraModel(dist=(-0.25, 0.05, 0.0, 0.0, 0.0))  # a wide phone lens's barrel distortion


def test_hough_of_points_is_the_image_hough_on_integer_pixels() -> None:
    from runtime.vision.stages import hough_lines, hough_point_lines

    for bearing in (0.3, 1.0, -0.7):
        img = render(CAM, Scene([TapeRay(0.05, 0.0, math.pi / 2 + bearing)]), 0.0, 0.0, math.pi / 2)
        edges = canny_edges(gaussian_smoothing(to_gray(img)))
        vs, us = np.nonzero(edges)
        a, b = hough_lines(edges), hough_point_lines(us, vs)
        assert len(b) == 64 and np.array_equal(a[:64], b)


def test_the_hough_transform_votes_on_undistorted_edge_points() -> None:
    """A straight edge near the side of the view, through a k1 -0.25 lens: in the image it is bent and
    its strongest Hough line takes half its pixels, at the wrong angle; its points undistorted with the
    lens in the model are a straight line again, at the edge's angle, every pixel voting for it."""
    from runtime.vision.stages import hough_lines, hough_point_lines

    ss = 4
    big = np.full((CAM.height * ss, CAM.width * ss, 3), 200, np.uint8)
    x0, x1 = 12, 30  # the ideal edge: from (12, -10) to (30, 160) in the 192x144 frame
    cv2.fillPoly(big, [np.array([[x0 * ss, -10 * ss], [x1 * ss, 160 * ss], [-400 * ss, 160 * ss],
                                 [-400 * ss, -10 * ss]], np.int32)], (40, 40, 40))
    img = _through_lens(cv2.resize(big, (CAM.width, CAM.height), interpolation=cv2.INTER_AREA), LENS)
    edges = canny_edges(gaussian_smoothing(to_gray(img)))
    vs, us = np.nonzero(edges)
    want = math.degrees(math.atan2(x1 - x0, 170.0))  # the edge from the image's vertical

    def angle(line) -> float:  # (rho, theta): theta is the normal's angle
        return math.degrees(math.remainder(-float(line[1]), math.pi))

    lens = hough_point_lines(*LENS.undistort_pixels(us.astype(np.float64), vs.astype(np.float64)))[0]
    image = hough_lines(edges)[0]  # the lens not in the model: the pixels as recorded
    assert abs(angle(lens) - want) <= 1.0 and abs(angle(image) - want) >= 1.5, (angle(lens), angle(image), want)
    assert lens[2] >= 1.5 * image[2], (lens[2], image[2])
