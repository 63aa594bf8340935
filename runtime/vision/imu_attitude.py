"""Pitch and roll of the hand-held phone from its IMU, for the camera model (a complementary filter).

The tape offset moves by ``h tan(roll)`` (about 2 cm per degree at 1.1 m) when the hand rolls the
phone, so the vision stage wants the actual pitch and roll of each frame. The filter keeps the
*up* direction ``u`` (unit vector, device axes). A vector fixed in the world seen from a device
turning at ``w`` (gyro) changes as ``du/dt = -w x u``; the accelerometer, averaged over the walk's
bounces and sways, points along ``u`` too (a flat phone reads +9.81 on z). So

    u <- normalise(u - dt (w - b) x u),       u <- normalise((1 - dt / tau) u + (dt / tau) a / |a|)

with ``b`` the gyro bias when one is known (e.g. the PDR's estimate at rest; default 0). With
the camera model's ``R = Rx(pitch) Ry(roll)`` the up vector in device axes is ``(-sin roll cos pitch, sin pitch, cos roll cos pitch)``, hence

    pitch = asin(u_y),      roll = atan2(-u_x, u_z).

Yaw does not enter: turning about the vertical leaves ``u`` unchanged. Limits: a corner's
centripetal and braking accelerations tilt the accelerometer's direction by several degrees
(they leak in with weight ``dt / tau``), and the gyro bias leaves ``b tau``; on the simulator's
walks the walking pitch error is 1-2 deg and the roll error about the roll sway itself (1-1.7 deg
RMS), so this filter is a first step, not yet the attitude the offset target needs.
"""

from __future__ import annotations

import math

import numpy as np

from runtime.values import ImuSample

__all__ = ["TAU_S", "AttitudeFilter"]

TAU_S = 1.5  # [s] the accelerometer's weight: shorter follows bounces, longer follows gyro bias


class AttitudeFilter:
    """Complementary filter of the phone's up direction; ``attitude()`` gives (pitch, roll).

    Args:
        tau_s: time constant of the accelerometer correction.
        bias_radps: known gyro bias (x, y, z) [rad/s], subtracted from every sample.
    """

    def __init__(self, tau_s: float = TAU_S, bias_radps: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> None:
        self.tau_s = float(tau_s)
        self.up = None  # unit up vector in device axes (None until the first sample)
        self.bias = np.array(bias_radps, dtype=float)
        self._t_s: float | None = None

    def update(self, s: ImuSample) -> None:
        """Feed one IMU sample (time-ordered)."""
        acc = np.array([s.ax, s.ay, s.az])
        gyro = np.array([s.gx, s.gy, s.gz])
        norm = float(np.linalg.norm(acc))
        if not math.isfinite(norm) or norm < 1e-6 or not np.all(np.isfinite(gyro)):
            return
        if self.up is None or self._t_s is None:
            self.up, self._t_s = acc / norm, s.t_s
            return
        dt = s.t_s - self._t_s
        self._t_s = s.t_s
        if not 0.0 < dt < 0.5:
            return
        u = self.up - dt * np.cross(gyro - self.bias, self.up)
        k = min(dt / self.tau_s, 1.0)
        u = (1.0 - k) * u / np.linalg.norm(u) + k * acc / norm
        self.up = u / np.linalg.norm(u)

    def attitude(self) -> tuple[float, float] | None:
        """(pitch_rad, roll_rad) in the camera model's convention, None before the first sample."""
        if self.up is None:
            return None
        u = self.up
        return math.asin(max(-1.0, min(1.0, float(u[1])))), math.atan2(-float(u[0]), float(u[2]))
