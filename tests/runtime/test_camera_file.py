"""Real cameras: ``--camera FILE`` (OpenCV calibration, recording meta), FOV defaults, distortion on points."""

from __future__ import annotations

import math

import cv2
import numpy as np
import pytest

from runtime.camera import CameraModel, camera_from_fov
from runtime.camera_file import read_camera_file
from runtime.cli import main
from runtime.errors import UsageError
from runtime.recording.meta import RecordingMeta, meta_from_dict, meta_to_dict
from runtime.vision.floorgrid import FloorGrid
from runtime.vision.markers import aruco_dictionary, marker_pose
from runtime.vision.sources import open_frames

TUTORIAL = CameraModel(640, 480, 628.158, 628.156, 324.099, 260.908, dist=(0.0995485, -0.206384, 0.00754589, 0.00336531, 0.0))


def _write_opencv(path, k, dist=None, size=None, **extra):
    fs = cv2.FileStorage(str(path), cv2.FILE_STORAGE_WRITE)
    if size:
        fs.write("image_width", size[0])
        fs.write("image_height", size[1])
    fs.write("camera_matrix", np.asarray(k, np.float64))
    if dist is not None:
        fs.write("distortion_coefficients", np.asarray(dist, np.float64).reshape(-1, 1))
    for key, value in extra.items():
        fs.write(key, value)
    fs.release()
    return path


def test_the_opencv_tutorial_calibration_reads(shared_data) -> None:
    cam = read_camera_file(shared_data / "aruco-photos" / "tutorial_camera_params.yml")
    assert not cam.sized  # the file gives no image size
    m = cam.for_frames(640, 480)
    assert (m.width, m.height, m.fx, m.cy) == (640, 480, 628.158, 260.908) and len(m.dist) == 5
    with pytest.raises(UsageError, match="principal point"):
        cam.for_frames(320, 240)  # its principal point is not near the middle of a 320x240 frame


def test_a_sized_calibration_scales_uniformly_and_refuses_another_aspect(tmp_path) -> None:
    path = _write_opencv(tmp_path / "cam.yml", TUTORIAL.K, TUTORIAL.dist, (640, 480), height_m=0.9, pitch_deg=30.0)
    cam = read_camera_file(path)
    half = cam.for_frames(320, 240)
    assert math.isclose(half.fx, 314.079) and math.isclose(half.fy, 314.078) and half.dist == TUTORIAL.dist
    assert (half.height_m, half.pitch_deg) == (0.9, 30.0)
    with pytest.raises(UsageError, match="aspect ratio"):
        cam.for_frames(480, 640)


def test_a_recording_meta_is_a_camera_file(tmp_path) -> None:
    import yaml

    meta = RecordingMeta(camera=TUTORIAL)
    (tmp_path / "meta.yaml").write_text(yaml.safe_dump(meta_to_dict(meta)), encoding="utf-8")
    again, errors = meta_from_dict(yaml.safe_load((tmp_path / "meta.yaml").read_text()))
    assert not errors and again.camera == TUTORIAL  # the distortion survives the round trip
    assert read_camera_file(tmp_path).for_frames(640, 480) == TUTORIAL


@pytest.mark.parametrize("text", ["", "just: text\n", "%YAML:1.0\nfoo: 1\n", "camera: {fx: -3}\n"])
def test_unusable_camera_files_are_usage_errors(tmp_path, text) -> None:
    (tmp_path / "c.yml").write_text(text)
    with pytest.raises(UsageError):
        read_camera_file(tmp_path / "c.yml")
    with pytest.raises(UsageError):
        read_camera_file(tmp_path / "missing.yml")


def test_defaults_have_square_pixels_at_any_frame_size() -> None:
    portrait = camera_from_fov(368, 656)
    assert portrait.fx == portrait.fy and 465 < portrait.fx < 475  # not 287.5 / 683.3 stretched
    assert (portrait.cx, portrait.cy) == (183.5, 327.5)
    base = camera_from_fov(192, 144)
    assert math.isclose(base.fx, 150.0) and math.isclose(base.fy, 150.0)


def test_images_get_the_fov_default_and_camera_files_apply(tmp_path, shared_data) -> None:
    cv2.imwrite(str(tmp_path / "p.png"), np.zeros((656, 368, 3), np.uint8))
    assert open_frames(tmp_path / "p.png").camera.fx == open_frames(tmp_path / "p.png").camera.fy
    photo = shared_data / "aruco-photos" / "singlemarkersoriginal.jpg"
    cam = open_frames(photo, read_camera_file(shared_data / "aruco-photos" / "tutorial_camera_params.yml")).camera
    assert cam.fx == 628.158 and cam.distorted


def test_undistorting_inverts_the_lens_model() -> None:
    rng = np.random.default_rng(3)
    x, y = rng.uniform(-0.5, 0.5, 50), rng.uniform(-0.4, 0.4, 50)
    ideal_u, ideal_v = TUTORIAL.fx * x + TUTORIAL.cx, TUTORIAL.fy * y + TUTORIAL.cy
    measured, _ = cv2.projectPoints(np.stack([x, y, np.ones(50)], 1), np.zeros(3), np.zeros(3), TUTORIAL.K,
                                    np.array(TUTORIAL.dist))
    u, v = TUTORIAL.undistort_pixels(measured[:, 0, 0], measured[:, 0, 1])
    assert np.abs(u - ideal_u).max() < 0.05 and np.abs(v - ideal_v).max() < 0.05
    assert np.abs(measured[:, 0, 0] - ideal_u).max() > 3  # the lens moves them by pixels


def test_a_distorted_marker_gives_the_ideal_cameras_pose() -> None:
    """A marker's corners seen through the lens: with the distortion known, the pose is the pinhole one."""
    ideal = CameraModel(640, 480, TUTORIAL.fx, TUTORIAL.fy, TUTORIAL.cx, TUTORIAL.cy)
    floor = np.array([[0.3, 0.25], [0.5, 0.25], [0.5, 0.05], [0.3, 0.05]])  # near the image's corner
    p = ideal.floor_to_pixel() @ np.vstack([floor.T, np.ones(4)])
    u, v = p[0] / p[2], p[1] / p[2]
    x, y = (u - ideal.cx) / ideal.fx, (v - ideal.cy) / ideal.fy
    seen, _ = cv2.projectPoints(np.stack([x, y, np.ones(4)], 1), np.zeros(3), np.zeros(3), TUTORIAL.K, np.array(TUTORIAL.dist))
    corners = seen.reshape(4, 2)
    right, fwd, _, _ = marker_pose(corners, 0.2, TUTORIAL)
    assert math.hypot(right - 0.4, fwd - 0.15) < 0.002
    right0, fwd0, _, _ = marker_pose(corners, 0.2, ideal)  # ignoring the lens: off by ~9 mm
    assert math.hypot(right0 - 0.4, fwd0 - 0.15) > 0.006


def test_the_floor_grid_uses_the_lens() -> None:
    small = TUTORIAL.scaled(192, 144)
    pinhole = CameraModel(192, 144, small.fx, small.fy, small.cx, small.cy)
    g, g0 = FloorGrid(small), FloorGrid(pinhole)
    assert g.valid[72, 96] and abs(g.right_m[72, 96] - g0.right_m[72, 96]) < 0.002  # the centre barely moves
    assert np.abs(g.right_m - g0.right_m)[g.valid & g0.valid].max() > 0.005  # the edges do


def test_aruco_dictionaries_from_files_and_apriltag_families(tmp_path) -> None:
    d = aruco_dictionary("DICT_5X5_100")
    fs = cv2.FileStorage(str(tmp_path / "d.yml"), cv2.FILE_STORAGE_WRITE)
    d.writeDictionary(fs)
    fs.release()
    custom = aruco_dictionary(str(tmp_path / "d.yml"))
    assert custom.markerSize == 5 and len(custom.bytesList) == 100
    img = cv2.aruco.generateImageMarker(custom, 42, 200)
    img = cv2.copyMakeBorder(img, 60, 60, 60, 60, cv2.BORDER_CONSTANT, value=255)
    _, ids, _ = cv2.aruco.ArucoDetector(custom).detectMarkers(img)
    assert ids.ravel().tolist() == [42]
    assert aruco_dictionary("tag36h11").markerSize == 6
    (tmp_path / "bad.yml").write_text("%YAML:1.0\nnmarkers: 3\n")
    with pytest.raises(UsageError):
        aruco_dictionary(str(tmp_path / "bad.yml"))


def test_vision_command_takes_a_camera_and_a_dictionary_file(tmp_path, shared_data, capsys) -> None:
    import json

    photo = shared_data / "aruco-photos" / "singlemarkersoriginal.jpg"
    calib = shared_data / "aruco-photos" / "tutorial_camera_params.yml"
    fs = cv2.FileStorage(str(tmp_path / "d.yml"), cv2.FILE_STORAGE_WRITE)
    aruco_dictionary("DICT_6X6_250").writeDictionary(fs)
    fs.release()
    assert main(["vision", str(photo), "--camera", str(calib), "--aruco-dict", str(tmp_path / "d.yml"),
                 "--camera-height", "0.6", "--json"]) == 0
    frame = json.loads(capsys.readouterr().out.splitlines()[0])
    assert sorted(m["id"] for m in frame["markers"]) == [23, 40, 62, 98, 124, 203]
    assert main(["vision", str(photo), "--camera", str(tmp_path / "none.yml")]) == 2
    assert main(["vision", str(photo), "--aruco-dict", "DICT_NOPE"]) == 2
    assert main(["vision", str(photo), "--camera-height", "-1"]) == 2


@pytest.mark.parametrize("extra", [{"height_m": float("nan")}, {"height_m": -1.0}, {"pitch_deg": 500.0},
                                   {"pitch_deg": float("inf")}])
def test_a_calibration_files_hold_outside_physical_ranges_is_refused(tmp_path, extra) -> None:
    """The hold an OpenCV file carries meets the same ranges as a recording's meta.yaml: a NaN height
    made every metric value NaN (vision: 'no tape' on every frame; calibrate: a cv2 traceback)."""
    path = _write_opencv(tmp_path / "cam.yml", TUTORIAL.K, TUTORIAL.dist, (640, 480), **extra)
    with pytest.raises(UsageError, match="outside the physical range") as err:
        read_camera_file(path)
    assert "--camera-height" not in str(err.value)  # the file is refused before any option applies: fix the file


@pytest.mark.parametrize("flag", [["--height-m", "nan"], ["--pitch-deg", "500"], ["--height-m", "-2"]])
def test_calibrate_camera_refuses_an_impossible_hold_before_fitting(tmp_path, flag, capsys) -> None:
    """The hold is checked before the photos are read: nothing is written."""
    out = tmp_path / "cam.yml"
    rc = main(["calibrate-camera", str(tmp_path / "none.png"), "--out", str(out), *flag])
    err = capsys.readouterr().err
    assert rc == 2 and not out.exists()
    assert flag[0] in err and "must be between" in err, err
