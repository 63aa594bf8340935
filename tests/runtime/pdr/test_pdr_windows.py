"""The PDR's running sums and cached constants give what a direct computation over the window gives."""

from __future__ import annotations

import math

import numpy as np

from runtime.pdr.activity import ActivityClassifier, ActivityConfig
from runtime.pdr.heading import HeadingIntegrator


def test_activity_sigma_is_the_spread_of_the_samples_in_the_window():
    rng = np.random.default_rng(11)
    cfg = ActivityConfig(window_s=0.5)
    clf = ActivityClassifier(cfg)
    t = np.cumsum(rng.uniform(0.005, 0.02, size=600))  # uneven sampling
    acc = rng.normal(0.0, 1.5, size=(600, 3)) + np.array([0.0, 3.0, 9.0])
    for k in range(len(t)):
        clf.update(float(t[k]), *map(float, acc[k]))
        inside = acc[(t >= t[k] - cfg.window_s) & (t <= t[k])]
        expected = math.sqrt(float(np.var(inside, axis=0).sum())) if len(inside) >= 2 else 0.0
        assert abs(clf.sigma_mps2 - expected) < 1e-9


def test_a_still_period_after_walking_starts_from_nothing():
    """Walking samples leave no trace in the bias: the same still period gives the same bias."""
    rng = np.random.default_rng(12)
    still = [(0.01 * k, *(rng.normal(0.0, 0.002, 3) + [0.003, -0.002, 0.01])) for k in range(400)]
    up = (0.0, 0.3, 0.95)
    fresh, walked = HeadingIntegrator(), HeadingIntegrator()
    for k in range(300):  # walking first: turning, shaking
        walked.update(-3.0 + 0.01 * k, *rng.normal(0.0, 0.5, 3), up, 0.01, False)
    for t_s, gx, gy, gz in still:
        fresh.update(t_s, gx, gy, gz, up, 0.01, True)
        walked.update(t_s, gx, gy, gz, up, 0.01, True)
    assert fresh.bias_updates > 0 and walked.bias_updates == fresh.bias_updates
    assert walked.bias == fresh.bias
