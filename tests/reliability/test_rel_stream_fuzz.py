"""The navigator takes whatever a broken phone delivers without crashing or publishing a NaN pose (issue 9).

A short synthetic walk-in-place stream (IMU at 100 Hz with a step rhythm, gray frames at 20 Hz) gets
garbage spliced in: NaN/inf/huge readings, repeated, reversed, NaN and far-future timestamps,
frames of the wrong size, dtype, channels or none at all. The navigator must keep running and
every pose it reports must be finite.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, Phase, given, settings
from hypothesis import strategies as st

from runtime.camera import CameraModel
from runtime.nav.navigator import Navigator
from runtime.values import FrameSample, ImuSample
from runtime.venue.graph import VenueGraph
from runtime.venue.loader import find_venue, load_venue

VENUE = load_venue(find_venue("demo-museum"))
GRAPH = VenueGraph(VENUE)
CAMERA = CameraModel().scaled(192, 144)
GRAY = np.full((144, 192, 3), 128, np.uint8)


def _clean(duration_s: float = 4.0) -> list:
    items: list = []
    for k in range(int(duration_s * 100)):
        t = k / 100.0
        bob = 2.0 * math.sin(2 * math.pi * 1.8 * t) if t > 1.0 else 0.0  # steps after a second of rest
        items.append(ImuSample(t, 0.05, 0.3, 9.81 + bob, 0.001, 0.002, 0.0))
        if k % 5 == 0:
            items.append(FrameSample(t, k // 5, GRAY))
    return items


values = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.sampled_from([0.0, 1e300, -1e300, 9.81, math.nan]))
times = st.one_of(st.floats(-10, 10), st.sampled_from([math.nan, math.inf, -math.inf, 1e9, -1e9, 0.0]))
images = st.sampled_from([
    np.zeros((0, 0, 3), np.uint8), np.zeros((144, 192), np.uint8), np.zeros((144, 192, 4), np.uint8),
    np.zeros((7, 3000, 3), np.uint8), np.full((144, 192, 3), 0.5), np.full((144, 192, 3), np.nan, np.float32),
    None, "not an image", np.full((144, 192, 3), 255, np.uint8),
])


@st.composite
def garbage(draw):
    if draw(st.booleans()):
        return ImuSample(draw(times), *(draw(values) for _ in range(6)))
    return FrameSample(draw(times), draw(st.integers(-5, 10**9)), draw(images))


@settings(max_examples=8, derandomize=True, deadline=None, suppress_health_check=[HealthCheck.too_slow],
          phases=(Phase.explicit, Phase.reuse, Phase.generate))  # no shrinking: a failure prints as found
@given(st.lists(st.tuples(st.integers(0, 479), garbage()), min_size=1, max_size=12))
def test_garbage_items_never_crash_the_navigator_nor_give_a_nan_pose(splices):
    items = _clean()
    for at, bad in sorted(splices, key=lambda s: -s[0]):
        items.insert(at, bad)
    _assert_finite_poses(items)


def _assert_finite_poses(items) -> None:
    nav = Navigator.create(VENUE, GRAPH, "cafe", CAMERA, mode="fused", start=(0.0, 0.5, math.pi / 2))
    for item in items:
        nav.feed(item)
    assert nav.track
    for rec in nav.track:
        p = rec.pose
        assert all(math.isfinite(v) for v in (p.t_s, p.x_m, p.y_m, p.heading_rad)), p


@pytest.mark.parametrize("bad", [
    ImuSample(2.0, 0.05, 0.3, 9.81, 0.0, math.nan, 0.0), ImuSample(2.0, math.inf, 0.3, 9.81, 0.0, 0.0, 0.0),
    ImuSample(2.0, 0.05, 0.3, 9.81, 0.0, -2e16, 0.0), ImuSample(math.nan, 0.05, 0.3, 9.81, 0.0, 0.0, 0.0),
    FrameSample(math.nan, 3, GRAY)], ids=["gyro-nan", "accel-inf", "gyro-huge", "imu-t-nan", "frame-t-nan"])
def test_one_bad_imu_sample_is_survived(bad):
    items = _clean()
    items.insert(201, bad)
    _assert_finite_poses(items)


@pytest.mark.parametrize("axis", [3, 4, 5], ids=["gx", "gy", "gz"])
def test_one_infinite_gyro_sample_does_not_poison_the_heading(axis):
    items = _clean()
    reading = [2.0, 0.05, 0.3, 9.81, 0.0, 0.0, 0.0]
    reading[1 + axis] = math.inf
    items.insert(201, ImuSample(*reading))
    _assert_finite_poses(items)


@pytest.mark.parametrize("bad", [ImuSample(math.inf, 0.05, 0.3, 9.81, 0.0, 0.0, 0.0), FrameSample(math.inf, 3, GRAY)],
                         ids=["imu", "frame"])
def test_one_item_with_an_infinite_timestamp_is_survived(bad):
    items = _clean()
    items.insert(201, bad)
    _assert_finite_poses(items)
