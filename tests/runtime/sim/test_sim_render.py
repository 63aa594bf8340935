"""Camera frames: the tape is where the camera model says, real OpenCV detectors decode the markers,
dropped frames are really missing."""

from __future__ import annotations

import math

import cv2
import numpy as np
import pytest

from runtime.sim.canvas import TAPE_BGR
from sim_helpers import ARUCO_ID, QR_PAYLOAD, fully_in_view, short_config, straight_venue, walk


@pytest.fixture(scope="module")
def clean_walk():
    return walk(straight_venue(), ["a", "b"], short_config().clean(), seed=2)


def _venue_to_pixel(sim, pose, x_m, y_m):
    s, c = math.sin(pose.yaw_rad), math.cos(pose.yaw_rad)
    dx, dy = np.asarray(x_m) - pose.x_m, np.asarray(y_m) - pose.y_m
    right, fwd = dx * s - dy * c, dx * c + dy * s
    p = sim.camera.floor_to_pixel(pose.pitch_rad, pose.roll_rad, pose.height_m) @ np.vstack([right, fwd, np.ones_like(right)])
    return p[0] / p[2], p[1] / p[2]


def _is(color: str, bgr: np.ndarray) -> bool:
    b, g, r = (int(v) for v in bgr)
    if color == "blue":
        return b > r + 60 and b > g + 20
    return r > b + 80 and g > b + 80  # yellow


def test_tape_bands_appear_where_the_camera_model_projects_them(clean_walk):
    sim = clean_walk
    poses = sim.frame_poses()
    w = sim.venue.tape.band_width_m
    checked = 0
    for f in sim.frames():
        pose = poses[f.index]  # clean: nothing dropped, so index = nominal frame
        if not 0.5 < pose.y_m < 2.5:
            continue
        fwd = pose.y_m + np.array([0.3, 0.5, 0.8])
        for x, color in ((-w / 2, "blue"), (w / 2, "yellow")):  # walking north, blue is on the left (west)
            u, v = _venue_to_pixel(sim, pose, np.full(3, x), fwd)
            for ui, vi in zip(u, v):
                assert _is(color, f.image[int(round(vi)), int(round(ui))]), (f.index, color, ui, vi)
                checked += 1
        u, v = _venue_to_pixel(sim, pose, np.full(3, -0.3), fwd)  # 30 cm beside the tape: floor
        for ui, vi in zip(u, v):
            px = f.image[int(round(vi)), int(round(ui))]
            assert not _is("blue", px) and not _is("yellow", px)
    assert checked >= 6 * 20


def test_clean_frames_are_exactly_the_tape_colors(clean_walk):
    f = next(clean_walk.frames())
    blue = np.array(TAPE_BGR["blue"])
    assert np.any(np.all(np.abs(f.image.astype(int) - blue) <= 3, axis=2))


def _aruco_rate(sim) -> tuple[int, int, bool]:
    det = cv2.aruco.ArucoDetector(cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_4X4_50), cv2.aruco.DetectorParameters())
    mp = next(m for m in sim.renderer.markers if m.landmark_id == "m1")
    kept = [k for k, d in enumerate(sim.frame_dropped) if not d]
    poses = sim.frame_poses()
    seen = decoded = 0
    upright = True
    for f in sim.frames():
        if not fully_in_view(sim, poses[kept[f.index]], mp):
            continue
        seen += 1
        corners, ids, _ = det.detectMarkers(f.image)
        if ids is not None and ARUCO_ID in ids.ravel():
            decoded += 1
            c = corners[list(ids.ravel()).index(ARUCO_ID)].reshape(4, 2)
            upright &= bool(c[0, 1] < c[3, 1] and c[0, 0] < c[1, 0])  # top edge faces the walking direction
    return seen, decoded, upright


def test_aruco_decodes_at_192x144_when_fully_in_view(clean_walk):
    seen, decoded, upright = _aruco_rate(clean_walk)
    assert seen >= 10 and decoded / seen >= 0.8 and upright


def test_aruco_still_decodes_through_the_camera_noise():
    sim = walk(straight_venue(), ["a", "b"], short_config(drop_rate=0.0, occlusions_per_min=0.0), seed=5)
    seen, decoded, upright = _aruco_rate(sim)
    assert seen >= 10 and decoded / seen >= 0.5 and upright


def test_qr_decodes_at_1280x960_when_fully_in_view():
    sim = walk(straight_venue(), ["a", "b"], short_config(width=1280, height=960).clean(), seed=2)
    mp = next(m for m in sim.renderer.markers if m.landmark_id == "q1")
    qr = cv2.QRCodeDetector()
    seen = decoded = 0
    for k, pose in enumerate(sim.frame_poses()):
        if not 7.0 < pose.y_m < 8.2 or k % 2 or not fully_in_view(sim, pose, mp):
            continue
        seen += 1
        decoded += qr.detectAndDecode(sim.renderer.render(pose, k))[0] == QR_PAYLOAD
    assert seen >= 5 and decoded / seen >= 0.7


def test_dropped_frames_are_missing_from_the_stream():
    sim = walk(straight_venue(), ["a", "b"], short_config(drop_rate=0.2), seed=3)
    assert 0.1 < sim.frame_dropped.mean() < 0.35
    frames = [s for s in sim.stream() if hasattr(s, "image")]
    assert len(frames) == int((~sim.frame_dropped).sum())
    assert [f.index for f in frames] == list(range(len(frames)))
    assert np.allclose([f.t_s for f in frames], sim.frame_t_s[~sim.frame_dropped])
    gaps = np.diff([f.t_s for f in frames])
    assert gaps.max() > 0.09  # a real hole in the 20 Hz stream
    times = [s.t_s for s in sim.stream()]
    assert all(a <= b for a, b in zip(times, times[1:]))


def test_tape_truth_matches_the_pose_convention(clean_walk):
    from runtime.sim.truth import tape_truth

    sim = clean_walk
    # walking north on the north-going tape, 10 cm to its left (west): tape 10 cm to the right, angle 0
    t = tape_truth(sim.graph, -0.10, 5.0, math.pi / 2)
    assert t.edge_id == "e" and t.angle_rad == pytest.approx(0.0, abs=1e-9) and t.offset_m == pytest.approx(0.10)
    # facing south on it: the tape points backwards (angle pi), and 10 cm to the left of the device
    t = tape_truth(sim.graph, -0.10, 5.0, -math.pi / 2)
    assert abs(t.angle_rad) == pytest.approx(math.pi) and t.offset_m == pytest.approx(-0.10)
    # heading 30 deg left of the tape: the tape is seen turned 30 deg clockwise (negative)
    t = tape_truth(sim.graph, 0.0, 5.0, math.pi / 2 + math.radians(30))
    assert t.angle_rad == pytest.approx(-math.radians(30))


def test_edge_color_override_and_walking_against_the_edge():
    from dataclasses import replace

    v = straight_venue()
    v = replace(v, edges=(replace(v.edges[0], colors=("red", "green")),))
    sim = walk(v, ["b", "a"], short_config().clean(), seed=2)  # walking south, against from->to
    poses = sim.frame_poses()
    w = v.tape.band_width_m
    red, green = np.array(TAPE_BGR["red"]), np.array(TAPE_BGR["green"])
    checked = 0
    for f in sim.frames():
        pose = poses[f.index]
        if not 8.0 < pose.y_m < 10.0:
            continue
        ahead = pose.y_m - 0.5
        # from->to runs north with red on its left (west); walking south the walker sees red on the right
        for x, want in ((-w / 2, red), (w / 2, green)):
            u, v_px = _venue_to_pixel(sim, pose, np.array([x]), np.array([ahead]))
            px = f.image[int(round(v_px[0])), int(round(u[0]))].astype(int)
            assert np.abs(px - want).max() <= 12, (f.index, px, want)
            checked += 1
        assert u[0] < sim.camera.cx  # green (east) is on the walker's left, i.e. left in the image
    assert checked >= 20


def test_light_level_changes_only_when_noise_is_on():
    v = straight_venue()
    means = {}
    for name, cfg in (("noisy", short_config(duration_s=60.0, light_variation=0.3)), ("clean", short_config(duration_s=60.0).clean())):
        sim = walk(v, ["a", "b"], cfg, seed=4)
        poses = sim.frame_poses()
        still = [k for k, p in enumerate(poses) if p.t_s < 1.8]  # standing at the start: same view
        late = [k for k, p in enumerate(poses) if p.speed_mps == 0.0 and p.t_s > 40.0]  # standing at the far end
        means[name] = [float(sim.renderer.render(poses[k], k).mean()) for k in still[::8] + late[::40]]
    assert np.ptp(means["clean"][:4]) < 1.0
    assert np.ptp(means["noisy"]) > 5.0


def test_a_frame_is_the_same_whatever_was_rendered_before():
    cfg = short_config(drop_rate=0.0)
    a = walk(straight_venue(), ["a", "b"], cfg, seed=8)
    b = walk(straight_venue(), ["a", "b"], cfg, seed=8)
    in_order = [f.image for _, f in zip(range(120), a.frames())]
    poses = b.frame_poses()
    for k in (119, 60, 3):  # out of order, on a cold tile cache
        assert np.array_equal(b.renderer.render(poses[k], k), in_order[k])
