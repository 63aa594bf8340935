"""Real-time bench machinery: RSS slope, a few seconds of walk recorded by the simulator, replayed and fed."""

from __future__ import annotations

import math

import pytest

from runtime.evaluation.bench_realtime import (
    WARMUP_S,
    WalkSpec,
    _feed_all,
    _slope_mb_per_h,
    measure_walk,
)


def test_rss_slope_is_per_hour_and_skips_the_warm_up():
    samples = [(t, 100.0 + (50.0 if t < WARMUP_S else 0.0) + 0.01 * t) for t in range(60, 1200, 60)]
    assert _slope_mb_per_h(samples) == pytest.approx(36.0)
    assert math.isnan(_slope_mb_per_h([(60.0, 1.0), (WARMUP_S + 60, 2.0)]))


def test_a_short_walk_is_recorded_by_a_simulator_process_then_every_item_is_fed(tmp_path, monkeypatch):
    import glob

    import cv2

    monkeypatch.setenv("TMPDIR", str(tmp_path))  # the scratch folder goes here (tempfile reads TMPDIR once ...)
    monkeypatch.setattr("tempfile.tempdir", None)  # ... so make it read it again)
    threads = cv2.getNumThreads()
    progress: list[str] = []
    try:
        cost = measure_walk(WalkSpec(3.0, seed=3), progress.append)
    finally:
        cv2.setNumThreads(threads)
    assert glob.glob(str(tmp_path / "*")) == []  # the scratch folder is gone
    assert cost.complete and cost.duration_s == cost.planned_s == pytest.approx(3.0, abs=0.05)
    assert cost.imu_samples == pytest.approx(300, abs=3)
    assert 50 <= cost.frames <= 61  # 20 Hz, a few dropped
    assert cost.cpu_s > 0 and cost.rtf == pytest.approx(cost.duration_s / cost.cpu_s)
    assert cost.us_per_frame > cost.us_per_imu > 0
    assert cost.peak_rss_mb >= cost.rss_start_mb > 0
    assert cost.events.get("start") == 1 and cost.poses > 0 and cost.sim_cpu_s > 0
    assert cost.wall_s > cost.replay_wall_s > 0 and cost.errors == 0
    assert progress == []  # no whole minute walked


def test_replays_feed_the_whole_recording_each_time_and_the_median_counts(tmp_path, monkeypatch):
    import cv2

    monkeypatch.setenv("TMPDIR", str(tmp_path))
    monkeypatch.setattr("tempfile.tempdir", None)
    threads = cv2.getNumThreads()
    try:
        once = measure_walk(WalkSpec(2.0, seed=3))
        thrice = measure_walk(WalkSpec(2.0, seed=3), replays=3)
    finally:
        cv2.setNumThreads(threads)
    assert len(once.replay_rtfs) == 1 and once.rtf == once.replay_rtfs[0]
    assert len(thrice.replay_rtfs) == 3 and thrice.complete
    assert thrice.rtf == sorted(thrice.replay_rtfs)[1]  # the median replay's CPU figures
    assert thrice.rtf == pytest.approx(thrice.duration_s / thrice.cpu_s)
    # every replay saw the whole recording (a replay that did not rewind would find it truncated)
    assert (thrice.imu_samples, thrice.frames, thrice.events) == (once.imu_samples, once.frames, once.events)
    with pytest.raises(ValueError, match="replays"):
        measure_walk(WalkSpec(2.0, seed=3), replays=0)


def test_each_arrival_starts_guidance_to_the_next_destination():
    from runtime.guidance.engine import GuidanceEngine
    from runtime.values import GuidanceEvent, ImuSample
    from runtime.venue.graph import VenueGraph
    from runtime.venue.loader import find_venue, load_venue

    graph = VenueGraph(load_venue(find_venue("demo-museum")))

    class _Nav:  # arrives on the 2nd and the 4th item
        def __init__(self) -> None:
            self.track: list = []
            self.track_dropped = 0  # as Navigator: records its bounded track let go
            self.engine = GuidanceEngine(graph, "cafe")
            self.goals: list[str] = []

        def feed(self, item):
            self.goals.append(self.engine.destination.id)
            return [GuidanceEvent(item.t_s, "arrival", "")] if round(item.t_s * 100) in (2, 4) else []

    items = [ImuSample(k / 100, 0.0, 0.0, 9.81, 0.0, 0.0, 0.0) for k in range(1, 6)]
    nav = _Nav()
    cost = _feed_all(iter([("items", items[:3]), ("items", items[3:]), ("end", 0.5)]), nav, 0.05, None,
                     ("exit", "cafe"))
    assert nav.goals == ["cafe", "cafe", "exit", "exit", "cafe"]
    assert cost["events"] == {"arrival": 2} and cost["complete"] and cost["imu_samples"] == 5
    assert cost["sim_cpu_s"] == 0.5


def test_messages_that_end_without_their_end_message_are_an_error():
    from runtime.values import ImuSample

    class _Nav:
        def __init__(self) -> None:
            self.track: list = []
            self.track_dropped = 0

        def feed(self, item):
            return []

    items = [ImuSample(k / 100, 0.0, 0.0, 9.81, 0.0, 0.0, 0.0) for k in range(1, 6)]
    with pytest.raises(RuntimeError, match="without an 'end' message"):
        _feed_all(iter([("items", items)]), _Nav(), 0.05, None)
