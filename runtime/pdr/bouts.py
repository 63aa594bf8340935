"""Walking bouts: step candidates are counted only while the user walks, not while the phone is handled.

The peak/valley detector (:mod:`runtime.pdr.steps`) finds every up-down cycle big enough to be a
step. Picking the phone up, putting it in a pocket or shaking it makes such cycles too (real logs
start with 35 s of handling peaking at 23 m/s^2). Walking differs by its *rhythm*: cycles of a
steady period and similar size. The gate keeps a candidate only inside a walking bout:

* **Calm start.** A candidate that comes less than ``calm_lead_s`` after the phone was last calm
  (the activity classifier's sigma below its still threshold) starts a bout at once: someone who
  stood still and walks off (the paper's use) loses no step and gets it without delay.
* **Walk-off start.** A walk-off can be slower than that: after a turn on the spot, or cautiously,
  the first one or two steps are short and slow, under the amplitude threshold, and the first
  candidate comes 2-2.6 s after the phone stopped being calm (the one-hour soak: every walk-off
  after its 180 deg turnarounds). Candidates waiting since the phone was calm, the first less than
  ``walkoff_lead_s`` (the calm lead plus one slowest step period) after it, start a bout as soon
  as ``walkoff_steps`` of them walk from that first one on: periods within
  ``min_period_s..max_period_s``, strides at most ``max_period_ratio`` apart, ranges at most
  ``keep_amp_ratio`` apart (a walk-off's first step is smaller than the ones after it). They are
  released together with their own times. Further from a calm phone, or when the run since the calm
  does not walk from its first candidate (a turn's wobble, handling), the rhythm start below
  decides, with more candidates.
* **Rhythm start.** Otherwise candidates wait: the last ``confirm_steps`` of them start a bout when
  their rhythm is walking: each period within ``min_period_s..max_period_s``, the strides (two
  steps, ``t[i] - t[i-2]``: a phone in a trouser pocket or a swinging hand alternates long and
  short steps, but its strides stay steady) at most ``max_period_ratio`` apart (longest over
  shortest), and the ranges similar (largest over smallest at most ``max_amp_ratio``). The
  waiting steps are then released together, with their own times, so a walk resumed out of
  handling is counted whole, a few steps late. (Releasing also the earlier waiting ones that went
  on the same rhythm under the bounds that keep a bout was tried, for walkers who hesitate: the
  one-hour soak then counted the steps of turns on the spot as walked, ran 1.9-2.3 m ahead after
  stops with turns and re-routed three times.)
* **First step of a bout.** Its ``period_s`` is the time since the last *counted* step (NaN when
  there was none), as :class:`runtime.values.StepEvent` says, not since a candidate that was
  forgotten: the tracker tells a walk-off after standing by it (it measures the start-up walk
  with the flow and does not walk the turn made on the spot as a curve).
* **Stale and calm.** Waiting candidates older than the bout gap cannot be part of a rhythm with
  a new one, and candidates still waiting when the phone becomes calm never will be: both are
  forgotten, so that they no longer keep the calm start of the next walk from happening. (Counting
  a waiting run that walked when the phone goes calm was tried: a turn on the spot gives such a
  run too, and the one-hour soak then put the track 1.9-2.3 m ahead after stops with turns and
  re-routed three times.)
* **Handling.** While the phone turns over (:class:`AttitudeWatch`: the gravity direction moved by
  more than ``turn_deg`` (30) within the last ``turn_window_s`` (0.5 s); in one second walking
  moves it by 1.5-3 deg (median of the Oxford files, every position), 7-26 deg at the 99th
  percentile (pockets, bag), while a phone picked up, turned or put away turns by far more), a
  candidate never counts: the bout ends and the waiting candidates are forgotten.
* **In a bout** a candidate counts while the rhythm holds, judged more loosely than at the start
  (turns and hesitations change the pace): over the bout's last ``confirm_steps`` candidates the
  longest stride is at most ``keep_period_ratio`` times the shortest, the largest range at most
  ``keep_amp_ratio`` times the smallest, and the candidate's range at most ``max_jolt_ratio``
  times the bout's median. Otherwise the bout ends and the candidate waits as above: a phone
  picked up from a table starts a bout at once but ends it within a step or two. A bout also
  ends after ``max(bout_gap_s, gap_periods * period)`` without a candidate.
* **A hesitation** does not end a bout: a walker stops for a moment (a door, a sign, a waypoint
  marked on the phone in real mall walks: pauses of 1.3-1.5 s among 0.5-0.6 s steps) and walks
  on, often with one quick step. The strides across the pause break the rhythm above, so it is
  judged again without them: over the bout's last ``confirm_steps + 2`` candidates, the longest
  period is taken for the pause and the strides that do not span it (at least two) must keep the
  ``keep_period_ratio``, the ranges ``keep_amp_ratio``. Ending the bout there lost the walk-on
  until five new steps had the rhythm (a 3.4 m leg walked in 3.4 s counted 2 steps of 5).
"""

from __future__ import annotations

import dataclasses
import itertools
import math
import statistics
from collections import deque
from dataclasses import dataclass

from runtime.values import StepEvent

__all__ = ["BoutConfig", "BoutGate", "AttitudeWatch"]

_NONE: tuple[()] = ()


@dataclass(frozen=True, slots=True)
class BoutConfig:
    """Parameters of the walking-bout gate.

    Attributes:
        calm_lead_s: a candidate this soon after a calm phone starts a bout at once [s].
        walkoff_lead_s: candidates from one this soon after a calm phone on start a bout once
            ``walkoff_steps`` of them walk [s].
        walkoff_steps: walking candidates that start a bout from a calm phone's walk-off [-].
        confirm_steps: candidates whose rhythm starts a bout out of motion [-].
        min_period_s, max_period_s: step periods that can be walking [s].
        max_period_ratio: longest / shortest stride among the confirming candidates [-].
        max_amp_ratio: largest / smallest range among the confirming candidates [-].
        keep_period_ratio, keep_amp_ratio: the same bounds over the last candidates of a bout [-].
        max_jolt_ratio: a candidate this many times the bout's median range ends the bout [-].
        bout_gap_s, gap_periods: a bout ends after max(bout_gap_s, gap_periods * period) [s].
        amp_memory: ranges of the bout's last steps kept for its median [-].
        turn_deg, turn_window_s: the phone is handled while gravity's direction in the device
            turns by more than ``turn_deg`` within ``turn_window_s`` [deg], [s].
    """

    calm_lead_s: float = 1.5
    walkoff_lead_s: float = 3.0  # calm_lead_s + max_period_s: one more (slowest) step under the threshold
    walkoff_steps: int = 3
    confirm_steps: int = 5
    min_period_s: float = 0.25
    max_period_s: float = 1.5
    max_period_ratio: float = 1.4
    max_amp_ratio: float = 4.0
    keep_period_ratio: float = 1.8
    keep_amp_ratio: float = 6.0
    max_jolt_ratio: float = 4.0
    bout_gap_s: float = 2.0
    gap_periods: float = 3.0
    amp_memory: int = 8
    turn_deg: float = 30.0
    turn_window_s: float = 0.5


class BoutGate:
    """Streaming gate: ``offer(step, amp, calm_t)`` returns the (step, range) pairs to count now."""

    def __init__(self, config: BoutConfig | None = None) -> None:
        self.config = config or BoutConfig()
        self.in_bout = False
        self.bouts = 0
        self.refused = 0  # candidates never counted (handling)
        self._last_t = -math.inf
        self._period_s = 0.55
        self._amps: deque[float] = deque(maxlen=self.config.amp_memory)
        self._recent: deque[tuple[float, float]] = deque(maxlen=self.config.confirm_steps + 1)  # (t, amp) in the bout
        self._pending: deque[tuple[StepEvent, float]] = deque()
        self._walkoff = False  # the waiting candidates are a calm phone's walk-off, from its first one
        self._first = False  # the next counted step is a bout's first

    def shift_times(self, delta_s: float) -> None:
        """The clock was set back by ``-delta_s``: forget the waiting candidates, move the last time."""
        self.refused += len(self._pending)
        self._pending.clear()
        self._last_t += delta_s

    def offer(self, step: StepEvent, amp: float, calm_t: float, handled: bool = False
              ) -> tuple[tuple[StepEvent, float], ...]:
        """A step candidate of range ``amp`` [m/s^2]; ``calm_t`` is when the phone was last calm [s];
        ``handled``: the phone is being turned over now (see :class:`AttitudeWatch`)."""
        cfg = self.config
        t = step.t_s
        if handled:
            self.in_bout = False
            self.discard_pending()
            self.refused += 1
            return ()
        gap_s = self.gap_s()
        if self.in_bout and t - self._last_t > gap_s:
            self.in_bout = False
        if self._pending and t - self._pending[-1][0].t_s > gap_s:
            self.discard_pending()  # stale: a rhythm with this candidate is impossible
        if self.in_bout:
            if self._keeps_rhythm(t, amp):
                return (self._count(step, amp),)
            self.in_bout = False  # a jolt or a broken rhythm: handling, not walking
        elif not self._pending and t - calm_t <= cfg.calm_lead_s:
            self._start()
            return (self._count(step, amp),)
        return self._wait(step, amp, t - calm_t <= cfg.walkoff_lead_s)

    def gap_s(self) -> float:
        """A bout ends after this long without a candidate [s]."""
        return max(self.config.bout_gap_s, self.config.gap_periods * self._period_s)

    def _start(self) -> None:
        self.in_bout = True
        self.bouts += 1
        self._first = True
        self._amps.clear()
        self._recent.clear()

    def _keeps_rhythm(self, t: float, amp: float) -> bool:
        """The candidate at ``t`` of range ``amp`` goes on the bout's rhythm."""
        cfg = self.config
        if amp > cfg.max_jolt_ratio * statistics.median(self._amps):
            return False
        items = [*self._recent, (t, amp)]
        if _rhythmic(items[-cfg.confirm_steps:], cfg.min_period_s, math.inf, cfg.keep_period_ratio, cfg.keep_amp_ratio):
            return True
        return _hesitated(items, cfg.min_period_s, cfg.keep_period_ratio, cfg.keep_amp_ratio)

    def _count(self, step: StepEvent, amp: float) -> tuple[StepEvent, float]:
        if self._first:  # the time since the last counted step, not since a forgotten candidate
            self._first = False
            since = step.t_s - self._last_t
            step = dataclasses.replace(step, period_s=since if math.isfinite(since) else math.nan)
        if math.isfinite(step.period_s) and step.period_s <= self.config.max_period_s:
            self._period_s = step.period_s
        self._last_t = step.t_s
        self._amps.append(amp)
        self._recent.append((step.t_s, amp))
        return step, amp

    def _wait(self, step: StepEvent, amp: float, near_calm: bool) -> tuple[tuple[StepEvent, float], ...]:
        """Queue the candidate; when the walk-off since a calm phone walks, or the last
        ``confirm_steps`` do, start a bout and release the run."""
        cfg = self.config
        pending = self._pending
        if not pending:
            self._walkoff = near_calm
        pending.append((step, amp))
        if len(pending) > cfg.confirm_steps:
            pending.popleft()
            self.refused += 1
            self._walkoff = False  # its first candidate is gone
        if self._walkoff and len(pending) >= cfg.walkoff_steps:
            items = [(s.t_s, a) for s, a in pending]
            if _rhythmic(items, cfg.min_period_s, cfg.max_period_s, cfg.max_period_ratio, cfg.keep_amp_ratio):
                return self._release(len(pending))
        if len(pending) < cfg.confirm_steps or not self._walks(len(pending) - cfg.confirm_steps, cfg.confirm_steps):
            return _NONE
        return self._release(cfg.confirm_steps)

    def on_calm(self, t_s: float) -> tuple[tuple[StepEvent, float], ...]:
        """The phone is calm at ``t_s``: the waiting candidates will never start a bout; forgotten
        (see the module docstring, Stale and calm). Returns the steps counted now: none."""
        self.discard_pending()
        return _NONE

    @property
    def waiting(self) -> int:
        """Candidates waiting for a rhythm."""
        return len(self._pending)

    def _walks(self, start: int, n: int) -> bool:
        """The ``n`` waiting candidates from index ``start`` have a walking rhythm (the bounds that start a bout)."""
        cfg = self.config
        items = [(s.t_s, a) for s, a in itertools.islice(self._pending, start, start + n)]
        return _rhythmic(items, cfg.min_period_s, cfg.max_period_s, cfg.max_period_ratio, cfg.max_amp_ratio)

    def _release(self, n: int) -> tuple[tuple[StepEvent, float], ...]:
        """Start a bout with the last ``n`` waiting candidates (they walk); any before them are forgotten."""
        start = len(self._pending) - n
        self.refused += start
        run = list(itertools.islice(self._pending, start, None))
        self._pending.clear()
        self._start()
        return tuple(self._count(s, a) for s, a in run)

    def discard_pending(self) -> None:
        """Forget the waiting candidates (a gap in the stream broke their rhythm)."""
        self.refused += len(self._pending)
        self._pending.clear()


def _rhythmic(items: list[tuple[float, float]], min_period_s: float, max_period_s: float, stride_ratio: float,
              amp_ratio: float) -> bool:
    """``(t, range)`` candidates walk: step periods in bounds, strides (two steps: a phone on one
    leg or in a swinging hand alternates long and short steps) steady, ranges alike."""
    times = [t for t, _ in items]
    periods = [b - a for a, b in zip(times, times[1:])]
    if periods and not (min(periods) >= min_period_s and max(periods) <= max_period_s):
        return False
    strides = [b - a for a, b in zip(times, times[2:])]
    if len(strides) > 1 and max(strides) > stride_ratio * min(strides):
        return False
    amps = [a for _, a in items]
    return max(amps) <= amp_ratio * min(amps)


def _hesitated(items: list[tuple[float, float]], min_period_s: float, stride_ratio: float, amp_ratio: float) -> bool:
    """A bout's ``(t, range)`` candidates walk but for one hesitation: the longest period is a
    pause (a walker stops for a moment at a door, a sign, a waypoint, and walks on) and the strides
    that do not span it are steady (at least two of them), ranges alike. ``items`` are the bout's
    last ``confirm_steps + 2`` candidates: the two strides across the pause are left out, two more
    before it are looked at."""
    times = [t for t, _ in items]
    periods = [b - a for a, b in zip(times, times[1:])]
    if not periods or min(periods) < min_period_s:
        return False
    k = periods.index(max(periods))  # strides k-1 and k span it
    strides = [b - a for i, (a, b) in enumerate(zip(times, times[2:])) if i not in (k - 1, k)]
    if len(strides) < 2 or max(strides) > stride_ratio * min(strides):
        return False
    amps = [a for _, a in items]
    return max(amps) <= amp_ratio * min(amps)


class AttitudeWatch:
    """Is the phone being turned over? The angle gravity's direction moved within a window.

    ``update(t, up)`` takes the unit "up" vector of the gravity estimate (device frame) and keeps
    one every ``window_s / 10``; the phone is *handled* while the angle between the newest and one
    about ``window_s`` old exceeds ``turn_deg``, and for half a window after.
    """

    def __init__(self, turn_deg: float = 30.0, window_s: float = 0.5) -> None:
        self.cos_limit = math.cos(math.radians(turn_deg))
        self.window_s = float(window_s)
        self._every_s = self.window_s / 10.0
        self._ups: deque[tuple[float, tuple[float, float, float]]] = deque()
        self._next_t = -math.inf
        self.handled_until = -math.inf

    def update(self, t_s: float, up: tuple[float, float, float]) -> None:
        """Feed the current "up" vector (cheap: most samples only compare a time)."""
        if t_s < self._next_t:
            return
        self._next_t = t_s + self._every_s
        ups = self._ups
        ups.append((t_s, up))
        while len(ups) > 1 and ups[1][0] <= t_s - self.window_s:
            ups.popleft()
        old = ups[0][1]
        if old[0] * up[0] + old[1] * up[1] + old[2] * up[2] < self.cos_limit:
            self.handled_until = t_s + 0.5 * self.window_s

    def handled(self, t_s: float) -> bool:
        """The phone turned over within the last window."""
        return t_s <= self.handled_until

    def reset(self) -> None:
        """Forget the history (a gap in the stream, a clock jump)."""
        self._ups.clear()
        self._next_t = -math.inf
        self.handled_until = -math.inf
