"""Optical flow as a forward odometry: how far the phone moved over the floor between two times.

Each valid flow observation is a frame pair: the displacement ``d`` [m] over ``[a, b] = [t - dt, t]``.
Within a pair the speed is taken as constant, so the pairs form a piecewise-linear odometry
``D(t)``; a time covered by no pair (a dropped frame, a refused measurement) is a gap. Over a
window ``[t0, t1]`` the flow measured

    dist    = sum_k d_k |[t0, t1] n [a_k, b_k]| / (b_k - a_k)      (the pairs' prorated shares)
    covered = sum_k |[t0, t1] n [a_k, b_k]|                          (the time the pairs saw)
    pairs   = sum_k |[t0, t1] n [a_k, b_k]| / (b_k - a_k)            (how many pairs' worth, for the noise)

A gap inside the window is filled at the mean speed of the kept pairs on either side (before the
first kept pair: its speed; after the last: its speed), giving ``filled``. The step measurement
(:func:`step_measurement`) is ``z = dist + filled`` with the variance

    var = pairs sigma_flow_frame^2 + (flow_scale_sigma z)^2 + (flow_gap_sigma filled)^2

A step is measured between two step events, which rarely fall on frame times: at 10 Hz a pair
is 0.1 s, a sixth of a step, so counting whole pairs by their end time (as the tracker once did)
misplaces part of a pair at each end of the window. Prorating the pairs removes that, provided the
flow has come up to ``t1`` (:attr:`FlowOdometry.end_s`): the tracker waits for it (see
:mod:`runtime.fusion.tracker`). A pair far off the predicted walking speed is refused: at 10 Hz on
a repeating floor, Lucas-Kanade tracks can lock one tile period off and read ~0 or backwards.

Pairs come in time order and do not overlap: a pair starting before the previous one ended keeps
only its share after that end; one ending before it is ignored (out of order).
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

from runtime.fusion.config import TrackerConfig

__all__ = ["FlowOdometry", "FlowSpan", "step_measurement"]


@dataclass(frozen=True, slots=True)
class FlowSpan:
    """What the flow saw over a window.

    Attributes:
        dist_m: the kept pairs' prorated distance [m]; covered_s: the time they cover [s];
        pairs: how many pairs' worth they are [1]; refused: pairs refused for their speed [1];
        filled_m: the distance guessed for the uncovered time from the neighbouring pairs' speeds [m].
    """

    dist_m: float
    covered_s: float
    pairs: float
    refused: int = 0
    filled_m: float = 0.0


class FlowOdometry:
    """Recent frame pairs ``(a_s, b_s, fwd_m)``, kept for ``memory_s`` [s] behind the newest."""

    __slots__ = ("memory_s", "_pairs")

    def __init__(self, memory_s: float) -> None:
        self.memory_s = float(memory_s)
        self._pairs: deque[tuple[float, float, float]] = deque()

    @property
    def start_s(self) -> float:
        """Earliest time the kept pairs cover [s] (inf when empty)."""
        return self._pairs[0][0] if self._pairs else math.inf

    @property
    def end_s(self) -> float:
        """Latest time the kept pairs cover [s] (-inf when empty)."""
        return self._pairs[-1][1] if self._pairs else -math.inf

    def add(self, t_s: float, dt_s: float, fwd_m: float) -> bool:
        """Add the pair ``[t_s - dt_s, t_s]`` with displacement ``fwd_m``; False if out of order."""
        a, b, d = t_s - dt_s, t_s, fwd_m
        end = self.end_s
        if b <= end:
            return False
        if a < end:  # overlaps the previous pair: keep the share after its end
            d *= (b - end) / (b - a)
            a = end
        self._pairs.append((a, b, d))
        while self._pairs and self._pairs[0][1] < b - self.memory_s:
            self._pairs.popleft()
        return True

    def measure(self, t0_s: float, t1_s: float, speed_range_mps: tuple[float, float] = (-math.inf, math.inf),
                starting: bool = False) -> FlowSpan:
        """What the flow saw over ``[t0_s, t1_s]``, gaps filled (see the module docstring).

        A pair whose speed ``d / (b - a)`` is outside ``speed_range_mps`` [m/s] is refused: its time
        counts as a gap. ``starting``: the walk starts inside the window, so pairs slower than the
        range are kept until the first pair within it (the speed rising from standing).
        """
        lo, hi = speed_range_mps
        dist = covered = pairs = filled = 0.0
        refused = 0
        under_way = not starting
        t_prev, v_prev = t0_s, math.nan  # end of the last kept pair (clipped) and its speed
        for a, b, d in self._pairs:
            if a >= t1_s:
                break
            overlap = min(b, t1_s) - max(a, t0_s)
            if overlap <= 0.0:
                continue
            speed = d / (b - a)
            under_way = under_way or lo <= speed <= hi
            if speed > hi or (speed < lo and under_way):
                refused += 1
                continue
            gap = max(a, t0_s) - t_prev
            if gap > 0.0:  # between two kept pairs: their mean speed; before the first: its speed
                filled += gap * (speed if math.isnan(v_prev) else 0.5 * (v_prev + speed))
            share = overlap / (b - a)
            dist += d * share
            covered += overlap
            pairs += share
            t_prev, v_prev = min(b, t1_s), speed
        if pairs > 0.0 and t1_s > t_prev:  # after the last kept pair: its speed
            filled += (t1_s - t_prev) * v_prev
        return FlowSpan(dist, covered, pairs, refused, filled)

    def shift(self, jump_s: float) -> None:
        """Move every kept time by ``jump_s`` [s] (the clock was set back)."""
        self._pairs = deque((a + jump_s, b + jump_s, d) for a, b, d in self._pairs)


def step_measurement(odometry: FlowOdometry, cfg: TrackerConfig, window_s: tuple[float, float], s_pred_m: float,
                     period_s: float, first: bool) -> tuple[float | None, float, int]:
    """The flow's measurement ``(z [m], variance [m^2], pairs refused)`` of a step over ``window_s``.

    ``z`` is None when the kept pairs cover less than ``min_flow_coverage`` of the window. Pairs
    slower or faster than the predicted walking speed (``s_pred_m`` over the window, or over
    ``period_s`` for a ``first`` step after standing, whose window starts standing) by more than
    ``flow_pair_ratio`` are refused. The variance is the pairs' noise, the scale error and the
    guessed gaps' error (see the module docstring).
    """
    t0 = max(window_s[0], odometry.start_s)  # the window cannot start before the flow history does
    t1 = window_s[1]
    span = t1 - t0
    if not span > 0.0:
        return None, 0.0, 0
    v = max(s_pred_m, 0.0) / (period_s if first else span)
    speeds = (v / cfg.flow_pair_ratio, v * cfg.flow_pair_ratio) if v > 0.0 else (-math.inf, math.inf)
    got = odometry.measure(t0, t1, speeds, starting=first)
    if got.covered_s < cfg.min_flow_coverage * span:
        return None, 0.0, got.refused
    z = got.dist_m + got.filled_m
    var = got.pairs * cfg.sigma_flow_frame_m**2 + (cfg.flow_scale_sigma * z) ** 2 + (cfg.flow_gap_sigma * got.filled_m) ** 2
    return z, var, got.refused
