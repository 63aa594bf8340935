"""The mixed scheme's geometric pass looks around the colour blobs first (the whole image when that fails)."""

from __future__ import annotations

import math

import numpy as np

from runtime.camera import CameraModel
from runtime.vision.floorgrid import FloorGrid
from runtime.vision.stages import to_hsv
from runtime.vision.tape import TapeDetector
from runtime.vision.tape_geometric import detect_geometric_tape

from .synth import Scene, TapeRay, render

CAM = CameraModel()


def _frame():
    return render(CAM, Scene([TapeRay(0.0, 0.0, math.pi / 2)]), -0.05, 0.0, math.pi / 2 + 0.15)


def test_a_region_around_the_tape_finds_the_same_tape_and_one_without_it_finds_none() -> None:
    img = _frame()
    hsv, grid = to_hsv(img), FloorGrid(CAM)
    whole = detect_geometric_tape(0.0, img, hsv, grid, "blue", "yellow", 0.05)
    det = TapeDetector(CAM, scheme="mixed")
    fit, _ = det._color(0.0, to_hsv(np.ascontiguousarray(img[::2])), None, fall_back=True)
    region = det._region(fit)
    assert region is not None and region.shape == img.shape[:2] and 0 < np.count_nonzero(region) < region.size // 2
    near = detect_geometric_tape(0.0, img, hsv, grid, "blue", "yellow", 0.05, region=region)
    assert whole.observation.visible and near.observation.visible and near.observation.order_resolved
    assert abs(near.observation.angle_rad - whole.observation.angle_rad) < math.radians(0.5)
    assert abs(near.observation.offset_m - whole.observation.offset_m) < 0.003
    away = detect_geometric_tape(0.0, img, hsv, grid, "blue", "yellow", 0.05, region=255 - region)
    assert not away.observation.visible


def test_no_region_without_both_bands_and_the_whole_image_when_the_region_fails() -> None:
    det = TapeDetector(CAM, scheme="mixed")
    img = _frame()
    blank = render(CAM, Scene([]), 0.0, 0.0, 0.3)
    fit, _ = det._color(0.0, to_hsv(np.ascontiguousarray(blank[::2])), None, fall_back=True)
    assert det._region(fit) is None
    from runtime.vision.tape import _Frame

    empty = np.zeros(img.shape[:2], np.uint8)  # a region that cannot hold the tape
    geo = det._geometric(0.0, _Frame(img), None, empty)
    assert geo.observation.visible and geo.observation.order_resolved


def test_floor_points_are_the_masks_valid_pixels_in_image_order() -> None:
    grid = FloorGrid(CAM)
    mask = np.zeros((CAM.height, CAM.width), np.uint8)
    mask[100:104, 50:60] = 255
    x, y, a = grid.floor_points(mask)
    sel = mask > 0
    assert x.dtype == np.float64 and len(x) == 40
    assert np.array_equal(x, grid.right_m[sel].astype(np.float64))
    assert np.array_equal(y, grid.fwd_m[sel].astype(np.float64))
    assert np.array_equal(a, grid.area_m2[sel].astype(np.float64))


def test_junction_blob_drops_specks_and_keeps_the_tapes_pieces() -> None:
    from runtime.vision.junction import main_blobs

    union = np.zeros((144, 192), np.uint8)
    union[10:130, 90:100] = 255  # the tape (1200 px)
    union[60:70, 20:60] = 255  # a piece a shadow split off (400 px, a third of the largest)
    for k in range(8):  # grain specks of the band's colour
        union[5 + 15 * k : 7 + 15 * k, 150:155] = 255
    out = main_blobs(union)
    assert np.count_nonzero(out) == 1200 + 400
    assert np.array_equal(out[10:130, 90:100], union[10:130, 90:100]) and not out[:, 140:].any()
    clean = np.zeros_like(union)
    clean[10:130, 90:100] = 255
    assert main_blobs(clean) is clean


def test_specks_of_both_colours_beside_a_straight_tape_ask_for_no_junction_search() -> None:
    import cv2

    from runtime.vision import tape as tape_module

    img = render(CAM, Scene([TapeRay(0.0, 0.0, math.pi / 2)]), 0.0, 0.0, math.pi / 2)
    rng = np.random.default_rng(11)
    for k in range(40):  # small blue and yellow specks (a painted floor's grain) well beside the tape
        u = int(rng.choice([rng.integers(5, 60), rng.integers(135, 185)]))
        v = int(rng.integers(5, 139))
        cv2.rectangle(img, (u, v), (u + 2, v + 2), (200, 80, 20) if k % 2 else (20, 190, 230), -1)
    det = TapeDetector(CAM, scheme="color")
    frame = tape_module._Frame(img)
    fit, models = det._color(0.0, frame.sampled_hsv, None, fall_back=True)
    assert fit.observation.visible and fit.branching  # the specks widen both blobs as a corner would
    assert not det._still_branching(0.0, frame, fit, None, models)
    calls = []
    real = tape_module.detect_junction
    tape_module.detect_junction = lambda *a: calls.append(a) or real(*a)
    try:
        res = det.detect(0.0, img)
    finally:
        tape_module.detect_junction = real
    assert res.tape.visible and res.junction is None and not calls
