"""Hesitant walking (issue 19): a walker who pauses for a moment, or stands and walks off gently,
keeps the steps taken around the pause.

Found on real mall walks (Indoor Location Competition): the walker stops at each waypoint to mark
it, with the phone in hand (never calm), and walks on. The gate ended the bout at a 1.3 s pause and
waited for five new steps of rhythm; after a 2.3 s stand the first steps of the walk-off, a fifth
of the cruising range, stayed under a threshold learnt from the cruise. A 3.6 m leg walked in
4 s was counted as standing.
"""

from __future__ import annotations

import math

from runtime.pdr.bouts import BoutGate
from runtime.pdr.steps import StepDetector
from runtime.values import StepEvent

RATE_HZ = 100.0


def _cand(t: float) -> StepEvent:
    return StepEvent(t_s=t, a_max=1.0, a_min=-1.0, u2=math.sqrt(math.sqrt(2.0)), period_s=math.nan)


def _offer_all(gate: BoutGate, run: list[tuple[float, float]]) -> list[float]:
    return [ev.t_s for t, a in run for ev, _ in gate.offer(_cand(t), a, calm_t=-math.inf)]


def test_a_pause_within_a_bout_keeps_the_bout():
    """Walking at 0.6 s a step, a 1.3 s pause, then a quick step and the old pace again: every
    candidate counts. The old keep rule saw strides 1.7 s against 0.9 s across the pause, ended
    the bout and lost the walk-on until five new steps had the rhythm."""
    gate = BoutGate()
    walk = [10.0 + 0.6 * k for k in range(8)]  # started out of motion: released at the fifth
    after = [walk[-1] + 1.3, walk[-1] + 1.7, walk[-1] + 2.2, walk[-1] + 2.8, walk[-1] + 3.3, walk[-1] + 3.8]
    run = [(t, 6.0 + (k % 2)) for k, t in enumerate(walk)] + [(t, 4.0 + (k % 2)) for k, t in enumerate(after)]
    assert _offer_all(gate, run) == walk + after
    assert gate.in_bout and gate.bouts == 1


def test_a_pause_followed_by_no_rhythm_still_ends_the_bout():
    """The pause is forgiven only when the steps on either side of it keep a rhythm: after it, a
    phone shaken in the hand (periods 0.3-1.2 s, ranges 1-14 m/s^2) is not walking."""
    gate = BoutGate()
    walk = [10.0 + 0.6 * k for k in range(8)]
    t0 = walk[-1] + 1.4
    shaken = [t0, t0 + 0.3, t0 + 1.5, t0 + 1.8, t0 + 3.0, t0 + 3.3, t0 + 4.5]
    run = [(t, 6.0) for t in walk] + [(t, a) for t, a in zip(shaken, (5.0, 14.0, 1.2, 13.0, 1.0, 14.0, 1.1))]
    counted = _offer_all(gate, run)
    assert counted[:len(walk)] == walk
    assert len(counted) - len(walk) <= 2  # at most the pause's own step and one more, then the bout ends
    assert not gate.in_bout


def _cycles(ranges_periods: list[tuple[float, float]], t0: float) -> tuple[list[float], list[float], float]:
    """Samples of a vertical acceleration with one sine cycle per step of the given (range, period)
    (positive half first, as at heel strike); returns the samples, the step end times and the end."""
    out, ends, t = [], [], t0
    for rng, period in ranges_periods:
        n = int(round(period * RATE_HZ))
        out += [0.5 * rng * math.sin(2 * math.pi * k / n) for k in range(n)]
        t += n / RATE_HZ
        ends.append(t)
    return out, ends, t


def test_a_gentle_walk_off_after_a_stand_in_hand_counts_its_first_steps():
    """Cruising at 12 m/s^2 peak to valley, a 2.4 s stand with the phone held (a slight sway, never
    calm), then a walk-off whose first two steps have a sixth of the cruising range. They count:
    after a stand longer than the bout gap, the cruise's steps weigh as one in the thresholds'
    statistics (the old detector kept its ten, with a threshold of 2.5 m/s^2, and the walk-off's
    first steps were never candidates)."""
    cruise = [(12.0 + 0.8 * (k % 3), 0.56) for k in range(12)]
    walk_off = [(2.0, 0.62), (1.9, 0.66), (3.0, 0.6), (4.4, 0.56), (5.0, 0.56)] + [(9.0, 0.56)] * 8
    a1, ends1, t = _cycles(cruise, 0.0)
    n_stand = int(2.4 * RATE_HZ)
    stand = [0.12 * math.sin(2 * math.pi * 0.8 * k / RATE_HZ) for k in range(n_stand)]
    a2, ends2, _ = _cycles(walk_off, t + n_stand / RATE_HZ)
    det, times = StepDetector(), []
    dt = 1.0 / RATE_HZ
    for k, a in enumerate(a1 + stand + a2):
        times += [ev.t_s for ev in det.update(k * dt, a, dt)]
    first_off = ends2[0] - walk_off[0][1]
    off = [t for t in times if t > first_off]
    assert len(off) == len(walk_off) - 1 or len(off) == len(walk_off), (len(off), len(walk_off))
    assert off[0] < ends2[1], "the walk-off's first step was not counted"  # it is reported within its next step
    assert sum(1 for t in times if ends1[-1] + 0.4 < t <= first_off) == 0  # nothing counted while standing
