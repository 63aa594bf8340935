"""Walker, phone and IMU: clean walks are exact, noisy walks stay human, seeds reproduce."""

from __future__ import annotations

import math

import numpy as np
import pytest

from runtime.errors import UsageError
from runtime.sim import SimConfig
from runtime.sim.imu import GRAVITY_MPS2
from sim_helpers import heading_from_gyro, short_config, square_venue, straight_venue, walk, wrap


@pytest.fixture(scope="module")
def clean_loop():
    return walk(square_venue(), ["a", "b", "c", "d", "a"], short_config().clean().with_(laps=2), seed=4)


@pytest.fixture(scope="module")
def noisy_loop():
    return walk(square_venue(), ["a", "b", "c", "d", "a"], short_config(laps=2), seed=4)


def test_clean_gyro_integrates_to_the_true_heading(clean_loop):
    h = heading_from_gyro(clean_loop)
    err = np.abs(wrap(h - clean_loop.track.yaw_rad))
    assert err.max() < math.radians(0.5)
    # two laps: east at the start, seven left turns later heading south at a
    assert clean_loop.track.yaw_rad[-1] - clean_loop.track.yaw_rad[0] == pytest.approx(3.5 * math.pi, abs=0.05)


def test_clean_step_peaks_count_the_true_steps(clean_loop):
    imu = clean_loop.imu
    vert = np.sum(imu.acc_mps2 * imu.gravity_dev, axis=1) - GRAVITY_MPS2
    # a peak: local maximum above +level with a valley below -level since the previous peak
    def count(level: float) -> int:
        peaks, armed = 0, True
        for i in range(1, len(vert) - 1):
            if armed and vert[i] > level and vert[i] >= vert[i - 1] and vert[i] > vert[i + 1]:
                peaks, armed = peaks + 1, False
            elif vert[i] < -level:
                armed = True
        return peaks

    assert count(0.01) == len(clean_loop.truth_steps)
    # with a detector-like 0.5 m/s^2 threshold the short steps (start, end, slowing in corners) hide
    assert count(0.5) == int(np.sum(clean_loop.timeline.step_range_mps2 / 2 > 0.5))
    assert count(0.5) >= 0.75 * len(clean_loop.truth_steps)


def test_clean_cadence_is_constant_and_walk_is_on_the_tape(clean_loop):
    tl = clean_loop.timeline
    assert np.allclose(tl.step_period_s, 1.0 / 1.8)
    assert np.all(clean_loop.path.cross_track_m == 0.0)
    # on the straights (away from the rounded corners) the phone is exactly on the centreline
    x, y = clean_loop.track.x_m, clean_loop.track.y_m
    south = (x > 1.5) & (x < 4.5) & (y < 3)
    assert south.sum() > 100 and np.abs(y[south]).max() < 1e-9


def test_weinberg_holds_per_step(clean_loop, noisy_loop):
    for sim, tol in ((clean_loop, 1e-9), (noisy_loop, 0.25)):
        tl = sim.timeline
        walking = tl.step_length_m > 0.4
        est = tl.beta_m * tl.step_range_mps2[walking] ** 0.25
        rel = np.abs(est - tl.step_length_m[walking]) / tl.step_length_m[walking]
        assert rel.max() < tol
    # the measured (accelerometer, gravity-projected) range of each clean step matches too
    imu, tl = clean_loop.imu, clean_loop.timeline
    vert = np.sum(imu.acc_mps2 * imu.gravity_dev, axis=1) - GRAVITY_MPS2
    for t0, T, L in list(zip(tl.step_t_s, tl.step_period_s, tl.step_length_m))[3:10]:
        sel = (imu.t_s >= t0) & (imu.t_s < t0 + T)
        assert 0.48 * (vert[sel].max() - vert[sel].min()) ** 0.25 == pytest.approx(L, rel=0.02)


def test_noisy_walk_is_human(noisy_loop):
    sim = noisy_loop
    periods = sim.timeline.step_period_s
    assert 0.02 < np.std(periods[2:-2]) / np.mean(periods) < 0.2  # cadence varies a few %
    d = sim.path.cross_track_m
    assert 0.01 < np.std(d) < 0.3 and np.abs(d).max() < 1.0
    dt = np.diff(sim.imu.t_s)
    assert dt.min() > 0.005 and dt.max() < 0.015 and np.std(dt) > 5e-4  # jittered, still increasing
    standing = sim.imu.t_s < 1.5
    assert np.std(sim.imu.acc_mps2[standing], axis=0).max() < 0.1  # standing still: noise only
    g = np.linalg.norm(sim.imu.acc_mps2[standing].mean(axis=0))
    assert g == pytest.approx(GRAVITY_MPS2, abs=0.2)
    bias = np.degrees(np.abs(sim.imu.gyro_bias_rads))
    assert np.all((bias >= 0.1) & (bias <= 0.5))


def test_same_seed_same_walk_other_seed_other_walk():
    cfg = short_config()
    a = walk(straight_venue(), ["a", "b"], cfg, seed=9)
    b = walk(straight_venue(), ["a", "b"], cfg, seed=9)
    c = walk(straight_venue(), ["a", "b"], cfg, seed=10)
    assert np.array_equal(a.imu.acc_mps2, b.imu.acc_mps2) and np.array_equal(a.imu.t_s, b.imu.t_s)
    assert np.array_equal(a.track.x_m, b.track.x_m) and np.array_equal(a.frame_dropped, b.frame_dropped)
    assert not np.array_equal(a.imu.gyro_rads, c.imu.gyro_rads)
    fa, fb = next(a.frames()), next(b.frames())
    assert np.array_equal(fa.image, fb.image)


def test_stand_still_stops_duration_and_back_and_forth():
    v = straight_venue()
    sim = walk(v, ["a", "b"], short_config(stand_still_s=10.0, laps=2))
    tl = sim.timeline
    assert tl.step_t_s[0] == pytest.approx(10.0)
    assert np.all(tl.along_m[tl.t_s < 10.0] == 0.0)
    # two passes: out and back, the phone turned round on the spot
    assert sim.track.y_m[-1] == pytest.approx(0.0, abs=0.05)
    assert wrap(sim.track.yaw_rad[-1]) == pytest.approx(-math.pi / 2, abs=0.1)
    timed = walk(v, ["a", "b"], short_config(duration_s=40.0))
    assert timed.duration_s == pytest.approx(40.0, abs=0.011)


def test_bad_settings_are_usage_errors():
    with pytest.raises(UsageError, match="pitch_deg"):
        SimConfig(pitch_deg=70.0)
    with pytest.raises(UsageError, match="unknown simulator setting"):
        SimConfig().with_(stride=3)
    with pytest.raises(UsageError):
        walk(straight_venue(), ["a", "nowhere"], short_config())


def test_walker_profiles_change_the_gait():
    from runtime.sim.scenarios import WALKERS

    for changes in WALKERS.values():
        SimConfig().with_(**changes)  # every profile is a valid configuration
    slow = walk(straight_venue(), ["a", "b"], short_config(**WALKERS["slow"]).clean())
    brisk = walk(straight_venue(), ["a", "b"], short_config(**WALKERS["brisk"]).clean())
    assert np.median(slow.timeline.step_length_m) == pytest.approx(0.5, rel=0.08)  # short legs stretch steps a little
    assert np.median(brisk.timeline.step_period_s) == pytest.approx(1 / 2.1, abs=1e-6)
    assert slow.duration_s > brisk.duration_s
    assert slow.camera.height_m == pytest.approx(0.95) and slow.camera.pitch_deg == pytest.approx(35.0)
