"""Markers: ArUco and QR on the floor give the phone's venue pose; the real photos decode."""

from __future__ import annotations

import math

import cv2
import numpy as np
import pytest

from runtime.camera import CameraModel
from runtime.errors import UsageError
from runtime.venue.model import Landmark, Venue
from runtime.vision.markers import MarkerLocator, aruco_dictionary
from runtime.vision.qr import qr_finder_triple

from .synth import FloorMarker, Scene, render

FULL = CameraModel().scaled(640, 480)


def _venue(*landmarks: Landmark) -> Venue:
    return Venue(id="t", name="t", landmarks=tuple(landmarks))


def _aruco_scene(lm: Landmark) -> Scene:
    bitmap = cv2.aruco.generateImageMarker(aruco_dictionary(lm.dictionary), lm.marker_id, 120)
    return Scene([], [FloorMarker(bitmap, lm.x_m, lm.y_m, math.radians(lm.orientation_deg), lm.size_m)])


@pytest.mark.parametrize(
    "phone",
    [(2.0, 0.5, math.pi / 2), (2.1, 0.6, math.pi / 2 + 0.4), (3.3, 1.5, 0.2), (1.0, 2.0, -0.6)],
)
def test_aruco_fix_recovers_the_phone_pose(phone) -> None:
    lm = Landmark("m1", "aruco", 2.0, 1.3, orientation_deg=70.0, size_m=0.15, dictionary="DICT_4X4_50", marker_id=7)
    x, y, yaw = phone
    c, s = math.cos(yaw), math.sin(yaw)
    # put the marker 0.7 m ahead and 0.1 m right of the phone
    mx, my = x + 0.7 * c + 0.1 * s, y + 0.7 * s - 0.1 * c
    lm = Landmark(lm.id, "aruco", mx, my, lm.orientation_deg, lm.size_m, lm.dictionary, lm.marker_id)
    img = render(FULL, _aruco_scene(lm), x, y, yaw, ss=1)
    res = MarkerLocator(FULL, _venue(lm)).detect(1.5, img)
    assert [d.marker_id for d in res.detections] == [7] and not res.unknown
    (fix,) = res.fixes
    assert fix.landmark_id == "m1" and fix.t_s == 1.5
    assert math.hypot(fix.x_m - x, fix.y_m - y) < 0.03
    assert abs(math.remainder(fix.heading_rad - yaw, 2 * math.pi)) < math.radians(1.5)
    assert abs(fix.distance_m - math.hypot(0.7, 0.1)) < 0.03
    cov = np.array(fix.cov).reshape(3, 3)
    assert cov[0, 0] > 0 and cov[2, 2] > 0 and np.allclose(cov, cov.T)


def test_fix_covariance_grows_with_distance() -> None:
    near = Landmark("n", "aruco", 0.0, 0.6, 90.0, 0.15, "DICT_4X4_50", 1)
    far = Landmark("f", "aruco", 0.0, 1.0, 90.0, 0.15, "DICT_4X4_50", 2)
    covs = []
    for lm in (near, far):
        img = render(FULL, _aruco_scene(lm), 0.0, 0.0, math.pi / 2, ss=1)
        (fix,) = MarkerLocator(FULL, _venue(near, far)).detect(0.0, img).fixes
        covs.append(fix.cov[0])
    assert covs[1] > covs[0]


def test_unknown_ids_are_reported_not_used() -> None:
    lm = Landmark("m1", "aruco", 0.0, 0.7, 90.0, 0.15, "DICT_4X4_50", 3)
    img = render(FULL, _aruco_scene(lm), 0.0, 0.0, math.pi / 2, ss=1)
    other = Landmark("m9", "aruco", 5.0, 5.0, 90.0, 0.15, "DICT_4X4_50", 9)
    res = MarkerLocator(FULL, _venue(other)).detect(0.0, img)
    assert res.fixes == () and [d.marker_id for d in res.unknown] == [3]


def test_qr_fix_on_the_floor() -> None:
    payload = "arianna:demo/entrance"
    lm = Landmark("q1", "qr", 0.05, 0.75, 120.0, 0.2, payload=payload)
    qr = cv2.QRCodeEncoder.create().encode(payload)
    (r0, c0), (r1, c1) = np.argwhere(qr == 0).min(0), np.argwhere(qr == 0).max(0)
    bitmap = cv2.resize(qr[r0 : r1 + 1, c0 : c1 + 1], (210, 210), interpolation=cv2.INTER_NEAREST)
    scene = Scene([], [FloorMarker(bitmap, lm.x_m, lm.y_m, math.radians(lm.orientation_deg), lm.size_m)])
    img = render(FULL, scene, 0.0, 0.0, math.pi / 2 + 0.2, ss=1)
    res = MarkerLocator(FULL, _venue(lm)).detect(0.0, img)
    (fix,) = res.fixes
    assert math.hypot(fix.x_m, fix.y_m) < 0.04
    assert abs(math.remainder(fix.heading_rad - (math.pi / 2 + 0.2), 2 * math.pi)) < math.radians(2.0)


def test_broken_frames_give_no_markers() -> None:
    loc = MarkerLocator(FULL, _venue())
    for bad in (None, np.zeros((4, 4, 3), np.uint8), np.zeros((480, 640, 3), np.float64), "x"):
        assert loc.detect(0.0, bad).detections == ()
    assert loc.detect(0.0, np.zeros((480, 640, 3), np.uint8)).detections == ()


def test_unknown_dictionary_is_a_usage_error() -> None:
    with pytest.raises(UsageError):
        aruco_dictionary("DICT_9X9_1")


def test_all_six_markers_of_the_opencv_photo(shared_data) -> None:
    img = cv2.imread(str(shared_data / "aruco-photos" / "singlemarkersoriginal.jpg"))
    loc = MarkerLocator(CameraModel().scaled(640, 480), None, extra_dictionaries=("DICT_6X6_250",), qr=False)
    res = loc.detect(0.0, img)
    assert sorted(d.marker_id for d in res.detections) == [23, 40, 62, 98, 124, 203]
    assert all(d.dictionary == "DICT_6X6_250" for d in res.detections) and len(res.unknown) == 6


def test_the_locators_aruco_pass_opens_the_qr_gate_on_every_qr_photo(shared_data) -> None:
    """The QR gate reads the ArUco pass's rejected candidates: its threshold windows must still find the finders."""
    loc = MarkerLocator(FULL, None, extra_dictionaries=("DICT_4X4_50",), qr=False)
    (_, det), = loc._detectors
    photos = sorted((shared_data / "qr-photos").glob("*.webp"))
    assert len(photos) == 8
    for img_path in photos:
        gray = cv2.cvtColor(cv2.imread(str(img_path)), cv2.COLOR_BGR2GRAY)
        assert qr_finder_triple(list(det.detectMarkers(gray)[2]), gray), img_path.name
