"""The mixed scheme's geometric pass: every period, a longer one while the colour fit is confident."""

from __future__ import annotations

import math

import pytest

import runtime.vision.tape as tape_mod
from runtime.camera import CameraModel
from runtime.vision.colors import ColorModel, HsvInterval
from runtime.vision.tape import CONFIDENT_PERIOD_FACTOR, TapeDetector

from .synth import Scene, TapeRay, render

CAM = CameraModel()
STRAIGHT = Scene([TapeRay(0.0, 0.0, math.pi / 2)])
CORNER = Scene([TapeRay(0, -2, math.pi / 2, length_m=2.6, both_ways=False), TapeRay(0, 0.6, 0.0, both_ways=False)])


@pytest.fixture
def geometric_times(monkeypatch) -> list[float]:
    """Frame times at which the mixed detector ran its geometric pass (region-first counts once)."""
    times: list[float] = []
    real = tape_mod.detect_geometric_tape

    def counted(t_s, *args, **kwargs):
        if not times or times[-1] != t_s:
            times.append(t_s)
        return real(t_s, *args, **kwargs)

    monkeypatch.setattr(tape_mod, "detect_geometric_tape", counted)
    return times


def _walk(scene: Scene, times_s: list[float]) -> list:
    det = TapeDetector(CAM, scheme="mixed", resample_period_s=1.0)
    img = render(CAM, scene, 0.02, 0.0, math.pi / 2 + 0.1)
    return [det.detect(t, img) for t in times_s]


def test_a_confident_straight_tape_waits_the_longer_period(geometric_times) -> None:
    times = [0.0, 1.05, 2.05, CONFIDENT_PERIOD_FACTOR - 0.05, CONFIDENT_PERIOD_FACTOR + 0.05]
    results = _walk(STRAIGHT, times)
    assert all(r.tape.visible and r.tape.order_resolved and r.tape.confidence >= tape_mod.MIN_CONFIDENT
               for r in results)
    assert geometric_times == [0.0, CONFIDENT_PERIOD_FACTOR + 0.05]


def test_a_colour_fit_that_is_not_one_straight_tape_keeps_the_one_second_period(geometric_times) -> None:
    results = _walk(CORNER, [0.0, 0.5, 1.05, 2.1])
    assert all(r.tape.visible for r in results)
    assert geometric_times == [0.0, 1.05, 2.1]


def test_walking_into_a_shadow_brings_the_geometric_pass_back_at_once(geometric_times) -> None:
    # confident in the light (no pass at 1.05 s); then the whole view in deep shadow: the lit boxes
    # see no confident tape, so the pass runs on that frame (not 3 s after the last) and re-samples
    det = TapeDetector(CAM, scheme="mixed", resample_period_s=1.0)
    lit = render(CAM, STRAIGHT, 0.03, 0.0, math.pi / 2)
    deep = render(CAM, Scene([TapeRay(0.0, 0.0, math.pi / 2)], shadow_y_above=-5.0, shadow_gain=0.22),
                  0.03, 0.0, math.pi / 2)
    det.detect(0.0, lit)
    assert det.detect(1.05, lit).tape.confidence >= tape_mod.MIN_CONFIDENT
    res = det.detect(1.5, deep)
    assert geometric_times == [0.0, 1.5]
    assert res.resampled and res.tape.visible and res.tape.order_resolved
    later = det.detect(1.6, deep)
    assert later.tape.visible and abs(later.tape.offset_m - (-0.03)) < 0.01


def test_a_fit_with_the_default_boxes_fallen_back_to_keeps_the_one_second_period(geometric_times) -> None:
    # re-sampled boxes that no longer see the tape (the light changed): the default boxes see it
    # confidently, but the current boxes are what the pass must refresh
    det = TapeDetector(CAM, scheme="mixed", resample_period_s=1.0)
    img = render(CAM, STRAIGHT, 0.02, 0.0, math.pi / 2 + 0.1)
    det.detect(0.0, img)
    blind = HsvInterval(60, 70, 200, 255, 200, 255)  # green: neither band
    det.models = (ColorModel("blue", (blind,), resampled=True), ColorModel("yellow", (blind,), resampled=True))
    res = det.detect(1.05, img)
    assert geometric_times == [0.0, 1.05]
    assert res.resampled and res.tape.visible and res.tape.confidence >= tape_mod.MIN_CONFIDENT
    assert all(blind not in m.intervals for m in det.models)


def test_light_the_boxes_miss_gets_the_pass_at_once_deep_in_the_long_wait(geometric_times) -> None:
    # the long wait costs nothing when the light changes: a dimmer view the boxes still see whole
    # needs no pass, and one they miss shows as an unconfident fit and gets the pass on that frame
    det = TapeDetector(CAM, scheme="mixed", resample_period_s=1.0)
    scene = Scene([TapeRay(0.0, 0.0, math.pi / 2)])
    lit = render(CAM, scene, 0.03, 0.0, math.pi / 2)
    dimmer = render(CAM, Scene(scene.tapes, shadow_y_above=-5.0, shadow_gain=0.5), 0.03, 0.0, math.pi / 2)
    deep = render(CAM, Scene(scene.tapes, shadow_y_above=-5.0, shadow_gain=0.22), 0.03, 0.0, math.pi / 2)
    for t_s in (0.0, 1.0, 2.0, 3.0, 4.0):
        assert det.detect(t_s, lit).tape.confidence >= tape_mod.MIN_CONFIDENT
    assert det.detect(5.0, dimmer).tape.confidence >= tape_mod.MIN_CONFIDENT
    res = det.detect(5.5, deep)
    assert geometric_times == [0.0, 5.5]
    assert res.resampled and res.tape.confidence >= tape_mod.MIN_CONFIDENT
