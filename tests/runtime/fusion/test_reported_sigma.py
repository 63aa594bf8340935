"""The fused tracker reports its position covariance inflated by the NEES-derived factor (issue 20):
the filter keeps its own, the reported one stays a covariance, PDR-only reports its own as it is."""

from __future__ import annotations

import math

import numpy as np

from runtime.evaluation.experiments import RunScores
from runtime.evaluation.report import NEES68_2D, format_coverage
from runtime.fusion.config import TrackerConfig
from runtime.fusion.tracker import Tracker


def test_the_reported_position_block_is_scaled_and_the_filter_keeps_its_own():
    k = TrackerConfig().reported_sigma_scale
    assert 1.0 < k < 2.0
    fused = Tracker(TrackerConfig(), 1.0, 2.0, 0.3, mode="fused")
    fused.ekf.P[0, 1] = fused.ekf.P[1, 0] = 0.01  # a correlated covariance
    fused.ekf.P[0, 3] = fused.ekf.P[3, 0] = 0.002
    before = fused.ekf.P.copy()
    cov = np.array(fused.pose().cov).reshape(5, 5)
    assert np.array_equal(fused.ekf.P, before)  # the filter's own covariance is untouched
    assert np.allclose(cov[:2, :2], k * k * before[:2, :2]) and np.allclose(cov[2:, 2:], before[2:, 2:])
    assert np.allclose(cov[:2, 3], k * before[:2, 3])  # D P D: position-heading terms x k
    assert np.all(np.linalg.eigvalsh(cov) >= -1e-12)  # still a covariance
    assert math.isclose(fused.pose().pos_sigma_m, k * math.sqrt(before[0, 0] + before[1, 1]))
    pdr = Tracker(TrackerConfig(), 1.0, 2.0, 0.3, mode="pdr")
    assert np.allclose(np.array(pdr.pose().cov).reshape(5, 5), pdr.ekf.P)
    plain = Tracker(TrackerConfig(reported_sigma_scale=1.0), 1.0, 2.0, 0.3, mode="fused")
    assert np.allclose(np.array(plain.pose().cov).reshape(5, 5), plain.ekf.P)


def test_eval_prints_the_coverage_and_the_factor_the_sigma_is_off_by():
    def run(mode, c1, c2, nees68, n):
        return RunScores(scenario="s", mode=mode, seed=1, distance_m=10.0, duration_s=10.0, checkpoint_mean_m=0.1,
                         checkpoint_max_m=0.2, end_error_m=0.1, end_error_pct=1.0, along_rms_m=0.1,
                         right_edge_pct=100.0, n_poses=n, gated=0, cpu_s=0.1, sigma1_pct=c1, sigma2_pct=c2, nees68=nees68)

    line = format_coverage([run("fused", 60.0, 90.0, NEES68_2D, 100), run("fused", 70.0, 90.0, NEES68_2D, 300),
                            run("pdr", 99.0, 100.0, NEES68_2D / 16.0, 100)])
    assert "fused 68% / 90%, sigma off by x1.00" in line and "pdr 99% / 100%, sigma off by x0.25" in line
