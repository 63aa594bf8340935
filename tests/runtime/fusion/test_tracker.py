"""The fused tracker on seeded synthetic walks: accuracy, beta, gating, faults, modes, color order."""

from __future__ import annotations

import math

import numpy as np
import pytest
from fusion_synth import run_tracker, synth_path_walk

from runtime.fusion import Tracker, TrackerConfig, left_color_flipped
from runtime.fusion.accuracy import score_track
from runtime.values import ImuSample, MarkerFix
from runtime.venue.model import Edge, Node, Venue

SQUARE = [(0.0, 0.0), (10.0, 0.0), (10.0, 10.0), (0.0, 10.0), (0.0, 0.0)]
TWO_LAPS = SQUARE + SQUARE[1:]
NOISY = dict(bias=(0.001, -0.001, 0.002), bias_drift_radps=3e-5, acc_noise=0.05, gyro_noise=0.003,
             heading_noise_rad=0.05, offset_noise_m=0.03, flow_noise_m=0.005, cross_m=0.05)


def track(walk, mode, config=None, **kw):
    tracker = Tracker(config or TrackerConfig(), *walk.start, mode=mode, **kw)
    poses = run_tracker(tracker, walk, **({"skip": kw.pop("skip")} if "skip" in kw else {}))
    return tracker, poses, score_track(poses, walk.truth, tracker.step_times)


@pytest.fixture(scope="module")
def clean_walk():
    return synth_path_walk(1, TWO_LAPS)


def test_noiseless_walk_gives_near_zero_error(clean_walk):
    tracker, _, fused = track(clean_walk, "fused")
    assert fused.checkpoints == len(clean_walk.step_times)
    assert fused.checkpoint_mean_m < 0.06 and fused.checkpoint_max_m < 0.2
    assert fused.end_error_pct < 0.1
    assert tracker.stats.gated["heading"] == 0 and tracker.stats.gated["cross_track"] == 0
    _, _, pdr = track(clean_walk, "pdr")
    assert pdr.end_error_pct < 0.3 and pdr.checkpoint_mean_m < 0.15


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_seeded_noisy_walks_stay_within_bounds(seed):
    walk = synth_path_walk(seed, TWO_LAPS, still_s=0.5, **NOISY)  # no stop: the gyro bias is never estimated
    _, poses, fused = track(walk, "fused")
    _, _, pdr = track(walk, "pdr")
    assert fused.end_error_pct < 0.5 and fused.checkpoint_max_m < 0.3
    assert 0.6 < pdr.end_error_pct < 5.0
    assert fused.checkpoint_mean_m < 0.5 * pdr.checkpoint_mean_m
    assert all(np.all(np.isfinite(p.cov)) for p in poses)


def test_beta_is_estimated_from_optical_flow():
    walk = synth_path_walk(4, TWO_LAPS, beta_m=0.56, **NOISY)
    tracker, _, fused = track(walk, "fused")
    _, _, pdr = track(walk, "pdr")
    assert tracker.pose().beta_m == pytest.approx(0.56, rel=0.03)
    assert fused.end_error_pct < 0.5
    assert pdr.checkpoint_mean_m > 3 * fused.checkpoint_mean_m  # the baseline keeps the prior beta = 0.5


def test_gyro_bias_is_recovered_after_the_initial_stop():
    bias = (0.0, 0.002, 0.004)  # [rad/s]
    straight = [(0.0, 0.0), (40.0, 0.0)]
    still = synth_path_walk(5, straight, still_s=10.0, bias=bias)
    moving = synth_path_walk(5, straight, still_s=0.5, bias=bias)
    _, with_stop, _ = track(still, "pdr")
    _, without, _ = track(moving, "pdr")
    # the walk is along +x: the lateral (y) end error is the heading drift's
    assert abs(with_stop[-1].y_m) < 0.05
    assert abs(without[-1].y_m) > 10 * abs(with_stop[-1].y_m)


def test_a_wrong_marker_fix_5m_away_is_rejected_and_a_right_one_used():
    walk = synth_path_walk(6, [(0.0, 0.0), (30.0, 0.0)], **NOISY)
    tracker = Tracker(TrackerConfig(), *walk.start, mode="fused")
    cov = (0.05**2, 0, 0, 0, 0.05**2, 0, 0, 0, math.radians(3) ** 2)
    truth = {round(s.t_s, 2): s for s in walk.truth}
    for item in walk.events():
        if isinstance(item, ImuSample):
            tracker.on_imu(item)
            t = round(item.t_s, 2)
            if t == 15.0:
                before = tracker.pose()
                good = truth[t]
                assert tracker.on_marker(MarkerFix(item.t_s, "m1", good.x_m + 5.0, good.y_m, good.heading_rad, cov, 1.0)) is None
                after = tracker.pose()
                assert math.hypot(after.x_m - before.x_m, after.y_m - before.y_m) < 1e-9
            if t == 20.0:
                good = truth[t]
                assert tracker.on_marker(MarkerFix(item.t_s, "m2", good.x_m + 0.1, good.y_m, good.heading_rad, cov, 1.0))
        elif item[0] == "tape":
            tracker.on_tape(item[1], item[2])
        elif item[0] == "flow":
            tracker.on_flow(item[1])
    st = tracker.stats
    assert (st.used["marker"], st.gated["marker"], st.invalid["marker"]) == (1, 1, 0)


def test_nan_burst_camera_gap_and_imu_stall_do_not_break_the_filter():
    walk = synth_path_walk(7, TWO_LAPS, **NOISY)
    nan = math.nan

    def faulty(items):
        for it in items:
            if isinstance(it, ImuSample):
                if 20.0 <= it.t_s < 22.0:
                    it = ImuSample(it.t_s, nan, nan, nan, nan, nan, nan)  # NaN burst
                elif 40.0 <= it.t_s < 41.0:
                    continue  # 1 s IMU stall
            elif 25.0 <= it[1].t_s < 35.0:
                continue  # no camera for 10 s
            yield it

    walk.events = lambda orig=walk.events: list(faulty(orig()))
    tracker, poses, fused = track(walk, "fused")
    assert all(math.isfinite(p.x_m) and math.isfinite(p.y_m) and np.all(np.isfinite(p.cov)) for p in poses)
    assert tracker.stats.imu_dropped >= 200 and tracker.stats.imu_gaps >= 1
    assert fused.end_error_m < 0.5  # recovered by the end
    late = [p for p in poses if p.t_s > 55.0]
    assert late and late[-1].pos_sigma_m < 0.5


def test_covariance_grows_without_vision_and_stays_bounded_with_it():
    walk = synth_path_walk(10, [(0.0, 0.0), (40.0, 0.0)], **NOISY)
    _, pdr_poses, _ = track(walk, "pdr")
    _, fused_poses, _ = track(walk, "fused", TrackerConfig(reported_sigma_scale=1.0))  # the filter's own covariance
    assert pdr_poses[-1].pos_sigma_m > 3 * pdr_poses[len(pdr_poses) // 4].pos_sigma_m
    cov = np.array(fused_poses[-1].cov).reshape(5, 5)
    assert math.sqrt(cov[1, 1]) < 0.05  # the tape pins the cross-track position
    assert fused_poses[-1].pos_sigma_m < 0.6  # along the tape: the start's 0.3 m plus flow's growth
    assert pdr_poses[-1].pos_sigma_m > 10 * fused_poses[-1].pos_sigma_m
    np.testing.assert_allclose(cov, cov.T, atol=1e-12)
    assert np.all(np.linalg.eigvalsh(cov) > -1e-12)


def test_quantized_mode_uses_only_the_side_tag_and_beats_pdr():
    walk = synth_path_walk(8, TWO_LAPS, still_s=0.5, **NOISY)
    tracker, _, quantized = track(walk, "quantized")
    _, _, pdr = track(walk, "pdr")
    _, _, fused = track(walk, "fused")
    assert set(tracker.stats.used) == {"quantized_heading", "quantized_side"}
    assert fused.checkpoint_mean_m < quantized.checkpoint_mean_m < pdr.checkpoint_mean_m


def test_swapped_edge_colors_flip_the_tape_direction():
    venue = Venue(id="v", name="v", nodes=(Node("a", 0.0, 0.0), Node("b", 30.0, 0.0)),
                  edges=(Edge("e0", "a", "b", colors=("yellow", "blue")),))
    assert left_color_flipped(venue, "e0")
    assert not left_color_flipped(venue, "unknown") and not left_color_flipped(None, "e0")
    walk = synth_path_walk(9, [(0.0, 0.0), (30.0, 0.0)], flipped=True, **NOISY)
    tracker, _, fused = track(walk, "fused", venue=venue)
    assert fused.end_error_m < 0.2
    assert tracker.stats.gated["heading"] == 0


def test_unknown_mode_is_refused():
    with pytest.raises(ValueError):
        Tracker(TrackerConfig(), mode="magic")


def _walk_into_gap(with_frames):
    """A straight walk whose IMU goes silent for 2 s at t=15 s; the camera keeps running or not."""
    walk = synth_path_walk(11, [(0.0, 0.0), (40.0, 0.0)], **NOISY)
    tracker = Tracker(TrackerConfig(), *walk.start, mode="pdr")
    after = None
    for s in walk.imu:
        if 15.0 <= s.t_s < 17.0:
            if with_frames and round(s.t_s * 100) % 5 == 0:
                tracker.note_frame(s.t_s)
            continue
        tracker.on_imu(s)
        if after is None and s.t_s >= 17.0:
            after = tracker.pose()
    truth_x = next(t.x_m for t in walk.truth if t.t_s >= after.t_s)
    return tracker, after, truth_x


def test_an_imu_stall_coasts_at_the_walking_speed_and_widens_the_heading():
    tracker, after, truth_x = _walk_into_gap(with_frames=True)
    assert tracker.stats.used["imu_gap"] == 1
    assert abs(after.x_m - truth_x) < 0.6  # 2.5 m walked in the gap, carried on at the last speed
    assert after.cov[18] > 0.5  # heading variance [rad^2]: the turns in the gap are unknown


def test_a_gap_without_frames_does_not_coast():
    """No frame in the gap either: maybe the clock jumped forward, so nothing is extrapolated."""
    tracker, after, truth_x = _walk_into_gap(with_frames=False)
    assert tracker.stats.used["imu_gap"] == 1
    assert truth_x - after.x_m > 1.5


def test_along_track_sigma_grows_with_the_distance_walked_blind_and_falls_back_with_flow():
    """Camera lost (no tape, no flow) after the flow has learnt the step gain: the gain's own
    variance is then small, yet the PDR's step lengths drift linearly with the distance walked.
    The along-track sigma must reach about blind_drift_frac x that distance (so that guidance can
    say it is unsure), and stop growing fast once the flow measures the steps again."""
    walk = synth_path_walk(11, [(0.0, 0.0), (80.0, 0.0)], **NOISY)
    blind = (20.0, 50.0)  # [s] no camera

    def skip(item):
        return not isinstance(item, ImuSample) and blind[0] <= item[1].t_s < blind[1]

    def sigma_along_at(poses, t_s):
        p = min(poses, key=lambda q: abs(q.t_s - t_s))
        return math.sqrt(np.array(p.cov).reshape(5, 5)[0, 0]), p  # the walk is along +x

    def blind_run(config):
        tracker = Tracker(config, *walk.start, mode="fused")
        return tracker, run_tracker(tracker, walk, skip=skip)

    cfg = TrackerConfig(reported_sigma_scale=1.0)  # the filter's own covariance, as its model has it
    tracker, poses = blind_run(cfg)
    before, p0 = sigma_along_at(poses, blind[0])
    end, p1 = sigma_along_at(poses, blind[1] - 0.05)
    walked = p1.x_m - p0.x_m
    assert walked > 20.0
    assert end >= 0.8 * cfg.blind_drift_frac * walked > 2 * before  # linear growth while blind
    _, off_poses = blind_run(TrackerConfig(blind_drift_frac=0.0, reported_sigma_scale=1.0))
    end_off, _ = sigma_along_at(off_poses, blind[1] - 0.05)
    assert end_off < 0.8 * end  # step noise and the learnt gain alone stay below it
    # the flow is back: it measures the steps again, so sigma stops growing that fast (only a
    # marker or junction would pull the position itself back)
    growth_blind = end - sigma_along_at(poses, blind[1] - 10.0)[0]
    growth_after = sigma_along_at(poses, blind[1] + 10.0)[0] - end
    assert growth_after < 0.3 * growth_blind
    assert tracker.blind_m < 2.0
