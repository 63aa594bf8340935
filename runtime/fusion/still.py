"""Whether the phone is held still right now: the hint that slows the vision while the walker stands.

Per IMU sample, after the PDR has taken it, the phone is *quiet* when

    sigma < STILL_SIGMA_MPS2  and  |omega_z| < STILL_YAW_RATE_RADPS  and  |w| < STILL_GYRO_RADPS

with ``sigma`` the activity classifier's running accelerometer spread over its 1 s window
(:class:`runtime.pdr.activity.ActivityClassifier`: ``sqrt(trace C)``), ``omega_z`` the
bias-corrected yaw rate (:attr:`runtime.pdr.pdr.Pdr.yaw_rate_radps`) and ``|w|`` the raw gyro
vector's norm (a tilt of the phone moves the view too). The phone is *still* once it has been
quiet for ``STILL_HOLD_S`` without a break, and stops being still on the first sample that is not
quiet: none of the classifier's hysteresis (~1 s each way). Its walking state is not asked
either: after a stop it turns to still only ~2 s after the last step, while the window's sigma
falls under ``STILL_SIGMA_MPS2`` ~1 s after it (requiring both kept 65 % of the demo walk's
standing time still instead of 80 %, with the same ``eval`` tables, fault table and soak). A frame
whose newest IMU sample is more than ``STILL_STALE_S`` old (an IMU stall, a stream without IMU)
gets None: not known.

Thresholds, from the bench's demo-museum walk (300 s, seed of the bench; the simulator's hand
sways while standing): standing steadily (classifier "still"), sigma is 0.083 m/s^2 median and
0.123 max, ``|omega_z|`` 0.13 rad/s median, 0.50 at the 99th percentile and 0.74 max, ``|w|``
0.27 median, 0.62 at the 99th percentile and 0.91 max; walking, sigma is over 0.35 on 99 % of the
samples and 1.6 median; a pivot on the spot turns at 1.5-2.7 rad/s. A step's onset drives the
window's variance over 0.2^2 within a few samples (a 1 m/s^2 swing on 3 of the window's 100
samples does), so on that walk every one of the 16 stops ends within 0-10 ms of the walker
starting to move (the simulator's true speed turning positive), and the hint said still on 0.15 s
of moving time in all (300 s); on the eval walks (s-path, q-path, outdoor, seeds 1-3) too, every
stand ends within 12 ms. Still covers ~80 % of the standing time (27 % of the demo walk): a
stop's first ~1.3 s go to the classifier's window and the hold. On a real walk (Oxford Step
Counter, phone in the hand, 194 s) sigma never drops under 1.5 m/s^2 between the first and the
last step, so the hint never says still there.
"""

from __future__ import annotations

import math

from runtime.values import ImuSample

__all__ = ["STILL_GYRO_RADPS", "STILL_HOLD_S", "STILL_SIGMA_MPS2", "STILL_STALE_S", "STILL_YAW_RATE_RADPS",
           "StillHint"]

STILL_SIGMA_MPS2 = 0.2  # [m/s^2] accelerometer spread below which the phone may be still (standing: <= 0.12)
STILL_YAW_RATE_RADPS = 0.6  # [rad/s] yaw rate below which it may be still (standing sway: 99 % under 0.5)
STILL_GYRO_RADPS = 1.0  # [rad/s] gyro norm below which it may be still (standing sway: at most 0.91)
STILL_HOLD_S = 0.3  # [s] how long the phone must be quiet before it counts as still
STILL_STALE_S = 0.1  # [s] a frame later than this after the newest IMU sample: stillness not known


class StillHint:
    """Tracks quiet IMU samples; :meth:`at` says whether the phone is still at a frame's time."""

    __slots__ = ("_last_t_s", "_quiet_since_s")

    def __init__(self) -> None:
        self._quiet_since_s = math.nan  # [s] first sample of the current quiet run (NaN: not quiet)
        self._last_t_s = -math.inf  # [s] newest sample's time

    def update(self, sample: ImuSample, pdr: object) -> None:
        """Take one IMU sample that ``pdr`` (a :class:`runtime.pdr.pdr.Pdr`) has just processed."""
        t_s = sample.t_s
        if t_s < self._last_t_s:  # the clock was set back: start over
            self._quiet_since_s = math.nan
        self._last_t_s = t_s
        gx, gy, gz = sample.gx, sample.gy, sample.gz
        # (NaN in any term makes a comparison False: not quiet)
        if (pdr.activity.sigma_mps2 < STILL_SIGMA_MPS2 and abs(pdr.yaw_rate_radps) < STILL_YAW_RATE_RADPS
                and gx * gx + gy * gy + gz * gz < STILL_GYRO_RADPS * STILL_GYRO_RADPS):
            if self._quiet_since_s != self._quiet_since_s:  # NaN: a quiet run starts
                self._quiet_since_s = t_s
        else:
            self._quiet_since_s = math.nan

    def at(self, t_s: float) -> bool | None:
        """Still at a frame's time ``t_s`` (None: no IMU sample within ``STILL_STALE_S`` of it)."""
        if not abs(t_s - self._last_t_s) <= STILL_STALE_S:
            return None
        return self._last_t_s - self._quiet_since_s >= STILL_HOLD_S  # False while not quiet (NaN)
