"""Re-anchoring a lost track on two agreeing marker fixes from different landmarks (soak issue)."""

from __future__ import annotations

import math

from fusion_synth import synth_path_walk

from runtime.fusion import Tracker, TrackerConfig
from runtime.values import ImuSample, MarkerFix

COV = (0.05**2, 0, 0, 0, 0.05**2, 0, 0, 0, math.radians(3) ** 2)
NOISY = dict(bias=(0.001, -0.001, 0.002), acc_noise=0.05, gyro_noise=0.003)


def _walk_with_fixes(start_offset_m, fixes):
    """IMU-only walk along +x; ``fixes``: {t_s: (landmark_id, dx_m, dy_m)} offsets from the truth."""
    walk = synth_path_walk(11, [(0.0, 0.0), (40.0, 0.0)], **NOISY)
    x0, y0, g0 = walk.start
    tracker = Tracker(TrackerConfig(), x0 + start_offset_m[0], y0 + start_offset_m[1], g0, mode="fused")
    truth = {round(s.t_s, 2): s for s in walk.truth}
    used = {}
    for item in walk.events():
        if not isinstance(item, ImuSample):
            continue
        tracker.on_imu(item)
        t = round(item.t_s, 2)
        if t in fixes:
            lm, dx, dy = fixes[t]
            good = truth[t]
            used[t] = tracker.on_marker(MarkerFix(item.t_s, lm, good.x_m + dx, good.y_m + dy, good.heading_rad, COV, 1.0))
    end = tracker.pose()
    last = walk.truth[-1]
    return tracker, used, math.hypot(end.x_m - last.x_m, end.y_m - last.y_m)


def test_a_lost_track_re_anchors_on_two_agreeing_landmarks():
    tracker, used, end_err_m = _walk_with_fixes((0.0, 20.0), {10.0: ("m1", 0, 0), 16.0: ("m2", 0, 0)})
    assert used[10.0] is None  # one fix 20 m away alone is gated (it might be a swapped marker)
    assert used[16.0] is not None
    assert end_err_m < 1.0


def test_the_same_landmark_twice_does_not_re_anchor():
    _, used, end_err_m = _walk_with_fixes((0.0, 20.0), {10.0: ("m1", 0, 0), 16.0: ("m1", 0, 0)})
    assert used[10.0] is None and used[16.0] is None
    assert end_err_m > 15.0


def test_two_wrong_markers_that_disagree_stay_gated():
    # the track is right; two wrong fixes 20 m away in different directions never agree
    tracker, used, end_err_m = _walk_with_fixes((0.0, 0.0), {10.0: ("m1", 20.0, 0.0), 16.0: ("m2", 0.0, -20.0)})
    assert used[10.0] is None and used[16.0] is None
    assert tracker.stats.gated["marker"] == 2
    assert end_err_m < 1.5
