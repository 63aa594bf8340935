"""``arianna navigate`` and the pieces of ``arianna demo`` through the real CLI entry point.

The recording is a short simulated walk written to disk once; the CLI runs use ``--pdr-only`` (the
IMU only, fast); the fused navigator is exercised in test_navigator.py.
"""

from __future__ import annotations

import io
import json
import shutil

import pytest

from runtime.cli import main
from runtime.commands import demo
from runtime.guidance import speech
from runtime.sim import SimConfig, simulate
from runtime.sim.output import write_recording


@pytest.fixture(scope="module")
def recording(museum, tmp_path_factory):
    sim = simulate(museum.venue, ["entrance", "shop"], SimConfig(stand_still_s=3.0, frame_rate_hz=5.0), 2, graph=museum)
    out = tmp_path_factory.mktemp("nav") / "rec"
    write_recording(sim, out)
    return out


def _json_lines(text):
    return [json.loads(line) for line in text.splitlines() if line.strip()]


def test_navigate_json_events_and_summary(recording, capsys):
    code = main(["navigate", "demo-museum", "--recording", str(recording), "--to", "Museum shop", "--pdr-only", "--json"])
    lines = _json_lines(capsys.readouterr().out)
    events, summary = lines[:-1], lines[-1]
    assert summary["summary"] and summary["mode"] == "pdr"
    # PDR-only: "arrived" only when within 2 m with 80 % probability given the stated sigma, else
    # "Museum shop should be close, about N metres" (and the walk counts as not arrived)
    done = [e["kind"] for e in events if e["kind"] in ("arrival", "near_goal")]
    assert done in (["arrival"], ["near_goal"], ["near_goal", "arrival"]) and summary["arrived"] == (done[-1] == "arrival")
    assert code == (0 if summary["arrived"] and summary["accuracy"]["all_turns_in_time"] else 1)
    assert events[0]["kind"] == "start"
    for ev in events:
        assert set(ev) >= {"t_s", "kind", "text", "haptic", "residual_m", "edge", "offset_m", "pose"}
    acc = summary["accuracy"]
    assert set(acc) >= {"along_rms_m", "cross_rms_m", "end_m", "end_pct", "turns", "all_turns_in_time"}
    assert 17.0 < acc["distance_m"] < 19.0


def test_navigate_timing_names_every_phase(recording, capsys):
    main(["navigate", "demo-museum", "--recording", str(recording), "--to", "shop", "--pdr-only", "--timing"])
    captured = capsys.readouterr()
    line = next(t for t in captured.err.splitlines() if t.startswith("timing:"))
    for phase in ("start-up and imports", "set-up", "navigator loop", "scoring and summary", "whole command",
                  "x the loop"):
        assert phase in line
    assert "timing:" not in captured.out  # the events and the summary stay clean on stdout


def test_navigate_text_output(recording, capsys):
    main(["navigate", "demo-museum", "--recording", str(recording), "--to", "shop", "--pdr-only"])
    out = capsys.readouterr().out
    assert "[start" in out and "Route to Museum shop" in out
    # PDR-only: "arrived" only when sure enough, else "did not arrive" after "... should be close"
    assert ("arrived at Museum shop" in out or "[near_goal" in out) and "end error" in out


@pytest.mark.skipif(not speech.available(), reason="espeak-ng not installed")
def test_navigate_writes_one_wav_per_spoken_event(recording, tmp_path, capsys):
    main(["navigate", "demo-museum", "--recording", str(recording), "--to", "shop", "--pdr-only", "--json",
          "--audio-dir", str(tmp_path / "wav")])
    lines = _json_lines(capsys.readouterr().out)
    spoken = [ev for ev in lines[:-1] if ev["text"]]
    assert len(list((tmp_path / "wav").glob("*.wav"))) == len(spoken) == lines[-1]["audio_files"]
    assert all(ev["audio"].endswith(".wav") for ev in spoken)


def test_navigate_without_espeak_says_speech_is_off(recording, capsys, monkeypatch, tmp_path):
    monkeypatch.setattr(speech, "ESPEAK", "espeak-ng-not-here")
    code = main(["navigate", "demo-museum", "--recording", str(recording), "--to", "shop", "--pdr-only",
                 "--audio-dir", str(tmp_path / "wav")])
    captured = capsys.readouterr()
    assert captured.err.count("speech is off") == 1 and ("[arrival" in captured.out or "[near_goal" in captured.out)
    assert code in (0, 1) and not (tmp_path / "wav").exists()


def test_navigate_bad_destination_is_exit_2(recording, capsys):
    assert main(["navigate", "demo-museum", "--recording", str(recording), "--to", "moon", "--pdr-only"]) == 2
    err = capsys.readouterr().err
    assert "no point of interest 'moon'" in err and "cafe (Cafe)" in err


def test_navigate_without_truth_uses_the_route_start(recording, tmp_path, capsys):
    bare = tmp_path / "bare"
    shutil.copytree(recording, bare)
    (bare / "truth.csv").unlink()
    code = main(["navigate", "demo-museum", "--recording", str(bare), "--to", "shop", "--pdr-only", "--json"])
    lines = _json_lines(capsys.readouterr().out)
    summary = lines[-1]
    assert code == 0 and "accuracy" not in summary
    assert {e["kind"] for e in lines[:-1]} & {"arrival", "near_goal"}  # PDR-only: arrival when sure


def test_navigate_missing_recording_is_exit_2(tmp_path, capsys):
    assert main(["navigate", "demo-museum", "--recording", str(tmp_path / "none"), "--to", "shop"]) == 2
    assert "arianna: error" in capsys.readouterr().err


def test_demo_unknown_venue_says_what_to_do(capsys):
    assert main(["demo", "--venue", "no-such-venue"]) == 2
    assert "--venue PATH" in capsys.readouterr().err


def test_demo_across_levels_says_it_walks_one_level_and_what_walks_more(capsys):
    """Not "no route ... disconnected tapes": a connector joins the places; simulate + navigate walk it."""
    assert main(["demo", "--venue", "civic-library", "--from", "entrance", "--to", "map_room"]) == 2
    err = capsys.readouterr().err
    assert "walks one level" in err and "level 0" in err and "level 1" in err
    assert "arianna simulate civic-library" in err and "arianna navigate civic-library" in err
    assert "disconnected" not in err and "Traceback" not in err


def test_demo_progress_bar_plain_text():
    buf = io.StringIO()
    bar = demo._Bar(40.0, stream=buf)
    for t in range(41):
        bar.draw(float(t), 40.0 - t)
    bar.draw(40.0, 0.0, force=True)
    lines = buf.getvalue().splitlines()
    assert lines[0].startswith("[------------------------------]   0%")
    assert lines[-1].startswith("[##############################] 100%") and "0.0 m to go" in lines[-1]
    assert 5 <= len(lines) <= 7  # a line per quarter on a pipe, not one per redraw


def test_navigate_unknown_start_is_exit_2(recording, capsys):
    assert main(["navigate", "demo-museum", "--recording", str(recording), "--to", "shop", "--start", "nowhere"]) == 2
    assert "nowhere" in capsys.readouterr().err


def test_navigate_without_truth_or_route_needs_a_start(recording, tmp_path, capsys):
    import yaml

    bare = tmp_path / "bare"
    shutil.copytree(recording, bare)
    (bare / "truth.csv").unlink()
    meta = yaml.safe_load((bare / "meta.yaml").read_text())
    meta.pop("route", None)
    (bare / "meta.yaml").write_text(yaml.safe_dump(meta))
    assert main(["navigate", "demo-museum", "--recording", str(bare), "--to", "shop", "--pdr-only"]) == 2
    assert "--start PLACE" in capsys.readouterr().err
    code = main(["navigate", "demo-museum", "--recording", str(bare), "--to", "shop", "--pdr-only", "--json",
                 "--start", "entrance"])
    lines = _json_lines(capsys.readouterr().out)
    assert code == 0 and {e["kind"] for e in lines[:-1]} & {"arrival", "near_goal"}


def test_navigate_profile_starts_from_it_and_gets_the_learnt_beta_back(recording, tmp_path, capsys):
    """The fused tracker starts from the profile's beta and writes back what it learnt (issue 19)."""
    from runtime.pdr.profile import StepProfile, load_profile, save_profile

    profile = save_profile(tmp_path / "profile.yaml", StepProfile(0.40, 0.08, 1.7, "test", 1))
    main(["navigate", "demo-museum", "--recording", str(recording), "--to", "shop", "--json",
          "--profile", str(profile)])
    err = capsys.readouterr().err
    learnt = load_profile(profile)
    assert "profile" in err and learnt.walks == 2
    assert learnt.sigma_beta_m < 0.08 and learnt.beta_m != 0.40  # the flow taught it (the sim's walker: ~0.48)
    assert abs(learnt.beta_m - 0.48) < abs(0.40 - 0.48)


def test_a_recording_of_another_venue_is_refused_unless_forced(recording, tmp_path, capsys):
    """Issue 20: another venue's recording was accepted silently and ended in "did not arrive"."""
    import yaml

    other = tmp_path / "other"
    shutil.copytree(recording, other)
    meta = yaml.safe_load((other / "meta.yaml").read_text())
    meta["venue_id"] = "roma-tre-lab"
    (other / "meta.yaml").write_text(yaml.safe_dump(meta))
    assert main(["navigate", "demo-museum", "--recording", str(other), "--to", "shop", "--pdr-only"]) == 2
    err = capsys.readouterr().err
    assert "'roma-tre-lab', not in 'demo-museum'" in err and "--force" in err
    code = main(["navigate", "demo-museum", "--recording", str(other), "--to", "shop", "--pdr-only", "--force", "--json"])
    assert code in (0, 1) and _json_lines(capsys.readouterr().out)[-1]["summary"]


def test_navigate_and_route_speak_italian_with_the_italian_voice(recording, tmp_path, capsys, monkeypatch):
    """--lang it: every spoken event in Italian, each WAV made by espeak-ng's Italian voice (issue 20)."""
    if not speech.available():
        pytest.skip("espeak-ng is not installed")
    voices = []
    real = speech._run_espeak
    monkeypatch.setattr(speech, "_run_espeak", lambda text, out, voice, wpm: (voices.append(voice), real(text, out, voice, wpm)))
    main(["navigate", "demo-museum", "--recording", str(recording), "--to", "Negozio del museo", "--pdr-only", "--json",
          "--lang", "it", "--audio-dir", str(tmp_path / "wav")])
    lines = _json_lines(capsys.readouterr().out)
    spoken = [ev["text"] for ev in lines[:-1] if ev["text"]]
    assert spoken[0].startswith("Destinazione Negozio del museo: ") and voices and set(voices) == {"it"}
    assert len(list((tmp_path / "wav").glob("*.wav"))) == len(spoken)
    assert main(["route", "demo-museum", "--from", "entrance", "--to", "cafe", "--lang", "it"]) == 0
    out = capsys.readouterr().out
    assert "Tra 10 metri, gira a destra presso Atrio." in out and "Sei a destinazione: Caffè, davanti a te." in out
    assert main(["route", "demo-museum", "--from", "entrance", "--to", "cafe", "--lang", "fr"]) == 2
    assert "does not speak 'fr'" in capsys.readouterr().err


def test_a_route_profile_given_as_profile_is_exit_2_and_writes_no_step_file(recording, tmp_path, capsys, monkeypatch):
    # --profile is the step-length file; `--profile lift-only` meant the route's needs (--needs): refused,
    # never a silent 'shortest' route nor a new step file named lift-only in the current folder
    monkeypatch.chdir(tmp_path)
    code = main(["navigate", "demo-museum", "--recording", str(recording), "--to", "shop", "--pdr-only",
                 "--profile", "lift-only"])
    err = capsys.readouterr().err
    assert code == 2 and "--needs lift-only" in err and "Traceback" not in err
    assert list(tmp_path.iterdir()) == []


def test_route_takes_the_needs_by_the_name_navigate_uses(capsys):
    assert main(["route", "civic-library", "--from", "entrance", "--to", "map_room", "--needs", "lift-only"]) == 0
    assert "lift" in capsys.readouterr().out.lower()
