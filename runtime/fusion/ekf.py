"""A small typed wrapper around filterpy's ``ExtendedKalmanFilter``: nonlinear predict, wrapped
angle residuals, a Mahalanobis gate that counts what it rejects.

Predict: the caller evaluates the motion model (:mod:`runtime.fusion.models`) and passes
``f(x)``, its Jacobian ``F`` and ``Q``; filterpy then does ``P = F P F^T + Q``.

Update with measurement ``z``, model ``h``, Jacobian ``H`` and noise ``R``::

    y  = z - h(x)              (angle components wrapped to [-pi, pi))
    S  = H P H^T + R
    d2 = y^T S^-1 y            (squared Mahalanobis distance)

The update is refused when ``d2`` exceeds the chi-square quantile ``GATE_CHI2[dim z]`` (99.7 %, the
1-D "3 sigma") or ``z`` is not finite; otherwise it is applied with filterpy's update equations
(Joseph form)::

    K  = P H^T S^-1,    x' = x + K y,    P' = (I - K H) P (I - K H)^T + K R K^T

computed by :meth:`_Filter.update_residual` from the residual already gated (filterpy's
``update`` would recompute ``S`` and ``y`` and pay, on every call, for argument checks, scipy's
validated ``inv`` and copies of ``z``, ``x`` and ``P`` that nothing here reads; ``S^-1`` of a 1-D
update is a division). The products on the hot paths (these updates, the gate's ``H P H^T``) are
``ndarray.dot``, as in filterpy, rather than the ``@`` operator: the same BLAS call and so the same
floats (``tests/runtime/fusion/test_ekf.py`` checks it), without the matmul ufunc's dispatch, which
on these 5x5 and 2x5 arrays costs ~0.5 us a product, more than the arithmetic. ``stats`` counts
``used``, ``gated`` and ``invalid`` per measurement kind. After ``relock_after`` gated updates of
the same kind in a row, the state is too sure of itself for a measurement that keeps agreeing with
itself (e.g. the tape after a long camera gap): the covariance is inflated along ``H`` by the
residual so the next one gets through. Only residuals up to ``relock_max`` count (markers relock
after a few consistent fixes within ~1.5 m, so that a fix far away, e.g. a wrongly surveyed or
swapped marker, cannot drag the track; ``relock_after=0`` never relocks).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
from runtime.fusion.filterpy_import import ExtendedKalmanFilter  # filterpy, scipy.stats not at start-up

from runtime.fusion.models import DIM, IG, wrap_angle

__all__ = ["GATE_CHI2", "Ekf", "Measurement", "Scalar", "UpdateResult"]

#: chi-square 99.7 % quantiles by degrees of freedom [-]
GATE_CHI2 = {1: 8.81, 2: 11.62, 3: 14.16}


class _Filter(ExtendedKalmanFilter):
    """filterpy EKF whose ``predict_x`` takes the already propagated state as ``u``."""

    def predict_x(self, u: np.ndarray = 0) -> None:  # type: ignore[override]
        self.x = u

    def update_residual(self, y: np.ndarray, H: np.ndarray, R: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """filterpy's ``EKF.update`` equations for a given residual ``y``: the posterior ``(x, P)``.

        The same products in the same order as filterpy (Joseph form); the state is left alone, so
        the caller can keep the prior when the posterior is not finite.
        """
        P = self.P
        PHT = P.dot(H.T)
        S = H.dot(PHT) + R
        SI = 1.0 / S if S.shape == (1, 1) else np.linalg.inv(S)  # a 1x1 inverse is exactly 1/s
        K = PHT.dot(SI)
        I_KH = self._I - K.dot(H)
        return self.x + K.dot(y), I_KH.dot(P).dot(I_KH.T) + K.dot(R).dot(K.T)


class Measurement(NamedTuple):
    """One measurement for :meth:`Ekf.update_many` (fields as in :meth:`Ekf.update`)."""

    kind: str
    z: Sequence[float]
    hx: np.ndarray
    H: np.ndarray
    R: np.ndarray | Sequence[Sequence[float]]
    angles: tuple[int, ...] = ()
    relock_after: int = 0
    relock_max: float = math.inf


class Scalar(NamedTuple):
    """One 1-D measurement for :meth:`Ekf.update_scalars`: ``z``, ``h(x)`` and the noise variance
    ``var`` as floats, ``H`` the Jacobian's row (``DIM`` floats); ``angle``: the residual is wrapped."""

    kind: str
    z: float
    hx: float
    H: Sequence[float]
    var: float
    angle: bool = False
    relock_after: int = 0
    relock_max: float = math.inf


def _block_diag(blocks: list[np.ndarray]) -> np.ndarray:
    if all(b.shape == (1, 1) for b in blocks):  # 1-D measurements (the tape's heading and offset)
        return np.diag([b.item(0) for b in blocks])
    n = sum(b.shape[0] for b in blocks)
    out = np.zeros((n, n))
    k = 0
    for b in blocks:
        d = b.shape[0]
        out[k:k + d, k:k + d] = b
        k += d
    return out


class UpdateResult:
    """Outcome of one update: accepted or not, and its squared Mahalanobis distance."""

    __slots__ = ("accepted", "d2", "reason")

    def __init__(self, accepted: bool, d2: float, reason: str) -> None:
        self.accepted, self.d2, self.reason = accepted, d2, reason

    def __bool__(self) -> bool:
        return self.accepted


class Ekf:
    """The tracker's filter: state ``x`` (5,), covariance ``P`` (5, 5).

    Args:
        x0: initial state; P0: initial covariance.
        gate_scale: multiplies every chi-square threshold (1 = 99.7 %).
    """

    def __init__(self, x0: Sequence[float], P0: np.ndarray, gate_scale: float = 1.0) -> None:
        self._kf = _Filter(dim_x=DIM, dim_z=1)
        self._kf.x = np.asarray(x0, dtype=float).copy()
        self._kf.P = np.asarray(P0, dtype=float).copy()
        self.gate_scale = float(gate_scale)
        self.stats: dict[str, dict[str, int]] = {}
        self._streak: dict[str, int] = {}

    @property
    def x(self) -> np.ndarray:
        """State estimate (a view; do not modify)."""
        return self._kf.x

    @property
    def P(self) -> np.ndarray:
        """State covariance."""
        return self._kf.P

    def set_state(self, x: np.ndarray, P: np.ndarray | None = None) -> None:
        """Overwrite the state (and covariance), e.g. for a re-initialisation."""
        self._kf.x = np.asarray(x, dtype=float).copy()
        if P is not None:
            self._kf.P = np.asarray(P, dtype=float).copy()

    def predict(self, x_next: np.ndarray, F: np.ndarray, Q: np.ndarray) -> None:
        """Propagate: ``x = x_next`` (= f(x)), ``P = F P F^T + Q``."""
        kf = self._kf
        kf.F = F
        kf.Q = Q
        kf.predict(u=x_next)

    def shift(self, index: int, delta: float, variance: float) -> None:
        """Predict with ``F = I``: add ``delta`` to one state and ``variance`` to its diagonal.

        The same as :meth:`predict` with ``f(x) = x + delta e_i``, ``F = I``, ``Q = variance e_i e_i^T``
        without the two 5x5 products (it runs at every camera frame).
        """
        self._kf.x[index] += delta
        self._kf.P[index, index] += variance

    def count(self, kind: str, what: str) -> None:
        """Count one ``what`` ("used", "gated", "invalid") of measurement or event ``kind`` in :attr:`stats`."""
        counts = self.stats.get(kind)
        if counts is None:  # (not setdefault: that builds the default dict on every call)
            counts = self.stats[kind] = {"used": 0, "gated": 0, "invalid": 0}
        counts[what] += 1

    def update(self, kind: str, z: Sequence[float], hx: np.ndarray, H: np.ndarray, R: np.ndarray,
               angles: Sequence[int] = (), relock_after: int = 0, relock_max: float = math.inf) -> UpdateResult:
        """Gate and apply one measurement.

        Args:
            kind: name for the statistics ("heading", "cross_track", "marker", ...).
            z: measurement; hx: h(x) at the current state; H: its Jacobian; R: noise covariance.
            angles: indices of z that are angles (their residual is wrapped).
            relock_after: gated updates in a row after which the covariance is inflated (0: never).
            relock_max: only residuals with a norm up to this count towards a relock (a fix 5 m
                away never relocks the filter, however often it is seen).
        """
        m = Measurement(kind, z, hx, H, R, tuple(angles), relock_after, relock_max)
        return self.update_many([m])[0]

    def update_many(self, measurements: Sequence["Measurement"]) -> list[UpdateResult]:
        """Gate each measurement against the current state, then apply the accepted ones together.

        One filterpy update for all of them (a stacked ``z``, block-diagonal ``R``): the same
        result as sequential updates for independent noises, at a fraction of the cost.
        """
        results, accepted = [], []
        for m in measurements:
            res, prepared = self._gate(m)
            results.append(res)
            if prepared is not None:
                accepted.append(prepared)
        if len(accepted) == 1:
            self._apply(*accepted[0])
        elif accepted:
            y = np.concatenate([a[0] for a in accepted])
            H = np.concatenate([a[1] for a in accepted])  # (stacks the rows, as vstack; fewer checks)
            self._apply(y, H, _block_diag([a[2] for a in accepted]))
        return results

    def _gate(self, m: "Measurement") -> tuple[UpdateResult, tuple | None]:
        """Residual and Mahalanobis test of one measurement; counts it."""
        kind = m.kind
        z = np.asarray(m.z, dtype=float)
        R = np.asarray(m.R, dtype=float)
        if R.ndim != 2:
            R = np.atleast_2d(R)
        # NaN or inf anywhere propagates into the sum (summed in Python: a numpy reduction's call
        # overhead is several times the arithmetic on a few numbers)
        if not math.isfinite(sum(z.tolist()) + sum(R.ravel().tolist())):
            self.count(kind, "invalid")
            return UpdateResult(False, math.nan, "invalid"), None
        y = z - m.hx
        if m.angles:  # wrapped in floats (numpy scalar arithmetic costs more than the maths)
            yl = y.tolist()
            for i in m.angles:
                yl[i] = wrap_angle(yl[i])
            y = np.array(yl)
        H = m.H
        S = H.dot(self._kf.P).dot(H.T) + R
        if len(y) == 1:
            s00, y0 = S.item(0), y.item(0)
            d2 = y0 * y0 / s00 if s00 > 0.0 else math.inf
        else:
            try:
                d2 = float(y @ np.linalg.solve(S, y))
            except np.linalg.LinAlgError:
                d2 = math.inf
        res = self._judge(kind, d2, len(z), H, y, m.relock_after, m.relock_max)
        return res, ((y, H, R) if res.accepted else None)

    def _judge(self, kind: str, d2: float, dim: int, H: np.ndarray, y, relock_after: int,
               relock_max: float) -> UpdateResult:
        """The gate's verdict on a squared distance ``d2``; counts it, relocks after a streak."""
        if not math.isfinite(d2):
            self.count(kind, "invalid")
            return UpdateResult(False, math.nan, "singular")
        if d2 > GATE_CHI2.get(dim, 16.0) * self.gate_scale:
            self.count(kind, "gated")
            norm = math.sqrt(y[0] * y[0]) if dim == 1 else float(np.linalg.norm(y))  # (np.linalg.norm's sqrt of the dot)
            streak = self._streak.get(kind, 0) + 1 if norm <= relock_max else 0
            self._streak[kind] = streak
            if relock_after and streak >= relock_after:
                self._inflate(H, y)
                self._streak[kind] = 0
            return UpdateResult(False, d2, "gated")
        self._streak[kind] = 0
        self.count(kind, "used")
        return UpdateResult(True, d2, "used")

    def update_scalars(self, measurements: Sequence[Scalar]) -> list[UpdateResult]:
        """:meth:`update_many` for 1-D measurements given as floats and Jacobian rows.

        The same gate and update, value for value (``S = H P H^T + r`` by the same two products;
        residuals, their wrap and the distance in floats, as the 1-D case of :meth:`_gate` reads
        them), without building and re-reading a ``z``, ``R`` and residual array per measurement:
        the tape's heading and cross-track come in at 10 Hz.
        """
        P = self._kf.P
        results, ys, rows, variances, Hs = [], [], [], [], []
        for m in measurements:
            kind, z, var = m.kind, m.z, m.var
            if not math.isfinite(z + var):  # NaN or inf in z or r
                self.count(kind, "invalid")
                results.append(UpdateResult(False, math.nan, "invalid"))
                continue
            y = z - m.hx
            if m.angle:
                y = wrap_angle(y)
            H = np.array([m.H])
            s00 = H.dot(P).dot(H.T).item() + var
            res = self._judge(kind, y * y / s00 if s00 > 0.0 else math.inf, 1, H, [y], m.relock_after, m.relock_max)
            results.append(res)
            if res.accepted:
                ys.append(y)
                rows.append(m.H)
                variances.append(var)
                Hs.append(H)
        if len(ys) == 1:
            self._apply(np.array(ys), Hs[0], np.array([variances]))
        elif ys:
            self._apply(np.array(ys), np.array(rows), np.diag(variances))
        return results

    def _apply(self, y: np.ndarray, H: np.ndarray, R: np.ndarray) -> None:
        """Apply a gated (stacked) measurement with its wrapped residual ``y``."""
        kf = self._kf
        x, P = kf.update_residual(y, H, R)
        P = 0.5 * (P + P.T)
        xl = x.tolist()
        if not math.isfinite(sum(xl) + sum(P.ravel().tolist())):  # (summed in Python, as in _gate)
            return  # numerical trouble: keep the prior rather than NaN
        x[IG] = wrap_angle(xl[IG])
        kf.x, kf.P = x, P

    def _inflate(self, H: np.ndarray, y: np.ndarray) -> None:
        """Add the residual's size as variance to the states this measurement sees."""
        for row, resid in zip(H, y):
            norm2 = float(row @ row)
            if norm2 > 0.0:
                u = row / math.sqrt(norm2)
                self._kf.P += np.outer(u, u) * (resid * resid / norm2)
