"""Property tests: any tape polyline (sharp turns, short segments) gives a sane, exact clean walk."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from runtime.sim import simulate
from runtime.venue.model import Edge, Node, Venue
from sim_helpers import heading_from_gyro, short_config, wrap


@st.composite
def polylines(draw):
    n = draw(st.integers(1, 4))
    turns = draw(st.lists(st.floats(-2.6, 2.6), min_size=n - 1, max_size=n - 1))
    lengths = draw(st.lists(st.floats(0.8, 5.0), min_size=n, max_size=n))
    pts, heading = [(0.0, 0.0)], draw(st.floats(-math.pi, math.pi))
    for k, length in enumerate(lengths):
        if k:
            heading += turns[k - 1]
        x, y = pts[-1]
        pts.append((x + length * math.cos(heading), y + length * math.sin(heading)))
    return pts


@settings(max_examples=12, deadline=None)
@given(pts=polylines(), seed=st.integers(0, 1000))
def test_any_tape_gives_a_sane_clean_walk(pts, seed):
    venue = Venue("prop", "prop", nodes=(Node("a", *pts[0], "end"), Node("b", *pts[-1], "end")),
                  edges=(Edge("e", "a", "b", points=tuple(pts[1:-1])),))
    sim = simulate(venue, ["a", "b"], short_config().clean(), seed)
    tl, tr = sim.timeline, sim.track
    assert np.all(np.diff(tl.along_m) >= -1e-12)
    assert np.isfinite(sim.imu.acc_mps2).all() and np.isfinite(sim.imu.gyro_rads).all()
    assert math.hypot(tr.x_m[-1] - pts[-1][0], tr.y_m[-1] - pts[-1][1]) < 0.02
    assert np.abs(wrap(heading_from_gyro(sim) - tr.yaw_rad)).max() < math.radians(1.0)
    assert np.abs(np.gradient(tr.yaw_rad, tl.dt_s)).max() < 8.0  # [rad/s] a hand can turn that fast, no faster
    assert len(sim.truth_steps) >= 1 and np.all(tl.step_length_m < 1.0)


@settings(max_examples=8, deadline=None)
@given(pts=polylines(), seed=st.integers(0, 1000))
def test_any_tape_gives_a_bounded_noisy_walk(pts, seed):
    venue = Venue("prop", "prop", nodes=(Node("a", *pts[0], "end"), Node("b", *pts[-1], "end")),
                  edges=(Edge("e", "a", "b", points=tuple(pts[1:-1])),))
    sim = simulate(venue, ["a", "b"], short_config(), seed)
    assert np.abs(sim.path.cross_track_m).max() < 0.9
    acc = np.linalg.norm(sim.imu.acc_mps2, axis=1)
    assert 2.0 < acc.min() and acc.max() < 25.0  # a hand-held phone, not a dropped one
