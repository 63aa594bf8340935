"""A stop adds the walk the step detector missed since the last step, from the flow (Tracker._catch_up).

The PDR is scripted (its ``update`` returns the events a test wants), so the test controls when the
last step and the stop come; the flow pairs are fed as the vision stage would.
"""

from __future__ import annotations

import math

import pytest

from runtime.fusion import Tracker
from runtime.values import (
    ActivityChange,
    FlowObservation,
    ImuSample,
    MarkerFix,
    StepEvent,
)


def _imu(t_s: float) -> ImuSample:
    return ImuSample(t_s, 0.0, 0.0, 9.81, 0.0, 0.0, 0.0)


def _walk_then_soft_steps(tracker: Tracker, soft_m: float, fix_at_s: float | None = None) -> None:
    """Two counted steps north (heading +y) by t=1.0 s, then ``soft_m`` of flow over 2 s with no step event,
    then the classifier's stop at 3.5 s; a marker fix at the track's own position at ``fix_at_s``."""
    script = {0.5: [StepEvent(0.5, 2.0, -2.0, 2.0 ** 0.25 * 1.0, 0.5)], 1.0: [StepEvent(1.0, 2.0, -2.0, 2.0 ** 0.25, 0.5)],
              3.5: [ActivityChange(3.5, False)]}
    tracker.pdr.update = lambda sample: script.get(round(sample.t_s, 2), [])
    for k in range(1, 351):
        t = k / 100
        tracker.advance_imu(_imu(t))
        if k % 10 == 0:  # 10 Hz frame pairs: 0.6 m/s during the counted steps, soft_m over 1.0 .. 3.0 s
            d = 0.06 if t <= 1.0 else (soft_m / 20 if t <= 3.0 else 0.0)
            tracker.on_flow(FlowObservation(t, 0.1, d, 0.0, d / 0.1, 0.0, True, 50))
        if fix_at_s is not None and abs(t - fix_at_s) < 1e-9:
            p = tracker.pose()
            tracker.on_marker(MarkerFix(t, "m", p.x_m, p.y_m, p.heading_rad, (0.01, 0, 0, 0, 0.01, 0, 0, 0, 0.01), 0.5))


def _north_tracker() -> Tracker:
    return Tracker(heading_rad=math.pi / 2, mode="fused")


def test_a_stop_adds_the_flow_walked_after_the_last_step():
    soft, plain = _north_tracker(), _north_tracker()
    _walk_then_soft_steps(soft, 1.2)
    _walk_then_soft_steps(plain, 0.0)
    assert soft.stats.used.get("catch_up") == 1 and "catch_up" not in plain.stats.used
    assert soft.pose().y_m - plain.pose().y_m == pytest.approx(1.2, abs=0.05)
    assert soft.pose().x_m == pytest.approx(plain.pose().x_m, abs=1e-6)  # along the steps' heading
    assert soft.pose().pos_sigma_m > plain.pose().pos_sigma_m  # with its noise


def test_the_catch_up_goes_along_the_last_steps_heading_even_after_a_turn_on_the_spot():
    turned, plain = _north_tracker(), _north_tracker()
    _walk_then_soft_steps(plain, 1.2)
    turned_script_heading = math.pi  # the walker has turned to face west before the stop is noticed
    original = turned.advance_imu

    def advance(sample):
        if round(sample.t_s, 2) == 3.4:
            turned.ekf.x[3] = turned_script_heading
        return original(sample)

    turned.advance_imu = advance
    _walk_then_soft_steps(turned, 1.2)
    assert turned.pose().y_m == pytest.approx(plain.pose().y_m, abs=0.05)
    assert turned.pose().x_m == pytest.approx(plain.pose().x_m, abs=0.05)


def test_a_marker_fix_after_the_last_step_leaves_only_the_flow_after_it():
    fixed = _north_tracker()
    _walk_then_soft_steps(fixed, 1.2, fix_at_s=2.5)  # at 2.5 s: 0.9 m of the soft 1.2 m already walked
    base = _north_tracker()
    _walk_then_soft_steps(base, 0.0)
    # the fix pinned the track where it stood (it could not know the 0.9 m); only 0.3 m is added after it
    assert fixed.stats.used.get("catch_up") == 1
    assert fixed.pose().y_m - base.pose().y_m == pytest.approx(0.3, abs=0.05)


def test_a_few_centimetres_of_flow_after_the_last_step_are_left_alone():
    tr = _north_tracker()
    _walk_then_soft_steps(tr, 0.1)  # under CATCH_UP_MIN_M
    assert "catch_up" not in tr.stats.used
