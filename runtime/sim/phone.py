"""Where the phone is and how it is turned, on the walk's time grid.

Position. The phone's floor point is the walker's line at the along-route coordinate, plus a
lateral body sway at stride frequency (half the step frequency):
``p = xy(s) + r sway * sin(pi phi) * v_ratio`` with ``r`` the right vector of the heading.

Attitude. ``R = Rz(psi - pi/2) Rx(theta) Ry(phi_r)`` takes device axes to the venue frame (as in
:mod:`runtime.camera`, with the floor frame turned so that ``fwd`` points along ``psi``):

* yaw ``psi``: the walking direction through a first-order lag ``yaw_lag_s``
  (``psi' = (chi - psi) / tau``), turned on the spot during turnaround rests (smoothstep), plus sway
  at stride frequency and hand tremor. ``psi`` is the truth heading (device +y projected).
* pitch ``theta`` = profile pitch + a bob at step frequency + slow wander + tremor; roll
  ``phi_r`` = sway at stride frequency + slow wander + tremor. Tremor is white noise band-passed to
  3-8 Hz (physiological tremor), scaled to ``tremor_deg`` standard deviation per axis; the wander
  (the arm drifting) is band-passed to 0.05-0.5 Hz with ``pitch_wander_deg`` / ``roll_wander_deg``,
  full while walking and 30 % of it while standing (the speed ratio through a 1 s lag).
* height = profile height + the vertical bob of :mod:`runtime.sim.walker` + a slow wander of
  ``height_wander_m``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.signal import lfilter

from runtime.sim.config import SimConfig
from runtime.sim.path import WalkPath
from runtime.sim.walker import Timeline

__all__ = ["PhoneTrack", "phone_track"]

_TREMOR_BAND_HZ = (3.0, 8.0)  # [Hz]
_WANDER_BAND_HZ = (0.05, 0.5)  # [Hz]
_STILL_WANDER = 0.3  # [-] share of the arm's wander left while standing still


@dataclass(frozen=True, eq=False)
class PhoneTrack:
    """The phone's pose on the grid ``t_s``: floor point [m], yaw/pitch/roll [rad], height [m]."""

    t_s: np.ndarray
    x_m: np.ndarray
    y_m: np.ndarray
    yaw_rad: np.ndarray
    pitch_rad: np.ndarray
    roll_rad: np.ndarray
    height_m: np.ndarray

    def at(self, t_s: float | np.ndarray) -> dict[str, np.ndarray]:
        """The pose interpolated at ``t_s`` (yaw is unwrapped, so plain interpolation is right)."""
        names = ("x_m", "y_m", "yaw_rad", "pitch_rad", "roll_rad", "height_m")
        return {n: np.interp(t_s, self.t_s, getattr(self, n)) for n in names}


def _band_noise(n: int, dt_s: float, std: float, rng: np.random.Generator,
                band_hz: tuple[float, float] = _TREMOR_BAND_HZ) -> np.ndarray:
    """White noise band-passed to ``band_hz`` and scaled to ``std`` (zeros when ``std`` is 0)."""
    if std <= 0.0 or n < 4:
        return np.zeros(n)
    spec = np.fft.rfft(rng.standard_normal(n))
    f = np.fft.rfftfreq(n, dt_s)
    spec[(f < band_hz[0]) | (f > band_hz[1])] = 0.0
    x = np.fft.irfft(spec, n)
    return x * (std / max(float(np.std(x)), 1e-12))


def _smoothstep(u: np.ndarray) -> np.ndarray:
    u = np.clip(u, 0.0, 1.0)
    return u * u * (3.0 - 2.0 * u)


def pass_index(tl: Timeline) -> np.ndarray:
    """Which pass of the path the walker is on at each grid time (turnarounds end a pass)."""
    idx = np.zeros(len(tl.t_s), dtype=int)
    for rest, t0 in zip(tl.rests, tl.rest_t_s):
        if rest.turn_rad != 0.0:
            idx[tl.t_s >= t0 + rest.duration_s] += 1
    return idx


def _yaw_target(tl: Timeline, path: WalkPath) -> np.ndarray:
    """Walking direction over time, with the on-the-spot turns of turnaround rests.

    A turn rest rotates smoothly from the direction it arrived in to the one the next pass leaves
    in (both as walked, so nothing jumps afterwards), the way round its planned ``turn_rad`` says.
    """
    passes = pass_index(tl)
    chi = path.direction_at(tl.along_m, passes)
    for rest, t0 in zip(tl.rests, tl.rest_t_s):
        if rest.turn_rad == 0.0:
            continue
        inside = (tl.t_s >= t0) & (tl.t_s < t0 + rest.duration_s)
        if not inside.any():
            continue
        first, last = int(np.argmax(inside)), int(len(inside) - 1 - np.argmax(inside[::-1]))
        before = float(chi[max(first - 1, 0)])
        after = float(chi[min(last + 1, len(chi) - 1)])
        delta = math.remainder(after - before, 2.0 * math.pi)
        if delta * rest.turn_rad < 0 and abs(rest.turn_rad) > math.pi / 2:
            delta += math.copysign(2.0 * math.pi, rest.turn_rad)
        u = _smoothstep((tl.t_s[inside] - t0) / rest.duration_s)
        chi[inside] = before + delta * u
    wrapped = np.angle(np.exp(1j * chi))
    return np.unwrap(wrapped)


def _lag(x: np.ndarray, dt_s: float, tau_s: float) -> np.ndarray:
    if tau_s <= 0.0:
        return x.copy()
    a = math.exp(-dt_s / tau_s)
    y, _ = lfilter([1.0 - a], [1.0, -a], x, zi=[a * x[0]])
    return y


def phone_track(tl: Timeline, path: WalkPath, cfg: SimConfig, rng: np.random.Generator) -> PhoneTrack:
    """The phone's floor point, attitude and height for the walk ``tl`` along ``path``."""
    n, dt = len(tl.t_s), tl.dt_s
    stride = np.sin(math.pi * tl.phase) * tl.speed_ratio
    step = np.cos(2.0 * math.pi * tl.phase) * tl.speed_ratio
    yaw = _lag(_yaw_target(tl, path), dt, cfg.yaw_lag_s)
    yaw = yaw + math.radians(cfg.sway_yaw_deg) * stride + _band_noise(n, dt, math.radians(cfg.tremor_deg), rng)
    pitch = math.radians(cfg.pitch_deg) + math.radians(cfg.pitch_bob_deg) * step
    pitch = pitch + _band_noise(n, dt, math.radians(cfg.tremor_deg), rng)
    roll = math.radians(cfg.sway_roll_deg) * stride + _band_noise(n, dt, math.radians(cfg.tremor_deg), rng)
    calm = _lag(np.minimum(tl.speed_ratio, 1.0), dt, 1.0) * (1.0 - _STILL_WANDER) + _STILL_WANDER
    pitch = pitch + calm * _band_noise(n, dt, math.radians(cfg.pitch_wander_deg), rng, _WANDER_BAND_HZ)
    roll = roll + calm * _band_noise(n, dt, math.radians(cfg.roll_wander_deg), rng, _WANDER_BAND_HZ)
    x = path.lookup(tl.along_m, path.xy_m[:, 0])
    y = path.lookup(tl.along_m, path.xy_m[:, 1])
    heading = path.direction_at(tl.along_m, pass_index(tl))
    sway = cfg.sway_m * stride
    x = x + sway * np.sin(heading)
    y = y - sway * np.cos(heading)
    height = cfg.phone_height_m + tl.bob_m + calm * _band_noise(n, dt, cfg.height_wander_m, rng, _WANDER_BAND_HZ)
    return PhoneTrack(tl.t_s, x, y, yaw, np.asarray(pitch, dtype=float) * np.ones(n), roll * np.ones(n), height)
