"""bench --venue-size: one size measured in-process gives every figure; the targets judge both
load + validate figures and leave the density figure out."""

from __future__ import annotations

import math

from runtime.evaluation.bench_venue import FIGURES, VenueCost, measure_one
from runtime.evaluation.bench_venue_report import venue_table, venue_targets


def test_the_demo_museum_gives_every_figure(tmp_path, monkeypatch):
    monkeypatch.setenv("ARIANNA_CACHE_DIR", str(tmp_path / "outer"))  # measure_one sets its own; restored after
    got: dict = {}
    measure_one("demo", str(tmp_path), lambda name, value: got.__setitem__(name, value))
    assert set(FIGURES) <= set(got), set(FIGURES) - set(got)
    assert got["edges"] == 14 and all(math.isfinite(got[k]) and got[k] >= 0 for k in FIGURES)
    assert got["validate_cached_s"] < got["validate_s"]  # a hit replays, it does not validate
    assert 1.0 <= got["cands_mean"] <= 8.0
    assert got["load_s_per_ke"] == got["load_s"] * 1000.0 / 14 and got["graph_s_per_ke"] == got["graph_s"] * 1000.0 / 14


def test_targets_judge_both_load_and_validate_figures_and_not_the_density():
    figures = {k: 1.0 for k in FIGURES}
    big = VenueCost("50000", 50_000, {**figures, "load_s": 4.0, "validate_s": 7.0, "validate_cached_s": 0.1,
                                     "update_p99_us": 400.0, "peak_rss_mb": 450.0})
    demo = VenueCost("demo", 14, dict(figures))
    small = VenueCost("1000", 1000, {**figures, "cands_mean": 9.0, "nearest_us": 1.4})
    ts = {t.name: t for t in venue_targets([demo, small, big])}
    assert not ts["50000 edges: load+validate_s"].ok and ts["50000 edges: load+validate_s"].value == 11.0
    assert ts["50000 edges: load+validate_cached_s"].ok and ts["50000 edges: load+validate_cached_s"].value == 4.1
    assert ts["1000 edges vs demo: nearest_us <= 1.5x"].ok
    assert not any("cands_mean" in name for name in ts)
    table = venue_table([demo, small, big])
    assert "candidates per pose" in table and "validate, cached [s]" in table and "load per 1 000 e [s]" in table


def test_the_linear_stages_are_compared_with_the_demo_per_edge_the_queries_as_they_are():
    """70 times the tapes cost 70 times the load: judged per 1 000 edges; a query is judged as it is."""
    demo_f = {k: 1.0 for k in FIGURES}
    demo_f.update({"load_s": 0.005, "load_s_per_ke": 0.005 * 1000 / 14, "update_p50_us": 50.0})
    small_f = {k: 1.0 for k in FIGURES}
    small_f.update({"load_s": 0.08, "load_s_per_ke": 0.08, "update_p50_us": 80.0})
    ts = {t.name: t for t in venue_targets([VenueCost("demo", 14, demo_f), VenueCost("1000", 1000, small_f)])}
    assert "1000 edges vs demo: load_s <= 1.5x" not in ts  # the absolute load: 16x, as 70x the tapes must
    assert ts["1000 edges vs demo: load_s_per_ke <= 1.5x"].ok
    assert not ts["1000 edges vs demo: update_p50_us <= 1.5x"].ok  # 1.6x: judged as measured
