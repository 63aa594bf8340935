"""The IMU noise makes a PDR-only baseline drift by a few % of the distance, as in the paper
(3.1 m over the 76 m outdoor path), and by almost nothing when the walk is clean."""

from __future__ import annotations

import math

import numpy as np
import pytest

from runtime.sim import simulate
from runtime.sim.scenarios import SCENARIOS
from runtime.venue.loader import find_venue, load_venue


def _pdr_end_error_m(sim) -> float:
    """A plain PDR: bias and gravity from the stand-still, low-passed gravity, gyro about gravity,
    Weinberg with the profile's nominal beta on the true step intervals."""
    imu, t = sim.imu, sim.imu.t_s
    still = t < sim.config.stand_still_s - 0.5
    g0 = imu.acc_mps2[still].mean(axis=0)
    bias = imu.gyro_rads[still].mean(axis=0)
    up, cur, k = np.empty_like(imu.acc_mps2), imu.acc_mps2[0].copy(), 0.01  # 1 s low-pass at 100 Hz
    for i, a in enumerate(imu.acc_mps2):
        cur += k * (a - cur)
        up[i] = cur / np.linalg.norm(cur)
    rate = np.sum((imu.gyro_rads - bias) * up, axis=1)
    heading = sim.track.yaw_rad[0] + np.concatenate([[0.0], np.cumsum(0.5 * (rate[1:] + rate[:-1]) * np.diff(t))])
    vert = np.sum(imu.acc_mps2 * up, axis=1) - np.linalg.norm(g0)
    x, y = sim.track.x_m[0], sim.track.y_m[0]
    for st in sim.truth_steps:
        sel = (t >= st.t_s) & (t < st.t_s + st.period_s)
        if sel.sum() < 3:
            continue
        length = sim.config.weinberg_beta_m * (vert[sel].max() - vert[sel].min()) ** 0.25
        h = np.interp(st.t_s + st.period_s / 2, t, heading)
        x, y = x + length * math.cos(h), y + length * math.sin(h)
    return math.hypot(x - sim.track.x_m[-1], y - sim.track.y_m[-1])


@pytest.fixture(scope="module")
def outdoor():
    sc = SCENARIOS["outdoor"]
    return sc, load_venue(find_venue(sc.venue_id))


def test_pdr_drifts_a_few_percent_on_the_outdoor_path(outdoor):
    sc, venue = outdoor
    rel = []
    for seed in range(4):
        sim = simulate(venue, list(sc.waypoints), sc.settings(), seed)
        assert sim.distance_m == pytest.approx(76.0, abs=1.5)
        rel.append(_pdr_end_error_m(sim) / sim.distance_m)
    assert 0.01 < float(np.mean(rel)) < 0.08
    assert max(rel) < 0.12


def test_pdr_on_a_clean_walk_ends_where_the_walker_does(outdoor):
    sc, venue = outdoor
    sim = simulate(venue, list(sc.waypoints), sc.settings().clean(), 0)
    assert _pdr_end_error_m(sim) / sim.distance_m < 0.01
