"""Writing a simulation: the recording reader accepts it, truth files line up, the command works."""

from __future__ import annotations

import json

import numpy as np
import pytest

from runtime.cli import main
from runtime.errors import UsageError
from runtime.recording import open_recording
from runtime.sim.output import write_recording
from runtime.sim.scenarios import SCENARIOS
from runtime.venue.loader import find_venue, load_venue
from sim_helpers import short_config, straight_venue, walk


def test_written_recording_is_accepted_by_the_reader(tmp_path):
    sim = walk(straight_venue(), ["a", "b"], short_config(drop_rate=0.05), seed=6)
    out = tmp_path / "rec"
    summary = write_recording(sim, out)
    rec = open_recording(out)
    assert rec.problems == []
    assert rec.meta.source == "simulator" and rec.meta.venue_id == "sim-straight"
    assert (rec.meta.camera.width, rec.meta.camera.height) == (192, 144)
    imu = rec.imu_array()
    assert imu.shape == (summary.n_imu, 7) and np.allclose(imu[:, 1:4], sim.imu.acc_mps2, atol=1e-5)
    assert 1.0 / np.median(np.diff(imu[:, 0])) == pytest.approx(100.0, rel=0.01)
    frames = list(rec.frames())
    assert len(frames) == summary.n_frames == int((~sim.frame_dropped).sum())
    assert frames[3].image.shape == (144, 192, 3)
    assert np.array_equal(frames[3].image, list(sim.frames())[3].image)  # PNG is lossless
    truth = rec.truth()
    assert len(truth) == summary.n_truth and truth[-1].y_m == pytest.approx(12.0, abs=0.05)
    tf = np.genfromtxt(out / "truth_frames.csv", delimiter=",", names=True)
    assert len(tf) == len(sim.frame_t_s) and int(tf["dropped"].sum()) == summary.n_dropped
    assert np.all(tf["frame"][tf["dropped"] == 1] == -1)
    ts = np.genfromtxt(out / "truth_steps.csv", delimiter=",", names=True)
    assert len(ts) == summary.n_steps and ts["length_m"].sum() == pytest.approx(sim.distance_m, rel=0.01)


def test_existing_output_is_kept_unless_overwrite(tmp_path):
    sim = walk(straight_venue(), ["a", "b"], short_config().clean(), seed=1)
    out = tmp_path / "rec"
    out.mkdir()
    (out / "keep.txt").write_text("mine")
    with pytest.raises(UsageError, match="already exists"):
        write_recording(sim, out)
    assert (out / "keep.txt").read_text() == "mine"


def test_scenarios_name_real_places_in_the_bundled_venues():
    from runtime.venue.graph import VenueGraph

    for name, sc in SCENARIOS.items():
        venue = load_venue(find_venue(sc.venue_id))
        graph = VenueGraph(venue)
        for wp in sc.waypoints:
            graph.resolve(wp)
    assert SCENARIOS["q-path"].laps == 5


def test_command_writes_a_recording_and_a_json_summary(tmp_path, capsys):
    out = tmp_path / "cmd"
    code = main(["simulate", "demo-museum", "--from", "entrance", "--to", "hall", "--out", str(out), "--seed", "2", "--json"])
    assert code == 0
    lines = [json.loads(x) for x in capsys.readouterr().out.strip().splitlines()]
    summary = lines[-1]
    assert summary["kind"] == "summary" and summary["imu_rate_hz"] == 100.0 and (summary["width"], summary["height"]) == (192, 144)
    assert open_recording(out).meta.venue_id == "demo-museum" and (out / "frames.avi").is_file()
    png = tmp_path / "png"
    assert main(["simulate", "demo-museum", "--from", "entrance", "--to", "hall", "--out", str(png), "--frames", "png", "--clean"]) == 0
    assert (png / "frames" / "000000.png").is_file()
    rows = (png / "frames.csv").read_text().strip().splitlines()[1:]
    assert len(list(open_recording(png).frames())) == len(rows) == len(list((png / "frames").iterdir())) > 300
    capsys.readouterr()
    assert main(["simulate", "demo-museum", "--from", "entrance", "--to", "hall", "--out", str(out)]) == 2
    assert "already exists" in capsys.readouterr().err
    assert main(["simulate", "demo-museum", "--from", "entrance", "--to", "nowhere", "--out", str(tmp_path / "x")]) == 2
    assert "nowhere" in capsys.readouterr().err


def test_video_recording_is_accepted_by_the_reader(tmp_path):
    sim = walk(straight_venue(), ["a", "b"], short_config(), seed=6)
    summary = write_recording(sim, tmp_path / "vid", video=True)
    rec = open_recording(tmp_path / "vid")
    frames = list(rec.frames())
    assert (tmp_path / "vid" / "frames.avi").is_file() and len(frames) == summary.n_frames
    # the video's own compression stands in for the simulated JPEG: close to the uncompressed frame
    raw = list(sim.frames(compress=False))[40].image.astype(int)
    assert np.abs(frames[40].image.astype(int) - raw).mean() < 6.0


def test_a_bad_marker_fails_before_anything_is_written(tmp_path):
    from dataclasses import replace

    from runtime.venue.model import Landmark

    v = straight_venue()
    bad = replace(v, landmarks=(Landmark("m9", "aruco", 0.2, 3.0, 90.0, 0.15, "DICT_9X9_7", 1),))
    with pytest.raises(UsageError, match="m9.*DICT_9X9_7"):
        walk(bad, ["a", "b"], short_config())
    assert not any(tmp_path.iterdir())
