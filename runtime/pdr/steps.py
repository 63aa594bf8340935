"""Step detection from the vertical acceleration: peaks, valleys, zero crossings, adaptive thresholds.

Input is the vertical acceleration ``a_v`` (gravity removed, + up; see :mod:`runtime.pdr.gravity`),
smoothed by two cascaded first-order low-passes (cut-off ``smooth_hz``; together about -12 dB/oct,
group delay ~ 1/(pi f_c))::

    s1 += alpha (a_v - s1),  s2 += alpha (s1 - s2),   alpha = dt / (1/(2 pi f_c) + dt)

Each step of a hand-held phone gives one up-down cycle of ``s2``: a maximum ``a_max > 0`` at heel
strike, then a minimum ``a_min < 0``. A two-phase state machine finds them:

1. *seek peak*: track the running maximum; it is confirmed once the signal falls ``hyst`` below it,
   and the peak must be above ``+peak_thr`` (so the signal crossed zero upwards before it);
2. *seek valley*: track the running minimum (a higher maximum met first replaces the peak); it is
   confirmed once the signal rises ``hyst`` above it, below ``-peak_thr`` (a downward zero crossing
   lies between peak and valley).

The pair is a step *candidate* when ``a_max - a_min >= amp_thr`` and at least ``min_interval``
passed since the previous candidate; a valley that comes too early keeps the peak and waits for a
later, deeper valley (a pocketed phone sees a double-humped cycle on the leg without the phone).
A candidate counts as a step only inside a walking bout (:mod:`runtime.pdr.bouts`: a calm phone
that starts walking, or candidates of a steady rhythm), so handling the phone adds no steps.

The thresholds adapt to the walker from robust statistics over a window: with ``A`` the median
range and ``P`` the median period of the counted steps of the last ``stats_window_s`` seconds
(at most ``stats_steps`` of them; with one step, its mean with the prior; with none, the config's
priors)::

    amp_thr = max(min_amp, k_amp A),  peak_thr = max(min_peak, k_peak A / 2),  hyst = k_hyst A / 2
    min_interval = clip(k_interval P, min_period, max_refractory)

The thresholds therefore come back down by themselves: steps leave the window with time, so a
burst of violent motion (which, not being walking, is not learnt either) cannot lock the walk
that follows out for minutes, as an exponential mean that only accepted steps could lower did.
They also come down when the walker stops: once no step was counted for the bout gap
(:meth:`runtime.pdr.bouts.BoutGate.gap_s`), the walk before the stop counts as one step, of its
median range, beside the steps counted since (with none, the one-step rule above: half way back to
the prior), as long as its steps are in the window; a stop never raises the thresholds (the
smaller of that and the window's own median is used). A walk-off is gentle
(its first steps a fifth of the cruise's range on real mall walks, with the phone in hand, never
calm, after a 2.3 s stand): under the cruise's ten steps, with a threshold of 2.5 m/s^2, a 3.6 m
leg walked in 4 s counted none.

Detection runs on the smoothed ``s2``, whose amplitude the two low-passes shrink (by ~25% at a
1.8 Hz cadence); ``a_max`` and ``a_min`` reported with the step are therefore the extremes, since
the previous valley confirmation, of a lighter one-stage low-pass (``extremes_hz``) that keeps the
true range and only removes sensor noise, so that Weinberg's ``beta`` keeps its usual meaning.

The step is emitted when its valley is confirmed (a latency of about a quarter stride); its time is
that detection time, so events stay in stream order. The Weinberg input is
``u2 = (a_max - a_min) ** 0.25`` (:mod:`runtime.pdr.weinberg`).
"""

from __future__ import annotations

import math
import statistics
from collections import deque
from dataclasses import dataclass, field

from runtime.pdr.bouts import BoutConfig, BoutGate
from runtime.pdr.weinberg import weinberg_u2
from runtime.values import StepEvent

__all__ = ["StepConfig", "StepDetector"]

_NONE: tuple[()] = ()  # what update returns for a sample that counted no step


@dataclass(frozen=True, slots=True)
class StepConfig:
    """Parameters of the step detector (priors for the adaptive thresholds).

    Attributes:
        smooth_hz: low-pass cut-off of the vertical acceleration used for detection [Hz].
        extremes_hz: cut-off of the lighter low-pass whose extremes give a_max, a_min [Hz].
        prior_amp_mps2: initial guess of a step's peak-to-valley range [m/s^2].
        prior_period_s: initial guess of the step period [s].
        min_amp_mps2: smallest peak-to-valley range that can be a step [m/s^2].
        min_peak_mps2: smallest |peak| / |valley| around zero [m/s^2].
        k_amp, k_peak, k_hyst: fractions of the learnt amplitude for the thresholds [-].
        k_interval: fraction of the learnt period below which a second step is refused [-].
        min_period_s, max_period_s: plausible step periods [s] (0.25 s = 4 steps/s running).
        max_refractory_s: upper bound of ``min_interval`` [s]; without it, a detector that once
            locked on strides (a phone in a trouser pocket sees one leg) would refuse every
            other step forever.
        stats_window_s: the thresholds' statistics cover the counted steps this recent [s].
        stats_steps: and at most this many of them [-].
        bouts: the walking-bout gate's parameters.
    """

    smooth_hz: float = 3.0
    extremes_hz: float = 20.0
    prior_amp_mps2: float = 3.0
    prior_period_s: float = 0.55
    min_amp_mps2: float = 0.5
    min_peak_mps2: float = 0.15
    k_amp: float = 0.2
    k_peak: float = 0.1
    k_hyst: float = 0.15
    k_interval: float = 0.6
    min_period_s: float = 0.25
    max_period_s: float = 2.0
    max_refractory_s: float = 0.4
    stats_window_s: float = 10.0
    stats_steps: int = 10
    bouts: BoutConfig = field(default_factory=BoutConfig)


def _learnt_from(values: list[float], prior: float) -> float:
    """A learnt range or period from the counted steps' ones: their median; with one, its mean with
    the prior; with none, the prior."""
    return statistics.median(values) if len(values) > 1 else (values[0] + prior) / 2.0 if values else prior


class StepDetector:
    """Streaming peak/valley step detector over the vertical acceleration."""

    def __init__(self, config: StepConfig | None = None) -> None:
        self.config = config or StepConfig()
        cfg = self.config
        self.amp_mps2 = cfg.prior_amp_mps2
        self.period_s = cfg.prior_period_s
        self.n_steps = 0
        self.gate = BoutGate(cfg.bouts)
        self._stats: deque[tuple[float, float, float]] = deque(maxlen=cfg.stats_steps)  # (t, amp, period)
        self._stats_expire_t = math.inf  # [s] when the oldest counted step leaves the window, or a stop counts
        self._stop_t = -math.inf  # [s] the last step before the walker stopped (while still in the window)
        self._calm_t = -math.inf  # [s] when the phone was last calm
        self._thr: tuple[float, float, float, float] | None = None
        self._s1 = self._s2 = self._fast = 0.0
        self._last_step_t = -math.inf
        self._smooth_tau_s = 1.0 / (2.0 * math.pi * cfg.smooth_hz)  # [s] time constants of the low-passes,
        self._extremes_tau_s = 1.0 / (2.0 * math.pi * cfg.extremes_hz)  # [s] computed once, not per sample
        self.reset_phase()

    def reset_phase(self) -> None:
        """Forget a half-seen step (after a gap in the stream); learnt thresholds are kept."""
        self._seek_peak = True
        self._max = -math.inf
        self._max_t = -math.inf
        self._min = math.inf
        self._win_max, self._win_min = -math.inf, math.inf
        if hasattr(self, "gate"):
            self.gate.discard_pending()

    @property
    def smoothed_mps2(self) -> float:
        """The current smoothed vertical acceleration [m/s^2]."""
        return self._s2

    def _thresholds(self) -> tuple[float, float, float, float]:
        """(amp_thr, peak_thr, hyst, min_interval), recomputed only when the statistics changed."""
        if self._thr is None:
            self._thr = self._compute_thresholds()
        return self._thr

    def _compute_thresholds(self) -> tuple[float, float, float, float]:
        cfg = self.config
        a = self.amp_mps2
        amp_thr = max(cfg.min_amp_mps2, cfg.k_amp * a)
        peak_thr = max(cfg.min_peak_mps2, cfg.k_peak * a / 2.0)
        hyst = max(0.05, cfg.k_hyst * a / 2.0)
        min_interval = min(max(cfg.k_interval * self.period_s, cfg.min_period_s), cfg.max_refractory_s)
        return amp_thr, peak_thr, hyst, min_interval

    def shift_times(self, delta_s: float) -> None:
        """The clock was set back by ``-delta_s``: move the remembered step and peak times with it."""
        self._last_step_t += delta_s
        self._max_t += delta_s
        self._calm_t += delta_s
        self._stop_t += delta_s
        self._stats = deque(((t + delta_s, a, p) for t, a, p in self._stats), maxlen=self._stats.maxlen)
        self._stats_expire_t += delta_s
        self.gate.shift_times(delta_s)

    def _learnt(self, t_s: float) -> None:
        """Drop the counted steps that left the window; set ``amp_mps2``, ``period_s`` from the rest."""
        cfg = self.config
        stats = self._stats
        while stats and stats[0][0] < t_s - cfg.stats_window_s:
            stats.popleft()
        stop_s = self.gate.gap_s()
        if stats and t_s - stats[-1][0] > stop_s:
            self._stop_t = stats[-1][0]  # the walker stopped after this step
        if not stats or stats[0][0] > self._stop_t:
            self._stop_t = -math.inf  # the steps before the stop left the window
        # learnt again when the oldest step leaves the window, and when the walker has stopped for the
        # bout gap after the last step (unless that stop is already counted)
        if not stats:
            self._stats_expire_t = math.inf
        elif self._stop_t == stats[-1][0]:
            self._stats_expire_t = stats[0][0] + cfg.stats_window_s
        else:
            self._stats_expire_t = min(stats[0][0] + cfg.stats_window_s, stats[-1][0] + stop_s)
        amps = [a for _, a, _ in stats]
        periods = [p for _, _, p in stats if p <= cfg.max_period_s]
        self.amp_mps2 = _learnt_from(amps, cfg.prior_amp_mps2)
        if math.isfinite(self._stop_t):  # the walk before the stop counts as one step, of its median range
            before = [a for t, a, _ in stats if t <= self._stop_t]
            after = [a for t, a, _ in stats if t > self._stop_t]
            self.amp_mps2 = min(self.amp_mps2, _learnt_from([statistics.median(before), *after], cfg.prior_amp_mps2))
        self.period_s = _learnt_from(periods, cfg.prior_period_s)
        self._thr = None

    def update(self, t_s: float, a_v_mps2: float, dt_s: float, calm: bool = False, handled: bool = False
               ) -> tuple[StepEvent, ...]:
        """Feed one vertical acceleration sample (``calm``: the activity classifier sees a still
        phone now; ``handled``: the phone is being turned over); returns the steps counted now
        (usually none; several when a bout starts out of motion or a short walk ends standing, see
        :mod:`runtime.pdr.bouts`)."""
        if calm:
            self._calm_t = t_s
            if self.gate.waiting:
                released = self._counted(self.gate.on_calm(t_s), t_s)
                return released + self._advance(t_s, a_v_mps2, dt_s, handled)
        return self._advance(t_s, a_v_mps2, dt_s, handled)

    def _advance(self, t_s: float, a_v_mps2: float, dt_s: float, handled: bool) -> tuple[StepEvent, ...]:
        """The detector's state machine over one sample (see :meth:`update`)."""
        if t_s > self._stats_expire_t:
            self._learnt(t_s)
        alpha = dt_s / (self._smooth_tau_s + dt_s)
        s1 = self._s1 + alpha * (a_v_mps2 - self._s1)
        s = self._s2 + alpha * (s1 - self._s2)
        self._s1, self._s2 = s1, s
        beta = dt_s / (self._extremes_tau_s + dt_s)
        fast = self._fast = self._fast + beta * (a_v_mps2 - self._fast)
        if fast > self._win_max:
            self._win_max = fast
        if fast < self._win_min:
            self._win_min = fast
        thr = self._thr or self._thresholds()  # (the cached thresholds without a call, at 100 Hz)
        peak_thr, hyst = thr[1], thr[2]
        if self._seek_peak:
            if s > self._max:
                self._max, self._max_t = s, t_s
            if self._max > peak_thr and s < self._max - hyst:
                self._seek_peak = False
                self._min = s
            return _NONE
        if s > self._max:  # a higher peak before any valley: it replaces the first one
            self._max, self._max_t, self._min = s, t_s, s
            return _NONE
        if s < self._min:
            self._min = s
        if self._min < -peak_thr and s > self._min + hyst:
            if t_s - self._last_step_t < thr[3]:
                self._min = s  # too early: keep the peak and wait for a later, deeper valley
                return _NONE
            steps = self._candidate(t_s, self._max - self._min, self._win_max, self._win_min, handled)
            self._win_max, self._win_min = -math.inf, math.inf
            self._seek_peak = True
            self._max, self._max_t = s, t_s
            return steps
        return _NONE

    def _candidate(self, t_s: float, amp: float, a_max: float, a_min: float, handled: bool
                   ) -> tuple[StepEvent, ...]:
        """A peak/valley pair of detection range ``amp``: the steps the bout gate counts now."""
        if amp < self._thresholds()[0]:
            return _NONE
        period = t_s - self._last_step_t
        self._last_step_t = t_s
        period_out = period if math.isfinite(period) else math.nan
        step = StepEvent(t_s=t_s, a_max=a_max, a_min=a_min, u2=weinberg_u2(a_max, a_min), period_s=period_out)
        return self._counted(self.gate.offer(step, amp, self._calm_t, handled), t_s)

    def _counted(self, counted: tuple[tuple[StepEvent, float], ...], t_s: float) -> tuple[StepEvent, ...]:
        """The steps the gate counted now: learnt from, then returned."""
        if not counted:
            return _NONE
        for ev, ev_amp in counted:
            self._stats.append((ev.t_s, ev_amp, ev.period_s))
        self.n_steps += len(counted)
        self._learnt(t_s)
        return tuple(ev for ev, _ in counted)
