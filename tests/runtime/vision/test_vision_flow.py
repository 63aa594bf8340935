"""Optical-flow speed on synthetic frame pairs shifted by a known floor displacement."""

from __future__ import annotations

import math

import numpy as np
import pytest

from runtime.camera import CameraModel
from runtime.vision.flow import FlowEstimator, rigid_inliers, solve_floor_motion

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


def test_tracks_are_carried_over_while_enough_remain_and_the_motion_stays_right(monkeypatch) -> None:
    import runtime.vision.flow as flow_mod

    yaw0 = math.pi / 2 + 0.1
    c, s = math.cos(yaw0), math.sin(yaw0)
    frames = [render(CAM, SCENE, 0.1 + 0.04 * k * c, 0.04 * k * s, yaw0, ss=2) for k in range(4)]
    calls = []
    real = flow_mod.cv2.goodFeaturesToTrack
    monkeypatch.setattr(flow_mod.cv2, "goodFeaturesToTrack", lambda *a, **k: calls.append(1) or real(*a, **k))
    est = FlowEstimator(CAM)
    est.update(0.0, frames[0])
    obs = [est.update(0.05 * k, frames[k]) for k in range(1, 4)]
    assert all(o is not None and o.valid and abs(o.fwd_m - 0.04) < 0.004 and abs(o.right_m) < 0.004 for o in obs)
    carried = est._carried
    assert carried is not None and len(carried) >= 10
    # fresh corners on the first pair only: on this textured floor >= MIN_KEPT_TRACKS tracks survive each pair
    assert len(calls) == 1
    est.reset()
    assert est._carried is None
