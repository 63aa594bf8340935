"""Stage rates while the phone is held still: tape and flow slow down, full rate from the first moving frame."""

from __future__ import annotations

import math

import pytest

from runtime.values import FrameSample
from runtime.vision import markers as markers_mod
from runtime.vision.pipeline import VisionPipeline
from runtime.vision.rates import EVERY_FRAME, REALTIME, VisionRates

from .fakewalk import CAM, VENUE
from .synth import Scene, TapeRay, render

FULL = CAM.scaled(640, 480)
TAPE = TapeRay(0.0, 0.0, math.pi / 2, length_m=12.0, both_ways=False)
FRAME_S = 0.05  # [s] 20 Hz stream
ONSET = 20  # first frame that is not still (t = 1.0 s), and the first that moves


def _y_m(k: int) -> float:
    """Standing at 1.8 m until the onset, then walking north at 1 m/s (5 cm a frame)."""
    return 1.8 + 0.05 * max(k - ONSET + 1, 0)


def _walk(pipe: VisionPipeline, n: int = 30):
    out = []
    for k in range(n):
        img = render(FULL, Scene([TAPE], []), 0.0, _y_m(k), math.pi / 2, ss=1)
        out.append(pipe.process(FrameSample(k * FRAME_S, k, img), still=k < ONSET))
    return out


def test_tape_and_flow_run_at_the_still_rates_and_at_full_rate_from_the_first_moving_frame() -> None:
    results = _walk(VisionPipeline(FULL, VENUE, markers=False))
    tape_k = [k for k, r in enumerate(results) if r.tape_fresh]
    flow_k = [k for k, r in enumerate(results) if r.flow is not None]
    assert tape_k[:3] == [0, 9, 18]  # 2 Hz: the first 10 Hz tick 0.45 s after the last pass
    assert flow_k[:2] == [9, 18]
    assert flow_k[2:] == [20, 22, 24, 26, 28]  # 10 Hz again at once
    # the tape too, for a new steady run (the sightings made standing do not count), then at the steady rate
    assert tape_k[3:] == [20, 22, 24, 28]
    onset = results[20].flow  # the pair across the stillness' end: 0.1 s long, the motion since frame 18
    assert onset.valid and onset.dt_s == pytest.approx(0.1)
    assert onset.fwd_m == pytest.approx(_y_m(20) - _y_m(18), abs=0.01)
    slow = results[18].flow  # a still stretch's pair spans 0.45 s and measures the stand
    assert slow.valid and slow.dt_s == pytest.approx(0.45) and math.hypot(slow.fwd_m, slow.right_m) < 0.01
    assert all(r.tape.visible for r in results)


def test_a_still_stretch_pair_measures_what_moved_over_it() -> None:
    """Told still while the view moves (a late hint), the long pair still measures the whole motion."""
    pipe = VisionPipeline(FULL, VENUE, markers=False)
    flows = []
    for k in range(10):
        img = render(FULL, Scene([TAPE], []), 0.0, 1.8 + 0.01 * k, math.pi / 2, ss=1)
        flows.append(pipe.process(FrameSample(k * FRAME_S, k, img), still=True).flow)
    (pair,) = [f for f in flows if f is not None]
    assert pair.dt_s == pytest.approx(0.45) and pair.fwd_m == pytest.approx(0.09, abs=0.01)


def test_not_known_or_every_frame_keeps_the_full_rates() -> None:
    for still in (None, False):
        pipe = VisionPipeline(FULL, VENUE, markers=False)
        img = render(FULL, Scene([TAPE], []), 0.0, 1.8, math.pi / 2, ss=1)
        fresh = [pipe.process(FrameSample(k * FRAME_S, k, img), still=still).tape_fresh for k in range(6)]
        assert fresh == [True, False] * 3
    every = VisionPipeline(FULL, VENUE, markers=False, rates=EVERY_FRAME)
    img = render(FULL, Scene([TAPE], []), 0.0, 1.8, math.pi / 2, ss=1)
    assert all(every.process(FrameSample(k * FRAME_S, k, img), still=True).tape_fresh for k in range(4))
    assert REALTIME.still_tape_hz == 2.0 and REALTIME.still_flow_hz == 2.0
    with pytest.raises(ValueError):
        VisionRates(still_tape_hz=0.0)
    with pytest.raises(ValueError):
        VisionRates(still_flow_hz=-1.0)


def test_the_end_of_stillness_counts_as_motion_for_the_markers_still_view() -> None:
    pipe = VisionPipeline(FULL, VENUE)
    calls: list[float] = []
    pipe.markers.detect = lambda t_s, image, attitude=None: calls.append(t_s) or markers_mod.MarkerResult()
    img = render(FULL, Scene([TAPE], []), 0.0, 1.8, math.pi / 2, ss=1)
    for k in range(60):  # the view never moves; the IMU says still for 1.5 s, then not
        pipe.process(FrameSample(k * FRAME_S, k, img), still=k < 30)
    # an empty standing view: 1 Hz; the first tick after the IMU's onset passes, then 1 Hz again
    assert calls == pytest.approx([0.0, 1.0, 1.6, 2.6])
