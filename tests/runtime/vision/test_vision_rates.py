"""Stage rates: which frames run which vision stage, the stale tape on skipped frames, the QR gate."""

from __future__ import annotations

import math

import cv2
import numpy as np
import pytest

from runtime.camera import CameraModel
from runtime.values import FrameSample, MarkerDetection
from runtime.venue.model import Landmark, Venue
from runtime.vision import markers as markers_mod
from runtime.vision.markers import MarkerLocator
from runtime.vision.pipeline import VisionPipeline
from runtime.vision.qr import qr_finder_triple
from runtime.vision.rates import EVERY_FRAME, REALTIME, StageClock, VisionRates

from .fakewalk import CAM, VENUE
from .synth import FloorMarker, Scene, TapeRay, render

FULL = CameraModel().scaled(640, 480)


def _qr_bitmap(payload: str, side_px: int = 210) -> np.ndarray:
    qr = cv2.QRCodeEncoder.create().encode(payload)
    (r0, c0), (r1, c1) = np.argwhere(qr == 0).min(0), np.argwhere(qr == 0).max(0)
    return cv2.resize(qr[r0 : r1 + 1, c0 : c1 + 1], (side_px, side_px), interpolation=cv2.INTER_NEAREST)


def _venue(*landmarks: Landmark) -> Venue:
    return Venue(id="v", name="v", nodes=VENUE.nodes, edges=VENUE.edges, landmarks=tuple(landmarks))


def test_stage_clock_runs_every_other_frame_at_half_the_frame_rate() -> None:
    clock = StageClock(10.0)
    times = [k * 0.05 + (0.002 if k % 3 == 0 else -0.002) for k in range(12)]  # jittered 20 Hz
    ran = [k for k, t in enumerate(times) if clock.due(t)]
    assert ran == [0, 2, 4, 6, 8, 10]
    assert clock.due(0.0)  # time went backwards: a new recording starts over
    every = StageClock(math.inf)
    assert all(every.due(t) for t in (0.0, 0.0, 0.01))


def test_rates_must_be_positive() -> None:
    with pytest.raises(ValueError):
        VisionRates(tape_hz=0.0)
    with pytest.raises(ValueError):
        VisionRates(qr_period_s=-1.0)
    with pytest.raises(ValueError):
        VisionRates(still_view_m=-0.01)


def test_realtime_rates_run_tape_and_flow_at_10_hz_and_markers_at_5() -> None:
    assert REALTIME.flow_hz == 10.0 and REALTIME.tape_hz == 10.0 and REALTIME.markers_hz == 5.0


def test_pipeline_skips_stages_and_repeats_the_last_tape() -> None:
    full = CAM.scaled(640, 480)
    # (steady_tape_hz as tape_hz: the straight walk would slow the tape after 3 sightings, test_vision_rates_steady)
    pipe = VisionPipeline(full, VENUE, rates=VisionRates(tape_hz=10.0, flow_hz=10.0, steady_tape_hz=10.0))
    tape = TapeRay(0.0, 0.0, math.pi / 2, length_m=12.0, both_ways=False)
    results = []
    for k in range(9):
        img = render(full, Scene([tape], []), 0.0, 1.8 + 0.05 * k, math.pi / 2, ss=1)
        results.append(pipe.process(FrameSample(k * 0.05, k, img)))
    fresh = [r.tape_fresh for r in results]
    assert fresh == [True, False] * 4 + [True]
    for k in range(1, 9, 2):  # a skipped frame carries the previous frame's observation, unchanged
        assert results[k].tape is results[k - 1].tape and results[k].junction is None
    assert all(r.tape.visible for r in results)
    flows = [r.flow for r in results]
    assert all(f is None for f in flows[1::2]) and all(f is not None and f.valid for f in flows[2::2])
    assert abs(flows[2].dt_s - 0.1) < 1e-9 and abs(flows[2].fwd_m - 0.10) < 0.01  # two frames of 5 cm
    broken = pipe.process(FrameSample(0.45, 9, None))  # an unusable frame is never stale
    assert broken.tape_fresh and not broken.tape.visible


def test_markers_at_five_hertz() -> None:
    pipe = VisionPipeline(FULL, VENUE, rates=REALTIME)
    calls = []
    pipe.markers.detect = lambda t_s, image, attitude=None: calls.append(t_s) or markers_mod.MarkerResult()
    img = np.full((480, 640, 3), 128, np.uint8)
    img[::7] = 30
    for k in range(10):
        pipe.process(FrameSample(k * 0.05, k, img))
    assert calls == pytest.approx([0.0, 0.2, 0.4])
    every = VisionPipeline(FULL, VENUE, rates=EVERY_FRAME)
    assert every.markers.qr_gate is False


def test_finder_triple_of_a_real_code_and_not_of_a_grid_of_squares() -> None:
    det = cv2.aruco.ArucoDetector(cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_4X4_50))
    code = np.full((300, 300), 255, np.uint8)
    code[45:255, 45:255] = _qr_bitmap("arianna:demo/entrance")
    assert qr_finder_triple(det.detectMarkers(code)[2])
    assert qr_finder_triple(det.detectMarkers(code)[2], code)  # its finders look like finders
    tiles = render(FULL, Scene([], []), 0.0, 0.0, math.pi / 2, ss=1)
    gray = cv2.cvtColor(tiles, cv2.COLOR_BGR2GRAY)
    rejected = det.detectMarkers(gray)[2]
    assert len(rejected) >= 3 and not qr_finder_triple(rejected, gray)  # tiles are light in the middle
    square = np.array([[0, 0], [10, 0], [10, 10], [0, 10]], np.float64)
    row = [square + (40 * k, 0) for k in range(5)]  # squares in a line: no L
    assert not qr_finder_triple(row)
    far = [square, square + (40, 0), square + (0, 1200)]  # an L far too long for its squares
    assert not qr_finder_triple(far)
    assert qr_finder_triple([square, square + (40, 0), square + (0, 40)])
    assert not qr_finder_triple([square, square + (40, 0)])
    grid = [square + (40 * a, 40 * b) for a in range(2) for b in range(2)]  # four tiles: the L's corner is taken
    assert not qr_finder_triple(grid)


def test_gated_locator_decodes_a_qr_code_and_skips_a_plain_floor(monkeypatch) -> None:
    payload = "arianna:demo/entrance"
    lm = Landmark("q1", "qr", 0.05, 0.75, 120.0, 0.2, payload=payload)
    scene = Scene([], [FloorMarker(_qr_bitmap(payload), lm.x_m, lm.y_m, math.radians(lm.orientation_deg), lm.size_m)])
    img = render(FULL, scene, 0.0, 0.0, math.pi / 2 + 0.2, ss=1)
    loc = MarkerLocator(FULL, _venue(lm), qr_gate=True)
    (fix,) = loc.detect(0.0, img).fixes
    assert math.hypot(fix.x_m, fix.y_m) < 0.04 and loc.qr_attempts == 1
    tried = []
    monkeypatch.setattr(markers_mod, "decode_qr", lambda gray, thorough=False: tried.append(1) or [])
    floor = render(FULL, Scene([], []), 0.0, 0.0, math.pi / 2, ss=1)  # a tiled floor: its tiles are square candidates
    assert loc.detect(0.1, floor).detections == () and tried == []
    periodic = MarkerLocator(FULL, _venue(lm), qr_gate=True, qr_period_s=1.0)
    periodic.detect(0.0, floor)  # the first attempt is due at once
    periodic.detect(0.5, floor)
    periodic.detect(1.2, floor)
    assert len(tried) == 2


def _marker_calls(pipe: VisionPipeline, hints, frame_s: float = 0.05) -> list[float]:
    """Times of the marker passes over a 20 Hz stream with one hint per frame."""
    calls: list[float] = []
    pipe.markers.detect = lambda t_s, image, attitude=None: calls.append(t_s) or markers_mod.MarkerResult()
    img = np.full((480, 640, 3), 128, np.uint8)
    img[::7] = 30
    for k, near in enumerate(hints):
        pipe.process(FrameSample(k * frame_s, k, img), markers_near=near)
    return calls


def test_markers_slow_to_the_background_rate_where_no_landmark_can_be_in_view() -> None:
    assert _marker_calls(VisionPipeline(FULL, VENUE), [False] * 50) == pytest.approx([0.0, 1.0, 2.0])
    assert _marker_calls(VisionPipeline(FULL, VENUE), [None] * 10) == pytest.approx([0.0, 0.2, 0.4])
    # near for the first 0.5 s: the 5 Hz passes, then the next background pass 1 s after the last one
    hints = [True] * 10 + [False] * 40
    assert _marker_calls(VisionPipeline(FULL, VENUE), hints) == pytest.approx([0.0, 0.2, 0.4, 1.4, 2.4])
    # far, then near again: the 5 Hz ticks come back at once, on the same frames as without a hint
    hints = [False] * 12 + [True] * 8
    assert _marker_calls(VisionPipeline(FULL, VENUE), hints) == pytest.approx([0.0, 0.6, 0.8])
    every = VisionPipeline(FULL, VENUE, rates=EVERY_FRAME)
    assert len(_marker_calls(every, [False] * 6)) == 6
    with pytest.raises(ValueError):
        VisionRates(markers_far_hz=0.0)


def test_a_frame_no_stage_is_due_on_is_not_prepared(monkeypatch) -> None:
    from runtime.vision import pipeline as pipeline_mod

    prepared = []
    real = pipeline_mod.prepare_frame
    monkeypatch.setattr(pipeline_mod, "prepare_frame", lambda img, w, h: prepared.append(1) or real(img, w, h))
    pipe = VisionPipeline(FULL, VENUE, markers=False, rates=VisionRates(steady_tape_hz=10.0))  # (not slowed when steady)
    tape = TapeRay(0.0, 0.0, math.pi / 2, length_m=12.0, both_ways=False)
    img = render(FULL, Scene([tape], []), 0.0, 1.8, math.pi / 2, ss=1)
    for k in range(6):
        pipe.process(FrameSample(k * 0.05, k, img))
    assert len(prepared) == 3  # tape and flow at 10 Hz: every second frame
    # a blank image on a frame no stage is due on is found on the next prepared frame, and resets the flow there
    blank = np.zeros_like(img)
    assert pipe.process(FrameSample(0.30, 6, img)).tape_fresh  # due: prepared
    stale = pipe.process(FrameSample(0.35, 7, blank))
    assert not stale.tape_fresh and stale.tape.visible
    found = pipe.process(FrameSample(0.40, 8, blank))
    assert found.tape_fresh and not found.tape.visible and found.flow is None
    again = pipe.process(FrameSample(0.50, 9, img))
    assert again.flow is None  # the flow starts over after the blank frame: no pair across it
    assert pipe.process(FrameSample(0.60, 10, img)).flow is not None


def test_markers_slow_down_while_an_empty_view_stands_still() -> None:
    pipe = VisionPipeline(FULL, VENUE)
    calls: list[float] = []
    pipe.markers.detect = lambda t_s, image, attitude=None: calls.append(t_s) or markers_mod.MarkerResult()
    tape = TapeRay(0.0, 0.0, math.pi / 2, length_m=12.0, both_ways=False)
    flows = []
    for k in range(50):  # standing for 1.5 s, then walking north at 1 m/s
        y_m = 1.8 + 0.05 * max(k - 29, 0)
        img = render(FULL, Scene([tape], []), 0.0, y_m, math.pi / 2, ss=1)
        r = pipe.process(FrameSample(k * 0.05, k, img))
        flows.append(r.flow)
    assert all(f.valid and math.hypot(f.fwd_m, f.right_m) < 0.01 for f in flows[2:29:2])  # the flow sees the stand
    assert calls == pytest.approx([0.0, 1.0, 1.6, 1.8, 2.0, 2.2, 2.4])
    # a frame the flow cannot pair counts as motion: the next tick passes
    calls.clear()
    still = VisionPipeline(FULL, VENUE)
    still.markers.detect = lambda t_s, image, attitude=None: calls.append(t_s) or markers_mod.MarkerResult()
    img = render(FULL, Scene([tape], []), 0.0, 1.8, math.pi / 2, ss=1)
    for k in range(10):
        still.process(FrameSample(k * 0.05, k, None if k == 5 else img))
    assert calls == pytest.approx([0.0, 0.4])
    # standing with a marker in view: its fixes keep coming at 5 Hz
    calls.clear()
    seen = VisionPipeline(FULL, VENUE)
    found = markers_mod.MarkerResult(detections=(MarkerDetection(0.0, "aruco", "DICT_4X4_50", 4, "", ((0.0, 0.0),) * 4),))
    seen.markers.detect = lambda t_s, image, attitude=None: calls.append(t_s) or found
    for k in range(10):
        seen.process(FrameSample(k * 0.05, k, img))
    assert calls == pytest.approx([0.0, 0.2, 0.4])
    never = VisionPipeline(FULL, VENUE, rates=VisionRates(still_view_m=0.0))
    never.markers.detect = lambda t_s, image, attitude=None: calls.append(t_s) or markers_mod.MarkerResult()
    calls.clear()
    for k in range(10):
        never.process(FrameSample(k * 0.05, k, img))
    assert calls == pytest.approx([0.0, 0.2, 0.4])
