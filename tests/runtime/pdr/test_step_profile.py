"""Step-length calibration and the walker's profile (issue 19): calibrate-steps, eval --recording."""

from __future__ import annotations

import json

import pytest
import yaml
from pdr_synth import synth_walk

from runtime.cli import main
from runtime.errors import UsageError
from runtime.pdr.profile import StepProfile, combine, default_beta, height_profile, load_profile, save_profile
from runtime.recording import RecordingMeta, RecordingWriter
from runtime.values import TruthSample


def _recording(path, seed=31, step_m=0.7, beta_m=0.45, walk_s=30.0):
    """A straight synthetic walk along +x with its truth: 0.7 m steps made with the given beta."""
    walk = synth_walk(seed, segments=(("still", 2.0), ("walk", walk_s), ("still", 2.0)), step_m=step_m, beta_m=beta_m)
    with RecordingWriter(path, RecordingMeta(source="simulator")) as w:
        last = -1.0
        for s in walk.samples:
            if round(s.t_s, 6) > round(last, 6):  # (segment joins can repeat a time)
                w.add_imu(s)
                last = s.t_s
        for k, t in enumerate(walk.step_times):
            w.add_truth(TruthSample(t, (k + 1) * step_m, 0.0, 0.0))
    return walk


def test_height_default_and_profile_round_trip(tmp_path):
    assert default_beta(1.70) == pytest.approx(0.415 * 1.70 / 1.8)
    assert default_beta(1.90) > default_beta(1.60)
    with pytest.raises(UsageError):
        default_beta(17.0)  # centimetres given as metres... or a typo
    p = save_profile(tmp_path / "p.yaml", StepProfile(0.41, 0.02, 1.8, "x", 2))
    assert load_profile(p) == StepProfile(0.41, 0.02, 1.8, "x", 2)
    merged = combine(StepProfile(0.40, 0.02), 0.44, 0.02, "y")
    assert merged.beta_m == pytest.approx(0.42) and merged.sigma_beta_m == pytest.approx(0.02 / 2**0.5)
    (tmp_path / "bad.yaml").write_text("beta_m: lots\n")
    with pytest.raises(UsageError):
        load_profile(tmp_path / "bad.yaml")


def test_calibrate_steps_fits_the_walkers_beta_and_writes_the_profile(tmp_path, capsys):
    walk = _recording(tmp_path / "rec", beta_m=0.45)
    distance = 0.7 * len(walk.step_times)
    profile = tmp_path / "profile.yaml"
    assert main(["calibrate-steps", str(tmp_path / "rec"), "--distance-m", f"{distance}", "--profile", str(profile),
                 "--height-m", "1.75", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["beta_m"] == pytest.approx(0.45, rel=0.03)  # the Weinberg relation holds on the synthetic walk
    assert 0.0 < out["sigma_beta_m"] < 0.05 * out["beta_m"]
    saved = yaml.safe_load(profile.read_text())
    assert saved["beta_m"] == pytest.approx(out["beta_m"], abs=1e-4) and saved["height_m"] == 1.75
    assert saved["walks"] == 1
    # a second calibration is combined with the first, and narrows the uncertainty
    main(["calibrate-steps", str(tmp_path / "rec"), "--distance-m", f"{distance}", "--profile", str(profile), "--json"])
    again = json.loads(capsys.readouterr().out)
    assert again["profile_sigma_beta_m"] < out["sigma_beta_m"] and load_profile(profile).walks == 2


def test_calibrate_steps_refuses_what_it_cannot_fit(tmp_path, capsys):
    _recording(tmp_path / "rec", walk_s=8.0)
    assert main(["calibrate-steps", str(tmp_path / "rec"), "--profile", str(tmp_path / "p.yaml")]) == 2
    assert "length is unknown" in capsys.readouterr().err
    assert main(["calibrate-steps", str(tmp_path / "rec"), "--distance-m", "-3", "--profile", str(tmp_path / "p.yaml")]) == 2
    assert not (tmp_path / "p.yaml").exists()


def test_eval_recording_scores_distance_and_position_and_applies_bounds(tmp_path, capsys):
    for k, beta in enumerate((0.45, 0.45, 0.45)):
        _recording(tmp_path / f"rec{k}", seed=40 + k, beta_m=beta)
    recs = [str(tmp_path / f"rec{k}") for k in range(3)]
    code = main(["eval", "--recording", *recs, "--beta-from-first", "--max-distance-error-pct", "3", "--json"])
    lines = [json.loads(x) for x in capsys.readouterr().out.splitlines()]
    walks, summary = lines[:-1], lines[-1]
    assert code == 0 and summary["ok"] and summary["walks"] == 2
    assert walks[0]["note"] == "fit" and abs(walks[0]["distance_error_pct"]) < 1e-6
    assert summary["beta_m"] == pytest.approx(0.45, rel=0.03)
    assert all(abs(w["distance_error_pct"]) < 3.0 and w["end_position_error_m"] < 1.0 for w in walks)
    # the wrong beta: the distance is 0.5 / 0.45 - 1 = +11 % too long, over a 3 % bound: exit 1
    assert main(["eval", "--recording", *recs[1:], "--beta", "0.5", "--max-distance-error-pct", "3"]) == 1
    assert "FAIL: median distance error" in capsys.readouterr().out


def test_height_profile_is_the_start_of_a_profile():
    p = height_profile(1.70)
    assert p.walks == 0 and p.sigma_beta_m == pytest.approx(0.15 * p.beta_m)


def test_calibrate_steps_takes_the_distance_from_a_venue_route(tmp_path, capsys):
    """--venue with the recording's route: the tape length between its first and last place."""
    rec = tmp_path / "walk"
    assert main(["simulate", "demo-museum", "--from", "hall", "--to", "toilets", "--out", str(rec),
                 "--seed", "3", "--clean"]) == 0
    capsys.readouterr()
    assert main(["route", "demo-museum", "--from", "hall", "--to", "toilets", "--json"]) == 0
    length = json.loads(capsys.readouterr().out.splitlines()[-1])["length_m"]
    assert main(["calibrate-steps", str(rec), "--venue", "demo-museum", "--from", "hall", "--to", "toilets",
                 "--dry-run", "--json", "--profile", str(tmp_path / "p.yaml")]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["distance_m"] == pytest.approx(length) and not out["written"]
    assert 0.3 < out["beta_m"] < 0.7 and not (tmp_path / "p.yaml").exists()
    assert main(["calibrate-steps", str(rec), "--venue", "demo-museum", "--distance-m", "3"]) == 2
