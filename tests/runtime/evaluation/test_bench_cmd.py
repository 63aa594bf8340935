"""``arianna bench`` wiring and targets, on made-up measurements (the measuring itself is tested apart)."""

from __future__ import annotations

import json
import math

import pytest

import runtime.commands.bench as bench_cmd
from runtime.cli import main
from runtime.evaluation.bench_breakdown import Breakdown, StageShare
from runtime.evaluation.bench_realtime import WalkCost
from runtime.evaluation.bench_report import (
    format_duration,
    stage_table,
    targets,
    walk_table,
)
from runtime.evaluation.bench_stages import StageCost


def _walk(duration_s: float, cpu_s: float, peak_mb: float, planned_s: float | None = None) -> WalkCost:
    return WalkCost(duration_s=duration_s, planned_s=planned_s or duration_s, complete=planned_s is None,
                    distance_m=duration_s * 0.9, imu_samples=int(duration_s * 100),
                    frames=int(duration_s * 20), cpu_s=cpu_s, rtf=duration_s / cpu_s, us_per_imu=20.0,
                    us_per_frame=900.0, setup_cpu_s=0.5, rss_start_mb=150.0, peak_rss_mb=peak_mb,
                    rss_end_mb=peak_mb - 1, growth_mb_per_h=1.5, rss_samples=((60.0, 151.0), (120.0, 152.0)),
                    events={"start": 1, "turn": 2}, poses=1000, sim_cpu_s=9.0, wall_s=30.0, replay_wall_s=6.0)


def _breakdown(mixed_s: float, geometric_s: float) -> Breakdown:
    shares = [StageShare("markers: QR", 3.0, 100, 75.0), StageShare("guidance", 1.0, 100, 25.0)]
    return Breakdown(shares, 40.0, 800, mixed_s, geometric_s)


ROWS = [StageCost("Gaussian smoothing", "192x144", 6.5e-5, 6.0e-5, 20, 3),
        StageCost("Gaussian smoothing", "640x480", 2.0e-3, 1.9e-3, 20, 3),
        StageCost("mixed scheme (per frame)", "192x144", 2e-4, 2e-4, 20, 3),
        StageCost("geometric scheme", "192x144", 1.6e-3, 1.5e-3, 20, 3),
        StageCost("EKF predict (step)", "-", 1.5e-5, 1.3e-5, 200, 3),
        StageCost("colour scheme as run (every 2nd row, tape evidence)", "192x144", 1.4e-4, 1.3e-4, 20, 3)]


def test_targets_pass_and_fail_on_their_bounds():
    short, long = _walk(600, 5.0, 200.0), _walk(3600, 30.0, 219.0)
    ts = targets(short, long, _breakdown(2e-4, 1e-3), 0.3)
    assert [t.ok for t in ts] == [True, True, True, True]
    ts = targets(_walk(600, 10.0, 200.0), _walk(3600, 60.0, 221.0), _breakdown(3e-4, 1e-3), 0.3)
    assert [t.ok for t in ts] == [False, False, False, True]
    assert ts[0].value == pytest.approx(60.0) and ts[2].value == pytest.approx(0.105)
    assert not targets(short, long, _breakdown(2e-4, 0.0), 0.3)[1].ok  # no geometric figure: not a pass


def test_the_colour_scheme_as_run_and_issue_23s_real_time_factor_are_judged_when_table_1_is_given():
    from runtime.evaluation.bench_stages import COLOR_RUNTIME_ROW, color_runtime_s

    short, long = _walk(600, 2.5, 200.0), _walk(3600, 30.0, 201.0)  # 240x on the short walk
    rows = ROWS[:-1] + [StageCost(COLOR_RUNTIME_ROW, "192x144", 1.4e-4, 1.3e-4, 20, 3)]
    ts = targets(short, long, _breakdown(2e-4, 1e-3), 0.3, color_runtime_s(rows))
    assert [t.name for t in ts[4:]] == ["color_scheme", "real_time_factor_200"] and all(t.ok for t in ts)
    assert "140.0 us per frame" in ts[4].text and "target >= 200x (issue 23)" in ts[5].text
    ts = targets(_walk(600, 5.0, 200.0), long, _breakdown(2e-4, 1e-3), 0.3, 1.6e-4)
    assert [t.ok for t in ts] == [True, True, True, True, False, False]  # 160 us; 120x
    assert not targets(short, long, None, 0.3, color_runtime_s(ROWS[:-1]))[4].ok  # the row missing: not a pass


def test_the_mixed_target_is_path_detection_and_shows_the_junction_search_apart():
    from dataclasses import replace

    b = replace(_breakdown(2e-4, 1e-3), junction_s=6e-5)  # 20% without, 26% with the junction search
    t = targets(_walk(600, 5.0, 200.0), _walk(3600, 30.0, 201.0), b, 0.3)[1]
    assert t.ok and t.value == pytest.approx(0.2) and b.mixed_with_junction_ratio == pytest.approx(0.26)
    assert "mixed scheme 20% of geometric" in t.text and "adds 60.0 us per frame: 26% with it" in t.text


def test_stopped_or_missing_measurements_miss_their_targets_and_say_so():
    stopped = _walk(1500, 10.0, 205.0, planned_s=3600)
    ts = targets(_walk(600, 5.0, 200.0), stopped, None, 0.3)
    assert ts[0].ok and "stopped after 25.0 min" in ts[0].text
    assert not ts[1].ok and "not measured" in ts[1].text and "30% on the Table-1 frames" in ts[1].text
    assert not ts[2].ok and ts[2].text.startswith("not judged") and ts[2].value == pytest.approx(0.025)
    assert "| 25.0 of 60 min |" in walk_table([stopped])
    ts = targets(None, None, None, math.nan)
    assert not any(t.ok for t in ts) and all("not measured" in t.text for t in ts)


def test_runtime_errors_fail_the_bench_and_are_printed(monkeypatch, capsys):
    from dataclasses import replace

    crashed = replace(_walk(600, 5.0, 200.0), errors=2, first_errors=("t=12.30 s FrameSample: error: boom",))
    ts = targets(crashed, _walk(3600, 30.0, 201.0), _breakdown(2e-4, 1e-3), 0.3)
    assert [t.ok for t in ts] == [True, True, True, False] and "2 items" in ts[3].text
    monkeypatch.setattr(bench_cmd, "_measure", _fake_measure(crashed, _walk(3600, 30.0, 201.0),
                                                             _breakdown(2e-4, 1e-3)))
    assert main(["bench"]) == 1
    out = capsys.readouterr().out
    assert "RUNTIME ERRORS: Navigator.feed raised on 2 items" in out and "t=12.30 s FrameSample" in out


def test_tables_show_both_sizes_and_size_free_rows():
    table = stage_table(ROWS)
    assert "| Gaussian smoothing | 65.0 us / 60.0 us | 2.00 ms / 1.90 ms |" in table
    assert "| EKF predict (step) | 15.0 us / 13.0 us | (any size) |" in table
    assert "| mixed scheme (per frame) | 200.0 us / 200.0 us | – |" in table
    walks = walk_table([_walk(600, 5.0, 200.0)])
    assert "| 10 min |" in walks and "120.0x" in walks and "+1.5 MB/h" in walks
    assert format_duration(2.5) == "2.50 s" and format_duration(math.nan) == "n/a"


def _fake_measure(short, long, breakdown):
    def measure(args, plan, on_result):
        assert plan is (bench_cmd.QUICK if args.quick else bench_cmd.FULL)
        for value in (long, ROWS, breakdown, short):
            on_result(0, value)
        return short, long, ROWS, breakdown

    return measure


def test_json_lines_end_with_a_summary_and_a_missed_target_exits_1(monkeypatch, capsys):
    monkeypatch.setattr(bench_cmd, "_measure", _fake_measure(_walk(600, 10.0, 200.0), _walk(3600, 60.0, 201.0),
                                                             _breakdown(2e-4, 1e-3)))
    assert main(["bench", "--quick", "--json"]) == 1
    lines = [json.loads(line) for line in capsys.readouterr().out.splitlines()]
    kinds = [d["kind"] for d in lines]
    assert kinds[0] == "machine" and kinds[-1] == "summary"
    assert {"stage", "breakdown", "tape_schemes", "walk", "target"} <= set(kinds)
    assert lines[-1]["ok"] is False and lines[-1]["failed"] == ["real_time_factor", "real_time_factor_200"]


def test_text_report_says_pass_per_target_and_exits_0(monkeypatch, capsys):
    monkeypatch.setattr(bench_cmd, "_measure", _fake_measure(_walk(600, 2.5, 200.0), _walk(3600, 30.0, 201.0),
                                                             _breakdown(2e-4, 1e-3)))
    assert main(["bench"]) == 0
    out = capsys.readouterr().out
    assert out.count("PASS: ") == 6 and "FAIL" not in out
    assert "machine: " in out and "Table 1, measured" in out and "markers: QR" in out
    assert out.index("60-min walk") < out.index("Table 1") < out.index("10-min walk")  # printed as they come
    assert "recorded by the simulator first, then replayed" in out and "wall 30 s (6 s replaying)" in out


def test_bad_jobs_is_a_usage_error(capsys):
    assert main(["bench", "--jobs", "0"]) == 2
    assert "--jobs" in capsys.readouterr().err
