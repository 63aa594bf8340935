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
    """Four steps out of motion long after the phone was last calm (a phone just turned in the hand
    while walking), then standing: they never started a bout, and they must not keep the next
    walk-off from starting one at once (the diagonal-grip fault froze the track 3-5 m behind for
    10 s with a 0.3 m sigma, and the hall's prompt came late)."""
    gate = BoutGate()
    times = [22.2, 22.72, 23.28, 23.85]
    assert all(gate.offer(_cand(t, 0.55), a, calm_t=12.0) == () for t, a in zip(times, (1.2, 1.7, 1.6, 1.2)))
    assert gate.on_calm(24.6) == () and gate.waiting == 0
    assert len(gate.offer(_cand(25.5, 1.65), 1.3, calm_t=24.8)) == 1 and gate.in_bout  # 0.7 s after calm


def test_a_slow_walk_off_from_a_calm_phone_counts_from_its_first_candidate_by_the_third():
    """After a turn on the spot the first steps are short and slow: the first candidate comes 2.0 s
    after the phone was calm (the soak's walk-offs: 1.9-2.6 s), past the calm lead. The old gate
    waited for five candidates of rhythm, released them 2.7 s late and forgot the first one (the
    soak's track 1.8-2.2 m behind at the next marker). The walk-off's first three candidates walk:
    all of them count, released at the third, with their own times."""
    gate = BoutGate()
    run = [(2212.09, 0.72), (2212.63, 2.38), (2213.17, 2.50), (2213.73, 3.57), (2214.27, 2.95)]
    out = [gate.offer(_cand(t, 0.54), a, calm_t=2210.08) for t, a in run]
    assert out[0] == () and out[1] == ()
    assert [ev.t_s for ev, _ in out[2]] == [2212.09, 2212.63, 2213.17]
    assert [len(o) for o in out[3:]] == [1, 1] and gate.in_bout
    assert math.isnan(out[2][0][0].period_s)  # the bout's first step: no step counted before it


def test_a_walk_off_that_does_not_walk_from_its_first_candidate_waits_for_the_rhythm():
    """Near a calm phone, candidates that do not walk (a turn's wobble, handling: irregular times
    and sizes) start nothing; five later ones of a walking rhythm do, and only those count."""
    gate = BoutGate()
    wobble = [(11.9, 0.3), (12.1, 2.5), (12.9, 0.4)]
    walk = [13.5 + 0.55 * k for k in range(5)]
    out = [gate.offer(_cand(t, 0.5), a, calm_t=10.0) for t, a in wobble]
    out += [gate.offer(_cand(t, 0.55), 2.0 + 0.2 * (k % 2), calm_t=10.0) for k, t in enumerate(walk)]
    counted = [ev.t_s for o in out for ev, _ in o]
    assert counted == walk


def test_the_first_step_of_a_bout_carries_the_time_since_the_last_counted_step():
    """A bout started out of waiting candidates: its first step's period is not the time since a
    candidate that was forgotten (the tracker reads a walk-off after standing from it)."""
    gate = BoutGate()
    assert len(gate.offer(_cand(1.0, math.nan), 2.0, calm_t=0.5)) == 1
    gate.offer(_cand(1.55, 0.55), 2.0, calm_t=0.5)
    for t, a in ((10.0, 2.0), (10.3, 9.0)):  # forgotten on calm
        gate.offer(_cand(t, 0.5), a, calm_t=1.0)
    gate.on_calm(11.0)
    times = [20.0 + 0.55 * k for k in range(5)]
    released = [ev for k, t in enumerate(times) for ev, _ in gate.offer(_cand(t, 0.55), 2.0 + 0.2 * (k % 2), calm_t=11.0)]
    assert [ev.t_s for ev in released] == times
    assert released[0].period_s == pytest.approx(20.0 - 1.55)
    assert [ev.period_s for ev in released[1:]] == [0.55] * 4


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


@pytest.mark.parametrize("seed", [1, 2])
def test_a_walk_off_after_a_turn_on_the_spot_counts_its_steps_in_time(seed):
    """The simulator's walk to the demo museum's toilets and back: a stop, a 180 deg turn on the
    spot, then the slow walk-off of a hairpin (the soak's worst passages). Every step of the
    walk-off big enough to be seen is counted, reported at most 0.8 s after it ended, and the first
    one says it follows a stand (the tracker walks the turn on the spot as a pivot, not a curve).
    The old gate reported them 2.2 s late, forgot the first and gave it the forgotten one's period."""
    from runtime.pdr.pdr import Pdr
    from runtime.sim import SimConfig, simulate
    from runtime.venue.loader import find_venue, load_venue

    sim = simulate(load_venue(find_venue("demo-museum")), ["hall", "toilets"],
                   SimConfig(laps=2, stand_still_s=3.0, stop_at_pois=True), seed)
    tl = sim.timeline
    (turn_end,) = [t + r.duration_s for r, t in zip(tl.rests, tl.rest_t_s) if r.kind == "turnaround"]
    pdr, emitted = Pdr(), []  # (time reported, step)
    for s in sim.imu_samples():
        emitted += [(s.t_s, ev) for ev in pdr.update(s) if isinstance(ev, StepEvent)]
    after = [(t, ev) for t, ev in emitted if ev.t_s > turn_end]
    assert after and not after[0][1].period_s <= 1.2  # a walk-off after standing (NaN or long)
    walk_off = [(a, p) for a, p, r in zip(tl.step_t_s, tl.step_period_s, tl.step_range_mps2)
                if turn_end <= a <= turn_end + 6.0 and r >= 2.0]
    assert len(walk_off) >= 4
    for start, period in walk_off:
        end = start + period
        hits = [t for t, ev in after if start < ev.t_s <= end + 0.45]
        assert hits, f"true step {start:.2f}-{end:.2f} s not counted"
        assert hits[0] - end <= 0.8, f"true step ending {end:.2f} s reported at {hits[0]:.2f} s"
