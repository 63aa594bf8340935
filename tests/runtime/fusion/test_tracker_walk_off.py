"""A walk-off after a stand is walked once: the first step's flow does not add what the tape updates moved.

Between a stand and the first step the state does not move. A walker who walks off askew of the
tape changes the offset the camera sees, and with the along-track uncertainty the stop's catch-up
left (along the last steps' heading, itself askew of the tape), the tape updates slide the
position along the walk. The first step's flow then measures that same walk: added in full, the
track ran ahead (the soak's walk-offs from the toilets' dead end: 1.1-1.8 m ahead at the next
marker). The PDR is scripted, as in test_tracker_catch_up.
"""

from __future__ import annotations

import math

import pytest

from runtime.fusion import Tracker
from runtime.values import ActivityChange, FlowObservation, ImuSample, MarkerFix, StepEvent, TapeObservation
from runtime.venue.graph import TapePosition

WALK_RAD = math.radians(100.0)  # the walker's line, 10 deg askew of the tape (which runs north along x = 0)
U2 = 2.0 ** 0.25


def _walk(tape: bool, fix_at_s: float | None = None) -> tuple[Tracker, float]:
    """Two steps and 1.2 m of soft steps along WALK_RAD, the stop at 3.5 s (catch-up), standing, then a
    walk-off of 0.75 m over 5.0-6.5 s with no step event until the first one at 6.5 s; the flow at
    10 Hz throughout, the tape (when ``tape``) at 5 Hz but over the soft steps, a marker fix at the
    true position at ``fix_at_s``. Returns the tracker and the
    distance truly walked along the line [m]."""
    tr = Tracker(heading_rad=WALK_RAD, mode="fused")
    script = {0.5: [StepEvent(0.5, 2.0, -2.0, U2, 0.5)], 1.0: [StepEvent(1.0, 2.0, -2.0, U2, 0.5)],
              3.5: [ActivityChange(3.5, False)], 6.5: [StepEvent(6.5, 2.0, -2.0, U2, 5.5)]}
    tr.pdr.update = lambda sample: script.get(round(sample.t_s, 2), [])
    walked = 0.0
    for k in range(1, 661):
        t = k / 100
        tr.advance_imu(ImuSample(t, 0.0, 0.0, 9.81, 0.0, 0.0, 0.0))
        if k % 10 == 0:
            d = 0.06 if t <= 3.0 else (0.05 if 5.0 < t <= 6.5 else 0.0)
            walked += d
            tr.on_flow(FlowObservation(t, 0.1, d, 0.0, d / 0.1, 0.0, True, 50))
        if tape and k % 20 == 0 and not 1.0 < t < 3.6:
            x_true, y_est = walked * math.cos(WALK_RAD), float(tr.ekf.x[1])
            obs = TapeObservation(t, True, math.pi / 2 - WALK_RAD, -x_true, 0.004, 1.0)
            tr.apply_tape(obs, TapePosition("e", y_est, 0.0, y_est, math.pi / 2), flipped=False)
        if fix_at_s is not None and abs(t - fix_at_s) < 1e-9:
            c, sn = math.cos(WALK_RAD), math.sin(WALK_RAD)
            tr.on_marker(MarkerFix(t, "m", walked * c, walked * sn, WALK_RAD, (1e-4, 0, 0, 0, 1e-4, 0, 0, 0, 1e-4), 0.5))
    return tr, walked


def test_a_walk_off_askew_of_the_tape_is_walked_once():
    plain, walked = _walk(tape=False)
    taped, _ = _walk(tape=True)
    along = lambda tr: tr.ekf.x[0] * math.cos(WALK_RAD) + tr.ekf.x[1] * math.sin(WALK_RAD)
    assert along(plain) == pytest.approx(walked, abs=0.01)  # the flow alone: steps, catch-up, walk-off
    assert taped.stats.used.get("catch_up") == 1 and taped.stats.used.get("cross_track", 0) > 10
    # the tape updates slid the track ~0.15 m along the walk-off before its first step: not walked twice
    assert along(taped) == pytest.approx(walked, abs=0.05)


def test_a_marker_fix_during_a_walk_off_leaves_the_first_step_only_the_flow_after_it():
    fixed, walked = _walk(tape=False, fix_at_s=5.8)  # 0.4 m into the walk-off's 0.75 m
    assert fixed.stats.used.get("marker") == 1
    along = fixed.ekf.x[0] * math.cos(WALK_RAD) + fixed.ekf.x[1] * math.sin(WALK_RAD)
    assert along == pytest.approx(walked, abs=0.05)  # not 0.4 m ahead
