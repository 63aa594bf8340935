"""``arianna vision`` on a recording (with --eval), an image, a video, and bad input."""

from __future__ import annotations

import json
import math

import cv2
import numpy as np
import pytest

from runtime.cli import main
from runtime.recording import RecordingMeta, RecordingWriter
from runtime.values import ImuSample
from runtime.venue.writer import save_venue

from .fakewalk import CAM, VENUE, FakeSimulation
from .synth import FloorMarker, Scene, TapeRay, render


@pytest.fixture(scope="module")
def walk(tmp_path_factory):
    """A recording of the fake walk (frames, IMU, truth_frames.csv) and its venue on disk."""
    root = tmp_path_factory.mktemp("walk")
    venue_dir = root / "corridor"
    save_venue(VENUE, venue_dir / "venue.yaml")
    sim = FakeSimulation(24)
    rec = root / "rec"
    rows = ["t_s,frame,x,y,heading,pitch_deg,roll_deg,height_m,dropped"]
    with RecordingWriter(rec, RecordingMeta(source="test", camera=CAM, venue_id="corridor")) as w:
        pitch = math.radians(20.0)  # the phone held at the camera model's pitch, no roll
        for k in range(130):
            w.add_imu(ImuSample(k * 0.01, 0.0, 9.81 * math.sin(pitch), 9.81 * math.cos(pitch), 0.0, 0.0, 0.0))
        for f in sim.frames():
            w.add_frame(f.t_s, f.image)
            p = sim.pose_at(f.t_s)
            rows.append(f"{f.t_s},{f.index},{p.x_m},{p.y_m},{p.yaw_rad},{math.degrees(p.pitch_rad)},0,{p.height_m},0")
        (w.staging / "truth_frames.csv").write_text("\n".join(rows) + "\n", encoding="utf-8")
    return rec, venue_dir


def _json_lines(capsys) -> list[dict]:
    return [json.loads(line) for line in capsys.readouterr().out.splitlines() if line.strip()]


def test_eval_prints_every_scheme_and_meets_the_targets(walk, capsys) -> None:
    rec, venue_dir = walk
    assert main(["vision", str(rec), "--venue", str(venue_dir), "--eval", "--json"]) == 0
    lines = _json_lines(capsys)
    rows = [r for r in lines if "scheme" in r and "attitude" in r]
    assert {(r["scheme"], r["attitude"]) for r in rows} == {
        (s, a) for s in ("color", "geometric", "mixed") for a in ("nominal", "imu", "true")
    }
    for attitude in ("nominal", "imu"):
        mixed = next(r for r in rows if r["scheme"] == "mixed" and r["attitude"] == attitude)
        assert mixed["in_view"] == 24 and mixed["detection_rate"] == 1.0 and mixed["misses"] == {}
    assert any(r.get("flow") for r in lines)
    assert lines[-1]["summary"] and lines[-1]["targets_met"] is True


def test_frames_of_a_recording_one_line_each_then_a_summary(walk, capsys) -> None:
    rec, venue_dir = walk
    assert main(["vision", str(rec), "--venue", str(venue_dir), "--json", "--max-frames", "5"]) == 0
    lines = _json_lines(capsys)
    assert len(lines) == 6 and [r["frame"] for r in lines[:5]] == [0, 1, 2, 3, 4]
    assert all(r["tape"]["visible"] for r in lines[:5]) and "flow" in lines[1]
    assert lines[-1]["frames"] == 5 and lines[-1]["venue"] == "corridor"
    assert main(["vision", str(rec), "--json", "--max-frames", "1"]) == 0
    assert _json_lines(capsys)[-1]["venue"] is None  # meta.yaml names "corridor", not a bundled venue
    assert main(["vision", str(rec), "--max-frames", "2"]) == 0
    text = capsys.readouterr().out
    assert "tape" in text and "2 frame(s) from recording" in text


def test_an_image_with_an_unknown_marker(tmp_path, capsys) -> None:
    full = CAM.scaled(640, 480)
    bitmap = cv2.aruco.generateImageMarker(cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_4X4_50), 9, 120)
    scene = Scene([TapeRay(0.0, 0.0, math.pi / 2)], [FloorMarker(bitmap, 0.12, 0.6, math.pi / 2, 0.15)])
    path = tmp_path / "floor.png"
    cv2.imwrite(str(path), render(full, scene, 0.0, 0.0, math.pi / 2, ss=1))
    assert main(["vision", str(path), "--aruco-dict", "DICT_4X4_50", "--json"]) == 0
    frame, summary = _json_lines(capsys)
    assert frame["tape"]["visible"] and abs(frame["tape"]["angle_deg"]) < 1.0
    assert frame["markers"] == [{"kind": "aruco", "dictionary": "DICT_4X4_50", "id": 9, "payload": ""}]
    assert len(frame["unknown"]) == 1 and frame["fixes"] == [] and summary["kind"] == "image"


def test_a_video_file(tmp_path, capsys) -> None:
    path = tmp_path / "walk.avi"
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), 20.0, (192, 144))
    if not writer.isOpened():
        pytest.skip("this OpenCV build cannot write MJPG video")
    for f in FakeSimulation(4).frames():
        writer.write(f.image)
    writer.release()
    assert main(["vision", str(path), "--json"]) == 0
    lines = _json_lines(capsys)
    assert len(lines) == 5 and lines[-1]["kind"] == "video" and lines[-1]["tape_frames"] == 4
    assert lines[2]["flow"]["valid"]


@pytest.mark.parametrize(
    "argv",
    [
        ["vision", "/nonexistent/rec"],
        ["vision", "{img}", "--colors", "blue,yellow,red"],  # one name is single-colour tape (issue 18)
        ["vision", "{img}", "--colors", "purple,blue"],
        ["vision", "{img}", "--aruco-dict", "DICT_9X9_7"],
        ["vision", "{img}", "--eval"],
        ["vision", "{img}", "--max-frames", "0"],
        ["vision", "{bad}"],
        ["vision", "{txt}"],
        ["vision", "{img}", "--scheme", "hough"],
    ],
)
def test_bad_input_exits_2_with_a_message(argv, tmp_path, capsys) -> None:
    img, bad, txt = tmp_path / "a.png", tmp_path / "broken.jpg", tmp_path / "notes.txt"
    cv2.imwrite(str(img), np.full((144, 192, 3), 120, np.uint8))
    bad.write_bytes(b"\xff\xd8 not really a jpeg")
    txt.write_text("hello", encoding="utf-8")
    args = [a.format(img=img, bad=bad, txt=txt) for a in argv]
    try:
        code = main(args)
    except SystemExit as exc:  # argparse rejects bad choices itself
        code = exc.code
    assert code == 2
    assert "error" in capsys.readouterr().err
