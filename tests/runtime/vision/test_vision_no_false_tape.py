"""No false tape (issue 18): frames without tape say "not visible", with any tape colours; single-colour tape."""

from __future__ import annotations

import math

import numpy as np
import pytest

from runtime.camera import camera_from_fov
from runtime.values import FrameSample, JunctionObservation
from runtime.vision.colors import color_mask, color_model
from runtime.vision.floorgrid import FloorGrid, sampled_camera
from runtime.vision.pipeline import VisionPipeline
from runtime.vision.negatives import NEGATIVES, negative
from runtime.vision.rates import EVERY_FRAME
from runtime.vision.stages import to_hsv
from runtime.vision.tape import COLOR_STEP, TapeDetector
from runtime.vision.tape_check import (
    BRANCH_FROM_W,
    BRANCH_LENGTH_M,
    MIN_BRANCH_LENGTH_M,
    MIN_BRANCH_VIEW_SHARE,
    band_evidence,
    branches_ok,
)
from runtime.vision.tape_color import detect_color_tape

from .fakewalk import CAM
from .synth import Scene, TapeRay, render

COLOURS = (None, ("black", "black"), ("blue", "blue"), ("yellow", "yellow"), ("red", "green"), ("black", "white"))


@pytest.mark.parametrize("name", sorted(NEGATIVES))
@pytest.mark.parametrize("seed", [0, 1])  # ~1-2 s each
def test_a_frame_without_tape_has_no_tape_and_no_junction(name, seed) -> None:
    img = negative(name, seed)
    if img is None:
        pytest.skip("OpenCV's desk photo is not in ../shared/data")
    for colors in COLOURS:
        pipe = VisionPipeline(camera_from_fov(640, 480), None, colors=colors, rates=EVERY_FRAME, markers=False)
        for k in range(3):  # the mixed scheme's geometric retries (every 0.25 s) and re-sampling on later frames
            r = pipe.process(FrameSample(0.15 * k, k, img))
            assert not r.tape.visible and r.junction is None, (name, seed, colors, k, r.tape)


def test_the_negatives_are_what_they_say() -> None:
    """They really look as named (a check on the generator, so that the test above tests something)."""
    assert negative("black-screen").mean() < 25
    assert 120 < negative("noise").mean() < 135 and negative("noise").std() > 60
    wood = negative("wood").reshape(-1, 3).mean(axis=0)
    assert wood[2] > wood[1] > wood[0]  # red > green > blue: brown-amber
    terrazzo = negative("terrazzo")
    assert len(np.unique(terrazzo.reshape(-1, 3)[::97], axis=0)) > 100  # many chip colours


def test_a_tape_beside_the_negatives_texture_is_still_seen() -> None:
    """The evidence does not refuse real tape: the straight bi-colour tape of the simulator is seen on every frame."""
    det = TapeDetector(CAM, scheme="mixed")
    for k, yaw in enumerate(np.linspace(math.pi / 2 - 0.4, math.pi / 2 + 0.4, 9)):
        img = render(CAM, Scene([TapeRay(0.05 * k - 0.2, 0.0, math.pi / 2)]), 0.0, 0.0, float(yaw))
        obs = det.detect(0.1 * k, img).tape
        assert obs.visible and obs.order_resolved
        assert abs(math.remainder(obs.angle_rad - (math.pi / 2 - yaw), 2 * math.pi)) < math.radians(2.0)


def test_single_colour_tape_is_seen_with_the_order_unresolved() -> None:
    scene = Scene([TapeRay(0.1, 0.0, math.pi / 2 + 0.3, left="black", right="black", band_width_m=0.05)])
    det = TapeDetector(CAM, "black", "black", 0.1, scheme="mixed")
    for k in range(6):
        obs = det.detect(0.1 * k, render(CAM, scene, 0.0, 0.0, math.pi / 2)).tape
        assert obs.visible and not obs.order_resolved  # one colour: the direction along it is not the stage's to say
        # the line's direction, folded to point ahead (never the order-resolved backwards of issue 18)
        assert abs(math.remainder(obs.angle_rad - 0.3, 2 * math.pi)) < math.radians(2.0)


@pytest.mark.parametrize("real, venue_default", [(0.02, 0.05), (0.1, 0.04)])
def test_the_band_evidence_measures_against_the_edges_own_width(real: float, venue_default: float) -> None:
    """A tape laid narrower or wider than the venue's default (an edge's own ``band_width_m``): against the
    default its width is out of tolerance and it is no tape; told the edge's width, it is seen."""
    img = render(CAM, Scene([TapeRay(0.05, 0.0, math.pi / 2 + 0.2, band_width_m=real)]), 0.0, 0.0, math.pi / 2)
    for told, seen in ((venue_default, False), (real, True)):
        pipe = VisionPipeline(CAM, None, rates=EVERY_FRAME, markers=False, band_width_m=venue_default)
        pipe.use_band_width(told)
        obs = [pipe.process(FrameSample(0.1 * k, k, img)).tape for k in range(3)]
        assert all(o.visible == seen for o in obs), (told, obs[-1])
    assert abs(obs[-1].band_width_m - real) < 0.25 * real


def test_the_union_moments_of_a_colour_fit_are_those_of_its_union_mask() -> None:
    """The band evidence takes the blob's moments from the colour fit's per-band ones (their sum): the
    same as the union mask's own, and not used when the two masks share pixels (their sum would count
    those twice)."""
    grid = FloorGrid(sampled_camera(CAM, COLOR_STEP, 1))
    img = render(CAM, Scene([TapeRay(0.05, 0.0, math.pi / 2 + 0.2)]), 0.0, 0.0, math.pi / 2)
    hsv = to_hsv(np.ascontiguousarray(img[::COLOR_STEP]))
    fit = detect_color_tape(0.0, hsv, grid, color_model("blue"), color_model("yellow"), 0.05)
    assert fit.observation.visible and fit.observation.order_resolved
    union = np.maximum(fit.mask_left, fit.mask_right)
    direct = grid.raw_moments((union.reshape(-1) > 0).astype(np.float32)).astype(np.float64)
    assert np.allclose(fit.union_moments(), direct, rtol=1e-5, atol=0.0)
    overlap = fit.mask_left.copy()
    overlap[fit.mask_right > 0] = 255  # the left mask covers the right band too: the sum would count it twice
    shared = detect_color_tape(0.0, hsv, grid, color_model("blue"), color_model("yellow"), 0.05,
                               masks=(overlap, fit.mask_right))
    assert shared.union_moments() is None


def test_a_junctions_branches_are_judged_as_over_the_whole_grid() -> None:
    """``branches_ok`` looks only at the floor points near the crossing: the same evidence, branch by
    branch, as over every point of the grid, for branches that are tape and branches that are not."""
    grid = FloorGrid(CAM)
    scene = Scene([TapeRay(0, -2, math.pi / 2, length_m=2.6, both_ways=False), TapeRay(0, 0.6, 0.0, both_ways=False)])
    hsv = to_hsv(render(CAM, scene, 0.0, 0.0, math.pi / 2))
    mask = np.maximum(color_mask(hsv, color_model("blue")), color_mask(hsv, color_model("yellow")))
    w = 0.1
    start = BRANCH_FROM_W * w
    min_length = min(MIN_BRANCH_LENGTH_M, MIN_BRANCH_VIEW_SHARE * grid.short_extent_m)
    for (right, fwd), angles, passing in (((0.0, 0.6), (-math.pi / 2, math.pi), 2),  # the corner's own branches
                                          ((0.0, 0.6), (0.0, math.pi / 2, -math.pi / 2, math.pi), 2),  # two are floor
                                          ((0.3, 0.4), (0.0, 1.0, 2.0), 0)):  # beside the tape: none is tape
        whole = sum(band_evidence(grid, mask, (right, fwd), a, w, (start, start + BRANCH_LENGTH_M)).ok(w, min_length)
                    for a in angles)
        junction = JunctionObservation(0.0, angles, fwd, right, 1.0)
        assert branches_ok(grid, mask, junction, w) == whole == passing


def _curved_every_piece(blob, angle_rad: float, width_m: float, nominal_width_m: float) -> bool:
    """The curved-tape test over every piece, no early answer (what ``tape_check._curved`` decides sooner)."""
    from runtime.vision.geometry import direction
    from runtime.vision.tape_check import CHUNK_W, MIN_CHUNK_SHARE, MIN_LENGTH_W, _piece_ok

    d = direction(angle_rad)
    t = blob.x * np.float32(d[0]) + blob.y * np.float32(d[1])
    t0, t1 = float(t[blob.on].min()), float(t[blob.on].max())
    if t1 - t0 < MIN_LENGTH_W * width_m:
        return False
    step = CHUNK_W * width_m
    bins = np.floor((t - t0) / step).astype(np.int64)
    n = int((t1 - t0) // step) + 1
    m = [np.bincount(bins[blob.on], w, minlength=n)[:n] for w in blob.weights]
    total = passed = 0.0
    for b in range(n):
        if float(m[0][b]) < 0.25 * step * width_m:
            continue
        total += float(m[0][b])
        sel = np.flatnonzero(bins == b)
        if _piece_ok([float(mk[b]) for mk in m], blob.x[sel], blob.y[sel], blob.area[sel], blob.on[sel], width_m,
                     nominal_width_m):
            passed += float(m[0][b])
    return total > 0 and passed >= MIN_CHUNK_SHARE * total


def test_the_curved_tape_test_answers_as_over_every_piece() -> None:
    """The curved-tape test stops once its answer is decided: the same answer as testing every piece, on
    a corner, an S-curve, a straight band, and noise and floor clutter of the tape's colours, at every
    cut direction."""
    from runtime.vision.tape_check import CUT_DIRECTIONS_DEG, _Blob, _curved

    grid = FloorGrid(sampled_camera(CAM, COLOR_STEP, 1))
    scenes = [Scene([TapeRay(0, -2, math.pi / 2, length_m=2.6, both_ways=False), TapeRay(0, 0.6, 0.0, both_ways=False)]),
              Scene([TapeRay(-0.1, -2, math.pi / 2 + 0.15, length_m=2.55, both_ways=False),
                     TapeRay(0.28, 0.52, math.pi / 2 - 0.35, both_ways=False)]),
              Scene([TapeRay(0.05, 0.0, math.pi / 2 + 0.2)])]
    masks = []
    for scene in scenes:
        hsv = to_hsv(np.ascontiguousarray(render(CAM, scene, 0.0, 0.0, math.pi / 2)[::COLOR_STEP]))
        masks.append(np.maximum(color_mask(hsv, color_model("blue")), color_mask(hsv, color_model("yellow"))))
    rng = np.random.default_rng(3)
    masks.append(np.where(rng.random(masks[0].shape) < 0.2, 255, 0).astype(np.uint8))  # noise of the colours
    clutter = masks[2].copy()
    clutter[5:60, 10:40] = 255  # a rug of the tape's colour beside it
    masks.append(clutter)
    answers = []
    for mask in masks:
        blob = _Blob(grid, mask)
        for cut in CUT_DIRECTIONS_DEG + (20.0, 70.0):
            angle = math.pi / 2 + math.radians(cut)
            early, every = _curved(blob, angle, 0.1, 0.05), _curved_every_piece(blob, angle, 0.1, 0.05)
            assert early == every, (cut, early, every)
            answers.append(every)
    assert any(answers) and not all(answers)  # both answers were tested
