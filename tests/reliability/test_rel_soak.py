"""The soak (runtime.evaluation.soak): memory slope, verdict, the walk's wiring and its stop (issue 9).

The soak itself is a command (``arianna eval --soak``), not a test: it runs for many minutes. Its
per-pose bookkeeping is tested in tests/runtime/evaluation/test_soak_watch.py.
"""

from __future__ import annotations

import argparse
import math

import pytest

from runtime.errors import UsageError
from runtime.evaluation.soak import (
    BETWEEN_MARKERS_BOUND_M,
    MEMORY_SLOPE_BOUND_MB_H,
    SOAK_DESTINATIONS,
    SOAK_WAYPOINTS,
    SoakResult,
    format_soak,
    rss_mb,
    run_soak_command,
)
from runtime.evaluation.soak_watch import Passage, WatchFigures
from runtime.guidance.engine import find_poi
from runtime.venue.graph import VenueGraph
from runtime.venue.loader import find_venue, load_venue


def _passage(t_s: float, landmark: str, error_m: float) -> Passage:
    return Passage(t_s, landmark, error_m, "m_prev", 20.0, 15.0, 6.0, 90.0, 0.1, "turn 1")


def _figures(*passages: Passage) -> WatchFigures:
    return WatchFigures(poses=100, passages=list(passages), first_window=(0.3, 1.0), last_window=(0.3, 1.0))


def test_memory_slope_and_verdict():
    res = SoakResult(3600.0, 3000.0, 1, watch=_figures(_passage(10.0, "m", 0.5)))
    slow = MEMORY_SLOPE_BOUND_MB_H / 2.0  # [MB/h]
    res.rss = [(60.0 * k, 150.0 + (50.0 if k < 5 else 0.0) + slow / 60.0 * k) for k in range(61)]  # warm-up bump
    assert res.rss_slope_mb_h == pytest.approx(slow, abs=0.01)
    assert res.verdict() == []
    res.rss = [(60.0 * k, 150.0 + 0.1 * k) for k in range(61)]  # 6 MB/h: a per-pose leak
    assert any("memory grew 6.0 MB/h" in b for b in res.verdict())
    res.watch.passages.append(_passage(20.0, "m2", BETWEEN_MARKERS_BOUND_M + 0.1))
    res.error = "ValueError: boom"
    bad = res.verdict()
    assert any("crashed" in b for b in bad) and any("before a marker fix" in b for b in bad)
    assert [p.landmark for p in res.worst_passages(1)] == ["m2"]
    text = format_soak(res)
    assert "ValueError: boom" in text and "CRASH" in text and text.splitlines()[-1].startswith("FAIL")
    assert "worst 2 passages" in text and "since m_prev" in text
    d = res.as_dict()
    assert d["kind"] == "soak" and d["rss_slope_mb_h"] == pytest.approx(6.0, abs=0.01) and d["failed"]
    assert d["worst_passages"][0].startswith("t=") and d["marker_passages"] == 2


def test_error_growth_fails_the_soak():
    res = SoakResult(3600.0, 3000.0, 1, watch=_figures(_passage(10.0, "m", 0.5)))
    assert res.verdict() == []
    res.watch.last_window = (1.0, 1.5)
    assert any("grew" in b for b in res.verdict())


def test_no_marker_passage_is_not_a_pass():
    res = SoakResult(600.0, 500.0, 1, watch=_figures())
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
    res = run_soak(20.0, seed=2, stop=stop)
    assert res.crashes == 2 and "ValueError: boom" in res.error and res.error.startswith("t=")
    assert 1.0 < res.walked_s < 3.0 and res.duration_s == pytest.approx(20.0)
    assert res.watch.poses > 10 and res.rss and math.isnan(res.sim_peak_rss_mb)  # stopped: no simulator figures
    assert calls["items"] > 120  # the walk went on after the crashes
    assert any("crashed 2 time(s)" in b for b in res.verdict())


def test_a_short_soak_runs_to_the_end_with_the_simulator_apart():
    """The simulator streams from its own process: the walk ends with its figures, this process's RSS
    samples are the runtime's, and the navigator's track is its own bounded history."""
    from runtime.evaluation.soak import run_soak

    res = run_soak(15.0, seed=3)
    assert not res.error and res.walked_s == pytest.approx(res.duration_s, abs=0.1)
    assert math.isfinite(res.sim_peak_rss_mb) and res.sim_peak_rss_mb > 10.0
    assert res.rss and res.watch.poses > 30 and res.track_kept == res.watch.poses
    assert res.watch.max_error_m < 1.0
