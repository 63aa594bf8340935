"""The EKF wrapper: its lean update equals filterpy's, the gate counts, bad numbers keep the prior."""

from __future__ import annotations

import math

import numpy as np
import pytest
from filterpy.kalman import ExtendedKalmanFilter

from runtime.fusion import models as m
from runtime.fusion.ekf import Ekf, Measurement, Scalar, _Filter


def _random_case(rng: np.random.Generator, dim_z: int):
    A = rng.normal(size=(5, 5))
    P = A @ A.T * 0.05 + np.eye(5) * 0.01
    H = rng.normal(size=(dim_z, 5))
    B = rng.normal(size=(dim_z, dim_z))
    R = B @ B.T * 0.01 + np.eye(dim_z) * 1e-3
    x = rng.normal(size=5)
    y = rng.normal(size=dim_z) * 0.1
    return x, P, H, R, y


@pytest.mark.parametrize("dim_z", [1, 2, 3, 5])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_update_residual_is_filterpys_update(dim_z, seed):
    x, P, H, R, y = _random_case(np.random.default_rng(seed), dim_z)
    ref = ExtendedKalmanFilter(dim_x=5, dim_z=dim_z)
    ref.x, ref.P = x.copy(), P.copy()
    z = H @ x + y
    ref.update(z, HJacobian=lambda _x: H, Hx=lambda _x: z - y, R=R)
    lean = _Filter(dim_x=5, dim_z=1)
    lean.x, lean.P = x.copy(), P.copy()
    x_post, P_post = lean.update_residual(y, H, R)
    np.testing.assert_allclose(x_post, ref.x, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(P_post, ref.P, rtol=1e-12, atol=1e-14)
    assert np.array_equal(lean.x, x) and np.array_equal(lean.P, P)  # the prior is left alone



@pytest.mark.parametrize("dim_z", [1, 2, 3])
@pytest.mark.parametrize("seed", range(4))
def test_update_residual_products_are_the_matmul_formula_bit_for_bit(dim_z, seed):
    """ndarray.dot in the update (for speed) gives exactly the floats of the ``@`` formula."""
    rng = np.random.default_rng(10 + seed)
    for _ in range(50):
        x, P, H, R, y = _random_case(rng, dim_z)
        P = P * 10.0 ** rng.uniform(-3, 3)
        lean = _Filter(dim_x=5, dim_z=1)
        lean.x, lean.P = x.copy(), P.copy()
        x_post, P_post = lean.update_residual(y, H, R)
        PHT = P @ H.T
        S = H @ PHT + R
        K = PHT @ (1.0 / S if dim_z == 1 else np.linalg.inv(S))
        I_KH = np.eye(5) - K @ H
        assert np.array_equal(x_post, x + K @ y)
        assert np.array_equal(P_post, (I_KH @ P) @ I_KH.T + (K @ R) @ K.T)


@pytest.mark.parametrize("seed", range(6))
def test_scalar_updates_equal_update_many_value_for_value(seed):
    """update_scalars (floats and rows) and update_many (arrays): the same states, verdicts and counts."""
    rng = np.random.default_rng(seed)
    a, b = None, None
    for k in range(40):
        x, P, _, _, _ = _random_case(rng, 1)
        if a is None:
            a, b = Ekf(x, P), Ekf(x, P)
        xl = a.x.tolist()
        args = (rng.normal(), rng.normal(), rng.uniform(-3, 3), rng.choice([-1.0, 1.0]), rng.uniform(0, 0.5))
        z_g = rng.normal() * (0.05 if k % 3 else 2.0) + xl[m.IG]  # every third far off: gated, then relocked
        z_c = rng.normal() * 0.3 if k % 7 else math.nan  # every seventh invalid
        var_g, var_c = rng.uniform(1e-4, 0.02), rng.uniform(1e-4, 0.02)
        ra = a.update_many([Measurement("heading", [z_g], m.h_heading(a.x), m.H_heading(a.x), [[var_g]], (0,), 2),
                            Measurement("cross_track", [z_c], m.h_cross_track(a.x, *args), m.H_cross_track(a.x, *args),
                                        [[var_c]], (), 2)])
        rb = b.update_scalars([Scalar("heading", z_g, xl[m.IG], m.HEADING_ROW, var_g, True, 2),
                               Scalar("cross_track", z_c, m.cross_track(xl, *args), m.cross_track_row(xl, *args), var_c,
                                      False, 2)])
        assert [r.reason for r in ra] == [r.reason for r in rb]
        assert [r.d2 for r in ra if not math.isnan(r.d2)] == [r.d2 for r in rb if not math.isnan(r.d2)]
        assert np.array_equal(a.x, b.x) and np.array_equal(a.P, b.P)
    assert a.stats == b.stats and a.stats["heading"]["gated"] > 0 and a.stats["cross_track"]["invalid"] > 0


def test_a_batch_is_one_stacked_filterpy_update_with_the_heading_wrapped():
    rng = np.random.default_rng(4)
    x, P, _, _, _ = _random_case(rng, 1)
    x[m.IG] = 3.1
    ekf = Ekf(x, P)
    args = (0.5, -0.2, 0.4, 1.0, 0.3)
    batch = [Measurement("heading", [-3.1], m.h_heading(x), m.H_heading(x), [[0.04]], (0,)),
             Measurement("cross_track", [0.05], m.h_cross_track(x, *args), m.H_cross_track(x, *args), [[0.01]])]
    results = ekf.update_many(batch)
    assert [r.reason for r in results] == ["used", "used"]
    ref = ExtendedKalmanFilter(dim_x=5, dim_z=2)
    ref.x, ref.P = x.copy(), P.copy()
    y = np.array([m.wrap_angle(-3.1 - x[m.IG]), 0.05 - m.h_cross_track(x, *args)[0]])
    H = np.vstack([m.H_heading(x), m.H_cross_track(x, *args)])
    z = np.zeros(2)
    ref.update(z, HJacobian=lambda _x: H, Hx=lambda _x: z - y, R=np.diag([0.04, 0.01]))
    expected_x = ref.x.copy()
    expected_x[m.IG] = m.wrap_angle(expected_x[m.IG])
    np.testing.assert_allclose(ekf.x, expected_x, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(ekf.P, 0.5 * (ref.P + ref.P.T), rtol=1e-12, atol=1e-14)
    assert -math.pi <= ekf.x[m.IG] < math.pi
    assert ekf.stats == {"heading": {"used": 1, "gated": 0, "invalid": 0},
                         "cross_track": {"used": 1, "gated": 0, "invalid": 0}}


@pytest.mark.parametrize("z, R", [([math.nan], [[0.01]]), ([0.1], [[math.inf]]), ([0.1, math.inf], np.eye(2))])
def test_non_finite_measurements_are_counted_invalid_and_change_nothing(z, R):
    x, P, _, _, _ = _random_case(np.random.default_rng(5), 1)
    ekf = Ekf(x, P)
    H = m.H_position(x) if len(z) == 2 else m.H_step(x)
    hx = m.h_position(x) if len(z) == 2 else m.h_step(x)
    res = ekf.update("k", z, hx, H, R)
    assert not res and res.reason == "invalid"
    assert ekf.stats["k"] == {"used": 0, "gated": 0, "invalid": 1}
    assert np.array_equal(ekf.x, x) and np.array_equal(ekf.P, P)


def test_gate_refuses_a_far_measurement_and_relocks_after_a_streak():
    x = np.array([0.0, 0.0, 0.5, 0.0, 0.45])
    ekf = Ekf(x, np.diag([0.01, 0.01, 0.01, 0.001, 0.001]))
    for k in range(3):
        res = ekf.update("step", [2.0], m.h_step(ekf.x), m.H_step(ekf.x), [[1e-4]], relock_after=3)
        assert res.reason == "gated" and res.d2 > 8.81
    assert ekf.stats["step"]["gated"] == 3
    assert ekf.P[m.IS, m.IS] > 1.0  # inflated along H by the residual: the next one gets through
    assert ekf.update("step", [2.0], m.h_step(ekf.x), m.H_step(ekf.x), [[1e-4]], relock_after=3)
    assert ekf.x[m.IS] == pytest.approx(2.0, abs=0.01)


@pytest.mark.filterwarnings("ignore:overflow encountered:RuntimeWarning")
def test_a_posterior_that_overflows_keeps_the_prior():
    x = np.array([1.0, 2.0, 0.5, 0.1, 0.45])
    P = np.eye(5) * 1.5e308  # finite, but twice it is not
    ekf = Ekf(x, P)
    res = ekf.update("position", [1.5, 2.5], m.h_position(x), m.H_position(x), np.eye(2))
    assert res  # the gate passes (a huge covariance), but symmetrising the posterior overflows
    assert np.array_equal(ekf.x, x) and np.array_equal(ekf.P, P)
