"""Optical-flow speed on synthetic frame pairs shifted by a known floor displacement."""

from __future__ import annotations

import math

import numpy as np
import pytest

from runtime.camera import CameraModel
from runtime.vision.flow import FlowEstimator, rigid_fit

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


def test_rigid_fit_recovers_rotation_and_translation() -> None:
    rng = np.random.default_rng(7)
    p0 = rng.uniform(-1, 1, (30, 2))
    ang = 0.3
    r = np.array([[math.cos(ang), -math.sin(ang)], [math.sin(ang), math.cos(ang)]])
    p1 = p0 @ r.T + np.array([0.2, -0.1])
    rr, t = rigid_fit(p0, p1)
    assert np.allclose(rr, r) and np.allclose(t, [0.2, -0.1])
