"""Colours as calibrated data (issue 18): ``calibrate_colors``, the venue's ``tape.color_models``, ``arianna calibrate``.

The scenes are the exact renderer's: a "blue" tape that a warm lamp turned dull grey-green (no
default box takes it), laid twice as a lane, on the simulator's tiled floor. Fitted on some
poses, the models are tried on others.
"""

from __future__ import annotations

import math
import shutil
from dataclasses import replace
from pathlib import Path

import cv2
import numpy as np
import pytest

from runtime.cli import main
from runtime.venue.loader import check_venue, load_venue, parse_venue
from runtime.venue.model import ColorCalibration
from runtime.venue.roundtrip import patch_venue_text
from runtime.venue.writer import venue_to_yaml
from runtime.vision.calibrate_colors import calibrate_colors
from runtime.vision.colors import color_model
from runtime.vision.negatives import negative
from runtime.vision.pipeline import VisionPipeline
from runtime.vision.tape import TapeDetector

from . import synth
from .fakewalk import CAM
from .synth import Scene, TapeRay, expected_tape, render

VENUES = Path(__file__).resolve().parents[3] / "venues"
DULL = (96, 108, 74)  # BGR of blue painter's tape under a warm lamp: grey-green, saturation ~80


@pytest.fixture()
def dull(monkeypatch):
    monkeypatch.setitem(synth.BGR, "dull", DULL)
    # a lane: two single-colour tapes 0.45 m apart, 5 cm wide each (two 2.5 cm "bands" of one colour)
    return Scene([TapeRay(-0.22, 0.0, math.pi / 2, "dull", "dull", 0.025),
                  TapeRay(0.23, 0.0, math.pi / 2 + 0.05, "dull", "dull", 0.025)])


def _frames(scene: Scene, poses) -> list[np.ndarray]:
    return [render(CAM, scene, x, y, math.pi / 2 + yaw, ss=2) for x, y, yaw in poses]


FIT_POSES = [(0.0, 0.0, 0.0), (-0.15, 0.4, 0.2), (0.1, 0.8, -0.25), (-0.25, 1.2, 0.1)]
TRY_POSES = [(0.05, 2.0, 0.15), (-0.2, 2.5, -0.1), (0.2, 3.0, 0.3), (-0.1, 3.5, -0.3)]


def test_a_dull_tape_is_found_by_its_calibrated_model_not_by_the_named_default(dull) -> None:
    result = calibrate_colors(_frames(dull, FIT_POSES), CAM, "blue", "blue", 0.05)
    assert result is not None and set(result.fits) == {"blue"}
    fit = result.fits["blue"]
    assert fit.frames_found == len(FIT_POSES) and fit.floor_share < 0.02
    assert len(result.band_masks) == len(FIT_POSES) and all(m.any() for m in result.band_masks)
    model = fit.model
    calibrated = TapeDetector(CAM, "blue", "blue", 0.05, "mixed", models=(model, model))
    default = TapeDetector(CAM, "blue", "blue", 0.05, "mixed")
    for k, img in enumerate(_frames(dull, TRY_POSES)):  # other poses than the fit's
        assert not default.detect(0.1 * k, img).tape.visible  # the named default's boxes miss it
        obs = calibrated.detect(0.1 * k, img).tape
        assert obs.visible and not obs.order_resolved, k
    # and the calibrated model sees no tape where there is none
    for name in ("black-screen", "noise", "terrazzo", "wood"):
        det = TapeDetector(CAM, "blue", "blue", 0.05, "mixed", models=(model, model))
        assert not det.detect(0.0, negative(name)).tape.visible, name


@pytest.mark.parametrize("name", ["wood", "terrazzo", "noise"])
def test_no_tape_in_the_frames_gives_no_model(name) -> None:
    """Plank seams and terrazzo chips do form bands with boxes fitted to them, but their colour is
    all over the floor: no tape colour (the contrast test)."""
    assert calibrate_colors([negative(name, 0), negative(name, 1)], CAM, "blue", "blue", 0.05) is None


def test_one_tape_of_a_lane_is_reported_on_its_own_line(dull) -> None:
    """Two tapes in view: the blob of both is no band; the larger piece is, and its line is the one said."""
    model = calibrate_colors(_frames(dull, FIT_POSES), CAM, "blue", "blue", 0.05).fits["blue"].model
    det = TapeDetector(CAM, "blue", "blue", 0.05, "color", models=(model, model))
    x, y, yaw = TRY_POSES[0]
    obs = det.detect(0.0, _frames(dull, [TRY_POSES[0]])[0]).tape
    assert obs.visible
    wanted = [expected_tape(t, x, y, math.pi / 2 + yaw) for t in dull.tapes]
    errs = [(abs(math.remainder(obs.angle_rad - a, math.pi)), abs(abs(obs.offset_m) - abs(o))) for a, o in wanted]
    assert min(e[1] for e in errs) < 0.02 and min(e[0] for e in errs) < math.radians(3.0)


def test_single_colour_tape_offset_is_its_centreline() -> None:
    """One band of one colour: the centroid is the centreline (it was reported half a band aside)."""
    tape = TapeRay(0.12, 0.0, math.pi / 2, "black", "black", 0.025)
    det = TapeDetector(CAM, "black", "black", 0.05, "color")
    obs = det.detect(0.0, render(CAM, Scene([tape]), 0.0, 0.0, math.pi / 2)).tape
    angle, offset = expected_tape(tape, 0.0, 0.0, math.pi / 2)
    assert obs.visible and abs(abs(obs.offset_m) - abs(offset)) < 0.01


def _venue_copy(tmp_path: Path) -> Path:
    dest = tmp_path / "venue"
    shutil.copytree(VENUES / "demo-museum", dest)
    return dest


def test_color_models_round_trip_through_the_venue_file(tmp_path) -> None:
    path = _venue_copy(tmp_path) / "venue.yaml"
    text = path.read_text(encoding="utf-8")
    venue = load_venue(path)
    cal = ColorCalibration("blue", ((20, 46, 40, 200, 20, 120), (175, 8, 60, 255, 30, 200)), "test fit")
    new = replace(venue, tape=replace(venue.tape, color_models=(cal,)))
    patched = patch_venue_text(text, venue, new)
    assert patched is not None and "# ARIANNA demo venue" in patched  # comments kept: only the tape key changed
    assert [ln for ln in patched.splitlines() if "color_models" not in ln and "hsv" not in ln and "source" not in ln
            and "blue:" not in ln] == [ln for ln in text.splitlines() if ln.strip() != "blue:"]
    built, problems, _ = parse_venue(patched, "venue.yaml")
    assert built == new and not [p for p in problems if p.severity == "error"]
    whole, _, _ = parse_venue(venue_to_yaml(new), "venue.yaml")
    assert whole.tape.color_models == (cal,)
    # the vision stage starts from them; the colour not calibrated keeps its named default
    pipe = VisionPipeline(CAM, new, markers=False)
    assert pipe.tape.defaults[0].intervals[0].h_lo == 20 and pipe.tape.defaults[1] == color_model("yellow")


@pytest.mark.parametrize("snippet, code", [
    ("  color_models:\n    blue: {hsv: [[0, 200, 0, 255, 0, 255]]}\n", "out-of-range"),
    ("  color_models:\n    blue: {hsv: [[0, 20, 200, 100, 0, 255]]}\n", "out-of-range"),
    ("  color_models:\n    teal: {hsv: [[0, 20, 0, 255, 0, 255]]}\n", "bad-color"),
    ("  color_models:\n    blue: {hsv: [[0, 20, 0, 255]]}\n", "wrong-type"),
    ("  color_models:\n    blue: {hsv: [[0, 20, 0, 255, 0, 255]], when: today}\n", "unknown-key"),
])
def test_a_broken_color_model_is_a_clear_error(tmp_path, snippet, code) -> None:
    path = _venue_copy(tmp_path) / "venue.yaml"
    text = path.read_text(encoding="utf-8").replace("  band_width_m: 0.05\n", "  band_width_m: 0.05\n" + snippet, 1)
    path.write_text(text, encoding="utf-8")
    _, problems = check_venue(path)
    errors = [p for p in problems if p.severity == "error"]
    assert any(p.code == code and "color_models" in (p.message + str(p.element)) or p.code == code for p in errors), errors
    assert main(["validate", str(path)]) == 1


def test_the_command_writes_the_models_and_the_picture(tmp_path, dull, capsys) -> None:
    folder = _venue_copy(tmp_path)
    shots = []
    for k, img in enumerate(_frames(dull, FIT_POSES)):
        shots.append(tmp_path / f"tape{k}.png")
        cv2.imwrite(str(shots[-1]), img)
    before = (folder / "venue.yaml").read_text(encoding="utf-8")
    cam = ["--camera-height", str(CAM.height_m), "--camera-pitch", str(CAM.pitch_deg)]
    args = ["calibrate", str(folder), "--from", *map(str, shots), "--colors", "blue", *cam]
    assert main([*args, "--dry-run"]) == 0
    assert (folder / "venue.yaml").read_text(encoding="utf-8") == before and (folder / "calibration.png").is_file()
    assert main(args) == 0
    out = capsys.readouterr().out
    assert "tape found in 4 of 4 frames" in out and "written to" in out
    venue = load_venue(folder)
    cal = venue.tape.calibration("blue")
    assert cal is not None and "tape0.png" in cal.source and (folder / "venue.yaml.bak").read_text() == before
    picture = cv2.imread(str(folder / "calibration.png"))
    assert picture is not None and picture.shape[1] == 4 * 320
    # a frame without tape: nothing found, nothing written (exit 1); a colour nobody knows: exit 2
    cv2.imwrite(str(tmp_path / "wood.png"), negative("wood"))
    after = (folder / "venue.yaml").read_text(encoding="utf-8")
    assert main(["calibrate", str(folder), "--from", str(tmp_path / "wood.png"), "--colors", "blue", *cam]) == 1
    assert (folder / "venue.yaml").read_text(encoding="utf-8") == after
    assert main(["calibrate", str(folder), "--from", str(shots[0]), "--colors", "teal"]) == 2


def test_a_single_colour_venue_is_valid_with_a_warning(tmp_path) -> None:
    """Issue 18: a venue can describe single-colour tape (the stage then says the order is unresolved)."""
    path = _venue_copy(tmp_path) / "venue.yaml"
    path.write_text(path.read_text(encoding="utf-8").replace("  right_color: yellow\n", "  right_color: blue\n", 1),
                    encoding="utf-8")
    venue, problems = check_venue(path)
    assert not [p for p in problems if p.severity == "error"]
    assert [p.code for p in problems if p.severity == "warning" and p.code == "single-color"] == ["single-color"]
    assert VisionPipeline(CAM, venue, markers=False).tape.single
