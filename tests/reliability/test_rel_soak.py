"""The soak's bookkeeping (runtime.evaluation.soak): passages, windows, memory slope, verdict (issue 9).

The soak itself is a command (``arianna eval --soak``), not a test: it runs for many minutes.
"""

from __future__ import annotations

import argparse
import math

import pytest

from runtime.errors import UsageError
from runtime.evaluation.soak import (BETWEEN_MARKERS_BOUND_M, SOAK_DESTINATIONS, SOAK_WAYPOINTS, SoakResult,
                                     _Watch, format_soak, rss_mb, run_soak_command)
from runtime.guidance.engine import find_poi
from runtime.values import Pose, TruthSample
from runtime.venue.graph import VenueGraph
from runtime.venue.loader import find_venue, load_venue


def _truth(duration_s: float = 1300.0) -> list[TruthSample]:
    """Walking east at 1 m/s."""
    return [TruthSample(t_s=float(t), x_m=float(t), y_m=0.0, heading_rad=0.0) for t in range(int(duration_s) + 1)]


def _pose(t_s: float, x_m: float, y_m: float = 0.0) -> Pose:
    return Pose(t_s=t_s, x_m=x_m, y_m=y_m, step_m=0.7, heading_rad=0.0, beta_m=0.48, cov=(0.0,) * 25)


def test_errors_windows_and_marker_passages():
    res = SoakResult(1200.0, 1200.0, 1)
    w = _Watch(res, _truth())
    for t in [t for t in range(0, 1201, 10) if t != 600]:
        w.pose(_pose(float(t), t + (0.2 if t < 600 else 0.6), 0.0))  # error 0.2 m first half, 0.6 m after
    w.fixes(100.0, ["m_hall"], 0.4)
    w.fixes(100.05, ["m_hall"], 0.1)  # same passage: ignored
    w.fixes(300.0, ["m_hall", "m_east"], 0.7)  # a new passage of m_hall and a first one of m_east
    w.fixes(301.0, ["m_east"], math.nan)
    w.windows(1200.0)
    assert res.poses == 120 and res.max_error_m == pytest.approx(0.6)
    assert [(t, lm) for t, lm, _ in res.pre_fix] == [(100.0, "m_hall"), (300.0, "m_hall"), (300.0, "m_east")]
    assert res.max_pre_fix_m == pytest.approx(0.7)
    assert res.first_window[0] == pytest.approx(0.2) and res.last_window[0] == pytest.approx(0.6)
    assert res.verdict() == []  # 0.4 m growth is under the bound
    res.last_window = (1.0, 1.5)
    assert any("grew" in b for b in res.verdict())


def test_memory_slope_and_verdict():
    res = SoakResult(3600.0, 3000.0, 1, pre_fix=[(10.0, "m", 0.5)], first_window=(0.3, 1.0), last_window=(0.3, 1.0))
    res.rss = [(60.0 * k, 400.0 + (50.0 if k < 5 else 0.0) + 0.1 * k) for k in range(61)]  # warm-up bump, then 6 MB/h
    assert res.rss_slope_mb_h == pytest.approx(6.0, abs=0.01)
    assert res.verdict() == []
    res.rss = [(60.0 * k, 400.0 + 1.0 * k) for k in range(61)]  # 60 MB/h: a leak
    assert any("memory grew" in b for b in res.verdict())
    res.pre_fix.append((20.0, "m2", BETWEEN_MARKERS_BOUND_M + 0.1))
    res.error = "ValueError: boom"
    bad = res.verdict()
    assert any("crashed" in b for b in bad) and any("before a marker fix" in b for b in bad)
    text = format_soak(res)
    assert "ValueError: boom" in text and "CRASH" in text and text.splitlines()[-1].startswith("FAIL")
    d = res.as_dict()
    assert d["kind"] == "soak" and d["rss_slope_mb_h"] == pytest.approx(60.0, abs=0.01) and d["failed"]


def test_no_marker_passage_is_not_a_pass():
    res = SoakResult(600.0, 500.0, 1, first_window=(0.3, 1.0), last_window=(0.3, 1.0))
    assert math.isnan(res.max_pre_fix_m) and res.verdict()


def test_rss_is_measured():
    assert 1.0 < rss_mb() < 100_000.0


def test_soak_walk_and_destinations_exist_in_the_demo_museum():
    venue = load_venue(find_venue("demo-museum"))
    graph = VenueGraph(venue)
    assert SOAK_WAYPOINTS[0] == SOAK_WAYPOINTS[-1]  # a loop: walked lap after lap
    for a, b in zip(SOAK_WAYPOINTS, SOAK_WAYPOINTS[1:]):
        assert graph.route(a, b).length_m > 10.0
    for dest, wp in zip(SOAK_DESTINATIONS, SOAK_WAYPOINTS[1:]):
        poi = find_poi(venue, dest)
        at = graph.resolve(wp)
        assert math.hypot(poi.x_m - at.x_m, poi.y_m - at.y_m) < 3.0 or graph.resolve(dest).edge_id == at.edge_id


@pytest.mark.parametrize("minutes", [0.0, -5.0, math.nan, 1e9])
def test_soak_minutes_out_of_range_are_a_usage_error(minutes):
    with pytest.raises(UsageError, match="--soak"):
        run_soak_command(argparse.Namespace(soak=minutes, json=True, seeds=3))


def test_a_soak_stops_on_request_and_counts_crashes_without_ending_the_walk(monkeypatch):
    from runtime.evaluation.soak import run_soak
    from runtime.nav.navigator import Navigator

    real_feed = Navigator.feed
    calls = {"items": 0, "frames": 0}

    def flaky_feed(self, item):
        calls["items"] += 1
        if calls["items"] in (50, 120):
            raise ValueError("boom")
        return real_feed(self, item)

    def stop() -> bool:
        calls["frames"] += 1
        return calls["frames"] > 40  # about two seconds of walk

    monkeypatch.setattr(Navigator, "feed", flaky_feed)
    res = run_soak(60.0, seed=2, stop=stop)
    assert res.crashes == 2 and "ValueError: boom" in res.error and res.error.startswith("t=")
    assert 1.0 < res.walked_s < 3.0 and res.duration_s == pytest.approx(60.0)
    assert calls["items"] > 120  # the walk went on after the crashes
    assert any("crashed 2 time(s)" in b for b in res.verdict())
