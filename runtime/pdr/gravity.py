"""Gravity direction from the accelerometer, so that a tilted phone still gives vertical quantities.

The accelerometer measures specific force ``f = a - g`` in the device frame (Android: a flat phone
at rest reads ``f = (0, 0, +9.81)``, i.e. ``f`` points *up*). Walking accelerations average out over
a stride, so a first-order low-pass of ``f`` with time constant ``tau`` is the "up" vector::

    f_lp(k) = f_lp(k-1) + alpha * (f(k) - f_lp(k-1)),     alpha = dt / (tau + dt)
    up_hat  = f_lp / |f_lp|

From it the stage derives the vertical acceleration ``a_v = f . up_hat - |f_lp|`` (gravity removed,
positive upwards) and the yaw rate ``omega_z = gyro . up_hat`` (rotation about the vertical,
counter-clockwise seen from above is positive, as the venue heading).
"""

from __future__ import annotations

import math

__all__ = ["GravityEstimator"]

GRAVITY_MPS2 = 9.80665  # [m/s^2] standard gravity, the estimate before the first sample


class GravityEstimator:
    """Low-pass "up" vector in the device frame.

    Args:
        tau_s: low-pass time constant [s]; long enough to average a stride (~1 s), short enough
            to follow a change of grip.
    """

    def __init__(self, tau_s: float = 1.0) -> None:
        self.tau_s = float(tau_s)
        self._f = (0.0, 0.0, GRAVITY_MPS2)
        self._started = False
        self.up = (0.0, 0.0, 1.0)
        self.magnitude_mps2 = GRAVITY_MPS2

    def update(self, ax: float, ay: float, az: float, dt_s: float, tau_s: float | None = None) -> float:
        """Feed one accelerometer sample [m/s^2] taken ``dt_s`` after the previous one; returns its
        vertical acceleration (:meth:`vertical`) against the updated estimate [m/s^2].
        ``tau_s`` overrides the time constant for this sample (a phone being turned over)."""
        if not self._started:
            fx, fy, fz = ax, ay, az
            self._started = True
        else:
            alpha = dt_s / ((self.tau_s if tau_s is None else tau_s) + dt_s)
            fx, fy, fz = self._f
            fx, fy, fz = fx + alpha * (ax - fx), fy + alpha * (ay - fy), fz + alpha * (az - fz)
        self._f = (fx, fy, fz)
        norm = math.sqrt(fx * fx + fy * fy + fz * fz)
        if norm > 1e-6:
            ux, uy, uz = self.up = (fx / norm, fy / norm, fz / norm)
            self.magnitude_mps2 = norm
            return ax * ux + ay * uy + az * uz - norm
        return self.vertical(ax, ay, az)

    def turn_axes(self, rotate) -> None:
        """The device axes were turned about z: ``rotate(x, y) -> (x', y')`` maps the estimate along."""
        fx, fy, fz = self._f
        self._f = (*rotate(fx, fy), fz)
        ux, uy, uz = self.up
        self.up = (*rotate(ux, uy), uz)

    def vertical(self, ax: float, ay: float, az: float) -> float:
        """Vertical acceleration with gravity removed [m/s^2], + upwards."""
        ux, uy, uz = self.up
        return ax * ux + ay * uy + az * uz - self.magnitude_mps2

    def project(self, vx: float, vy: float, vz: float) -> float:
        """Component of a device-frame vector along "up" (e.g. the gyro -> yaw rate)."""
        ux, uy, uz = self.up
        return vx * ux + vy * uy + vz * uz
