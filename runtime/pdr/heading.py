"""Heading from the gyroscope: yaw rate on the gravity estimate, integrated, bias re-estimated at rest.

With ``up`` the unit gravity-opposite vector in the device frame (:mod:`runtime.pdr.gravity`), the
gyro vector ``w`` (rad/s) and its bias vector ``b``::

    u1 = (w - b) . up                  [rad/s]   (the paper's omega_z - b, eq. 1)
    dgamma = sum_k u1(k) dt_k          [rad]     accumulated between two filter predictions

Projecting on gravity makes the yaw rate independent of how the phone is tilted. The bias vector
is the mean gyro reading while the user stands still (paper V-B): a still period of at least
``min_still_s`` replaces the bias with the mean of that period (a running mean over it, so a
longer stop gives a better estimate). Samples join the mean ``guard_s`` late, and only if the
user is still still then, because the activity classifier recognises walking about a second late.
When the bias changes, the heading integrated since the still period began is recomputed with the
new bias (the raw integral is kept), so the seconds before the estimate was ready do not leave a
heading error behind. When the mean gyro vector over the last ``guard_s`` exceeds ``MAX_REST_RATE_RADPS`` (hand sway
averages out, a pivot does not) the still period ends: the accelerometer stays quiet while the
user turns on the spot, and a pivot's rate is no bias (taking it as one made the heading turn a phantom 360 deg after a turnaround). Samples with NaN gyro values add nothing; a gap longer than
``max_gap_s`` is not integrated (the rotation during it is unknown; vision or a marker corrects it).
"""

from __future__ import annotations

from collections import deque

__all__ = ["HeadingIntegrator"]

MAX_RATE_RADPS = 50.0  # [rad/s] beyond any hand motion (MPU6500 full scale is 2000 deg/s = 35 rad/s)
MAX_REST_RATE_RADPS = 0.1  # [rad/s] a phone whose gyro MEAN over guard_s is larger is turning, not at rest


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
        self._still_sum = [0.0, 0.0, 0.0]
        self._still_n = 0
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
            self._still_t0 = None
            self._still_n = 0
            self._still_sum = [0.0, 0.0, 0.0]
            self._guard.clear()
            self._guard_sum = [0.0, 0.0, 0.0]
            return False
        if self._still_t0 is None:
            self._still_t0 = t_s
            self._raw_rad = self._applied_rad = self._still_dt_s = 0.0
        # a sample joins the mean only once it is guard_s old and the user is still still: the
        # activity classifier notices walking ~1 s late, and a turn in that second is no bias
        if self._guard[0][0] > t_s - self.guard_s:
            return False
        _, hx, hy, hz = self._guard.popleft()
        g = self._guard_sum
        g[0] -= hx; g[1] -= hy; g[2] -= hz  # noqa: E702
        s = self._still_sum
        s[0] += hx; s[1] += hy; s[2] += hz  # noqa: E702
        self._still_n += 1
        if t_s - self._still_t0 >= self.min_still_s + self.guard_s and self._still_n >= 10:
            n = self._still_n
            self.bias = (s[0] / n, s[1] / n, s[2] / n)
            self.bias_updates += 1
            return True
        return False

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

    def bias_along(self, up: tuple[float, float, float]) -> float:
        """The bias projected on "up": the yaw-rate bias [rad/s]."""
        return self.bias[0] * up[0] + self.bias[1] * up[1] + self.bias[2] * up[2]

    def pop_change_rad(self) -> float:
        """Heading change integrated since the last call [rad] (the filter's ``u1 T``)."""
        d, self._pending_rad = self._pending_rad, 0.0
        return d
