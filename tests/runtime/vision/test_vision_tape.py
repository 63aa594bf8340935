"""Tape detection on exact synthetic frames: known angle and offset, colour order, junctions, shadows."""

from __future__ import annotations

import math

import cv2
import numpy as np
import pytest

from runtime.camera import CameraModel
from runtime.errors import UsageError
from runtime.vision.colors import color_model
from runtime.vision.tape import TapeDetector, prepare_frame, working_camera

from .synth import Scene, TapeRay, expected_tape, render


def _branches_near(angles_rad, want_deg, tol_deg: float) -> bool:
    """As many branches as wanted, each wanted direction within ``tol_deg`` of one (180 deg is -180 deg)."""
    return len(angles_rad) == len(want_deg) and all(
        min(abs(math.degrees(math.remainder(a - math.radians(w), 2.0 * math.pi))) for a in angles_rad) < tol_deg
        for w in want_deg
    )

CAM = CameraModel()
# (tape bearing, phone x, phone y, phone yaw) in the world frame
POSES = [
    (math.pi / 2, 0.0, 0.0, math.pi / 2),
    (math.pi / 2, -0.1, 0.0, math.pi / 2 + 0.2),
    (0.3, 0.0, 0.3, 0.5),
    (math.pi / 2, 0.2, 0.0, math.pi / 2 - 0.3),
    (math.pi / 2, 0.05, 0.0, -math.pi / 2 + 0.1),  # walking the tape backwards: angle near 180 deg
]


def _err_deg(a: float, b: float) -> float:
    return abs(math.degrees(math.remainder(a - b, 2 * math.pi)))


@pytest.mark.parametrize("scheme", ["color", "geometric", "mixed"])
@pytest.mark.parametrize("pose", POSES)
def test_angle_and_offset_on_the_floor(scheme: str, pose) -> None:
    bearing, x, y, yaw = pose
    tape = TapeRay(0.0, 0.0, bearing)
    img = render(CAM, Scene([tape]), x, y, yaw)
    obs = TapeDetector(CAM, scheme=scheme).detect(0.0, img).tape
    angle, offset = expected_tape(tape, x, y, yaw)
    assert obs.visible and obs.order_resolved
    assert _err_deg(obs.angle_rad, angle) < 0.6
    assert abs(obs.offset_m - offset) < 0.006
    assert abs(obs.band_width_m - 0.05) < 0.008
    assert obs.scheme == scheme and 0.5 < obs.confidence <= 1.0


def test_true_pitch_other_than_nominal_shifts_the_answer_but_stays_close() -> None:
    tape = TapeRay(0.0, 0.0, math.pi / 2)
    img = render(CAM, Scene([tape]), -0.1, 0.0, math.pi / 2 + 0.2, pitch_rad=math.radians(22.0))
    obs = TapeDetector(CAM, scheme="color").detect(0.0, img).tape
    angle, offset = expected_tape(tape, -0.1, 0.0, math.pi / 2 + 0.2)
    assert _err_deg(obs.angle_rad, angle) < 2.0 and abs(obs.offset_m - offset) < 0.02


def test_full_resolution_frames_are_downscaled_to_the_working_camera() -> None:
    full = CAM.scaled(640, 480)
    assert working_camera(full).width == 192 and working_camera(full).height == 144
    tape = TapeRay(0.0, 0.0, math.pi / 2)
    img = render(full, Scene([tape]), 0.08, 0.0, math.pi / 2 - 0.1, ss=1)
    obs = TapeDetector(working_camera(full), scheme="color").detect(0.0, img).tape
    angle, offset = expected_tape(tape, 0.08, 0.0, math.pi / 2 - 0.1)
    assert _err_deg(obs.angle_rad, angle) < 0.6 and abs(obs.offset_m - offset) < 0.006


def test_one_colour_only_is_flagged_and_folded_towards_ahead() -> None:
    tape = TapeRay(0.0, 0.0, -math.pi / 2, left="yellow", right="green")  # blue missing
    img = render(CAM, Scene([tape]), 0.0, 0.0, math.pi / 2 + 0.1)
    obs = TapeDetector(CAM, scheme="color").detect(0.0, img).tape
    assert obs.visible and not obs.order_resolved
    assert abs(math.degrees(obs.angle_rad)) < 90.0
    assert abs(obs.offset_m) < 0.01  # the yellow band's centre is w/2 right of the centreline


def test_colour_order_resolves_the_180_degree_ambiguity() -> None:
    swapped = TapeRay(0.0, 0.0, math.pi / 2, left="yellow", right="blue")
    img = render(CAM, Scene([swapped]), 0.0, 0.0, math.pi / 2)
    for scheme in ("color", "geometric"):
        obs = TapeDetector(CAM, scheme=scheme).detect(0.0, img).tape
        assert obs.order_resolved and _err_deg(obs.angle_rad, math.pi) < 0.6


def test_corner_gives_a_junction_observation_with_both_branches() -> None:
    scene = Scene([TapeRay(0, -2, math.pi / 2, length_m=2.6, both_ways=False), TapeRay(0, 0.6, 0.0, both_ways=False)])
    res = TapeDetector(CAM, scheme="color").detect(0.0, render(CAM, scene, 0.0, 0.0, math.pi / 2))
    j = res.junction
    assert j is not None and len(j.angles_rad) == 2
    assert _branches_near(j.angles_rad, (-90.0, 180.0), 3.0)
    assert abs(j.fwd_m - 0.6) < 0.04 and abs(j.right_m) < 0.03


def test_straight_tape_has_no_junction() -> None:
    res = TapeDetector(CAM, scheme="mixed").detect(0.0, render(CAM, Scene([TapeRay(0, 0, 1.4)]), 0, 0, 1.5))
    assert res.junction is None


def test_clutter_of_one_band_colour_is_no_branching_a_corner_is() -> None:
    from runtime.vision.floorgrid import FloorGrid
    from runtime.vision.stages import to_hsv
    from runtime.vision.tape_color import detect_color_tape

    grid = FloorGrid(CAM)
    models = (color_model("blue"), color_model("yellow"))
    img = render(CAM, Scene([TapeRay(0, 0, math.pi / 2)]), 0.0, 0.0, math.pi / 2)
    for u in (15, 40, 150, 175):  # yellowish floor planks well beside the tape
        cv2.rectangle(img, (u, 30), (u + 2, 70), (20, 190, 230), -1)
    fit = detect_color_tape(0.0, to_hsv(img), grid, *models, 0.05)
    assert fit.observation.visible and not fit.straight and not fit.branching
    assert TapeDetector(CAM, scheme="color").detect(0.0, img).junction is None
    corner = Scene([TapeRay(0, -2, math.pi / 2, length_m=2.6, both_ways=False), TapeRay(0, 0.6, 0.0, both_ways=False)])
    fit = detect_color_tape(0.0, to_hsv(render(CAM, corner, 0.0, 0.0, math.pi / 2)), grid, *models, 0.05)
    assert fit.branching


def test_mixed_scheme_resamples_colours_under_a_shadow_the_defaults_miss() -> None:
    tape = TapeRay(0.0, 0.0, math.pi / 2)
    scene = Scene([tape], shadow_y_above=-5.0, shadow_gain=0.22)  # everything in deep shadow
    img = render(CAM, scene, 0.03, 0.0, math.pi / 2)
    color_only = TapeDetector(CAM, scheme="color").detect(0.0, img).tape
    det = TapeDetector(CAM, scheme="mixed")
    first = det.detect(0.0, img)
    later = det.detect(0.05, img)
    assert not color_only.visible or not color_only.order_resolved
    assert first.resampled and det.models[0].resampled
    assert later.tape.visible and later.tape.order_resolved and later.tape.scheme == "mixed"
    assert abs(later.tape.offset_m - (-0.03)) < 0.01


def test_mixed_scheme_learns_two_modes_when_a_shadow_crosses_the_tape() -> None:
    scene = Scene([TapeRay(0.0, 0.0, math.pi / 2)], shadow_y_above=0.55, shadow_gain=0.25)
    img = render(CAM, scene, 0.0, 0.0, math.pi / 2)
    det = TapeDetector(CAM, scheme="mixed")
    res = det.detect(0.0, img)
    assert res.resampled
    learned = [[iv for iv in m.intervals if iv not in d.intervals] for m, d in zip(det.models, det.defaults)]
    # the lit part is inside the default box (dropped as redundant); the shadowed mode is new,
    # darker than the default box allows, and of the paint's own hue
    dark_yellow = [iv for iv in learned[1] if iv.v_lo < det.defaults[1].intervals[0].v_lo]
    assert dark_yellow and all(18 <= iv.h_lo <= iv.h_hi <= 38 for iv in dark_yellow)
    assert res.tape.visible and abs(res.tape.offset_m) < 0.01


@pytest.mark.parametrize(
    "frame",
    [
        None,
        np.zeros((144, 192, 3), np.uint8),  # black
        np.full((480, 640, 3), 255, np.uint8),  # blown out
        np.zeros((0, 0, 3), np.uint8),
        np.zeros((144, 192, 3), np.float32),
        np.zeros((5, 5, 3), np.uint8),
        np.zeros((144, 192, 7), np.uint8),
        "not an image",
    ],
)
@pytest.mark.parametrize("scheme", ["color", "geometric", "mixed"])
def test_unusable_frames_give_no_tape(frame, scheme: str) -> None:
    res = TapeDetector(CAM, scheme=scheme).detect(1.0, frame)
    assert not res.tape.visible and res.junction is None and res.tape.t_s == 1.0


def test_dark_and_overexposed_frames_give_no_tape() -> None:
    scene = Scene([TapeRay(0.0, 0.0, math.pi / 2)])
    dark = render(CAM, scene, 0, 0, math.pi / 2, gain=0.04)
    bright = np.clip(render(CAM, scene, 0, 0, math.pi / 2).astype(np.float32) * 20.0, 0, 255).astype(np.uint8)
    rng = np.random.default_rng(3)
    noise = rng.integers(0, 12, (144, 192, 3), dtype=np.uint8)
    for img in (dark, bright, noise):
        for scheme in ("color", "mixed"):
            assert not TapeDetector(CAM, scheme=scheme).detect(0.0, img).tape.visible


def test_floor_without_tape_gives_no_tape() -> None:
    img = render(CAM, Scene([]), 0.0, 0.0, 0.3)
    for scheme in ("color", "mixed"):
        assert not TapeDetector(CAM, scheme=scheme).detect(0.0, img).tape.visible


def test_prepare_frame_keeps_grey_and_bgra() -> None:
    grey = np.tile(np.arange(192, dtype=np.uint8), (144, 1))
    assert prepare_frame(grey, 192, 144).shape == (144, 192, 3)
    bgra = cv2.cvtColor(cv2.cvtColor(grey, cv2.COLOR_GRAY2BGR), cv2.COLOR_BGR2BGRA)
    assert prepare_frame(bgra, 96, 72).shape == (72, 96, 3)


def test_bad_arguments_are_usage_errors() -> None:
    with pytest.raises(UsageError):
        TapeDetector(CAM, scheme="fancy")
    with pytest.raises(UsageError):
        TapeDetector(CAM, left_color="purple")
    with pytest.raises(UsageError):
        TapeDetector(CAM, band_width_m=0.0)


def test_known_attitude_corrects_the_roll_and_pitch_of_the_hand() -> None:
    tape = TapeRay(0.0, 0.0, math.pi / 2)
    pitch, roll, height = math.radians(24.0), math.radians(2.5), 1.2
    img = render(CAM, Scene([tape]), -0.08, 0.0, math.pi / 2 + 0.15, pitch_rad=pitch, roll_rad=roll, height_m=height)
    det = TapeDetector(CAM, scheme="color")
    raw = det.detect(0.0, img).tape
    fixed = det.detect(0.0, img, attitude=(pitch, roll, height)).tape
    angle, offset = expected_tape(tape, -0.08, 0.0, math.pi / 2 + 0.15)
    assert abs(raw.offset_m - offset) > 0.03  # 2.5 deg of roll moves the tape by ~5 cm
    assert _err_deg(fixed.angle_rad, angle) < 0.6 and abs(fixed.offset_m - offset) < 0.006
    assert abs(fixed.band_width_m - 0.05) < 0.008


def test_imu_attitude_filter_recovers_a_rolled_and_pitched_phone() -> None:
    from runtime.values import ImuSample
    from runtime.vision.imu_attitude import AttitudeFilter

    pitch, roll = math.radians(25.0), math.radians(-3.0)
    up = (-math.sin(roll) * math.cos(pitch), math.sin(pitch), math.cos(roll) * math.cos(pitch))
    rng = np.random.default_rng(8)
    filt = AttitudeFilter()
    assert filt.attitude() is None
    for k in range(600):  # 6 s of a noisy accelerometer and a gyro that only sees yaw
        a = 9.81 * np.array(up) + rng.normal(0.0, 0.3, 3)
        filt.update(ImuSample(k * 0.01, *a, 0.3 * up[0], 0.3 * up[1], 0.3 * up[2]))
    p, r = filt.attitude()
    assert abs(math.degrees(p - pitch)) < 0.5 and abs(math.degrees(r - roll)) < 0.5


def test_known_attitude_also_corrects_a_junction() -> None:
    scene = Scene([TapeRay(0, -2, math.pi / 2, length_m=2.6, both_ways=False), TapeRay(0, 0.6, 0.0, both_ways=False)])
    pitch, roll = math.radians(23.0), math.radians(2.0)
    img = render(CAM, scene, 0.0, 0.0, math.pi / 2, pitch_rad=pitch, roll_rad=roll)
    j = TapeDetector(CAM, scheme="color").detect(0.0, img, attitude=(pitch, roll)).junction
    assert j is not None and abs(j.fwd_m - 0.6) < 0.04 and abs(j.right_m) < 0.03
    assert _branches_near(j.angles_rad, (-90.0, 180.0), 3.0)


@pytest.mark.parametrize("stub", [False, True])
def test_a_close_up_crossing_branch_that_leaves_the_view_is_a_branch_a_stub_is_not(stub: bool) -> None:
    """A camera 9 cm over 19 mm single-colour tape sees ~4.5 tape widths across: a crossing's upward branch
    leaves the view ~1.2 tape widths past the crossing band, less than the fixed least branch length, and is
    still a branch (it fills what the view holds of it); a stub ending 0.75 W past the band is not."""
    from runtime.camera import camera_from_fov

    w = 0.019
    cam = camera_from_fov(192, 144, 77.3, 0.09, 0.0)
    yc = 0.011  # the crossing band's centre, 1.7 cm ahead: the view's top edge is 4.3 cm ahead
    tape = dict(left="black", right="black", band_width_m=w / 2)  # the renderer's bands are half the tape each
    tapes = [TapeRay(0.0, yc, 0.0, **tape)]
    if stub:
        tapes += [TapeRay(0.0, yc, -math.pi / 2, length_m=1.0, both_ways=False, **tape),
                  TapeRay(0.0, yc, math.pi / 2, length_m=0.75 * w, both_ways=False, **tape)]  # + its W/2 cap
    else:
        tapes.append(TapeRay(0.0, 0.0, math.pi / 2, **tape))
    res = TapeDetector(cam, "black", "black", w, scheme="mixed").detect(0.0, render(cam, Scene(tapes), 0.0, 0.0, math.pi / 2))
    assert res.tape.visible and res.junction is not None
    want = (-90.0, 90.0, 180.0) if stub else (-90.0, 0.0, 90.0, 180.0)
    assert _branches_near(res.junction.angles_rad, want, 3.0), [math.degrees(a) for a in res.junction.angles_rad]


def test_the_geometric_scheme_through_a_wide_lens_needs_the_lens_in_the_model() -> None:
    """Twelve straight tapes seen through a k1 -0.25 lens: with the lens in the camera model (its edge
    points undistorted for the Hough transform and mapped to the floor through it) every heading is within
    0.8 deg and every offset within 1 cm; without it the same frames give headings off by up to ~2.5 deg."""
    from dataclasses import replace

    from runtime.vision.floorgrid import FloorGrid
    from runtime.vision.stages import to_hsv
    from runtime.vision.tape_geometric import detect_geometric_tape

    from .test_vision_stages import _through_lens

    lens = replace(CAM, dist=(-0.25, 0.05, 0.0, 0.0, 0.0))
    grids = {"lens": FloorGrid(lens), "pinhole": FloorGrid(CAM)}
    rng = np.random.default_rng(7)
    errs: dict[str, list[float]] = {"lens": [], "pinhole": []}
    for _ in range(12):
        tape = TapeRay(float(rng.uniform(-0.5, 0.5)), 0.0, math.pi / 2 + float(rng.uniform(-1.2, 1.2)))
        img = _through_lens(render(CAM, Scene([tape]), 0.0, 0.0, math.pi / 2), lens)
        want_angle, want_offset = expected_tape(tape, 0.0, 0.0, math.pi / 2)
        for name, grid in grids.items():
            obs = detect_geometric_tape(0.0, img, to_hsv(img), grid, "blue", "yellow", 0.05).observation
            assert obs.visible and obs.order_resolved
            errs[name].append(_err_deg(obs.angle_rad, want_angle))
            if name == "lens":
                assert abs(obs.offset_m - want_offset) < 0.01
    assert max(errs["lens"]) < 0.8, errs["lens"]
    assert max(errs["pinhole"]) > 1.5 and np.median(errs["pinhole"]) > 2.0 * np.median(errs["lens"]), errs


def test_when_only_the_main_blobs_are_a_band_their_line_is_reported(monkeypatch) -> None:
    """A straight tape and a 4 cm speck of its colour near the view's far corner: the whole blob is no
    straight band (0.5 m wide, its line 8 deg off). With the bent-tape test out of the way (it would pass
    the whole blob here: see TapeDetector._is_tape), the evidence passes on the main blob alone, and
    the line reported is that blob's, not the whole one's (the real DeepPiCar video's frame 36 was
    reported 0.56 m wide so)."""
    import runtime.vision.tape as tape_module

    monkeypatch.setattr(tape_module, "bent_ok", lambda *a: False)
    tape = TapeRay(0.0, 0.0, math.pi / 2)
    speck = TapeRay(0.7, 1.0, 0.3, length_m=0.04, both_ways=False, band_width_m=0.03)
    img = render(CAM, Scene([tape, speck]), 0.0, 0.0, math.pi / 2 + 0.1)
    want_angle, want_offset = expected_tape(tape, 0.0, 0.0, math.pi / 2 + 0.1)
    obs = TapeDetector(CAM, scheme="color").detect(0.0, img).tape
    assert obs.visible and _err_deg(obs.angle_rad, want_angle) < 0.5 and abs(obs.offset_m - want_offset) < 0.01
    assert abs(obs.band_width_m - 0.05) < 0.01


@pytest.mark.parametrize("bend_deg", [10.0, 15.0, 20.0])
def test_a_lane_s_near_tape_that_bends_ahead_is_reported_where_the_phone_is(bend_deg: float) -> None:
    """A forward-looking wide-angle camera (the DeepPiCar video's hold: 20 cm, pitch 80, 120 deg) over a
    lane of two single-colour 48 mm tapes; the near one bends ``bend_deg`` to the left 0.4 m ahead. The
    lane as a whole is no band, so one tape is reported: the near one, with its direction and offset
    where the phone is. Its whole piece passes the band evidence, but its fit is the far part's (the
    floor area per pixel grows with distance): reported so, it was the bend's direction and the offset's
    sign was wrong."""
    from runtime.camera import camera_from_fov

    cam = camera_from_fov(192, 144, 120.0, 0.20, 80.0)
    near = TapeRay(-0.05, -0.2, math.pi / 2, "blue", "blue", 0.024, length_m=0.6, both_ways=False)
    far = TapeRay(-0.05, 0.4, math.pi / 2 + math.radians(bend_deg), "blue", "blue", 0.024, length_m=3.0,
                  both_ways=False)
    other = TapeRay(0.3, 0.0, math.pi / 2, "blue", "blue", 0.024)
    yaw = math.pi / 2 + 0.05
    img = render(cam, Scene([near, far, other]), 0.0, 0.0, yaw)
    want_angle, want_offset = expected_tape(near, 0.0, 0.0, yaw)
    obs = TapeDetector(cam, "blue", "blue", 0.048, scheme="color").detect(0.0, img).tape
    assert obs.visible and not obs.order_resolved
    assert abs(math.degrees(math.remainder(obs.angle_rad - want_angle, math.pi))) < 4.0
    assert abs(obs.offset_m - want_offset) < 0.02 and abs(obs.band_width_m - 0.048) < 0.01


@pytest.mark.parametrize("speck", [(0.7, 1.0, 0.04), (-0.6, 0.9, 0.04), (0.6, 0.8, 0.15)])
def test_a_speck_far_off_does_not_turn_a_straight_tape_s_line(speck) -> None:
    """A straight tape and a speck (4 cm) or a short piece (15 cm) of its colour far off in the view: the
    whole blob is no straight band, but its pieces are bands when cut across one of its axes, so the
    bent-tape test passes it and the whole blob's line was reported, 5-9 deg and centimetres off the
    tape (the real DeepPiCar video's frame 24: one tape and specks of 4-9 cm^2, reported 78 deg off,
    0.38 m wide). The specks dropped (:func:`junction.main_blobs`), the tape is one straight band: that
    is tried first, and its line is reported."""
    x, y, length = speck
    tape = TapeRay(0.0, 0.0, math.pi / 2)
    other = TapeRay(x, y, 0.3, length_m=length, both_ways=False, band_width_m=0.03)
    img = render(CAM, Scene([tape, other]), 0.0, 0.0, math.pi / 2 + 0.1)
    want_angle, want_offset = expected_tape(tape, 0.0, 0.0, math.pi / 2 + 0.1)
    obs = TapeDetector(CAM, scheme="color").detect(0.0, img).tape
    assert obs.visible and _err_deg(obs.angle_rad, want_angle) < 0.5 and abs(obs.offset_m - want_offset) < 0.01
    assert abs(obs.band_width_m - 0.05) < 0.01


def test_a_line_through_pixels_too_coarse_to_show_the_tape_is_no_tape() -> None:
    """The real DeepPiCar video's frame 0, pixel for pixel: its colour fit held two adjacent pixels 1.6 m
    off (each row there is 0.4-0.6 m of floor deep, 2.3 cm across) and six near specks, and the band
    evidence passed their line (50 deg, across the floor between the lane's two tapes, 41 deg off
    both) as 48 mm tape: the strip along it held little but those two far pixels, whose floor area
    made a full strip 0.8 m long. A pixel longer along the line than the least band is a band by
    itself whatever it saw, so it is no evidence of one: with nothing else there, "no tape"."""
    from runtime.camera import camera_from_fov

    cam = working_camera(camera_from_fov(320, 240, 120.0, 0.20, 80.0))
    img = np.full((144, 192, 3), (60, 110, 160), np.uint8)  # a warm wooden floor
    for row, col in [(34, 16), (34, 17), (48, 41), (50, 42), (50, 43), (57, 20), (59, 22), (61, 16)]:
        img[2 * row:2 * row + 2, col] = (120, 90, 60)  # the tape's colour, on the colour pass's rows
    obs = TapeDetector(cam, "blue", "blue", 0.048, scheme="color").detect(0.0, img).tape
    assert not obs.visible


@pytest.mark.parametrize("start_m, resolved", [(0.3, True), (0.5, True), (1.0, False), (2.0, False)])
def test_a_tape_narrower_than_a_pixel_is_not_used_for_the_line(start_m: float, resolved: bool) -> None:
    """The DeepPiCar hold (20 cm up, pitch 80, 120 deg) looking along a 48 mm tape that starts
    ``start_m`` ahead, 0.3 m to the side. Starting 0.3-0.5 m ahead, its near part is several pixels
    wide: its line is reported. Starting 1 m or more ahead, every pixel of it is wider across the
    tape than the tape (58-170 mm at 1-4 m) and 0.2-1.3 m long: the band is not resolved, and the
    stage says "no tape" instead of a line (on a clean rendered floor such a line happened to be
    right; on the real video, through such pixels, it was not)."""
    from runtime.camera import camera_from_fov

    cam = camera_from_fov(192, 144, 120.0, 0.20, 80.0)
    tape = TapeRay(0.3, start_m, math.pi / 2, "blue", "blue", 0.024, length_m=3.0, both_ways=False)
    yaw = math.pi / 2 + 0.05
    img = render(cam, Scene([tape]), 0.0, 0.0, yaw)
    obs = TapeDetector(cam, "blue", "blue", 0.048, scheme="color").detect(0.0, img).tape
    assert obs.visible == resolved
    if resolved:
        want_angle, want_offset = expected_tape(tape, 0.0, 0.0, yaw)
        assert abs(math.degrees(math.remainder(obs.angle_rad - want_angle, math.pi))) < 1.0
        assert abs(obs.offset_m - want_offset) < 0.01
