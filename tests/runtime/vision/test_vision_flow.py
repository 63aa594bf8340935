"""Optical-flow speed on synthetic frame pairs shifted by a known floor displacement."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from runtime.camera import CameraModel
from runtime.vision.flow import FlowEstimator, rigid_inliers, solve_floor_motion
from runtime.vision.stages import to_gray

from .synth import Scene, TapeRay, render

CAM = CameraModel()
SCENE = Scene([TapeRay(0.0, 0.0, math.pi / 2)])


def _pair(right_m: float, fwd_m: float, dyaw_rad: float, yaw0: float = math.pi / 2 + 0.1):
    x0, y0 = 0.1, 0.0
    c, s = math.cos(yaw0), math.sin(yaw0)
    x1, y1 = x0 + fwd_m * c + right_m * s, y0 + fwd_m * s - right_m * c
    return render(CAM, SCENE, x0, y0, yaw0, ss=2), render(CAM, SCENE, x1, y1, yaw0 + dyaw_rad, ss=2)


@pytest.mark.parametrize("move", [(0.0, 0.05, 0.0), (0.03, 0.04, 0.0), (-0.02, 0.06, 0.01), (0.0, 0.0, 0.0)])
def test_displacement_and_speed_of_a_known_shift(move) -> None:
    right, fwd, dyaw = move
    a, b = _pair(right, fwd, dyaw)
    est = FlowEstimator(CAM)
    assert est.update(0.0, a) is None
    obs = est.update(0.05, b)
    assert obs is not None and obs.valid and obs.n_tracks >= 20
    assert abs(obs.fwd_m - fwd) < 0.003 and abs(obs.right_m - right) < 0.003
    assert abs(obs.speed_mps - math.hypot(right, fwd) / 0.05) < 0.07
    assert abs(obs.rotation_rad - dyaw) < 0.003 and obs.dt_s == pytest.approx(0.05)


def test_fast_rotation_is_dropped() -> None:
    a, b = _pair(0.0, 0.05, 0.15)  # 3 rad/s
    est = FlowEstimator(CAM)
    est.update(0.0, a)
    obs = est.update(0.05, b)
    assert obs is not None and not obs.valid and math.isnan(obs.speed_mps)
    assert obs.rotation_rad == pytest.approx(0.15, abs=0.01)


def test_featureless_and_broken_frames_do_not_crash() -> None:
    est = FlowEstimator(CAM)
    flat = np.full((144, 192, 3), 128, np.uint8)
    assert est.update(0.0, flat) is None  # blank: resets
    grad = np.tile(np.linspace(0, 255, 192).astype(np.uint8), (144, 1))
    smooth = np.dstack([grad] * 3)
    assert est.update(0.05, smooth) is None
    obs = est.update(0.1, smooth)
    assert obs is not None and not obs.valid  # no corners to track
    assert est.update(0.15, None) is None
    a, b = _pair(0.0, 0.05, 0.0)
    assert est.update(0.2, a) is None  # the broken frame restarted the pair
    assert est.update(0.2, b) is None  # same timestamp: not a pair either
    assert est.update(0.25, a).valid


def test_pitch_tremor_is_not_read_as_motion() -> None:
    yaw = math.pi / 2
    a = render(CAM, SCENE, 0.0, 0.0, yaw, ss=2)
    b = render(CAM, SCENE, 0.0, 0.03, yaw, ss=2, pitch_rad=math.radians(20.0) + 0.012, roll_rad=-0.008)
    est = FlowEstimator(CAM)
    est.update(0.0, a)
    obs = est.update(0.05, b)
    assert obs.valid and abs(obs.fwd_m - 0.03) < 0.003 and abs(obs.right_m) < 0.003


def test_motion_field_solution_on_exact_projections() -> None:
    rng = np.random.default_rng(11)
    right, fwd = rng.uniform(-0.8, 0.8, 40), rng.uniform(0.1, 1.0, 40)
    u0, v0, _ = CAM.project(right, fwd)
    # the phone moves 4 cm forward, 1 cm right and turns 0.02 rad left: floor points in the new frame
    c, s = math.cos(0.02), math.sin(0.02)
    r1, f1 = right - 0.01, fwd - 0.04
    r2, f2 = c * r1 + s * f1, -s * r1 + c * f1
    u1, v1, _ = CAM.project(r2, f2)
    p0, p1 = np.column_stack([u0, v0]), np.column_stack([u1, v1])
    assert rigid_inliers(CAM, p0, p1).all()
    move, turn, n = solve_floor_motion(CAM, p0, p1)
    assert n == 40
    assert abs(move[0] - 0.01) < 5e-4 and abs(move[1] - 0.04) < 5e-4 and abs(move[2]) < 5e-4
    assert abs(turn[2] - 0.02) < 5e-4 and abs(turn[0]) < 5e-4


def test_motion_rows_are_the_motion_field_at_the_track_midpoints() -> None:
    """The monomial form of the rows equals the Longuet-Higgins-Prazdny equations written out per track."""
    from runtime.camera import nominal_geometry
    from runtime.vision.flow import _motion_rows

    cam = CameraModel(fx=160.0, fy=150.0, cx=90.0, cy=70.0)
    rng = np.random.default_rng(5)
    p0 = rng.uniform([0, 40], [191, 143], (30, 2))
    p1 = p0 + rng.normal(0.0, 6.0, (30, 2))
    rows, b = _motion_rows(cam, p0, p1)
    geo = nominal_geometry(cam)
    n_h = -geo.up_cam / cam.height_m
    for k in range(30):
        q0 = (p0[k] - (cam.cx, cam.cy)) / (cam.fx, cam.fy)
        q1 = (p1[k] - (cam.cx, cam.cy)) / (cam.fx, cam.fy)
        x, y = (q0 + q1) / 2
        invz = n_h @ (x, y, 1.0)
        u = np.array([-invz, 0.0, x * invz, x * y, -(1 + x * x), y])  # camera-axes unknowns
        v = np.array([0.0, -invz, y * invz, 1 + y * y, -x * y, -x])
        to_floor = np.kron(np.eye(2), geo.axes.T)  # rows of floor-axes unknowns: T = C^T T_f
        np.testing.assert_allclose(rows[k, 0], u @ to_floor, rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(rows[k, 1], v @ to_floor, rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(b[k], q1 - q0, rtol=1e-12, atol=1e-15)


def test_predicted_pixels_follow_the_last_floor_motion_scaled_to_the_gap() -> None:
    """The prediction maps each pixel to the floor, moves it by the last motion (scaled by the gap ratio), maps it back."""
    est = FlowEstimator(CAM)
    rng = np.random.default_rng(8)
    p0 = rng.uniform([10, 50], [180, 140], (25, 1, 2)).astype(np.float32)
    right, fwd, yaw = 0.02, 0.09, 0.05  # the last pair (0.1 s): predicted over 0.05 s, half of it
    got = est._predicted(p0, 0.05, (0.1, right, fwd, yaw))
    x, y, hits = CAM.unproject(p0[:, 0, 0].astype(float), p0[:, 0, 1].astype(float))
    assert hits.all()
    c, s = math.cos(yaw / 2), math.sin(yaw / 2)
    dx, dy = x - right / 2, y - fwd / 2
    u1, v1, _ = CAM.project(c * dx + s * dy, -s * dx + c * dy)
    np.testing.assert_allclose(got[:, 0], np.column_stack([u1, v1]), atol=1e-3)


def _walk_frames(step_m, yaw0: float = math.pi / 2 + 0.1, scene: Scene = SCENE, yaw_steps=None):
    """Frames of a walk along ``yaw0`` moving ``step_m[k]`` forward (and turning ``yaw_steps[k]``) before frame k + 1."""
    x, y, yaw = 0.1, 0.0, yaw0
    frames = [render(CAM, scene, x, y, yaw, ss=2)]
    for k, d in enumerate(step_m):
        x, y = x + d * math.cos(yaw), y + d * math.sin(yaw)
        yaw += 0.0 if yaw_steps is None else yaw_steps[k]
        frames.append(render(CAM, scene, x, y, yaw, ss=2))
    return frames


def test_tracks_are_carried_over_exactly_while_enough_remain() -> None:
    import runtime.vision.flow as flow_mod

    frames = _walk_frames([0.04] * 8)
    calls = []
    est = FlowEstimator(CAM)
    real = est._corners
    est._corners = lambda g: calls.append(1) or real(g)
    est.update(0.0, frames[0])
    carried_pairs = 0
    for k in range(1, len(frames)):
        carried = est._carried
        if carried is None:
            enough = False
        else:
            u = np.clip(np.rint(carried[:, 0, 0]).astype(int), 0, CAM.width - 1)
            v = np.clip(np.rint(carried[:, 0, 1]).astype(int), 0, CAM.height - 1)
            need = max(est.min_tracks, min(flow_mod.MIN_KEPT_TRACKS, math.ceil(flow_mod.KEPT_SHARE * est._detected)))
            enough = int(np.count_nonzero(est._mask[v, u])) >= need
        before = len(calls)
        o = est.update(0.05 * k, frames[k])
        assert o is not None and o.valid and abs(o.fwd_m - 0.04) < 0.004 and abs(o.right_m) < 0.004
        # fresh corners exactly when fewer than MIN_KEPT_TRACKS (or KEPT_SHARE of the last detection's
        # corners) carried tracks are left on the floor mask
        assert len(calls) - before == (0 if enough else 1)
        carried_pairs += enough
    assert carried_pairs >= 1 and len(calls) >= 1  # both branches ran on this textured floor
    assert est._carried is not None and len(est._carried) >= 10
    est.reset()
    assert est._carried is None


def test_corners_are_the_strongest_one_per_cell_and_the_fast_threshold_follows_the_contrast() -> None:
    import runtime.vision.flow as flow_mod

    est = FlowEstimator(CAM)
    g = to_gray(_walk_frames([])[0])
    p = est._corners(g)
    assert p is not None and p.shape[1:] == (1, 2) and p.dtype == np.float32
    assert flow_mod.MIN_TRACKS <= len(p) <= flow_mod.MAX_CORNERS
    u, v = np.rint(p[:, 0, 0]).astype(int), np.rint(p[:, 0, 1]).astype(int)
    assert (est._mask[v, u] > 0).all()
    cells = (p[:, 0, 1] // flow_mod.CORNER_CELL_PX) * CAM.width + p[:, 0, 0] // flow_mod.CORNER_CELL_PX
    assert len(np.unique(cells)) == len(p)
    # a low-contrast copy of the floor gives fewer candidates: the threshold steps down, not below its floor
    faint = (128 + (g.astype(int) - 128) // 6).astype(np.uint8)
    thresholds = []
    for _ in range(12):
        est._corners(faint)
        thresholds.append(est._fast.getThreshold())
    assert min(thresholds) == flow_mod.FAST_THRESHOLDS[0] < max(thresholds)
    assert all(b <= a for a, b in itertools.pairwise(thresholds))
    # a busy (noisy) floor gives many: it steps up again, not above its ceiling
    busy = np.random.default_rng(3).integers(0, 256, g.shape).astype(np.uint8)
    for _ in range(30):
        p = est._corners(busy)
    assert est._fast.getThreshold() == flow_mod.FAST_THRESHOLDS[1] and len(p) == flow_mod.MAX_CORNERS
    assert est._corners(np.full_like(g, 90)) is None  # a flat image has no corners


def test_frames_0_1_s_apart_at_walking_speed_are_measured() -> None:
    """Flow at 10 Hz: displacements of 8-14 cm per pair (up to ~25 px near the image bottom)."""
    steps = [0.03, 0.06, 0.09, 0.12, 0.14, 0.12, 0.08, 0.13]
    frames = _walk_frames(steps)
    est = FlowEstimator(CAM)
    est.update(0.0, frames[0])
    for k, d in enumerate(steps, start=1):
        o = est.update(0.1 * k, frames[k])
        assert o is not None and o.valid, k
        assert abs(o.fwd_m - d) < 0.004 and abs(o.right_m) < 0.004, (k, o)
        assert o.speed_mps == pytest.approx(d / 0.1, abs=0.04)


def test_a_sudden_change_of_speed_or_turn_is_not_smoothed_away() -> None:
    """Tracks start where the last pair's motion would carry them: the measurement must still follow the truth."""
    steps = [0.04, 0.04, 0.04, 0.005, 0.0, 0.05, 0.05, 0.05]
    turns = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.03, -0.03]
    frames = _walk_frames(steps, yaw_steps=turns)
    est = FlowEstimator(CAM)
    est.update(0.0, frames[0])
    for k, (d, w) in enumerate(zip(steps, turns), start=1):
        o = est.update(0.05 * k, frames[k])
        assert o is not None and o.valid, k
        assert abs(o.fwd_m - d) < 0.003 and abs(o.right_m) < 0.003 and abs(o.rotation_rad - w) < 0.003, (k, o)


def test_a_dropped_frame_scales_the_prediction_to_the_longer_gap() -> None:
    frames = _walk_frames([0.04, 0.04, 0.08, 0.04])  # the frame between 2 and 3 was dropped: 0.1 s gap
    est = FlowEstimator(CAM)
    est.update(0.0, frames[0])
    times = [0.05, 0.10, 0.20, 0.25]
    for k, (t, d) in enumerate(zip(times, [0.04, 0.04, 0.08, 0.04]), start=1):
        o = est.update(t, frames[k])
        assert o.valid and abs(o.fwd_m - d) < 0.003 and o.speed_mps == pytest.approx(0.8, abs=0.06)


def test_every_second_frame_of_a_simulated_walk_on_paving_bricks() -> None:
    """The outdoor walk (paving bricks ~10 px apart) at 10 Hz: speed against the simulator's truth.

    Started in place, Lucas-Kanade snapped to the wrong brick row on some pairs (speed error
    up to 1.2 m/s, RMS 0.21 m/s on this walk); started at the predicted place it does not.
    """
    from dataclasses import replace

    from runtime.sim import simulate
    from runtime.sim.scenarios import get_scenario
    from runtime.venue.loader import find_venue, load_venue
    from runtime.vision.tape import working_camera

    sc = get_scenario("outdoor")
    sim = simulate(load_venue(find_venue(sc.venue_id)), list(sc.waypoints), replace(sc.settings(), duration_s=20.0), seed=1)
    est = FlowEstimator(working_camera(sim.meta.camera))
    errors, last = [], None
    for k, pose in enumerate(sim.frame_poses()):
        if k % 2 or sim.frame_dropped[k]:
            continue  # every second frame (a dropped one leaves a 0.2 s gap)
        obs = est.update(pose.t_s, sim.renderer.render(pose, k, True))
        if obs is not None and obs.valid and last is not None:
            true_speed = math.hypot(pose.x_m - last.x_m, pose.y_m - last.y_m) / obs.dt_s
            turn_deg_s = math.degrees(abs(math.remainder(pose.yaw_rad - last.yaw_rad, 2 * math.pi))) / obs.dt_s
            if true_speed >= 0.2 and turn_deg_s < 20.0:
                errors.append(obs.speed_mps - true_speed)
        last = pose
    e = np.array(errors)
    assert len(e) >= 80
    assert abs(e.mean()) < 0.02 and math.sqrt(np.mean(e**2)) < 0.06 and np.abs(e).max() < 0.25


def _through_lens(img: np.ndarray, lens: CameraModel) -> np.ndarray:
    """What a camera with ``lens``'s distortion records of the ideal pinhole frame ``img``: each recorded
    pixel shows the ideal pixel its ray goes through (points undistorted, the frame resampled once)."""
    v, u = np.mgrid[0:img.shape[0], 0:img.shape[1]].astype(np.float64)
    ui, vi = lens.undistort_pixels(u, v)
    import cv2

    return cv2.remap(img, ui.astype(np.float32), vi.astype(np.float32), cv2.INTER_LINEAR, borderMode=cv2.BORDER_REFLECT)


def test_lens_distortion_is_undone_on_the_tracked_points() -> None:
    """A wide lens (k1 = -0.25) bends the floor's motion field; with the lens in the camera model the
    flow measures the shift as on an ideal lens, without it the shift comes out wrong."""
    from dataclasses import replace

    lens = replace(CAM, dist=(-0.25, 0.05, 0.0, 0.0, 0.0))
    a, b = (_through_lens(img, lens) for img in _pair(0.0, 0.05, 0.0))
    errs = {}
    for name, cam in (("lens", lens), ("pinhole", CAM)):
        est = FlowEstimator(cam)
        est.update(0.0, a)
        obs = est.update(0.05, b)
        assert obs is not None and obs.valid
        errs[name] = abs(obs.fwd_m - 0.05) + abs(obs.right_m)
    assert errs["lens"] < 0.004 and errs["pinhole"] > 3 * errs["lens"], errs
