"""Scoring against truth: the same figures as the per-pose reference, and O(n log n) on long walks (issue 23, F9)."""

from __future__ import annotations

import math
import time

import numpy as np

from runtime.guidance.engine import TurnPass
from runtime.mapmatch.hmm import to_match
from runtime.nav.accuracy import NODE_PASS_M, PASS_WINDOW_S, SAME_EDGE_M, _passage_near, nav_accuracy, turn_checks
from runtime.nav.navigator import NavRecord
from runtime.values import Pose, TruthSample

COV = (0.01,) + (0.0,) * 24


def _along(t: np.ndarray, lap_s: float, length_m: float) -> np.ndarray:
    """Distance along the route at times ``t``: there on even laps, back on odd ones."""
    frac = (t % lap_s) / lap_s
    return np.where((t // lap_s) % 2 == 0, frac, 1.0 - frac) * length_m


def _walk(graph, laps: int, truth_hz: float, pose_hz: float, seed: int):
    """Truth and a noisy matched track going along the museum's entrance -> garden route and back."""
    rng = np.random.default_rng(seed)
    route = graph.route("entrance", "garden_end")
    line = np.asarray(graph.route_polyline(route).coords)
    cum = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(line, axis=0).T))])
    lap_s = route.length_m / 1.2
    tt = np.arange(int(laps * lap_s * truth_hz)) / truth_hz
    a = _along(tt, lap_s, cum[-1])
    truth = [TruthSample(t, x, y, 0.0) for t, x, y in
             zip(tt.tolist(), np.interp(a, cum, line[:, 0]).tolist(), np.interp(a, cum, line[:, 1]).tolist())]
    pt = np.arange(int(laps * lap_s * pose_hz)) / pose_hz
    a = np.clip(_along(pt, lap_s, cum[-1]) + rng.normal(0.0, 0.3, pt.shape), 0.0, cum[-1])
    px = np.interp(a, cum, line[:, 0]) + rng.normal(0.0, 0.1, pt.shape)
    py = np.interp(a, cum, line[:, 1]) + rng.normal(0.0, 0.1, pt.shape)
    track = []
    for k, (t, x, y) in enumerate(zip(pt.tolist(), px.tolist(), py.tolist())):
        near = graph.nearest(x, y)
        pose = Pose(t, x, y, 0.7, near.bearing_rad, 0.5, COV)
        if k % 13 == 7:  # now and then matched to a far tape: the truth is not on the matched edge
            near = graph.position("east_cafe", 2.0)
        track.append(NavRecord(pose, None if k % 97 == 5 else to_match(t, near, 0.9), True))
    passes = [TurnPass(n, 0.0, t, 0.0, t - 3.0, t - 1.0, "") for t in np.arange(5.0, laps * lap_s, 17.0).tolist()
              for n in ("hall", "cross")]
    return truth, track, passes


def _reference(graph, truth, track, passes):
    """The figures as scoring computed them before the time index: the truth arrays rebuilt for every
    pose, every passage searched over the whole walk."""
    def xy(t):
        ts = np.array([s.t_s for s in truth])
        return np.interp(t, ts, [s.x_m for s in truth]), np.interp(t, ts, [s.y_m for s in truth])

    along, cross, right = [], [], 0
    for rec in track:
        if rec.match is None:
            continue
        tx, ty = xy(rec.pose.t_s)
        b = rec.match.bearing_rad
        cross.append((rec.pose.x_m - tx) * -math.sin(b) + (rec.pose.y_m - ty) * math.cos(b))
        pos = graph.project_on(rec.match.edge_id, float(tx), float(ty))
        if pos.distance_m <= SAME_EDGE_M:
            right += 1
            along.append(rec.match.offset_m - pos.offset_m)
    ts = np.array([s.t_s for s in truth])
    pts = np.array([(s.x_m, s.y_m) for s in truth])
    passed = []
    for p in passes:
        node = graph.venue.node(p.node_id)
        passed.append(_passage_near(ts, np.hypot(pts[:, 0] - node.x_m, pts[:, 1] - node.y_m), p.t_s))
    return np.array(along), np.array(cross), right, passed


def test_scoring_equals_the_per_pose_reference(museum):
    truth, track, passes = _walk(museum, laps=2, truth_hz=10.0, pose_hz=5.0, seed=3)
    along, cross, right, passed = _reference(museum, truth, track, passes)
    acc = nav_accuracy(museum, truth, track, passes)
    n = sum(r.match is not None for r in track)
    assert acc.samples == n and right < n  # some samples off the matched edge: both branches checked
    assert acc.right_edge_pct == 100.0 * right / n
    assert acc.along_rms_m == float(np.sqrt(np.mean(along * along)))
    assert acc.along_max_m == float(np.max(np.abs(along)))
    assert acc.cross_rms_m == float(np.sqrt(np.mean(cross * cross)))
    checks = turn_checks(museum, truth, passes)
    got = [c.truth_t_s for c in checks]
    assert len(got) == len(passed) and sum(math.isfinite(t) for t in got) > 5
    assert all((math.isnan(a) and math.isnan(b)) or a == b for a, b in zip(got, passed))


def test_passage_window_widens_to_whole_runs():
    """A long run near the node crossing the window's edge: its closest approach is inside the
    window only when the whole run is looked at."""
    from runtime.nav.accuracy import _window

    ts = np.arange(0.0, 200.0, 0.1)
    d = np.full(ts.shape, 10.0)
    run = (ts >= 20.0) & (ts < 80.0)  # near the node from 20 s to 80 s, closest at 25 s
    d[run] = 0.2 + np.abs(ts[run] - 25.0) / 100.0
    lo, hi = _window(ts, lambda i: bool(d[i] <= NODE_PASS_M), 50.0)
    assert ts[lo] <= 20.0 and ts[hi - 1] >= 79.9
    assert _passage_near(ts[lo:hi], d[lo:hi], 50.0) == _passage_near(ts, d, 50.0)
    assert math.isclose(_passage_near(ts, d, 50.0), 25.0)
    assert math.isnan(_passage_near(ts, d, 25.0 + PASS_WINDOW_S + 60.0))


def test_hour_long_walk_scores_in_seconds(museum):
    """F9: scoring a 2-hour walk was quadratic (> 1 000 s, never finished); an hour of truth at
    100 Hz, a pose a second, a prompted turn every 8.5 s (the old scoring: minutes)."""
    laps = int(3600.0 / (museum.route("entrance", "garden_end").length_m / 1.2)) + 1
    truth, track, passes = _walk(museum, laps=laps, truth_hz=100.0, pose_hz=1.0, seed=5)
    assert truth[-1].t_s > 3600.0 and len(truth) > 360_000
    t0 = time.process_time()
    acc = nav_accuracy(museum, truth, track, passes)
    cpu_s = time.process_time() - t0
    assert acc.samples > 3_500 and acc.turns == len(passes) > 400
    assert cpu_s < 20.0, f"scoring a 1-hour walk took {cpu_s:.0f} s of CPU"
