"""Real-time bench machinery: exclusive stage timers, RSS slope, a few seconds of walk measured end to end."""

from __future__ import annotations

import math

import pytest

import runtime.vision.markers as markers_mod
from runtime.evaluation.bench_realtime import (
    WARMUP_S,
    StageClock,
    WalkCost,
    WalkSpec,
    _feed_all,
    _navigator,
    _produce,
    _slope_mb_per_h,
    measure_breakdown,
)


class _FakeClock:
    def __init__(self) -> None:
        self.now = 0.0

    def __call__(self) -> float:
        return self.now


def test_stage_clock_counts_each_timer_without_its_nested_ones():
    fake = _FakeClock()
    clock = StageClock(fake)

    def inner() -> None:
        fake.now += 2.0

    def shadow() -> None:
        fake.now += 5.0

    timed_inner = clock.wrap("inner", inner)

    def outer() -> str:
        fake.now += 1.0
        timed_inner()
        clock.apart(shadow)
        fake.now += 3.0
        return "done"

    assert clock.wrap("outer", outer)() == "done"
    timed_inner()
    assert clock.cpu_s == {"outer": 4.0, "inner": 4.0}
    assert clock.calls == {"outer": 1, "inner": 2}
    shares = clock.shares()
    assert [s.stage for s in shares] == ["outer", "inner"] or [s.stage for s in shares] == ["inner", "outer"]
    assert sum(s.share_pct for s in shares) == pytest.approx(100.0)
    assert shares[0].us_per_call in (4e6, 2e6)


def test_rss_slope_is_per_hour_and_skips_the_warm_up():
    samples = [(t, 100.0 + (50.0 if t < WARMUP_S else 0.0) + 0.01 * t) for t in range(60, 1200, 60)]
    assert _slope_mb_per_h(samples) == pytest.approx(36.0)
    assert math.isnan(_slope_mb_per_h([(60.0, 1.0), (WARMUP_S + 60, 2.0)]))


class _Pipe:
    """In-process stand-in for both ends of the simulator pipe."""

    def __init__(self) -> None:
        self.sent: list = []
        self.closed = False

    def send(self, msg) -> None:
        self.sent.append(msg)

    def recv(self):
        return self.sent.pop(0)

    def close(self) -> None:
        self.closed = True


def test_a_short_walk_streams_from_the_simulator_and_every_item_is_fed():
    import cv2

    from runtime.venue.graph import VenueGraph
    from runtime.venue.loader import find_venue, load_venue

    threads = cv2.getNumThreads()
    pipe, spec = _Pipe(), WalkSpec(3.0, seed=3)
    try:
        _produce(spec, pipe)  # what the simulator process sends
    finally:
        cv2.setNumThreads(threads)
    assert pipe.closed and pipe.sent[0][0] == "meta" and pipe.sent[-1][0] == "end"
    assert all(kind == "items" for kind, *_ in pipe.sent[1:-1])
    _, camera, planned_s, _distance = pipe.recv()
    venue = load_venue(find_venue(spec.venue_id))
    graph = VenueGraph(venue)
    progress: list[str] = []
    cost = _feed_all(pipe, _navigator(venue, graph, spec, camera), planned_s, progress.append)
    duration_s = cost["duration_s"]
    assert cost["complete"] and duration_s == planned_s == pytest.approx(3.0, abs=0.05)
    assert cost["imu_samples"] == pytest.approx(300, abs=3)
    assert 50 <= cost["frames"] <= 61  # 20 Hz, a few dropped
    assert cost["cpu_s"] > 0 and cost["rtf"] == pytest.approx(duration_s / cost["cpu_s"])
    assert cost["us_per_frame"] > cost["us_per_imu"] > 0
    assert cost["peak_rss_mb"] >= cost["rss_start_mb"] > 0
    assert cost["events"].get("start") == 1 and cost["poses"] > 0 and cost["sim_cpu_s"] > 0
    assert progress == []  # no whole minute walked
    WalkCost(planned_s=planned_s, distance_m=_distance, setup_cpu_s=0.1, wall_s=1.0, **cost)  # fields match


def test_breakdown_names_every_stage_and_puts_the_qr_decoder_back():
    decoder = markers_mod.decode_qr
    b = measure_breakdown(WalkSpec(2.0, seed=3))
    assert markers_mod.decode_qr is decoder
    stages = {s.stage for s in b.shares}
    for stage in ("vision: tape (mixed)", "vision: optical flow", "markers: ArUco + pose", "markers: QR",
                  "EKF (tracker updates)", "PDR (steps, heading)", "map matcher", "guidance"):
        assert stage in stages
    assert sum(s.share_pct for s in b.shares) == pytest.approx(100.0)
    assert 30 <= b.frames <= 41
    assert b.mixed_s > 0 and b.geometric_s > 0 and math.isfinite(b.mixed_ratio)
