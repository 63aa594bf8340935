"""Synthetic IMU for PDR tests: a walker with a known step pattern, yaw rate and gyro bias.

Segments: ``still``, ``walk`` and ``handling`` (the phone shaken and turned over, see
:func:`_handling`). The vertical acceleration is one sine cycle per step with range ``(step_m / beta_m) ** 4`` (so the
Weinberg relation holds exactly on the raw signal), plus a forward sway at the step rate. The phone
is pitched by ``pitch_deg`` (top edge up): ``up`` in device axes is ``(0, sin p, cos p)``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from runtime.values import ImuSample

G = 9.80665


@dataclass
class SynthWalk:
    samples: list[ImuSample]
    step_times: list[float]
    up: tuple[float, float, float]
    bias: tuple[float, float, float]


def _handling(rng: np.random.Generator, t0: float, length: float, dt: float, peak_mps2: float
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Violent handling: the phone turned over, picked up, shaken, at no steady rhythm.

    Gravity's direction in the device wanders (a smooth random rotation, up to ~3 rad/s), and
    jolts (Gaussian pulses 0.04-0.35 s wide, random directions, at random Poisson times, about
    three a second) add linear acceleration, scaled so the largest |f| is ``peak_mps2``.
    Returns the times, the specific force (N, 3) and the angular rate (N, 3) of the segment.
    """
    t = t0 + np.arange(int(round(length / dt))) * dt
    n = t.size
    rates = np.cumsum(rng.normal(0.0, 0.25, (n, 3)), axis=0)
    rates -= np.linspace(0, 1, n)[:, None] * rates[-1]  # a random walk of the rate that returns to 0
    rates = np.clip(rates, -3.0, 3.0)
    up = np.empty((n, 3))
    u = np.array([0.0, 0.3, 0.95])
    u /= np.linalg.norm(u)
    for i in range(n):  # rotate "up" in the device frame by the angular rate
        u = u - np.cross(rates[i], u) * dt
        u /= np.linalg.norm(u)
        up[i] = u
    lin = np.zeros((n, 3))
    k = 0.0
    while True:
        k += rng.exponential(1.0 / 3.0)
        if k >= length:
            break
        width = rng.uniform(0.04, 0.35)
        direction = rng.normal(0.0, 1.0, 3)
        direction /= np.linalg.norm(direction)
        lin += np.exp(-0.5 * ((t - t0 - k) / width) ** 2)[:, None] * direction * rng.uniform(0.3, 1.0)
    f = G * up
    scale = 1.0
    for _ in range(30):  # scale the jolts so that the largest |f| is the peak asked for
        peak = np.linalg.norm(f + scale * lin, axis=1).max()
        scale *= 1.0 + 0.8 * (peak_mps2 - peak) / peak_mps2
    return t, f + scale * lin, rates


def synth_walk(
    seed: int,
    *,
    segments: tuple[tuple[str, float], ...] = (("still", 3.0), ("walk", 20.0), ("still", 3.0)),
    cadence_hz: float = 1.8,
    step_m: float = 0.7,
    beta_m: float = 0.5,
    pitch_deg: float = 20.0,
    yaw_rate: Callable[[float], float] = lambda t: 0.0,
    bias: tuple[float, float, float] = (0.0, 0.0, 0.0),
    acc_noise: float = 0.03,
    gyro_noise: float = 0.002,
    rate_hz: float = 100.0,
    jitter_s: float = 0.0,
    handling_peak_mps2: float = 23.0,
) -> SynthWalk:
    rng = np.random.default_rng(seed)
    p = math.radians(pitch_deg)
    up = np.array([0.0, math.sin(p), math.cos(p)])
    fwd = np.array([0.0, math.cos(p), -math.sin(p)])
    amp = (step_m / beta_m) ** 4 / 2.0
    samples: list[ImuSample] = []
    step_times: list[float] = []
    t = 0.0
    dt = 1.0 / rate_hz
    for kind, length in segments:
        t_end = t + length
        t_walk0 = t
        if kind == "handling":  # violent handling peaking at handling_peak_mps2
            ts, fs, ws = _handling(rng, t, length, dt, handling_peak_mps2)
            for ti, fi, wi in zip(ts, fs, ws):
                samples.append(ImuSample(float(ti), *map(float, fi + rng.normal(0.0, acc_noise, 3)),
                                         *map(float, wi + np.asarray(bias))))
            t = t_end
            continue
        while t < t_end:
            if kind == "walk":
                phase = 2 * math.pi * cadence_hz * (t - t_walk0)
                a_v = amp * math.sin(phase)
                a_f = 0.8 * math.sin(phase + 1.0)
                w = yaw_rate(t)
            else:
                a_v = a_f = w = 0.0
            f = (G + a_v) * up + a_f * fwd + rng.normal(0.0, acc_noise, 3)
            g = w * up + np.asarray(bias) + rng.normal(0.0, gyro_noise, 3)
            ts = t + (rng.uniform(-jitter_s, jitter_s) if jitter_s else 0.0)
            samples.append(ImuSample(ts, *map(float, f), *map(float, g)))
            t += dt
        if kind == "walk":
            n = int(math.floor(length * cadence_hz))
            step_times += [t_walk0 + (k + 0.75) / cadence_hz for k in range(n)]
        t = t_end
    return SynthWalk(samples, step_times, tuple(up), bias)
