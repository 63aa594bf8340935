"""The colour pass's sampled grid: the same pixels, the same floor points, the area they stand for."""

from __future__ import annotations

import math

import numpy as np
import pytest

from runtime.camera import CameraModel
from runtime.vision.floorgrid import FloorGrid, sampled_camera
from runtime.vision.tape import COLOR_STEP, TapeDetector, _sample, prepare_frame

from .synth import Scene, TapeRay, render

CAM = CameraModel()


@pytest.mark.parametrize("shape", [(144, 192, 3), (72, 96, 3), (143, 191, 3), (144, 192)])
def test_sampling_picks_every_other_row(shape) -> None:
    img = np.random.default_rng(7).integers(0, 256, shape, dtype=np.uint8)
    out = _sample(img)
    assert np.array_equal(out, img[::COLOR_STEP]) and out.flags.c_contiguous


@pytest.mark.parametrize("steps", [(2, 1), (2, 2), (3, 1)])
def test_sampled_camera_sees_the_full_cameras_floor_points_with_the_area_they_stand_for(steps) -> None:
    step, col_step = steps
    full, coarse = FloorGrid(CAM), FloorGrid(sampled_camera(CAM, step, col_step))
    assert (coarse.camera.width, coarse.camera.height) == (len(range(0, 192, col_step)), len(range(0, 144, step)))
    np.testing.assert_allclose(coarse.right_m, full.right_m[::step, ::col_step], atol=1e-6)
    np.testing.assert_allclose(coarse.fwd_m, full.fwd_m[::step, ::col_step], atol=1e-6)
    np.testing.assert_allclose(coarse.area_m2, step * col_step * full.area_m2[::step, ::col_step], rtol=1e-5)
    assert math.isclose(coarse.area_m2.sum(), full.area_m2.sum(), rel_tol=0.02)
    with pytest.raises(ValueError):
        sampled_camera(CAM, 0)


def test_sampled_moments_match_the_full_grids_on_a_tape_band() -> None:
    img = render(CAM, Scene([TapeRay(0.0, 0.0, math.pi / 2)]), -0.05, 0.0, math.pi / 2 + 0.15)
    blue = (img[:, :, 0] > 150) & (img[:, :, 2] < 100)  # the rendered blue band
    full = FloorGrid(CAM).moments(blue.astype(np.uint8))
    coarse = FloorGrid(sampled_camera(CAM, COLOR_STEP, 1)).moments(blue[::COLOR_STEP].astype(np.uint8))
    assert full is not None and coarse is not None
    assert math.isclose(coarse.area_m2, full.area_m2, rel_tol=0.03)
    assert math.dist(coarse.centroid_m, full.centroid_m) < 0.003


def test_prepare_frame_blank_check_is_exact() -> None:
    flat = np.full((144, 192, 3), 77, np.uint8)
    assert prepare_frame(flat, 192, 144) is None
    flat[143, 191, 2] = 78  # one channel of the last pixel differs: not blank
    out = prepare_frame(flat, 192, 144)
    assert out is not None and out.flags.c_contiguous and out[143, 191, 2] == 78
    strided = np.full((144, 384, 3), 9, np.uint8)[:, ::2]
    assert prepare_frame(strided, 192, 144) is None


def test_colour_and_mixed_schemes_run_on_the_sampled_grid() -> None:
    det = TapeDetector(CAM, scheme="mixed")
    assert (det.color_grid.camera.width, det.color_grid.camera.height) == (192, 72)
    img = render(CAM, Scene([TapeRay(0.0, 0.0, math.pi / 2)]), 0.0, 0.0, math.pi / 2)
    res = det.detect(0.0, img)
    assert res.tape.visible and res.resampled


def test_full_masks_from_the_sampled_rows_are_the_full_frames_masks() -> None:
    from runtime.vision.stages import to_hsv
    from runtime.vision.tape import _Frame, _full_masks
    from runtime.vision.colors import color_mask

    img = render(CAM, Scene([TapeRay(0.0, 0.0, math.pi / 2)]), 0.02, 0.0, math.pi / 2 + 0.3)
    img[::7, ::5] = (20, 190, 230)  # yellow specks on odd and even rows
    det = TapeDetector(CAM, scheme="color")
    frame = _Frame(img)
    fit, models = det._color(0.0, frame.sampled_hsv, None, fall_back=True)
    want = [color_mask(to_hsv(img), m) for m in models]
    got = _full_masks(frame, fit, models)
    assert not frame.has_hsv  # built without converting the whole frame
    assert all(np.array_equal(g, w) for g, w in zip(got, want)) and want[1].any()
    frame.hsv  # noqa: B018 - once converted, the whole frame's HSV is used
    assert all(np.array_equal(g, w) for g, w in zip(_full_masks(frame, fit, models), want))


def test_frame_hsv_is_the_same_in_either_order() -> None:
    """The whole frame's HSV built from the sampled rows plus the others is the whole frame converted,
    and the sampled rows taken from it are the sampled rows converted."""
    from runtime.vision.stages import to_hsv
    from runtime.vision.tape import COLOR_STEP, _Frame

    rng = np.random.default_rng(3)
    img = rng.integers(0, 256, (144, 192, 3), dtype=np.uint8)
    sampled_first = _Frame(img)
    sampled = sampled_first.sampled_hsv
    assert sampled.flags.c_contiguous and np.array_equal(sampled, to_hsv(np.ascontiguousarray(img[::COLOR_STEP])))
    assert np.array_equal(sampled_first.hsv, to_hsv(img))
    whole_first = _Frame(img)
    assert np.array_equal(whole_first.hsv, to_hsv(img))
    assert np.array_equal(whole_first.sampled_hsv, sampled)


@pytest.mark.parametrize("shape", [(72, 192), (144, 192), (5, 7)])
def test_mask_indices_are_numpys_flat_nonzero_in_image_order(shape) -> None:
    from runtime.vision.floorgrid import mask_indices

    rng = np.random.default_rng(11)
    for share in (0.0, 0.02, 0.5, 1.0):
        mask = np.where(rng.random(shape) < share, 255, 0).astype(np.uint8)
        got = mask_indices(mask)
        assert np.array_equal(got, np.flatnonzero(mask)) and got.dtype == np.intp
        assert np.array_equal(mask_indices(mask > 0), np.flatnonzero(mask))  # bool masks too


@pytest.mark.parametrize("dist", [(), (-0.25, 0.05, 0.0, 0.0, 0.0)])
def test_a_pixel_s_floor_footprint_is_the_floor_map_s_derivative(dist) -> None:
    """FloorGrid.footprint (the floor vectors of one pixel step along u and v, which the band evidence's
    resolution test uses) against the floor points of the neighbouring pixels, with and without a lens,
    on the sampled grid of a low forward camera (DeepPiCar's hold) where the footprint varies most."""
    from dataclasses import replace

    from runtime.camera import camera_from_fov

    cam = replace(camera_from_fov(192, 144, 120.0, 0.20, 80.0), dist=dist)
    g = FloorGrid(sampled_camera(cam, 2, 1))
    f = g.footprint
    inner = g.valid.copy()
    inner[[0, -1], :] = inner[:, [0, -1]] = False
    for axis in (0, 1):
        inner &= np.roll(g.valid, 1, axis) & np.roll(g.valid, -1, axis)
    near = inner & (g.fwd_m < 1.0)  # central differences are exact enough where the floor map bends little
    for k, (coord, axis) in enumerate(((g.right_m, 1), (g.fwd_m, 1), (g.right_m, 0), (g.fwd_m, 0))):
        diff = np.gradient(coord, axis=axis)
        scale = np.abs(diff[near]).max()
        assert np.abs(f[k][near] - diff[near]).max() <= 0.05 * scale  # the lens chain: central differences too
    assert (f[:, ~g.valid] == 0).all()
