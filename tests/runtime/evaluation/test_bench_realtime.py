"""Real-time bench machinery: RSS slope, a few seconds of walk streamed from the simulator and fed."""

from __future__ import annotations

import math

import pytest

from runtime.evaluation.bench_realtime import (
    WARMUP_S,
    WalkCost,
    WalkSpec,
    _feed_all,
    _navigator,
    _produce,
    _slope_mb_per_h,
    send_in_chunks,
)


def test_rss_slope_is_per_hour_and_skips_the_warm_up():
    samples = [(t, 100.0 + (50.0 if t < WARMUP_S else 0.0) + 0.01 * t) for t in range(60, 1200, 60)]
    assert _slope_mb_per_h(samples) == pytest.approx(36.0)
    assert math.isnan(_slope_mb_per_h([(60.0, 1.0), (WARMUP_S + 60, 2.0)]))


class _Pipe:
    """In-process stand-in for the measuring end of the simulator pipe: replies from a list, requests kept."""

    def __init__(self, replies: list) -> None:
        self.replies = list(replies)
        self.requests: list = []

    def send(self, msg) -> None:
        self.requests.append(msg)

    def recv(self):
        return self.replies.pop(0)


def test_a_short_walk_streams_from_the_simulator_in_lockstep_and_every_item_is_fed():
    import multiprocessing
    import threading

    import cv2

    from runtime.venue.graph import VenueGraph
    from runtime.venue.loader import find_venue, load_venue

    threads = cv2.getNumThreads()
    here, there = multiprocessing.Pipe(duplex=True)
    spec = WalkSpec(3.0, seed=3)
    producer = threading.Thread(target=_produce, args=(spec, there), daemon=True)  # the simulator process's part
    try:
        producer.start()
        kind, camera, planned_s, _distance = here.recv()
        assert kind == "meta"
        assert not here.poll(0.5)  # nothing is simulated before it is asked for
        venue = load_venue(find_venue(spec.venue_id))
        graph = VenueGraph(venue)
        progress: list[str] = []
        cost = _feed_all(here, _navigator(venue, graph, spec, camera), planned_s, progress.append)
        producer.join(timeout=30.0)
    finally:
        cv2.setNumThreads(threads)
    assert not producer.is_alive()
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


def test_lockstep_sends_each_chunk_only_when_asked_and_refuses_anything_else():
    from runtime.values import ImuSample

    items = [ImuSample(k / 100, 0.0, 0.0, 9.81, 0.0, 0.0, 0.0) for k in range(250)]  # 2.5 s: 3 chunks
    pipe = _Pipe([("next",)] * 3)
    with pytest.raises(IndexError):  # the 4th request (before the end) never came
        send_in_chunks(pipe, iter(items), 1.0, lockstep=True)
    assert [len(msg[1]) for msg in pipe.requests] == [100, 100, 50]
    pipe = _Pipe([("next",), ("stop",)])
    with pytest.raises(RuntimeError, match="expected a"):
        send_in_chunks(pipe, iter(items), 1.0, lockstep=True)
    assert len(pipe.requests) == 1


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
    pipe = _Pipe([("items", items), ("end", 0.5)])
    nav = _Nav()
    cost = _feed_all(pipe, nav, 0.05, None, ("exit", "cafe"))
    assert nav.goals == ["cafe", "cafe", "exit", "exit", "cafe"]
    assert cost["events"] == {"arrival": 2} and cost["complete"] and cost["imu_samples"] == 5
    assert pipe.requests == [("next",), ("next",)]  # one request before each chunk and after the last


def test_a_lockstep_chunk_carries_its_frames_in_one_buffer_and_unpacks_to_the_same_items():
    import pickle

    import numpy as np

    from runtime.evaluation.bench_realtime import fix_mmap_threshold, unpack
    from runtime.values import FrameSample, ImuSample

    rng = np.random.default_rng(5)
    frames = [FrameSample(k * 0.05, k, rng.integers(0, 256, (144, 192, 3), dtype=np.uint8)) for k in range(3)]
    items = [ImuSample(0.01, 0.0, 0.0, 9.81, 0.0, 0.0, 0.0), frames[0], frames[1], ImuSample(0.07, 0.0, 0.0, 9.81, 0.0, 0.0, 0.0), frames[2]]
    pipe = _Pipe([("next",), ("next",)])
    send_in_chunks(pipe, iter(items), 10.0, lockstep=True)
    kind, packed, blob = pickle.loads(pickle.dumps(pipe.requests[0]))  # as it crosses the pipe
    assert kind == "items" and len(blob) == 3 * 144 * 192 * 3
    got = unpack((kind, packed, blob))
    assert [type(i) for i in got] == [type(i) for i in items]
    for a, b in zip(got, items, strict=True):
        if isinstance(b, FrameSample):
            assert (a.t_s, a.index) == (b.t_s, b.index) and np.array_equal(a.image, b.image)
            assert a.image.flags.writeable and a.image.shape == (144, 192, 3)
        else:
            assert repr(a) == repr(b)  # (its magnetometer fields are NaN: no == between them)
    assert unpack(("items", items)) is items  # an unpacked message (the soak's) passes as it is
    assert fix_mmap_threshold() in (True, False)  # glibc here; elsewhere nothing is done


def test_the_runtime_alone_is_timed_on_a_walk_held_in_memory():
    import cv2

    from runtime.evaluation.bench_realtime import measure_in_memory

    threads = cv2.getNumThreads()
    progress: list[str] = []
    try:
        cost = measure_in_memory(WalkSpec(2.0, seed=3), runs=2, progress=progress.append)
    finally:
        cv2.setNumThreads(threads)
    assert len(cost.cpu_s) == 2 and min(cost.cpu_s) > 0 and len(progress) == 2
    assert cost.duration_s == pytest.approx(2.0, abs=0.05)
    assert cost.rtf == pytest.approx(cost.duration_s / min(cost.cpu_s))
    assert cost.as_dict()["rtf"] == round(cost.rtf, 2)
