"""A turn on the spot while the accelerometer says "still" is no gyro bias (soak issue)."""

from __future__ import annotations

import math

import numpy as np

from runtime.pdr.heading import HeadingIntegrator

UP = (0.0, 0.0, 1.0)
DT = 0.01  # [s]


def test_a_pivot_while_still_is_integrated_and_not_taken_as_bias():
    rng = np.random.default_rng(3)
    bias_z = 0.004  # [rad/s]
    h = HeadingIntegrator()
    t = 0.0
    rate = math.pi / 2.5  # [rad/s] 180 deg in 2.5 s
    phases = [(5.0, 0.0), (2.5, rate), (15.0, 0.0)]  # (duration s, true yaw rate rad/s), all "still"
    for dur, w in phases:
        for _ in range(int(round(dur / DT))):
            t += DT
            h.update(t, 0.0, 0.0, bias_z + w + rng.normal(0.0, 0.002), UP, DT, still=True)
    assert abs(h.bias[2] - bias_z) < 0.002
    assert abs(h.heading_rad - math.pi) < math.radians(5.0)
