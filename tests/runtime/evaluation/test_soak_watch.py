"""The soak's bookkeeping (runtime.evaluation.soak_watch): errors, windows, passages and what led to them."""

from __future__ import annotations

import math

import numpy as np
import pytest

from runtime.evaluation.soak_sim import SimTruth
from runtime.evaluation.soak_watch import PASSAGE_GAP_S, WINDOW_S, PoseError, SoakWatch
from runtime.values import GuidanceEvent, Pose


def _truth(duration_s: float = 1300.0, rate_hz: float = 10.0) -> SimTruth:
    """Walking east at 1 m/s."""
    t = np.arange(0.0, duration_s + 1e-9, 1.0 / rate_hz)
    return SimTruth(t, t.copy(), np.zeros_like(t), np.zeros_like(t))


def _pose(t_s: float, x_m: float, y_m: float = 0.0, sigma_m: float = 0.2) -> Pose:
    cov = [0.0] * 25
    cov[0] = cov[6] = sigma_m**2 / 2.0
    return Pose(t_s=t_s, x_m=x_m, y_m=y_m, step_m=0.7, heading_rad=0.0, beta_m=0.48, cov=tuple(cov))


def _before(error_m: float) -> PoseError:
    return PoseError(error_m, 0.1, error_m, 0.0)


def test_errors_windows_and_marker_passages():
    w = SoakWatch(_truth())
    for t in [t for t in range(0, 1201, 10) if t != 600]:
        w.pose(_pose(float(t), t + (0.2 if t < 600 else 0.6)))  # error 0.2 m first half, 0.6 m after
    w.fixes(100.0, ["m_hall"], _before(0.4))
    w.fixes(100.0 + PASSAGE_GAP_S / 2, ["m_hall"], _before(0.1))  # same passage: ignored
    w.fixes(300.0, ["m_hall", "m_east"], _before(0.7))  # a new passage of m_hall and a first one of m_east
    w.fixes(301.0, ["m_east"], _before(math.nan))
    w.windows(1200.0)
    f = w.fig
    assert f.poses == 120 and f.max_error_m == pytest.approx(0.6) and f.max_error_t_s == 610.0
    assert [(p.t_s, p.landmark, p.previous) for p in f.passages] == [
        (100.0, "m_hall", ""), (300.0, "m_hall", "m_hall"), (300.0, "m_east", "m_hall")]
    assert [p.error_m for p in f.passages] == [0.4, 0.7, 0.7]
    assert f.first_window[0] == pytest.approx(0.2) and f.last_window[0] == pytest.approx(0.6)
    assert f.window_s == pytest.approx(400.0)  # 20 min of walk: windows of a third of it
    assert f.max_gap_m == pytest.approx(200.0, abs=0.2)  # the truth walked 1 m/s from 100 to 300 s


def test_short_walk_windows_are_a_third_of_it():
    w = SoakWatch(_truth(100.0))
    for t in range(91):
        w.pose(_pose(float(t), t + (0.1 if t < 30 else 0.5)))
    w.windows(90.0)
    assert w.fig.window_s == pytest.approx(30.0)
    assert w.fig.first_window[0] == pytest.approx(0.1, abs=0.02) and w.fig.last_window[0] == pytest.approx(0.5)


def test_passage_says_what_the_walker_did_since_the_last_one():
    """Walk 10 m east, stand 6 s, turn left on the spot within 2 s, walk 5 m north; then a fix."""
    dt = 0.01
    seg = [(10.0, lambda s: (s, 0.0, 0.0)), (6.0, lambda s: (10.0, 0.0, 0.0)),
           (2.0, lambda s: (10.0, 0.0, math.pi / 2 * s / 2.0)), (5.0, lambda s: (10.0, s, math.pi / 2))]
    t, x, y, yaw, t0 = [], [], [], [], 0.0
    for length_s, at in seg:
        for s in np.arange(0.0, length_s, dt):
            px, py, pyaw = at(s)
            t.append(t0 + s), x.append(px), y.append(py), yaw.append(pyaw)
        t0 += length_s
    w = SoakWatch(SimTruth(*map(np.array, (t, x, y, yaw))))
    w.fixes(0.5, ["m_a"], _before(0.1))
    w.events([GuidanceEvent(3.0, "turn", "Turn left"), GuidanceEvent(9.0, "turn", "Turn left"),
              GuidanceEvent(12.0, "reroute", "Re-routing")])
    w.pose(_pose(22.9, 10.3, 4.9, sigma_m=0.5))
    before = w.last
    w.pose(_pose(23.0, 10.0, 5.0, sigma_m=0.05))  # the fix corrected the pose
    w.fixes(23.0, ["m_b"], before)
    p = w.fig.passages[-1]
    assert (p.landmark, p.previous) == ("m_b", "m_a") and p.error_m == pytest.approx(0.3, abs=0.02)
    assert p.since_s == pytest.approx(22.5) and p.walked_m == pytest.approx(14.5, abs=0.1)
    assert p.stopped_s == pytest.approx(8.0, abs=0.1)  # standing 6 s and turning on the spot 2 s
    assert p.turned_deg == pytest.approx(90.0, abs=10.0)
    assert p.sigma_m == pytest.approx(0.5, rel=0.01) and p.events == "reroute 1, turn 2"
    # truth at 22.9 s: (10, 4.9) heading north; the pose (10.3, 4.9) is 0.3 m to its right, not ahead
    assert p.along_m == pytest.approx(0.0, abs=0.02) and p.cross_m == pytest.approx(-0.3, abs=0.02)
    assert "m_b" in p.line() and "since m_a" in p.line() and "reroute 1" in p.line()


def test_bookkeeping_does_not_grow_on_a_long_walk():
    """Errors are kept for the first and the last window only, in buffers allocated up front."""
    w = SoakWatch(_truth(4 * WINDOW_S))
    buffers = (w._first, w._last)
    sizes = [b.nbytes for b in buffers]
    for k in range(int(4 * WINDOW_S * 10)):
        t = k / 10.0
        w.pose(_pose(t, t + (0.3 if t < 2 * WINDOW_S else 0.7)))
    assert w._first is buffers[0] and w._last is buffers[1] and [b.nbytes for b in buffers] == sizes
    w.windows(4 * WINDOW_S - 0.1)
    assert w.fig.first_window[0] == pytest.approx(0.3) and w.fig.last_window[0] == pytest.approx(0.7)


def test_minute_line_reports_the_last_minute_and_starts_a_new_one():
    w = SoakWatch(_truth())
    for t in range(60):
        w.pose(_pose(float(t), t + 0.5))
    assert "mean  0.50 max  0.50 m" in w.minute_line(60.0)
    w.pose(_pose(61.0, 61.1))
    assert "mean  0.10 max  0.10 m" in w.minute_line(120.0) and "overall max  0.50 m" in w.minute_line(120.0)
