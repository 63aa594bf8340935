"""Walking bouts (issue 19): handling the phone adds no steps and cannot lock the walk out."""

from __future__ import annotations

import math

import pytest
from pdr_synth import synth_walk

from runtime.pdr import detect_steps
from runtime.pdr.bouts import AttitudeWatch, BoutGate
from runtime.values import StepEvent

HANDLING = 35.0  # [s] of violent handling before the walk, as in the real logs


@pytest.mark.parametrize("seed, pause_s", [(1, 0.0), (3, 0.0), (2, 1.5)])
def test_violent_handling_before_a_walk_gives_the_walks_steps(seed, pause_s):
    """35 s peaking at 23 m/s^2, then a gentle hand-held walk (2.1 m/s^2 peak to valley): it used
    to teach the detector a range that kept the walk under its threshold (1 step of 108)."""
    segments = (("still", 2.0), ("handling", HANDLING)) + ((("still", pause_s),) if pause_s else ()) \
        + (("walk", 60.0), ("still", 2.0))
    walk = synth_walk(seed, segments=segments, step_m=0.6, handling_peak_mps2=23.0)
    steps = detect_steps(walk.samples)
    truth = len(walk.step_times)
    assert abs(len(steps) - truth) <= 0.02 * truth, (len(steps), truth)
    t_walk = 2.0 + HANDLING + pause_s
    assert sum(1 for s in steps if s.t_s < t_walk) <= 2  # at most the pick-up itself


def _cand(t, period):
    return StepEvent(t_s=t, a_max=1.0, a_min=-1.0, u2=math.sqrt(math.sqrt(2.0)), period_s=period)


def test_gate_counts_a_calm_start_at_once_and_an_irregular_burst_never():
    gate = BoutGate()
    assert len(gate.offer(_cand(1.0, math.nan), 2.0, calm_t=0.5)) == 1  # walked off from standing
    out = [gate.offer(_cand(t, 0.4), a, calm_t=0.5) for t, a in
           ((1.3, 9.0), (2.4, 2.0), (2.7, 15.0), (3.9, 3.0), (4.3, 20.0), (5.6, 2.5), (5.9, 12.0))]
    assert sum(len(o) for o in out) <= 1  # the rhythm broke at once: handling


def test_gate_releases_a_rhythmic_walk_out_of_motion_with_its_own_times():
    gate = BoutGate()
    times = [10.0 + 0.55 * k for k in range(8)]
    released = [ev for t in times for ev, _ in gate.offer(_cand(t, 0.55), 2.0 + 0.3 * (t % 2), calm_t=0.0)]
    assert [ev.t_s for ev in released] == times  # the waiting steps come out whole, in order


def test_gate_refuses_while_the_phone_turns_over():
    gate = BoutGate()
    assert gate.offer(_cand(1.0, math.nan), 2.0, calm_t=0.9, handled=True) == ()
    assert not gate.in_bout


def test_attitude_watch_sees_a_turn_over_not_a_sway():
    watch = AttitudeWatch(turn_deg=30.0, window_s=0.5)
    for k in range(200):  # a 10 deg sway at 1.8 Hz: walking
        a = math.radians(10.0) * math.sin(2 * math.pi * 1.8 * k / 100)
        watch.update(k / 100, (0.0, math.sin(a), math.cos(a)))
        assert not watch.handled(k / 100)
    for k in range(50):  # turned over in half a second
        a = math.pi * k / 50
        watch.update(2.0 + k / 100, (0.0, math.sin(a), math.cos(a)))
    assert watch.handled(2.5)


def test_waiting_candidates_are_forgotten_when_the_phone_is_calm_and_the_next_walk_starts_at_once():
    """Four steps out of motion (a phone just turned in the hand), then standing: they never started
    a bout, and they must not keep the next walk-off from starting one at once (the diagonal-grip
    fault froze the track 3-5 m behind for 10 s with a 0.3 m sigma, and the hall's prompt came late)."""
    gate = BoutGate()
    times = [22.2, 22.72, 23.28, 23.85]
    assert all(gate.offer(_cand(t, 0.55), a, calm_t=20.0) == () for t, a in zip(times, (1.2, 1.7, 1.6, 1.2)))
    assert gate.on_calm(24.6) == () and gate.waiting == 0
    assert len(gate.offer(_cand(25.5, 1.65), 1.3, calm_t=24.8)) == 1 and gate.in_bout  # 0.7 s after calm


def test_a_burst_that_does_not_walk_is_forgotten_when_the_phone_is_calm():
    gate = BoutGate()
    for t, a in ((1.3, 9.0), (1.6, 2.0), (2.7, 15.0), (3.0, 3.0)):  # irregular: handling
        gate.offer(_cand(t, 0.4), a, calm_t=0.0)
    assert gate.on_calm(4.0) == () and gate.waiting == 0


def test_stale_waiting_candidates_do_not_keep_a_calm_start_from_happening():
    """Candidates left waiting before a stand are older than the bout gap: the first step after the
    stand starts a bout at once, as any walk-off from standing does."""
    gate = BoutGate()
    gate.offer(_cand(5.0, 0.5), 2.0, calm_t=0.0)
    gate.offer(_cand(5.3, 0.3), 9.0, calm_t=0.0)  # waiting, not walking
    assert gate.waiting == 2
    assert len(gate.offer(_cand(12.0, 6.7), 2.0, calm_t=11.2)) == 1 and gate.in_bout
