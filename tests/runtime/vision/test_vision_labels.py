"""The real-footage regression set (issue 18): ``arianna vision --eval-labels`` on the hand labels.

Runs the photos and the negatives of tests/data/real-tape-labels/labels.yaml (~3 s) and the whole
file through the command (~10 s of CPU with the 222-frame video). Both real sets are scored with
colour models calibrated on their other frames (held out, no labels used). What is asserted is
what holds today and must not get worse: no false tape and no false junction anywhere, the tape
recall target met, the photos' tape and junctions seen with every labelled branch within 10 deg
(the L photo's lighter branch since single-colour tape is re-sampled by contrast), the straight
photo's heading, the heading sign never wrong (single-colour tape: unresolved on every detected
frame); on the video the line reported is checked against its labelled tapes on ten frames, and
lies on one wherever it is reported: the command exits 0.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from runtime.cli import main
from runtime.vision.labels import evaluate_labels

LABELS = Path(__file__).resolve().parents[2] / "data" / "real-tape-labels" / "labels.yaml"


@pytest.fixture(scope="module")
def photos_and_negatives(tmp_path_factory):
    if not (LABELS.parents[4] / "shared" / "data" / "real-tape").is_dir():
        pytest.skip("the real footage is not in ../shared/data/real-tape")
    raw = yaml.safe_load(LABELS.read_text(encoding="utf-8"))
    raw["sets"] = [s for s in raw["sets"] if s["name"] != "deeppicar"]
    for s in raw["sets"]:
        if "root" in s:
            s["root"] = str((LABELS.parent / s["root"]).resolve())
    path = tmp_path_factory.mktemp("labels") / "labels.yaml"
    path.write_text(yaml.safe_dump(raw), encoding="utf-8")
    return evaluate_labels(path)


def test_no_false_tape_and_no_false_junction(photos_and_negatives) -> None:
    t = photos_and_negatives.totals()
    assert t["false_tape"] == 0 and t["junction_false"] == 0
    negatives = [f for f in photos_and_negatives.frames if f.set == "synthetic-negatives"]
    assert len(negatives) == 20 and not any(f.seen or f.junction_seen for f in negatives)


def test_the_robocup_photos(photos_and_negatives) -> None:
    frames = {f.name: f for f in photos_and_negatives.frames if f.set == "robocup-rescue-line"}
    assert all(f.seen for f in frames.values())  # black single-colour tape in all six
    assert {f.sign for f in frames.values()} == {"unresolved"}  # and the stage says it cannot tell its direction
    straight = frames["straight.png"]
    assert not straight.junction_seen and straight.heading_err_deg < 2.0
    crossings = [frames[n] for n in ("90_left.png", "junction.png", "junc2.png", "junc3.png", "junc4.png")]
    assert all(f.junction_seen for f in crossings)
    assert all(f.branches_found == f.branches for f in crossings)  # all 17 labelled branches within 10 deg


def test_the_command_prints_the_scores_and_says_what_is_missed(shared_data, capsys) -> None:
    assert main(["vision", "--eval-labels", str(LABELS), "--json"]) == 0  # every target met
    lines = [json.loads(line) for line in capsys.readouterr().out.splitlines()]
    total = next(r for r in lines if r.get("summary"))
    assert total["frames"] == 248 and total["false_tape"] == 0 and total["junction_false"] == 0
    assert total["sign_wrong"] == 0 and total["sign_unresolved"] == sum(r["seen"] for r in lines if "seen" in r)
    assert math.isclose(total["tape_precision"], 1.0) and total["tape_recall"] >= 0.90
    assert total["branches_found"] == total["branches"] == 17
    # the video's ten frames with their tapes labelled: the line reported is a tape's on every one it is
    # reported on (4 of 10 once; frame 0, whose colour fit holds only pixels too coarse to show the tape
    # and a few specks, says "no tape" now rather than a line across the floor)
    assert total["line_scored"] >= 9 and total["line_on_tape"] == total["line_scored"]
    assert lines[-1]["misses"] == []
    # each part of the video scored with colours fitted on the other part, never on itself
    video = [c for c in lines[-1]["calibrations"] if c.startswith("deeppicar")]
    assert len(video) == 2 and all("fitted on" in c for c in video)


def test_a_bad_labels_file_is_a_usage_error(tmp_path) -> None:
    (tmp_path / "l.yaml").write_text("format: other\n")
    assert main(["vision", "--eval-labels", str(tmp_path / "l.yaml")]) == 2
    assert main(["vision"]) == 2


def _directed_labels(tmp_path, colors: list[str], items: list[dict]) -> Path:
    """Two rendered photos of a bi-colour tape (blue left of yellow walking world +y) and a labels file."""
    import cv2

    from runtime.camera import camera_from_fov

    from .synth import Scene, TapeRay, render

    cam = camera_from_fov(192, 144, 77.3, 1.1, 20.0)
    scene = Scene([TapeRay(0.0, 0.0, math.pi / 2)])
    cv2.imwrite(str(tmp_path / "ahead.png"), render(cam, scene, 0.0, 0.0, math.pi / 2))  # the tape runs up the image
    cv2.imwrite(str(tmp_path / "behind.png"), render(cam, scene, 0.0, 0.0, -math.pi / 2))  # ... and down it
    labels = {"format": "arianna-vision-labels/1", "sets": [{
        "name": "rendered", "root": str(tmp_path), "camera": {"height_m": 1.1, "pitch_deg": 20.0},
        "tape": {"colors": colors, "band_width_m": 0.05}, "items": items}]}
    path = tmp_path / "labels.yaml"
    path.write_text(yaml.safe_dump(labels), encoding="utf-8")
    return path


UP, DOWN = [95.5, 143, 95.5, 0], [95.5, 0, 95.5, 143]


def test_the_heading_sign_is_the_direction_along_the_tape(tmp_path) -> None:
    """Bi-colour tape resolves its direction: right against the labelled direction, wrong against the
    reverse, with lines or with direction: forward; single-colour tape is counted as unresolved."""
    items = [{"file": "ahead.png", "tape": True, "direction": "lines", "lines": [UP]},
             {"file": "ahead.png", "tape": True, "direction": "lines", "lines": [DOWN]},
             {"file": "ahead.png", "tape": True, "direction": "forward"},
             {"file": "behind.png", "tape": True, "direction": "lines", "lines": [DOWN]},
             {"file": "behind.png", "tape": True, "direction": "forward"},
             {"file": "behind.png", "tape": True, "direction": "none"}]
    scores = evaluate_labels(_directed_labels(tmp_path, ["blue", "yellow"], items))
    assert [f.seen for f in scores.frames] == [True] * 6
    assert [f.sign for f in scores.frames] == ["right", "wrong", "right", "right", "wrong", "wrong"]
    t = scores.totals()
    assert (t["sign_right"], t["sign_wrong"], t["sign_unresolved"]) == (3, 3, 0)
    single = evaluate_labels(_directed_labels(tmp_path, ["blue"], items)).frames
    assert [f.seen for f in single] == [True] * 6 and {f.sign for f in single} == {"unresolved"}


def test_an_item_with_tape_needs_a_direction(tmp_path) -> None:
    path = _directed_labels(tmp_path, ["blue", "yellow"], [{"file": "ahead.png", "tape": True, "lines": [UP]}])
    assert main(["vision", "--eval-labels", str(path)]) == 2
    path = _directed_labels(tmp_path, ["blue", "yellow"], [{"file": "ahead.png", "tape": True, "direction": "up"}])
    assert main(["vision", "--eval-labels", str(path)]) == 2


def test_a_reported_line_is_on_a_labelled_tape_only_when_along_it_and_over_it() -> None:
    """frame_lines are compared on the floor: the line through the labelled chord is on the tape; turned
    by 20 deg, or 20 cm beside it, it is not."""
    from runtime.camera import camera_from_fov
    from runtime.values import TapeObservation
    from runtime.vision.labels import _line_on_tape, _project

    cam = camera_from_fov(320, 240, 120.0, 0.2, 80.0)
    a, b = np.array([0.05, 0.4]), np.array([0.15, 0.9])  # a tape on the floor, away from the camera
    seg = list(_project(cam, np.array([a, b])).ravel())
    angle = math.atan2(-(b - a)[0], (b - a)[1])
    n = np.array([math.cos(angle), math.sin(angle)])
    offset = float(a @ n)
    on = TapeObservation(0.0, True, angle, offset if math.cos(angle) >= 0 else -offset)
    assert _line_on_tape(on, [seg], cam, 0.048) == (True, pytest.approx(0.0, abs=0.01))
    turned = TapeObservation(0.0, True, angle + math.radians(20.0), on.offset_m)
    beside = TapeObservation(0.0, True, angle, on.offset_m + 0.2)
    assert not _line_on_tape(turned, [seg], cam, 0.048)[0] and not _line_on_tape(beside, [seg], cam, 0.048)[0]
