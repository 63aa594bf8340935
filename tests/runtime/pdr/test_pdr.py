"""PDR on synthetic IMU: step counts, Weinberg inputs, activity hysteresis, heading and gyro bias."""

from __future__ import annotations

import dataclasses
import math

import pytest
from pdr_synth import synth_walk

from runtime.pdr import Pdr, PdrConfig, detect_steps, fit_beta, step_length_m, walked_distance_m, weinberg_u2
from runtime.values import ActivityChange, ImuSample, StepEvent


def run(samples, config=None):
    pdr = Pdr(config)
    events = [ev for s in samples for ev in pdr.update(s)]
    return pdr, events


def test_weinberg_formula():
    assert weinberg_u2(4.0, -12.0) == pytest.approx(2.0)
    assert weinberg_u2(1.0, 1.0) == 0.0
    assert step_length_m(0.5, 1.4) == pytest.approx(0.7)
    assert walked_distance_m(0.5, [1.0, 2.0]) == pytest.approx(1.5)
    assert fit_beta(10.0, [2.0, 2.0, 1.0]) == pytest.approx(2.0)
    assert math.isnan(fit_beta(1.0, []))


@pytest.mark.parametrize("pitch_deg", [0.0, 20.0, 40.0])
def test_counts_every_step_of_a_walk_at_any_tilt(pitch_deg):
    walk = synth_walk(1, pitch_deg=pitch_deg)
    steps = detect_steps(walk.samples)
    assert abs(len(steps) - len(walk.step_times)) <= 1
    # every step is detected within half a period of a true step, in order
    assert all(b.t_s > a.t_s for a, b in zip(steps, steps[1:]))
    for s in steps[1:]:
        assert min(abs(s.t_s - t) for t in walk.step_times) < 0.5 / 1.8


def test_weinberg_input_gives_the_true_step_length():
    walk = synth_walk(2, step_m=0.7, beta_m=0.5, acc_noise=0.01)
    steps = detect_steps(walk.samples)
    lengths = [step_length_m(0.5, s.u2) for s in steps[2:-1]]
    assert sum(lengths) / len(lengths) == pytest.approx(0.7, rel=0.04)
    for s in steps:
        assert s.u2 == pytest.approx(weinberg_u2(s.a_max, s.a_min))
        assert s.a_max > 0 > s.a_min


def test_cadence_change_is_followed():
    slow = synth_walk(3, segments=(("still", 2.0), ("walk", 15.0)), cadence_hz=1.4)
    fast = synth_walk(3, segments=(("still", 2.0), ("walk", 15.0)), cadence_hz=2.2)
    assert abs(len(detect_steps(slow.samples)) - len(slow.step_times)) <= 1
    assert abs(len(detect_steps(fast.samples)) - len(fast.step_times)) <= 1


def test_no_steps_while_standing_still_with_tremor():
    walk = synth_walk(4, segments=(("still", 20.0),), acc_noise=0.15)
    pdr, events = run(walk.samples)
    assert not [e for e in events if isinstance(e, StepEvent)]
    assert not pdr.walking


def test_activity_switches_with_hysteresis():
    walk = synth_walk(5, segments=(("still", 5.0), ("walk", 10.0), ("still", 5.0)))
    pdr, events = run(walk.samples)
    changes = [e for e in events if isinstance(e, ActivityChange)]
    assert [c.walking for c in changes] == [True, False]
    assert 5.0 < changes[0].t_s < 6.5
    assert 15.0 < changes[1].t_s < 17.5


def test_one_sway_does_not_flip_activity():
    still = synth_walk(6, segments=(("still", 10.0),)).samples
    sway = [dataclasses.replace(s, ax=s.ax + (1.5 if 5.0 <= s.t_s < 5.2 else 0.0)) for s in still]
    _, events = run(sway)
    assert not [e for e in events if isinstance(e, ActivityChange)]


def test_gyro_bias_is_recovered_after_a_stop():
    bias = (0.004, -0.003, 0.006)  # [rad/s] ~0.4 deg/s per axis
    walk = synth_walk(7, segments=(("walk", 8.0), ("still", 5.0), ("walk", 8.0)), bias=bias)
    true_bias = sum(b * u for b, u in zip(bias, walk.up))
    pdr = Pdr()
    drift_before = drift_after = 0.0
    for s in walk.samples:
        pdr.update(s)
        change = pdr.pop_heading_change_rad()
        if s.t_s < 8.0:
            drift_before += change
        elif s.t_s >= 13.0:
            drift_after += change
        if 12.9 < s.t_s < 13.0:  # the end of the stop
            assert pdr.bias_radps == pytest.approx(true_bias, abs=5e-4)
    # the walk has no rotation: before the stop the bias makes the heading drift, after it not
    assert drift_before == pytest.approx(8.0 * true_bias, rel=0.1)
    assert abs(drift_after) < 0.1 * abs(drift_before)


def test_heading_integrates_the_yaw_rate_of_a_tilted_phone():
    bias = (0.003, 0.002, -0.004)
    walk = synth_walk(8, segments=(("still", 3.0), ("walk", 10.0)), pitch_deg=35.0, bias=bias,
                      yaw_rate=lambda t: 0.2)
    pdr = Pdr()
    total = 0.0
    for s in walk.samples:
        pdr.update(s)
        if s.t_s >= 3.0:
            total += pdr.pop_heading_change_rad()
        else:
            pdr.pop_heading_change_rad()
    assert total == pytest.approx(0.2 * 10.0, abs=0.03)


def test_nan_bursts_stalls_and_repeated_times_do_not_break_counting():
    walk = synth_walk(9, segments=(("still", 2.0), ("walk", 30.0)))
    nan = math.nan
    broken: list[ImuSample] = []
    for s in walk.samples:
        if 10.0 <= s.t_s < 11.0:
            continue  # a 1 s stall
        if 15.0 <= s.t_s < 16.0:
            s = ImuSample(s.t_s, nan, nan, nan, nan, nan, nan)
        broken.append(s)
        if 20.0 <= s.t_s < 20.1:
            broken.append(s)  # a repeated time stamp
    pdr, events = run(broken)
    steps = [e for e in events if isinstance(e, StepEvent)]
    assert pdr.dropped >= 100 + 10
    assert pdr.gaps >= 1
    assert len(walk.step_times) - 6 <= len(steps) <= len(walk.step_times)
    assert any(s.t_s > 25.0 for s in steps)
    assert all(math.isfinite(s.u2) for s in steps)


def test_config_is_a_frozen_value():
    cfg = PdrConfig()
    with pytest.raises(dataclasses.FrozenInstanceError):
        cfg.max_gap_s = 1.0  # type: ignore[misc]


def test_a_clock_set_back_does_not_lose_the_following_samples():
    walk = synth_walk(14, segments=(("still", 2.0), ("walk", 20.0)))
    jumped = [dataclasses.replace(s, t_s=s.t_s - 2.0) if s.t_s >= 10.0 else s for s in walk.samples]
    pdr, events = run(jumped)
    steps = [e for e in events if isinstance(e, StepEvent)]
    assert pdr.clock_jumps == 1
    assert abs(len(steps) - len(walk.step_times)) <= 2
    assert pdr.dropped == 0


@pytest.mark.parametrize("bad", [
    dict(gx=math.inf), dict(gz=-math.inf), dict(gy=1e12), dict(ax=math.inf), dict(az=1e300), dict(t_s=math.inf),
    dict(t_s=math.nan)], ids=["gx-inf", "gz-minus-inf", "gy-huge", "ax-inf", "az-huge", "t-inf", "t-nan"])
def test_one_garbage_sample_does_not_poison_heading_or_time(bad):
    walk = synth_walk(15, segments=(("still", 3.0), ("walk", 10.0)), yaw_rate=lambda t: 0.1)
    samples = list(walk.samples)
    samples[600] = dataclasses.replace(samples[600], **bad)
    pdr = Pdr()
    total = 0.0
    steps = 0
    for s in samples:
        steps += sum(isinstance(e, StepEvent) for e in pdr.update(s))
        change = pdr.pop_heading_change_rad()
        if s.t_s >= 3.0:
            total += change
    assert math.isfinite(total) and total == pytest.approx(1.0, abs=0.05)
    assert abs(steps - len(walk.step_times)) <= 1
    assert math.isfinite(pdr.t_s)
