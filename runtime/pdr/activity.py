"""Standing still or walking, from the accelerometer's covariance over a sliding window (paper V-A).

Over the last ``window_s`` seconds of accelerometer samples ``f_i`` (device frame, m/s^2) the
classifier keeps running sums, so each sample costs O(1)::

    C = E[f f^T] - E[f] E[f]^T,        sigma = sqrt(trace C)        [m/s^2]

Standing still, ``sigma`` is sensor noise plus hand tremor (a few hundredths of m/s^2); walking
with the phone in hand it is 1-3 m/s^2. Hysteresis keeps one sway from flipping the state:

* still -> walking when ``sigma > walk_on_mps2`` for ``walk_hold_s``, or at once when the step
  detector reports a step (a detected step is evidence of walking);
* walking -> still when ``sigma < still_off_mps2`` for ``still_hold_s`` *and* no step came in the
  last ``still_hold_s``.

Samples with NaN are ignored; a gap in time longer than the window restarts the window.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

__all__ = ["ActivityConfig", "ActivityClassifier"]


@dataclass(frozen=True, slots=True)
class ActivityConfig:
    """Thresholds of the activity classifier.

    Attributes:
        window_s: sliding window length [s].
        walk_on_mps2: sigma above which the user is walking [m/s^2].
        still_off_mps2: sigma below which the user may be standing still [m/s^2].
        walk_hold_s: how long sigma must stay above ``walk_on_mps2`` [s]; longer than the window,
            so that one jolt (which stays in the window for ``window_s``) cannot flip the state;
            walking onset is normally signalled sooner by the first detected step.
        still_hold_s: how long sigma must stay below ``still_off_mps2`` (and no step) [s].
    """

    window_s: float = 1.0
    walk_on_mps2: float = 0.6
    still_off_mps2: float = 0.3
    walk_hold_s: float = 1.2
    still_hold_s: float = 1.0


class ActivityClassifier:
    """Sliding-window covariance classifier with hysteresis; starts as standing still."""

    def __init__(self, config: ActivityConfig | None = None) -> None:
        self.config = config or ActivityConfig()
        self.walking = False
        self.sigma_mps2 = 0.0
        self._buf: deque[tuple[float, float, float, float]] = deque()
        self._sums = [0.0] * 6  # sx, sy, sz, sxx, syy, szz (cross terms not needed for the trace)
        self._above_since: float | None = None
        self._below_since: float | None = None
        self._last_step_t = -math.inf
        self._window_s = self.config.window_s  # [s] read on every sample

    def _push(self, t_s: float, ax: float, ay: float, az: float) -> float:
        """Add a sample to the window, drop those older than ``window_s``; sigma of the window."""
        buf = self._buf
        buf.append((t_s, ax, ay, az))
        # the sums live in locals while they change (one list read and write per sample, not 12)
        sx, sy, sz, sxx, syy, szz = self._sums
        sx += ax; sy += ay; sz += az  # noqa: E702
        sxx += ax * ax; syy += ay * ay; szz += az * az  # noqa: E702
        oldest_s = t_s - self._window_s
        while buf and buf[0][0] < oldest_s:
            _, bx, by, bz = buf.popleft()
            sx -= bx; sy -= by; sz -= bz  # noqa: E702
            sxx -= bx * bx; syy -= by * by; szz -= bz * bz  # noqa: E702
        self._sums = [sx, sy, sz, sxx, syy, szz]
        n = len(buf)
        if n < 2:
            return 0.0
        mx, my, mz = sx / n, sy / n, sz / n
        var = sxx / n - mx * mx + syy / n - my * my + szz / n - mz * mz
        return math.sqrt(var) if var > 0.0 else 0.0

    def reset_window(self) -> None:
        """Forget the window (after a gap in the stream); the current state is kept."""
        self._buf.clear()
        self._sums = [0.0] * 6
        self._above_since = self._below_since = None

    def shift_times(self, delta_s: float) -> None:
        """The clock was set back by ``-delta_s``: forget the window, move the last step's time."""
        self.reset_window()
        self._last_step_t += delta_s

    def note_step(self, t_s: float) -> bool:
        """A step was detected at ``t_s``; returns True when this switched the state to walking."""
        self._last_step_t = t_s
        self._below_since = None
        if not self.walking:
            self.walking = True
            return True
        return False

    def update(self, t_s: float, ax: float, ay: float, az: float) -> bool:
        """Feed one sample; returns True when the state changed (read ``.walking``)."""
        cfg = self.config
        sigma = self.sigma_mps2 = self._push(t_s, ax, ay, az)
        buf = self._buf
        if len(buf) < 3 or t_s - buf[0][0] < 0.5 * self._window_s:  # t_s is the newest sample's time
            return False
        if sigma > cfg.walk_on_mps2:
            if self._above_since is None:
                self._above_since = t_s
        else:
            self._above_since = None
        if sigma < cfg.still_off_mps2:
            if self._below_since is None:
                self._below_since = t_s
        else:
            self._below_since = None
        if not self.walking and self._above_since is not None and t_s - self._above_since >= cfg.walk_hold_s:
            self.walking = True
            return True
        if (
            self.walking
            and self._below_since is not None
            and t_s - self._below_since >= cfg.still_hold_s
            and t_s - self._last_step_t >= cfg.still_hold_s
        ):
            self.walking = False
            return True
        return False
