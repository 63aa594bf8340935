"""Vision evaluation and pipeline on a small simulated walk rendered by the exact test renderer."""

from __future__ import annotations

import math

import cv2
import pytest

from runtime.errors import UsageError
from runtime.values import FrameSample
from runtime.venue.model import Edge, Node, Venue
from runtime.vision.evaluate import evaluate_vision
from runtime.vision.pipeline import VisionPipeline
from runtime.vision.rates import EVERY_FRAME
from runtime.vision.tape import TapeDetector
from runtime.vision.truth import FrameTruth, TapeTruth

from .fakewalk import CAM, VENUE, FakeSimulation
from .synth import FloorMarker, Scene, TapeRay, render


def test_truth_of_a_straight_tape_frame() -> None:
    tt = TapeTruth(VENUE, "blue", "yellow")
    true = tt.at(CAM, FrameTruth(0.0, 0.1, 2.0, math.pi / 2 + 0.2, math.radians(20.0), 0.0, 1.1))
    assert true.in_view and true.straight
    assert true.angle_rad == pytest.approx(-0.2) and true.offset_m == pytest.approx(-0.1, abs=0.006)
    away = tt.at(CAM, FrameTruth(0.0, 5.0, 2.0, math.pi / 2, math.radians(20.0), 0.0, 1.1))
    assert not away.in_view


def test_evaluation_scores_every_scheme_and_the_flow() -> None:
    scores = evaluate_vision(FakeSimulation(), VENUE)
    assert scores.frames == 40
    assert [(s.scheme, s.attitude) for s in scores.schemes] == [
        (a, b) for a in ("color", "geometric", "mixed") for b in ("nominal", "true")
    ]
    for name, att in (("color", "nominal"), ("mixed", "nominal"), ("color", "true")):
        s = scores.scheme(name, att)
        assert s.in_view == 40 and s.detection_rate == 1.0 and s.straight == 40
        assert abs(s.heading_mean_deg) < 1.0 and s.heading_std_deg < 1.0
        assert s.offset_rms_m < 0.012 and s.gross_errors == 0 and not s.misses()
    assert scores.scheme("geometric").detection_rate > 0.8
    assert scores.scheme("color", "true").offset_rms_m < scores.scheme("color").offset_rms_m + 0.002
    m = scores.markers
    assert m.fixes >= 5 and m.unknown == 0 and m.pos_median_m < 0.02 and m.within_2sigma >= 0.8
    f = scores.flow
    assert f.measured == 39 and f.scored >= 30
    assert abs(f.speed_mean_err_mps) < 0.1 and f.speed_rms_err_mps < 0.25


def test_a_wrong_scheme_name_is_a_usage_error() -> None:
    with pytest.raises(UsageError):
        evaluate_vision(FakeSimulation(2), VENUE, "hough")


def test_pipeline_runs_tape_flow_and_markers_per_frame() -> None:
    full = CAM.scaled(640, 480)
    pipe = VisionPipeline(full, VENUE, rates=EVERY_FRAME)
    assert pipe.camera.width == 192 and pipe.camera.height == 144
    bitmap = cv2.aruco.generateImageMarker(cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_4X4_50), 4, 120)
    tape = TapeRay(0.0, 0.0, math.pi / 2, length_m=12.0, both_ways=False)
    scene = Scene([tape], [FloorMarker(bitmap, 0.3, 2.4, math.pi / 2, 0.15)])
    results = []
    for k in range(3):
        img = render(full, scene, 0.0, 1.8 + 0.05 * k, math.pi / 2, ss=1)
        results.append(pipe.process(FrameSample(k * 0.05, k, img)))
    first, last = results[0], results[-1]
    assert first.flow is None and last.flow is not None and last.flow.valid
    assert abs(last.flow.fwd_m - 0.05) < 0.005
    assert last.tape.visible and abs(last.tape.angle_rad) < 0.02
    assert len(last.fixes) == 1 and abs(last.fixes[0].y_m - 1.9) < 0.02 and not last.unknown
    assert abs(last.fixes[0].x_m) < 0.02 and abs(math.remainder(last.fixes[0].heading_rad - math.pi / 2, 2 * math.pi)) < 0.02
    assert abs(last.flow_scale_ratio - 1.0) < 0.15
    broken = pipe.process(FrameSample(0.2, 3, None))
    assert not broken.tape.visible and broken.flow is None and broken.fixes == ()


def test_truth_knows_where_the_tape_bends() -> None:
    venue = Venue(
        id="ell", name="ell",
        nodes=(Node("a", 0.0, 0.0, "end"), Node("b", 0.0, 2.0, "corner"), Node("c", 2.0, 2.0, "end")),
        edges=(Edge("ab", "a", "b"), Edge("bc", "b", "c")),
    )
    tt = TapeTruth(venue, "blue", "yellow")
    ft = FrameTruth(0.0, 0.0, 1.45, math.pi / 2, math.radians(20.0), 0.0, 1.1)
    right, fwd = tt.bend_in_view(CAM, ft)
    assert right == pytest.approx(0.0, abs=1e-9) and fwd == pytest.approx(0.55)
    view = tt.at(CAM, ft)
    assert view.in_view and not view.straight
    assert tt.bend_in_view(CAM, FrameTruth(0.0, 0.0, 0.2, math.pi / 2, math.radians(20.0), 0.0, 1.1)) is None
    scene = Scene([TapeRay(0, 0, math.pi / 2, length_m=2.0, both_ways=False), TapeRay(0, 2, 0.0, both_ways=False)])
    res = TapeDetector(CAM, scheme="mixed").detect(0.0, render(CAM, scene, 0.0, 1.45, math.pi / 2))
    assert res.junction is not None and math.hypot(res.junction.right_m - right, res.junction.fwd_m - fwd) < 0.05
