"""The still hint: quiet IMU samples make the phone still after a hold, the first moving one ends it."""

from __future__ import annotations

import math

import numpy as np
import pytest

from runtime.camera import DEFAULT_CAMERA
from runtime.fusion.pipeline import TrackingPipeline
from runtime.fusion.still import STILL_HOLD_S, STILL_STALE_S, StillHint
from runtime.pdr.pdr import Pdr
from runtime.values import FrameSample, ImuSample, TapeObservation
from runtime.venue.graph import VenueGraph
from runtime.venue.model import Edge, Node, Venue

G_MPS2 = 9.81  # [m/s^2]
VENUE = Venue(id="l", name="L", nodes=(Node("a", 0.0, 0.0, "end"), Node("b", 20.0, 0.0, "end")), edges=(Edge("ab", "a", "b"),))


def _standing(rng: np.random.Generator, t_s: float) -> ImuSample:
    """A flat phone in a steady hand: a few hundredths of m/s^2 and rad/s of noise."""
    a = rng.normal(0.0, 0.03, 3)
    w = rng.normal(0.0, 0.02, 3)
    return ImuSample(t_s, a[0], a[1], G_MPS2 + a[2], w[0], w[1], w[2])


def _walking(t_s: float, t0_s: float) -> ImuSample:
    """Step onset at ``t0_s``: the vertical acceleration swings 2 m/s^2 at a 2 Hz cadence."""
    return ImuSample(t_s, 0.0, 0.3, G_MPS2 + 2.0 * math.sin(2 * math.pi * 2.0 * (t_s - t0_s)), 0.0, 0.0, 0.0)


def _pivot(rng: np.random.Generator, t_s: float, t0_s: float) -> ImuSample:
    """Turning on the spot from ``t0_s``: the yaw rate ramps up at 6 rad/s^2 to 1.5 rad/s, no steps."""
    s = _standing(rng, t_s)
    return ImuSample(t_s, s.ax, s.ay, s.az, s.gx, s.gy, min(6.0 * (t_s - t0_s), 1.5))


def _run(samples):
    """Feed a PDR and a hint; the hint at every sample's time."""
    pdr, hint, out = Pdr(), StillHint(), []
    for s in samples:
        pdr.update(s)
        hint.update(s, pdr)
        out.append((s.t_s, hint.at(s.t_s)))
    return out


def test_standing_is_still_after_the_hold_and_a_step_onset_ends_it_at_once() -> None:
    rng = np.random.default_rng(1)
    onset_s = 4.0
    samples = [_standing(rng, k / 100) if k / 100 < onset_s else _walking(k / 100, onset_s) for k in range(600)]
    out = _run(samples)
    still_t = [t for t, s in out if s]
    assert still_t and still_t[0] >= STILL_HOLD_S  # not before the phone was quiet for the hold
    assert all(s for t, s in out if 1.5 <= t < onset_s)  # standing steadily: still throughout
    first_moving = min(t for t, s in out if t >= onset_s and not s)
    assert first_moving - onset_s <= 0.1  # the onset ends it within 0.1 s (no 1 s hysteresis)
    assert not any(s for t, s in out if t >= first_moving)


def test_a_pivot_on_the_spot_is_not_still() -> None:
    rng = np.random.default_rng(2)
    turn_s = 3.0
    samples = [_standing(rng, k / 100) if k / 100 < turn_s else _pivot(rng, k / 100, turn_s) for k in range(500)]
    out = _run(samples)
    assert all(s for t, s in out if 1.5 <= t < turn_s)
    first_moving = min(t for t, s in out if t >= turn_s and not s)
    assert first_moving - turn_s <= 0.15  # 0.6 rad/s is reached 0.1 s into the turn
    assert not any(s for t, s in out if t >= first_moving)


def test_no_recent_imu_sample_is_not_known_and_nan_is_not_still() -> None:
    rng = np.random.default_rng(3)
    pdr, hint = Pdr(), StillHint()
    assert hint.at(0.0) is None  # no sample yet
    for k in range(200):
        s = _standing(rng, k / 100)
        pdr.update(s)
        hint.update(s, pdr)
    assert hint.at(1.99) is True
    assert hint.at(1.99 + 2 * STILL_STALE_S) is None  # an IMU stall: not known
    bad = ImuSample(2.0, 0.0, 0.0, G_MPS2, math.nan, 0.0, 0.0)
    pdr.update(bad)
    hint.update(bad, pdr)
    assert hint.at(2.0) is False


class _StillRecorder:
    """A vision stage that sees no tape and records the ``still`` hints it is given."""

    def __init__(self) -> None:
        self.hints: list[tuple[float, bool | None]] = []

    def process(self, frame, markers_near=None, still=None):
        self.hints.append((frame.t_s, still))
        return _Seen(frame.t_s)


class _Seen:
    def __init__(self, t_s: float) -> None:
        self.t_s, self.tape, self.junction, self.flow, self.fixes = t_s, TapeObservation(t_s, False), None, None, ()


def test_the_pipeline_tells_the_vision_stage_when_the_phone_is_still() -> None:
    rng = np.random.default_rng(4)
    vision = _StillRecorder()
    pipe = TrackingPipeline(VENUE, VenueGraph(VENUE), DEFAULT_CAMERA, start=(1.0, 0.0, 0.0), vision=vision)
    image = np.zeros((2, 2, 3), np.uint8)
    onset_s = 4.0
    for k in range(600):
        t_s = k / 100
        pipe.process(_standing(rng, t_s) if t_s < onset_s else _walking(t_s, onset_s))
        if k % 5 == 0:
            pipe.process(FrameSample(t_s, k // 5, image))
    hints = dict(vision.hints)
    assert all(h is True for t, h in hints.items() if 2.0 <= t < onset_s)
    assert all(h is False for t, h in hints.items() if t >= onset_s + 0.1)
    frames_only = _StillRecorder()  # frames without any IMU sample: not known
    pipe = TrackingPipeline(VENUE, VenueGraph(VENUE), DEFAULT_CAMERA, start=(1.0, 0.0, 0.0), vision=frames_only)
    for k in range(10):
        pipe.process(FrameSample(k * 0.05, k, image))
    assert {h for _, h in frames_only.hints} == {None}


def _first_step(still_pair_s: float) -> tuple[float | None, int]:
    """The flow's measurement of the first step after a stand whose pairs are ``still_pair_s`` long.

    Standing until 5.0 s (pairs of 0 m), then walking off at 1 m/s: the pair across the end of the
    stand starts at its last still frame, so with 0.5 s pairs it is [4.5, 5.1] with 0.1 m in it.
    """
    from runtime.fusion.config import TrackerConfig
    from runtime.fusion.odometry import FlowOdometry, step_measurement

    odo = FlowOdometry(memory_s=10.0)
    t_s = 0.0
    while t_s + still_pair_s <= 5.0 + 1e-9:
        t_s += still_pair_s
        odo.add(t_s, still_pair_s, 0.0)
    odo.add(5.1, 5.1 - t_s, 0.1)  # the onset pair
    for k in range(2, 7):  # walking pairs to 5.6 s
        odo.add(5.0 + 0.1 * k, 0.1, 0.1)
    z, _, refused = step_measurement(odo, TrackerConfig(), (5.6 - 1.5, 5.6), 0.6, 0.5, first=True)
    return z, refused


def test_the_first_step_after_a_slow_stand_is_measured_as_after_a_full_rate_one() -> None:
    """The odometry takes the long pair across the stand's end whole (the first step's window covers it)."""
    slow, slow_refused = _first_step(0.5)
    full, full_refused = _first_step(0.1)
    assert slow is not None and full is not None and slow_refused == full_refused == 0
    assert slow == pytest.approx(0.6, abs=1e-9) and full == pytest.approx(0.6, abs=1e-9)


def test_a_real_walk_in_the_hand_is_never_still(shared_data) -> None:
    """Oxford Step Counter, phone in the hand (Galaxy S6, ~100 Hz, accelerometer only): from the first
    ground-truth step to the last, the hint never says still (the walking sigma stays above 1.5 m/s^2)."""
    path = next((shared_data / "oxford-step-counter").glob("user1_hand_*.csv"))
    rows = np.loadtxt(path, delimiter=",")
    rows = rows[np.any(rows[:, 1:4] != 0.0, axis=1)]  # the first row can be all zeros
    t_s = (rows[:, 0] - rows[0, 0]) * 1e-9
    steps_t = t_s[np.nonzero(np.diff(rows[:, 5]) > 0)[0] + 1]
    out = _run([ImuSample(t, ax, ay, az, 0.0, 0.0, 0.0) for t, ax, ay, az in zip(t_s, rows[:, 1], rows[:, 2], rows[:, 3])])
    walking = [s for t, s in out if steps_t[0] <= t <= steps_t[-1]]
    assert len(walking) > 15000 and not any(walking)
