"""The tracker's flow measurement of a step: 10 Hz frame pairs that straddle the step events.

At 10 Hz a frame pair is a sixth of a step, so a step event falls inside a pair: the tracker must
prorate the pairs over the step's window and wait for the pair that covers the step's end.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from fusion_synth import run_tracker, synth_path_walk

from runtime.fusion import Tracker, TrackerConfig
from runtime.fusion.tracker import FLOW_WAIT_S
from runtime.values import FlowObservation

STRAIGHT = [(0.0, 0.0), (30.0, 0.0)]


def _gait_flows(walk, hz: float, still_s: float = 5.0) -> tuple[list[FlowObservation], object]:
    """Frame pairs at ``hz`` of a walker whose speed swings by +-30 % within each step (gait).

    Returns the pairs and ``F(t)``, the distance walked by ``t`` [m]; the walker starts at ``still_s``
    and walks on at the synthetic walk's mean speed ``V``: ``v = V (1 + 0.3 sin(w (t - still_s)))``.
    """
    speed, w = walk.distance_m / (walk.truth[-1].t_s - still_s - 2.0), 2.0 * math.pi * 1.8

    def walked(t: float) -> float:
        tau = max(t - still_s, 0.0)
        return speed * (tau - 0.3 / w * (math.cos(w * tau) - 1.0))

    times = [f.t_s for f in walk.flows][:: round(20.0 / hz)]
    pairs = []
    for t0, t1 in zip(times, times[1:]):
        d = walked(t1) - walked(t0)
        pairs.append(FlowObservation(t1, t1 - t0, d, 0.0, d / (t1 - t0), 0.0, True, 50))
    return pairs, walked


def _measured(walk, flows):
    """Run the fused tracker; returns it and every flow update as (update time, z, variance)."""
    walk.flows = flows
    tracker = Tracker(TrackerConfig(), *walk.start, mode="fused")
    updates = []
    update = tracker.ekf.update_scalars

    def spy(batch):
        updates.extend((tracker.t_s, float(s.z), float(s.var)) for s in batch if s.kind == "flow")
        return update(batch)

    tracker.ekf.update_scalars = spy
    run_tracker(tracker, walk)
    return tracker, updates


def _true_steps(walked, step_times):
    """What the flow saw between consecutive step events [m]."""
    return np.diff([walked(t) for t in step_times])


@pytest.mark.parametrize("hz", [10.0, 20.0])
def test_pairs_measure_every_step_within_a_few_mm(hz):
    walk = synth_path_walk(21, STRAIGHT)
    flows, walked = _gait_flows(walk, hz)
    tracker, updates = _measured(walk, flows)
    steps = tracker.step_times
    assert len(updates) == len(steps)  # every step measured, each once
    truth = _true_steps(walked, steps)
    z = np.array([u[1] for u in updates[1:]])  # the first step also holds the start-up half step
    assert np.max(np.abs(z - truth)) < 0.006  # the speed within a pair taken as constant (summing whole pairs: 16 mm)
    for (t_upd, _, _), t_step in zip(updates, steps):  # measured once a pair covers the step's end
        assert t_step <= t_upd <= t_step + 0.1 + 1e-9


def test_a_pair_locked_off_by_a_tile_period_is_refused():
    walk = synth_path_walk(22, STRAIGHT)
    flows, walked = _gait_flows(walk, 10.0)
    k = next(i for i, f in enumerate(flows) if f.t_s > 12.0)
    flows[k] = replace(flows[k], fwd_m=-0.02, speed_mps=-0.2)  # read ~0 while walking at 1.26 m/s
    flows[k + 5] = replace(flows[k + 5], valid=False, fwd_m=math.nan, speed_mps=math.nan)  # a refused one
    tracker, updates = _measured(walk, flows)
    assert tracker.stats.gated["flow_pair"] == 1 and tracker.stats.invalid["flow"] == 1
    truth = _true_steps(walked, tracker.step_times)
    z = np.array([u[1] for u in updates[1:]])
    assert np.max(np.abs(z - truth)) < 0.02  # the two lost pairs filled from their neighbours' speeds


def test_a_step_whose_flow_never_comes_is_measured_with_what_came():
    walk = synth_path_walk(23, STRAIGHT)
    flows, walked = _gait_flows(walk, 10.0)
    probe, _ = _measured(walk, flows)
    t_cut = probe.step_times[8] - 0.03  # the camera stops just before the ninth step
    tracker, updates = _measured(walk, [f for f in flows if f.t_s < t_cut])
    last = updates[-1]
    assert len(updates) == 9 and last[0] == pytest.approx(tracker.step_times[8] + FLOW_WAIT_S, abs=0.011)
    truth = _true_steps(walked, tracker.step_times)[7]
    assert last[1] == pytest.approx(truth, abs=0.02)  # the time after the last pair at its speed
    assert math.sqrt(last[2]) > math.sqrt(updates[-2][2])  # ... and a little less trusted
