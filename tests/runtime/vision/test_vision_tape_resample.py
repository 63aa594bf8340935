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


def _lit_corner() -> np.ndarray:
    """An L of single-colour black tape (one branch ahead, one to the left, on a plain floor) whose left
    branch lies in bright light (x < -8 cm lit 2.4 times): there the tape is V ~67, beyond the boxes
    that fit the tape in plain light (V <= 45), and the floor is white."""
    tape = dict(left="black", right="black", band_width_m=0.025)
    scene = Scene([TapeRay(0.0, -2.0, math.pi / 2, length_m=2.5, both_ways=False, **tape),
                   TapeRay(0.0, 0.5, math.pi, length_m=2.0, both_ways=False, **tape)],
                  tiles=False, shadow_x_above=-0.08, shadow_gain=1.0 / 2.4)  # plain right of x = -8 cm ...
    return render(CAM, scene, 0.0, 0.0, math.pi / 2, gain=2.4)  # ... lit left of it


def test_single_colour_tape_is_resampled_by_contrast_and_its_lit_branch_found() -> None:
    """Single-colour tape has no second band for the geometric pass: the mixed scheme grows the blob it
    sees into the connected pixels nearer the tape's colour than the floor's and re-fits the boxes for
    the frame; the corner is then found with both branches. The colour scheme alone (no re-sampling) sees one branch."""
    from runtime.vision.colors import ColorModel, HsvInterval
    from runtime.vision.tape import TapeDetector

    dark = ColorModel("black", (HsvInterval(0, 179, 0, 90, 0, 45),))  # as calibrated in plain light
    img = _lit_corner()
    assert (color_mask(to_hsv(img), dark)[: CAM.height // 2, : CAM.width // 2 - 20] > 0).sum() < 20  # the lit branch is out
    found = {}
    for scheme in ("color", "mixed"):
        det = TapeDetector(CAM, "black", "black", 0.05, scheme, models=(dark, dark))
        res = det.detect(0.0, img)
        found[scheme] = (res.tape.visible, None if res.junction is None else len(res.junction.angles_rad), det.n_resampled)
    assert found["color"][1] is None and found["mixed"] == (True, 2, 1), found
    det = TapeDetector(CAM, "black", "black", 0.05, "mixed", models=(dark, dark))
    j = det.detect(0.0, img).junction
    assert min(abs(math.degrees(math.remainder(a - math.pi / 2, 2 * math.pi))) for a in j.angles_rad) < 5.0  # to the left
    assert det.models == (dark, dark)  # the grown boxes served this frame only (see TapeDetector._single_pass)


def test_single_colour_resampling_does_not_grow_into_a_floor_of_no_contrast() -> None:
    """A frame with no tape-coloured blob, or a floor as dark as the tape, teaches nothing."""
    from runtime.vision.colors import ColorModel, HsvInterval
    from runtime.vision.tape_resample import resample_single

    grid = FloorGrid(sampled_camera(CAM, 2, 1))
    dark = ColorModel("black", (HsvInterval(0, 179, 0, 90, 0, 45),))
    flat = np.full((CAM.height // 2, CAM.width, 3), 30, np.uint8)  # all as dark as the tape
    seen = color_mask(to_hsv(flat), dark)
    assert resample_single(to_hsv(flat), flat, seen, grid, dark, dark) is None
