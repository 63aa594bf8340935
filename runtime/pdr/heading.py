"""Heading from the gyroscope: yaw rate on the gravity estimate, integrated, bias re-estimated at rest.

With ``up`` the unit gravity-opposite vector in the device frame (:mod:`runtime.pdr.gravity`), the
gyro vector ``w`` (rad/s) and its bias vector ``b``::

    u1 = (w - b) . up                  [rad/s]   (the paper's omega_z - b, eq. 1)
    dgamma = sum_k u1(k) dt_k          [rad]     accumulated between two filter predictions

Projecting on gravity makes the yaw rate independent of how the phone is tilted. The bias vector
is the mean gyro reading while the user stands still (paper V-B), over the *whole* still period,
weighted, without the moments the phone turns (:class:`BiasBlocks`): the still samples are
grouped in blocks of ``BLOCK_S``; a block whose mean is more than ``max(TURN_TOL_RADPS, 4 sigma)``
from the reference is the phone turning slowly and is left out; the reference is the median of
the period's block means once it has ``MIN_MEDIAN_BLOCKS`` of them, else the previous estimate.
The estimate is the inverse-variance weighted mean of the kept blocks and of the previous
estimate, whose weight (the still seconds behind it) halves every ``PRIOR_HALF_LIFE_S``, so a long
stop outweighs a short one and a slow turn at the end of a stop is not taken for bias (it was:
-1.69 deg/s set against a true +0.21, from the last 2-3 s of a 45 s stop). A still period with
less than ``min_still_s`` of kept blocks, or one where the phone kept turning, leaves the
previous estimate as it was. Samples join ``guard_s`` late, and only if the user is still still
then, because the activity classifier recognises walking about a second late.
When the bias changes, the heading integrated since the still period began is recomputed with the
new bias (the raw integral is kept), so the seconds before the estimate was ready do not leave a
heading error behind. When the mean gyro vector over the last ``guard_s`` exceeds ``MAX_REST_RATE_RADPS`` (hand sway
averages out, a pivot does not) the still period ends: the accelerometer stays quiet while the
user turns on the spot, and a pivot's rate is no bias (taking it as one made the heading turn a phantom 360 deg after a turnaround). Samples with NaN gyro values add nothing; a gap longer than
``max_gap_s`` is not integrated (the rotation during it is unknown; vision or a marker corrects it).
"""

from __future__ import annotations

import math
from collections import deque

__all__ = ["HeadingIntegrator", "BiasBlocks"]

MAX_RATE_RADPS = 50.0  # [rad/s] beyond any hand motion (MPU6500 full scale is 2000 deg/s = 35 rad/s)
MAX_REST_RATE_RADPS = 0.1  # [rad/s] a phone whose gyro MEAN over guard_s is larger is turning, not at rest
BLOCK_S = 0.5  # [s] still samples are averaged in blocks this long
TURN_TOL_RADPS = 0.004  # [rad/s] (0.23 deg/s) a block this far from the reference is the phone turning
MIN_MEDIAN_BLOCKS = 6  # blocks of the period before its own median is the reference
PRIOR_HALF_LIFE_S = 300.0  # [s] the previous estimate's weight halves over this time
MAX_BLOCKS = 240  # blocks kept per still period (2 min); older ones are folded into the prior


class BiasBlocks:
    """The blocks of one still period and the estimate they give with the previous one (see the
    module docstring). ``add(t, g)`` takes a gyro vector; it returns True when a block closed."""

    def __init__(self) -> None:
        self.prior: tuple[float, float, float] | None = None  # previous estimate
        self.prior_weight_s = 0.0  # [s] still time behind it
        self.prior_t = 0.0  # [s] when it was made
        self.blocks: list[tuple[tuple[float, float, float], float, float]] = []  # (mean, n, var of one sample)
        self._acc = [0.0] * 7  # sx, sy, sz, sxx, syy, szz, n
        self._t0: float | None = None
        self.dt_s = 0.01  # [s] sample interval, for the weights in seconds

    def start(self, t_s: float) -> None:
        """A new still period begins: the previous blocks become the prior."""
        self.blocks = []
        self._acc = [0.0] * 7
        self._t0 = None

    def add(self, t_s: float, gx: float, gy: float, gz: float) -> bool:
        a = self._acc
        a[0] += gx; a[1] += gy; a[2] += gz  # noqa: E702
        a[3] += gx * gx; a[4] += gy * gy; a[5] += gz * gz  # noqa: E702
        a[6] += 1.0
        if self._t0 is None:
            self._t0 = t_s
        if t_s - self._t0 < BLOCK_S - 1e-9 or a[6] < 5:
            return False
        n = a[6]
        mean = (a[0] / n, a[1] / n, a[2] / n)
        var = max((a[3] + a[4] + a[5]) / n - (mean[0] ** 2 + mean[1] ** 2 + mean[2] ** 2), 1e-12) / 3.0
        self.dt_s = (t_s - self._t0) / max(n - 1.0, 1.0)
        self.blocks.append((mean, n, var))
        if len(self.blocks) > MAX_BLOCKS:
            self.commit(t_s, self.blocks[:1])
            del self.blocks[0]
        self._acc = [0.0] * 7
        self._t0 = None
        return True

    def kept(self) -> list[tuple[tuple[float, float, float], float, float]]:
        """The blocks that are not the phone turning."""
        blocks = self.blocks
        if not blocks:
            return []
        if len(blocks) >= MIN_MEDIAN_BLOCKS or self.prior is None:
            ref = tuple(sorted(b[0][i] for b in blocks)[len(blocks) // 2] for i in range(3))
        else:
            ref = self.prior
        out = []
        for mean, n, var in blocks:
            tol = max(TURN_TOL_RADPS, 4.0 * math.sqrt(var / n))
            if (mean[0] - ref[0]) ** 2 + (mean[1] - ref[1]) ** 2 + (mean[2] - ref[2]) ** 2 <= tol * tol:
                out.append((mean, n, var))
        return out

    def estimate(self, t_s: float, min_still_s: float) -> tuple[float, float, float] | None:
        """The weighted estimate, or None when the kept blocks are too few (keep the previous one)."""
        kept = self.kept()
        if sum(n for _, n, _ in kept) * self.dt_s < min_still_s:
            return None
        return self._combine(t_s, kept)[0]

    def _combine(self, t_s: float, kept) -> tuple[tuple[float, float, float], float]:
        """Inverse-variance weighted mean of the kept blocks and the decayed prior; its weight [s]."""
        w_prior = self._prior_weight(t_s)
        noise = min((var for _, _, var in kept), default=1e-6)  # the prior counts as its seconds of quiet blocks
        num = [w_prior / self.dt_s / noise * p for p in (self.prior or (0.0, 0.0, 0.0))]
        den = w_prior / self.dt_s / noise
        seconds = w_prior
        for mean, n, var in kept:
            w = n / var
            num = [a + w * m for a, m in zip(num, mean)]
            den += w
            seconds += n * self.dt_s
        return (num[0] / den, num[1] / den, num[2] / den), seconds

    def _prior_weight(self, t_s: float) -> float:
        if self.prior is None:
            return 0.0
        return self.prior_weight_s * 0.5 ** (max(t_s - self.prior_t, 0.0) / PRIOR_HALF_LIFE_S)

    def commit(self, t_s: float, blocks=None) -> None:
        """The period ended (or its oldest blocks leave it): fold its kept blocks into the prior."""
        kept = self.kept() if blocks is None else blocks
        if not kept:
            return
        self.prior, self.prior_weight_s = self._combine(t_s, kept)
        self.prior_t = t_s
        if blocks is None:
            self.blocks = []


class HeadingIntegrator:
    """Integrates the bias-corrected yaw rate; re-estimates the gyro bias during still periods.

    Args:
        min_still_s: shortest still period that updates the bias [s].
        initial_bias: starting gyro bias vector in device axes [rad/s].
        guard_s: delay before a still sample joins the bias mean [s] (the activity latency).
    """

    def __init__(self, min_still_s: float = 1.0, initial_bias: tuple[float, float, float] = (0.0, 0.0, 0.0),
                 guard_s: float = 1.0) -> None:
        self.min_still_s = float(min_still_s)
        self.bias = tuple(float(b) for b in initial_bias)
        self.yaw_rate_radps = 0.0
        self.heading_rad = 0.0  # integral of u1 since the start [rad], unwrapped
        self._pending_rad = 0.0
        self._blocks = BiasBlocks()
        self._still_t0: float | None = None
        self.bias_updates = 0
        self.guard_s = float(guard_s)
        self._guard: deque[tuple[float, float, float, float]] = deque()
        self._guard_sum = [0.0, 0.0, 0.0]  # [rad/s] sum of the gyro samples in _guard
        self._raw_rad = self._applied_rad = self._still_dt_s = 0.0  # over the current still period

    def update(self, t_s: float, gx: float, gy: float, gz: float, up: tuple[float, float, float],
               dt_s: float, still: bool) -> None:
        """Feed one gyro sample [rad/s] with the current "up" vector and activity state."""
        if not (abs(gx) < MAX_RATE_RADPS and abs(gy) < MAX_RATE_RADPS and abs(gz) < MAX_RATE_RADPS):
            self.yaw_rate_radps = 0.0  # NaN, inf or absurd: no heading change from this sample
            return
        # walking, and the still period already forgotten: nothing to track (the usual case, no call)
        updated = (still or self._still_t0 is not None) and self._track_still(t_s, gx, gy, gz, still)
        bx, by, bz = self.bias
        ux, uy, uz = up
        yaw_rate = self.yaw_rate_radps = (gx - bx) * ux + (gy - by) * uy + (gz - bz) * uz
        step = yaw_rate * dt_s
        if still:
            self._raw_rad += (gx * ux + gy * uy + gz * uz) * dt_s
            self._applied_rad += step
            self._still_dt_s += dt_s
        if updated:  # re-integrate the whole still period with the new bias
            desired = self._raw_rad - (bx * ux + by * uy + bz * uz) * self._still_dt_s
            step += desired - self._applied_rad
            self._applied_rad = desired
        self.heading_rad += step
        self._pending_rad += step

    def _track_still(self, t_s: float, gx: float, gy: float, gz: float, still: bool) -> bool:
        """Collect still samples; True when the bias was just re-estimated."""
        if not still and self._still_t0 is None:
            return False  # walking, and the still period is already forgotten (see below)
        if not still or self._turning(t_s, gx, gy, gz):
            # after this, and only then, _still_t0 is None: the state above is all reset
            if self._still_t0 is not None:
                self._blocks.commit(t_s)  # what the period taught becomes the prior of the next
            self._still_t0 = None
            self._guard.clear()
            self._guard_sum = [0.0, 0.0, 0.0]
            return False
        if self._still_t0 is None:
            self._still_t0 = t_s
            self._blocks.start(t_s)
            self._raw_rad = self._applied_rad = self._still_dt_s = 0.0
        # a sample joins the mean only once it is guard_s old and the user is still still: the
        # activity classifier notices walking ~1 s late, and a turn in that second is no bias
        if self._guard[0][0] > t_s - self.guard_s:
            return False
        _, hx, hy, hz = self._guard.popleft()
        g = self._guard_sum
        g[0] -= hx; g[1] -= hy; g[2] -= hz  # noqa: E702
        if not self._blocks.add(t_s, hx, hy, hz):
            return False
        bias = self._blocks.estimate(t_s, self.min_still_s)
        if bias is None:
            return False  # too short so far, or the phone turning: the previous estimate stays
        self.bias = bias
        self.bias_updates += 1
        return True

    def _turning(self, t_s: float, gx: float, gy: float, gz: float) -> bool:
        """Queue the sample for the guard; True when the guard window's mean rate says "turning"."""
        self._guard.append((t_s, gx, gy, gz))
        g = self._guard_sum
        g[0] += gx; g[1] += gy; g[2] += gz  # noqa: E702
        n = len(self._guard)
        if n < 10 or t_s - self._guard[0][0] < 0.5 * self.guard_s:
            return False
        return g[0] * g[0] + g[1] * g[1] + g[2] * g[2] > (MAX_REST_RATE_RADPS * n) ** 2

    def reset_still(self) -> None:
        """Forget the current still period (its times no longer hold, e.g. after a clock jump)."""
        self._track_still(0.0, 0.0, 0.0, 0.0, False)

    def turn_axes(self, rotate) -> None:
        """The device axes were turned about z: ``rotate(x, y) -> (x', y')`` maps the bias along.

        The gyro's bias is fixed in the phone, so in the new axes it is the old one turned. The
        still period in progress restarts (its sums are in the old axes).
        """
        bx, by, bz = self.bias
        self.bias = (*rotate(bx, by), bz)
        self.reset_still()
        self._blocks = BiasBlocks()  # its blocks and prior are in the old axes
        self._blocks.prior, self._blocks.prior_weight_s = self.bias, 1.0

    def bias_along(self, up: tuple[float, float, float]) -> float:
        """The bias projected on "up": the yaw-rate bias [rad/s]."""
        return self.bias[0] * up[0] + self.bias[1] * up[1] + self.bias[2] * up[2]

    def pop_change_rad(self) -> float:
        """Heading change integrated since the last call [rad] (the filter's ``u1 T``)."""
        d, self._pending_rad = self._pending_rad, 0.0
        return d
