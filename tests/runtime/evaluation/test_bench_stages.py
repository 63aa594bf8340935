"""Table-1 machinery on tiny inputs: complete rows, sane figures, the vision bench's clock put back."""

from __future__ import annotations

import math
import time

import numpy as np
import pytest

import runtime.vision.bench as vision_bench
import runtime.vision.tape as tape_mod
from runtime.evaluation.bench_stages import (
    COLOR_PART_PREFIX,
    StageCost,
    color_runtime_parts,
    color_runtime_s,
    filter_rows,
    marker_rows,
    matcher_rows,
    mixed_ratio,
    sample_frames,
    stage_rows,
    time_passes,
    vision_rows,
)


@pytest.fixture(scope="module")
def small_frames():
    return sample_frames(192, 144, n_frames=5, seed=3)


def _sane(rows: list[StageCost]) -> None:
    for r in rows:
        assert math.isfinite(r.median_s) and r.median_s > 0, r
        assert 0 < r.best_s <= r.median_s, r
        assert r.calls >= 1 and r.passes >= 1


def test_time_passes_calls_every_item_once_per_pass():
    calls = []
    fake = iter(range(0, 1000, 5))  # each clock reading 5 s later than the previous one
    per_call = time_passes(calls.append, 4, 3, clock=lambda: float(next(fake)))
    assert calls == [0, 1, 2, 3] * 3
    assert per_call == [5 / 4] * 3


def test_frames_are_the_simulators_and_include_the_markers_passed(small_frames):
    assert len(small_frames.images) >= 5
    assert all(i.shape == (144, 192, 3) and i.dtype == np.uint8 for i in small_frames.images)
    assert small_frames.markers_in_view >= 2  # the walk starts on the entrance QR and passes the hall marker
    assert len({i.tobytes() for i in small_frames.images}) == len(small_frames.images)


def test_vision_rows_cover_table1_at_the_working_size_and_restore_the_clock(small_frames):
    rows = vision_rows(small_frames, passes=2)
    names = {r.stage for r in rows}
    for stage in ("Gaussian smoothing", "Canny", "Hough", "HSV thresholding (2 colours)", "blob moments",
                  "geometric scheme", "mixed scheme (per frame)", "optical flow"):
        assert stage in names
    assert {r.size for r in rows} == {"192x144"} and all(r.passes == 2 for r in rows)
    _sane(rows)
    assert vision_bench.time is time
    assert 0 < mixed_ratio(rows) < 10
    assert 0 < color_runtime_s(rows) < 1  # the colour scheme as the runtime runs it (issue 18's target)


def test_the_colour_scheme_as_run_is_split_into_its_parts_and_the_timers_are_put_back(small_frames):
    fit, evidence = tape_mod.detect_color_tape, tape_mod.tape_ok
    rows = color_runtime_parts(small_frames, passes=2)
    assert tape_mod.detect_color_tape is fit and tape_mod.tape_ok is evidence
    names = {r.stage.removeprefix(COLOR_PART_PREFIX) for r in rows}
    assert all(r.stage.startswith(COLOR_PART_PREFIX) for r in rows)
    # every frame is colour-fitted and the detector's own code runs around it; the frames have tape in view
    assert {"colour fit (masks, moments, line)", "band evidence (no false tape)",
            "the detector's own code around these"} <= names
    assert {r.size for r in rows} == {"192x144"} and all(r.passes == 2 for r in rows)
    _sane(rows)


def test_stage_marker_filter_and_matcher_rows(small_frames):
    rows = stage_rows(small_frames, 1) + marker_rows(small_frames, 1) + filter_rows(1, n_calls=5)
    rows += matcher_rows(small_frames, 2, n_calls=10)
    names = [r.stage for r in rows]
    assert "markers: ArUco (+ pose)" in names and "markers: QR" in names
    assert {"EKF predict (step)", "EKF update (heading, 1-D)", "EKF update (marker, 3-D)"} <= set(names)
    assert rows[-1].stage.startswith("map matching") and rows[-1].passes == 2 and rows[-1].calls == 10
    assert {r.size for r in rows} == {"192x144", "-"}
    _sane(rows)


def test_mixed_ratio_is_mixed_over_geometric_at_the_working_size():
    rows = [StageCost("mixed scheme (per frame)", "192x144", 2e-4, 1e-4, 20, 3),
            StageCost("geometric scheme", "192x144", 1e-3, 1e-3, 20, 3),
            StageCost("geometric scheme", "640x480", 9.0, 9.0, 20, 3)]
    assert mixed_ratio(rows) == pytest.approx(0.2)
    assert math.isnan(mixed_ratio(rows[1:]))
