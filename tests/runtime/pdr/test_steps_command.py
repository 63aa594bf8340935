"""`arianna steps` on the real Oxford step-counter files, on a CSV, and on a recording folder."""

from __future__ import annotations

import json

import numpy as np
import pytest
from pdr_synth import synth_walk

from runtime.cli import main
from runtime.recording import RecordingMeta, RecordingWriter

OXFORD_ARGS = ["--format", "csv", "--columns", "t_ns,ax,ay,az,_,_,_", "--no-header", "--json"]


def run_json(capsys, argv):
    code = main(argv)
    out = capsys.readouterr().out.strip().splitlines()
    return code, [json.loads(line) for line in out]


def oxford_truth(path):
    data = np.loadtxt(path, delimiter=",")
    return int(data[-1, 5])


@pytest.mark.parametrize(
    "position, tolerance",
    [("hand", 0.02), ("frontpocket", 0.10), ("backpocket", 0.10), ("bag", 0.10), ("neckpouch", 0.10), ("armband", 0.10)],
)
def test_oxford_step_counts(shared_data, capsys, position, tolerance):
    path = next((shared_data / "oxford-step-counter").glob(f"user1_{position}_*.csv"))
    code, lines = run_json(capsys, ["steps", str(path), *OXFORD_ARGS])
    summary = lines[-1]
    truth = oxford_truth(path)
    assert code == 0 and summary["kind"] == "summary"
    assert abs(summary["steps"] - truth) <= tolerance * truth, (position, summary["steps"], truth)
    assert len(lines) == summary["steps"] + 1
    assert 80.0 < summary["cadence_steps_per_min"] < 130.0


def test_csv_with_header_and_distance_for_beta(tmp_path, capsys):
    walk = synth_walk(11, segments=(("still", 2.0), ("walk", 20.0)), step_m=0.7, beta_m=0.5)
    path = tmp_path / "imu.csv"
    rows = ["t_s,ax,ay,az,gx,gy,gz"] + [",".join(f"{v:.6f}" for v in (s.t_s, s.ax, s.ay, s.az, s.gx, s.gy, s.gz))
                                         for s in walk.samples]
    path.write_text("\n".join(rows) + "\n")
    code, lines = run_json(capsys, ["steps", str(path), "--beta", "0.5", "--json"])
    summary = lines[-1]
    assert code == 0
    assert abs(summary["steps"] - len(walk.step_times)) <= 1
    assert summary["distance_m"] == pytest.approx(0.7 * len(walk.step_times), rel=0.06)
    assert summary["cadence_steps_per_min"] == pytest.approx(1.8 * 60, rel=0.03)


def test_recording_folder(tmp_path, capsys):
    walk = synth_walk(12, segments=(("still", 2.0), ("walk", 10.0)))
    rec = tmp_path / "rec"
    with RecordingWriter(rec, RecordingMeta(device="test", source="test")) as w:
        for s in walk.samples:
            w.add_imu(s)
    code, lines = run_json(capsys, ["steps", str(rec), "--json"])
    assert code == 0
    assert abs(lines[-1]["steps"] - len(walk.step_times)) <= 1


def test_text_output_lists_steps(tmp_path, capsys):
    walk = synth_walk(13, segments=(("walk", 5.0),))
    path = tmp_path / "imu.csv"
    path.write_text("\n".join(f"{s.t_s * 1e9:.0f},{s.ax},{s.ay},{s.az}" for s in walk.samples))
    assert main(["steps", str(path), "--columns", "t_ns,ax,ay,az", "--no-header", "--list"]) == 0
    out = capsys.readouterr().out
    assert "steps in" in out and "distance" in out and "period_s" in out


def test_bad_inputs_exit_2(tmp_path, capsys):
    assert main(["steps", str(tmp_path / "missing.csv")]) == 2
    bad = tmp_path / "bad.csv"
    bad.write_text("1,2,3\n")
    assert main(["steps", str(bad), "--columns", "t_s,ax,ay,az", "--no-header"]) == 2
    assert main(["steps", str(bad), "--columns", "time,ax,ay,az", "--no-header"]) == 2
    assert main(["steps", str(bad), "--beta", "-1"]) == 2
    assert "error" in capsys.readouterr().err


def test_error_table_over_files_with_a_truth_column(tmp_path, capsys):
    paths = []
    for seed in (21, 22):
        walk = synth_walk(seed, segments=(("still", 2.0), ("walk", 15.0), ("still", 1.0)))
        truth = [sum(1 for t in walk.step_times if t <= s.t_s) for s in walk.samples]
        path = tmp_path / f"w{seed}.csv"
        path.write_text("".join(f"{int(round(s.t_s * 1e9)) + 10**12},{s.ax:.6f},{s.ay:.6f},{s.az:.6f},{n + 5}\n"
                                for s, n in zip(walk.samples, truth)))
        paths.append(str(path))
    argv = ["steps", *paths, "--columns", "t_ns,ax,ay,az,gt", "--truth", "gt", "--json"]
    code, lines = run_json(capsys, argv)
    assert code == 0 and [r["kind"] for r in lines] == ["file", "file", "summary"]
    assert all(r["truth"] == 27 and abs(r["steps"] - 27) <= 1 for r in lines[:2])
    assert lines[-1]["ok"] and lines[-1]["worst_abs_error_pct"] <= 100 / 27
    assert main(argv[:-1] + ["--max-worst-pct", "-1"]) == 1  # over the bound: exit 1
    assert "FAIL" in capsys.readouterr().out
    assert main(["steps", *paths]) == 2  # several files need --truth
