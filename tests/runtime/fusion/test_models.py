"""Analytic Jacobians of the motion and measurement models against central finite differences."""

from __future__ import annotations

import math

import numpy as np
import pytest

from runtime.fusion import models as m

RNG = np.random.default_rng(42)
STATES = [np.array([RNG.uniform(-20, 20), RNG.uniform(-20, 20), RNG.uniform(0.0, 0.9), RNG.uniform(-math.pi, math.pi),
                    RNG.uniform(0.3, 0.7)]) for _ in range(6)]


def numeric_jacobian(f, x, eps=1e-6):
    fx = np.atleast_1d(f(x))
    J = np.zeros((len(fx), len(x)))
    for i in range(len(x)):
        d = np.zeros(len(x))
        d[i] = eps
        J[:, i] = (np.atleast_1d(f(x + d)) - np.atleast_1d(f(x - d))) / (2 * eps)
    return J


CASES = {
    "heading_motion": (lambda x: m.heading_motion(x, 0.3)[0], lambda x: m.heading_motion(x, 0.3)[1]),
    "step_motion": (lambda x: m.step_motion(x, 0.1, 1.45, 0.4)[0], lambda x: m.step_motion(x, 0.1, 1.45, 0.4)[1]),
    "stop_motion": (lambda x: m.stop_motion(x)[0], lambda x: m.stop_motion(x)[1]),
    "heading": (m.h_heading, m.H_heading),
    "step": (m.h_step, m.H_step),
    "position": (lambda x: m.h_position(x, 0.4), lambda x: m.H_position(x, 0.4)),
    "pose": (lambda x: m.h_pose(x, 0.7), lambda x: m.H_pose(x, 0.7)),
    "cross_track": (lambda x: m.h_cross_track(x, 1.0, -2.0, 0.8, -1.0, 0.5),
                    lambda x: m.H_cross_track(x, 1.0, -2.0, 0.8, -1.0, 0.5)),
    "junction": (lambda x: m.h_junction(x, 1.2, -0.3, 0.3), lambda x: m.H_junction(x, 1.2, -0.3, 0.3)),
    "lead": (lambda x: m.lead_point(x, 0.4), lambda x: m.H_lead(x, 0.4)),
}


@pytest.mark.parametrize("name", sorted(CASES))
@pytest.mark.parametrize("state", range(len(STATES)))
def test_jacobian_matches_finite_differences(name, state):
    f, jac = CASES[name]
    x = STATES[state]
    np.testing.assert_allclose(jac(x), numeric_jacobian(f, x), atol=1e-6, rtol=1e-6)


def test_step_motion_moves_by_beta_u2_along_the_mid_step_heading():
    x = np.array([1.0, 2.0, 0.0, 0.0, 0.5])
    out, _ = m.step_motion(x, math.pi / 2, 1.4, math.pi / 2)
    assert out[m.IS] == pytest.approx(0.7)
    assert out[m.IG] == pytest.approx(math.pi / 2)
    assert out[m.IX] == pytest.approx(1.0 + 0.7 * math.cos(math.pi / 4))
    assert out[m.IY] == pytest.approx(2.0 + 0.7 * math.sin(math.pi / 4))


def test_step_noise_is_symmetric_positive_semidefinite():
    x, _ = m.step_motion(STATES[0], 0.0, 1.4, 0.2)
    Q = m.step_noise(x, 0.2, 0.05, 0.02, 1e-4, 1e-6)
    np.testing.assert_allclose(Q, Q.T)
    assert np.all(np.linalg.eigvalsh(Q) > -1e-12)


def test_cross_track_sign_follows_the_camera_convention():
    # tape along +x through the origin; the phone 0.2 m to the left (+y) of it
    x = np.array([3.0, 0.2, 0.0, 0.0, 0.5])
    assert m.h_cross_track(x, 0.0, 0.0, 0.0, +1.0)[0] == pytest.approx(0.2)  # walking along: tape on the right
    assert m.h_cross_track(x, 0.0, 0.0, 0.0, -1.0)[0] == pytest.approx(-0.2)  # walking against: on the left


def test_wrap_angle():
    assert m.wrap_angle(3 * math.pi / 2) == pytest.approx(-math.pi / 2)
    assert m.wrap_angle(-3 * math.pi / 2) == pytest.approx(math.pi / 2)
    np.testing.assert_allclose(m.wrap_angle(np.array([0.0, 2 * math.pi + 0.1])), [0.0, 0.1], atol=1e-12)
