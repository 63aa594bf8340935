"""Synthetic IMU for PDR tests: a walker with a known step pattern, yaw rate and gyro bias.

The vertical acceleration is one sine cycle per step with range ``(step_m / beta_m) ** 4`` (so the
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
