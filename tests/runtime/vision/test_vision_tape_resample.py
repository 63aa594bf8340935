"""Re-sampling the colour boxes from delimited bands: accepted on the tape, refused on the floor."""

from __future__ import annotations

import math
from dataclasses import replace

import cv2
import numpy as np

from runtime.camera import CameraModel
from runtime.vision.colors import color_mask, color_model
from runtime.vision.floorgrid import FloorGrid, sampled_camera
from runtime.vision.stages import to_hsv
from runtime.vision.tape_geometric import detect_geometric_tape
from runtime.vision.tape_resample import MIN_OWN_BAND_COVER, resample_models

from .synth import Scene, TapeRay, render

CAM = CameraModel()
DEFAULTS = (color_model("blue"), color_model("yellow"))


def _frame():
    img = render(CAM, Scene([TapeRay(0.0, 0.0, math.pi / 2)]), 0.04, 0.0, math.pi / 2 + 0.1)
    geo = detect_geometric_tape(0.0, img, to_hsv(img), FloorGrid(CAM), "blue", "yellow", 0.05)
    assert geo.observation.visible and geo.observation.order_resolved and geo.bands is not None
    return img, geo


def test_bands_on_the_tape_give_models_that_cover_their_own_band() -> None:
    img, geo = _frame()
    hsv = to_hsv(np.ascontiguousarray(img[::2]))
    grid = FloorGrid(sampled_camera(CAM, 2, 1))
    out = resample_models(hsv, geo, grid, DEFAULTS)
    assert out is not None
    models, masks = out
    assert [m.name for m in models] == ["blue", "yellow"] and all(m.resampled for m in models)
    for model, mask in zip(models, masks):
        assert np.array_equal(mask, color_mask(hsv, model))  # the masks handed on are the models' own
    left, right = geo.bands.band_masks(grid)
    for own, mask in ((left, masks[0]), (right, masks[1])):
        covered = cv2.countNonZero(cv2.bitwise_and(own, mask)) / cv2.countNonZero(own)
        assert covered >= MIN_OWN_BAND_COVER


def test_bands_delimited_on_the_floor_are_refused() -> None:
    img, geo = _frame()
    hsv = to_hsv(np.ascontiguousarray(img[::2]))
    grid = FloorGrid(sampled_camera(CAM, 2, 1))
    beside = replace(geo, bands=replace(geo.bands, offset_m=geo.bands.offset_m + 0.3))  # grout 30 cm away
    assert resample_models(hsv, beside, grid, DEFAULTS) is None
    unresolved = replace(geo, observation=replace(geo.observation, order_resolved=False))
    assert resample_models(hsv, unresolved, grid, DEFAULTS) is None
