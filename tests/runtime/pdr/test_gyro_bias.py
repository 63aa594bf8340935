"""Gyro bias from the whole still period, without the phone's slow turns (issue 19)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from runtime.pdr.heading import HeadingIntegrator

UP = (0.0, 0.3, math.sqrt(1 - 0.09))
BIAS = tuple(math.radians(0.21) * u for u in UP)  # [rad/s] +0.21 deg/s about the vertical
TURN = math.radians(-1.9)  # [rad/s] a slow turn of the phone: bias + turn reads -1.69 deg/s


def feed(hi: HeadingIntegrator, rng, t0: float, length: float, *, still: bool, turn_from: float = math.inf) -> float:
    t = t0
    while t < t0 + length - 1e-9:
        w = TURN if t >= turn_from else 0.0
        g = np.asarray(BIAS) + w * np.asarray(UP) + rng.normal(0.0, 0.003, 3)
        hi.update(t, *map(float, g), UP, 0.01, still)
        t += 0.01
    return t


def vertical_deg(hi: HeadingIntegrator) -> float:
    return math.degrees(hi.bias_along(UP))


def test_a_slow_turn_at_the_end_of_a_long_stop_is_not_bias():
    rng = np.random.default_rng(1)
    hi = HeadingIntegrator()
    feed(hi, rng, 0.0, 45.0, still=True, turn_from=42.0)
    assert vertical_deg(hi) == pytest.approx(0.21, abs=0.03)


def test_a_short_still_stretch_that_turns_keeps_the_previous_estimate():
    """The stop broken by a sway: the last 3 s alone (turning) once set the bias to -1.69 deg/s."""
    rng = np.random.default_rng(2)
    hi = HeadingIntegrator()
    t = feed(hi, rng, 0.0, 42.0, still=True)
    before = vertical_deg(hi)
    t = feed(hi, rng, t, 0.5, still=False)
    feed(hi, rng, t, 3.0, still=True, turn_from=t)
    assert before == pytest.approx(0.21, abs=0.03)
    assert vertical_deg(hi) == pytest.approx(before, abs=0.02)


def test_a_too_short_stretch_keeps_the_estimate_and_a_long_one_refines_it():
    rng = np.random.default_rng(3)
    hi = HeadingIntegrator()
    t = feed(hi, rng, 0.0, 20.0, still=True)
    first, updates = vertical_deg(hi), hi.bias_updates
    t = feed(hi, rng, t, 1.0, still=False)
    t = feed(hi, rng, t, 1.2, still=True)  # the guard eats most of it: nothing learnt
    assert hi.bias_updates == updates and vertical_deg(hi) == first
    t = feed(hi, rng, t, 1.0, still=False)
    feed(hi, rng, t, 30.0, still=True)
    assert vertical_deg(hi) == pytest.approx(0.21, abs=0.02)
