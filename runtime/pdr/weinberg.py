"""Weinberg step length (paper eq. 1, ref. [35]).

The length of one step is proportional to the fourth root of the vertical acceleration's range
over that step::

    u2 = (a_max - a_min) ** (1/4),        step_m = beta_m * u2

``beta_m`` [m / (m/s^2)^(1/4)] depends on the walker and, for a hand-held phone, on how the hand
moves with the body; the fused tracker estimates it online (state component 5). Given a walk of
known length ``D`` over steps with inputs ``u2_i``, the least-squares ``beta`` is
``D / sum(u2_i)``.

>>> weinberg_u2(4.0, -12.0)
2.0
>>> step_length_m(0.5, 2.0)
1.0
"""

from __future__ import annotations

import math
from collections.abc import Iterable

__all__ = ["weinberg_u2", "step_length_m", "walked_distance_m", "fit_beta"]


def weinberg_u2(a_max_mps2: float, a_min_mps2: float) -> float:
    """Weinberg input ``(a_max - a_min) ** 0.25`` (0 for a non-positive range)."""
    rng = a_max_mps2 - a_min_mps2
    return math.sqrt(math.sqrt(rng)) if rng > 0.0 else 0.0


def step_length_m(beta_m: float, u2: float) -> float:
    """Length of one step [m] for a Weinberg coefficient ``beta_m`` and input ``u2``."""
    return beta_m * u2


def walked_distance_m(beta_m: float, u2s: Iterable[float]) -> float:
    """Distance of a sequence of steps [m]."""
    return beta_m * math.fsum(u2s)


def fit_beta(distance_m: float, u2s: Iterable[float]) -> float:
    """The ``beta_m`` that makes the steps add up to ``distance_m`` (NaN without steps)."""
    total = math.fsum(u2s)
    return distance_m / total if total > 0.0 else math.nan
