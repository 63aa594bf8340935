"""IMU synthesis: what a phone-grade MEMS IMU (MPU6500, Galaxy S6) reads along a phone track.

Kinematics. With ``R = Rz(psi - pi/2) Rx(theta) Ry(phi)`` (device -> venue, see
:mod:`runtime.sim.phone`) the accelerometer measures the specific force in device axes,

    f = R^T (a + g e_z),      a = (x'', y'', a_v)

(Android convention: a flat phone at rest reads f = (0, 0, +9.81)). The horizontal acceleration is
the second finite difference of the floor point; the vertical one is the walker's analytic step
pattern ``a_v`` (its peak-to-valley range obeys the Weinberg relation). The gyroscope measures the
body rate; for the yaw-pitch-roll sequence above,

    w = Ry(phi)^T Rx(theta)^T (0, 0, psi')  +  Ry(phi)^T (theta', 0, 0)  +  (0, phi', 0),

so the rate about gravity is ``w . R^T e_z = psi' + sin(theta) phi'`` (exactly ``psi'`` without roll
motion: integrating the gyroscope projected on gravity reproduces the heading).

Errors (per axis; values and sources in :mod:`runtime.sim.config`):
``w_m = (1 + k) w + b0 + b_rw(t) + n``, ``k ~ N(0, gyro_scale_sigma)``, ``|b0| ~ U(bias range)`` with a
random sign, ``b_rw`` a random walk of ``gyro_bias_rw_dps_rts * sqrt(dt)`` per sample, ``n`` white
with ``density * sqrt(rate / 2)``; ``f_m = f + b_a + n_a``. Timestamps are the nominal ones plus
uniform jitter, and the true signals are interpolated at those instants.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from runtime.sim.config import SimConfig
from runtime.sim.phone import PhoneTrack
from runtime.sim.walker import Timeline

__all__ = ["GRAVITY_MPS2", "ImuArrays", "attitude_matrices", "synthesize_imu"]

GRAVITY_MPS2 = 9.80665  # [m/s^2]


@dataclass(frozen=True, eq=False)
class ImuArrays:
    """IMU samples as arrays: ``t_s`` (n,), ``acc_mps2`` (n, 3), ``gyro_rads`` (n, 3), device axes.

    ``gravity_dev`` (n, 3) is the true unit "up" direction in device axes at each sample (for tests),
    ``gyro_bias_rads`` (3,) the constant bias that was added.
    """

    t_s: np.ndarray
    acc_mps2: np.ndarray
    gyro_rads: np.ndarray
    gravity_dev: np.ndarray
    gyro_bias_rads: np.ndarray


def _rx(a: np.ndarray) -> np.ndarray:
    c, s, o, z = np.cos(a), np.sin(a), np.ones_like(a), np.zeros_like(a)
    return np.stack([np.stack([o, z, z], -1), np.stack([z, c, -s], -1), np.stack([z, s, c], -1)], -2)


def _ry(a: np.ndarray) -> np.ndarray:
    c, s, o, z = np.cos(a), np.sin(a), np.ones_like(a), np.zeros_like(a)
    return np.stack([np.stack([c, z, s], -1), np.stack([z, o, z], -1), np.stack([-s, z, c], -1)], -2)


def _rz(a: np.ndarray) -> np.ndarray:
    c, s, o, z = np.cos(a), np.sin(a), np.ones_like(a), np.zeros_like(a)
    return np.stack([np.stack([c, -s, z], -1), np.stack([s, c, z], -1), np.stack([z, z, o], -1)], -2)


def attitude_matrices(yaw_rad: np.ndarray, pitch_rad: np.ndarray, roll_rad: np.ndarray) -> np.ndarray:
    """(n, 3, 3) device -> venue rotations ``Rz(yaw - pi/2) Rx(pitch) Ry(roll)``."""
    return _rz(yaw_rad - math.pi / 2.0) @ _rx(pitch_rad) @ _ry(roll_rad)


_CHUNK = 50_000  # [samples] attitude matrices are built this many at a time (bounds memory)


def _body_signals(yaw, pitch, roll, acc_w, d_yaw, d_pitch, d_roll):
    """Specific force, body rate and "up" in device axes for one chunk of samples."""
    R = attitude_matrices(yaw, pitch, roll)
    f_dev = np.einsum("nji,nj->ni", R, acc_w)
    ry_t = np.swapaxes(_ry(roll), 1, 2)
    rx_t = np.swapaxes(_rx(pitch), 1, 2)
    zeros = np.zeros_like(d_yaw)
    w = np.einsum("nij,nj->ni", ry_t @ rx_t, np.column_stack([zeros, zeros, d_yaw]))
    w += np.einsum("nij,nj->ni", ry_t, np.column_stack([d_pitch, zeros, zeros]))
    w += np.column_stack([zeros, d_roll, zeros])
    return f_dev, w, R[:, 2, :]  # R^T e_z is the third row of R


def _true_signals(track: PhoneTrack, tl: Timeline) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    dt = tl.dt_s
    acc_w = np.column_stack([
        np.gradient(np.gradient(track.x_m, dt), dt),
        np.gradient(np.gradient(track.y_m, dt), dt),
        tl.vert_acc_mps2 + GRAVITY_MPS2,
    ])
    angles = (track.yaw_rad, track.pitch_rad, track.roll_rad)
    rates = [np.gradient(v, dt) for v in angles]
    parts = [
        _body_signals(*(v[a : a + _CHUNK] for v in angles), acc_w[a : a + _CHUNK], *(r[a : a + _CHUNK] for r in rates))
        for a in range(0, len(acc_w), _CHUNK)
    ]
    return tuple(np.concatenate([p[j] for p in parts]) for j in range(3))


def _interp_columns(t_new: np.ndarray, t_grid: np.ndarray, values: np.ndarray) -> np.ndarray:
    return np.column_stack([np.interp(t_new, t_grid, values[:, j]) for j in range(values.shape[1])])


def synthesize_imu(track: PhoneTrack, tl: Timeline, cfg: SimConfig, rng: np.random.Generator) -> ImuArrays:
    """Accelerometer and gyroscope samples (device frame, with errors) along ``track``."""
    f_dev, w, up_dev = _true_signals(track, tl)
    n, dt = len(tl.t_s), tl.dt_s
    t = tl.t_s.copy()
    if cfg.imu_jitter_s > 0.0:
        t = t + rng.uniform(-cfg.imu_jitter_s, cfg.imu_jitter_s, n)
        t[0] = max(t[0], 0.0)
        t = np.clip(t, 0.0, tl.t_s[-1])
        f_dev, w, up_dev = (_interp_columns(t, tl.t_s, v) for v in (f_dev, w, up_dev))
    lo, hi = (math.radians(v) for v in cfg.gyro_bias_dps)
    bias = rng.uniform(lo, hi, 3) * rng.choice((-1.0, 1.0), 3)
    scale = 1.0 + cfg.gyro_scale_sigma * rng.standard_normal(3)
    rw_step = math.radians(cfg.gyro_bias_rw_dps_rts) * math.sqrt(dt)
    rw = np.cumsum(rng.standard_normal((n, 3)) * rw_step, axis=0)
    gyro = w * scale + bias + rw + rng.standard_normal((n, 3)) * cfg.gyro_noise_sigma_rads
    acc_bias = rng.standard_normal(3) * cfg.accel_bias_mps2
    acc = f_dev + acc_bias + rng.standard_normal((n, 3)) * cfg.accel_noise_sigma_mps2
    return ImuArrays(t, acc, gyro, up_dev, bias)
