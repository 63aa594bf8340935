"""CPU breakdown machinery: exclusive stage timers, every stage named on a short walk, patches undone."""

from __future__ import annotations

import math

import pytest

import runtime.vision.markers as markers_mod
from runtime.evaluation.bench_breakdown import (
    JUNCTION_STAGE,
    TAPE_PARTS,
    TAPE_STAGE,
    StageClock,
    measure_breakdown,
    tape_stages,
)
from runtime.evaluation.bench_realtime import WalkSpec


class _FakeClock:
    def __init__(self) -> None:
        self.now = 0.0

    def __call__(self) -> float:
        return self.now


def test_stage_clock_counts_each_timer_without_its_nested_ones():
    fake = _FakeClock()
    clock = StageClock(fake)

    def inner() -> None:
        fake.now += 2.0

    def shadow() -> None:
        fake.now += 5.0

    timed_inner = clock.wrap("inner", inner)

    def shadow_with_a_timer() -> None:  # a timer inside apart() (the shadow detector's own calls) counts nothing
        fake.now += 5.0
        timed_inner()

    def outer() -> str:
        fake.now += 1.0
        timed_inner()
        clock.apart(shadow)
        clock.apart(shadow_with_a_timer)
        fake.now += 3.0
        return "done"

    assert clock.wrap("outer", outer)() == "done"
    timed_inner()
    assert clock.cpu_s == {"outer": 4.0, "inner": 4.0}
    assert clock.calls == {"outer": 1, "inner": 2}
    shares = clock.shares()
    assert [s.stage for s in shares] == ["outer", "inner"] or [s.stage for s in shares] == ["inner", "outer"]
    assert sum(s.share_pct for s in shares) == pytest.approx(100.0)
    assert shares[0].us_per_call in (4e6, 2e6)


class _CostlyClock(_FakeClock):
    """Each reading costs ``cost`` of CPU (as clock_gettime does), after the value read."""

    def __init__(self, cost: float) -> None:
        super().__init__()
        self.cost = cost

    def __call__(self) -> float:
        now = self.now
        self.now += self.cost
        return now


def test_the_timers_own_cost_is_measured_and_taken_out_of_each_stage():
    fake = _CostlyClock(0.5)
    clock = StageClock(fake)
    clock.calibrate(n=10, rounds=2)
    assert clock.own_s == pytest.approx(0.5) and clock.parent_s == pytest.approx(0.5)

    def inner() -> None:
        fake.now += 2.0

    timed_inner = clock.wrap("inner", inner)

    def outer() -> None:
        fake.now += 1.0
        timed_inner()

    clock.wrap("outer", outer)()
    # as booked: each stage carries its timers' clock reads (inner 2 + 0.5, outer 1 + 0.5 + 0.5 of inner's)
    assert clock.cpu_s == {"outer": pytest.approx(2.0), "inner": pytest.approx(2.5)}
    # the work itself, once the timers' own cost is taken out
    assert clock.stage_s("outer") == pytest.approx(1.0) and clock.stage_s("inner") == pytest.approx(2.0)
    assert {s.stage: s.cpu_s for s in clock.shares()} == {"outer": pytest.approx(1.0), "inner": pytest.approx(2.0)}
    assert clock.timers_s("outer") + clock.timers_s("inner") == pytest.approx(1.5)


def test_breakdown_names_every_stage_and_puts_the_qr_decoder_back():
    import runtime.vision.tape as tape_mod

    decoder, junction_search = markers_mod.decode_qr, tape_mod.detect_junction
    parts = {name: getattr(tape_mod, name) for name in TAPE_PARTS}
    b = measure_breakdown(WalkSpec(2.0, seed=3))
    assert markers_mod.decode_qr is decoder and tape_mod.detect_junction is junction_search
    assert all(getattr(tape_mod, name) is fn for name, fn in parts.items())
    stages = {s.stage: s for s in b.shares}
    for stage in (TAPE_STAGE, "vision: tape, colour fit (masks, moments, line)", "vision: optical flow", "markers: ArUco + pose", "markers: QR",
                  "EKF (tracker updates)", "PDR (steps, heading)", "map matcher", "guidance",
                  "tracking pipeline (association)", "navigator (bookkeeping)"):
        assert stage in stages
    # the timers sit on the methods the navigator really calls: every item passes the pipeline, every
    # IMU sample the tracker (200 at 100 Hz), so neither is lumped into the navigator's bookkeeping
    items = stages["navigator (bookkeeping)"].calls
    assert stages["tracking pipeline (association)"].calls >= items >= 200
    assert stages["EKF (tracker updates)"].calls >= 195
    assert sum(s.share_pct for s in b.shares) == pytest.approx(100.0)
    # 20 Hz camera; the tape detector runs at 10 Hz, and at 2 Hz while the phone is held still (this walk's start)
    assert 3 <= b.frames <= 41
    assert b.mixed_s > 0 and b.geometric_s > 0 and math.isfinite(b.mixed_ratio)
    # the mixed detector's cost is the whole of it, its parts included (its junction search apart)
    assert b.mixed_s == pytest.approx(sum(stages[s].cpu_s for s in tape_stages() if s in stages) / b.frames)
    # the timers' own cost is measured and taken out; the same walk also ran without them
    assert b.timer_own_s > 0 and b.timer_parent_s > 0 and b.timed_calls >= items
    assert 0 < b.timers_s < b.timed_calls * 1e-3 and b.untimed_cpu_s > 0
    assert stages[TAPE_STAGE].cpu_s / b.frames < b.mixed_s
    junction = stages.get(JUNCTION_STAGE)  # timed apart from the mixed detector, when it ran at all
    assert b.junction_s == (junction.cpu_s / b.frames if junction else 0.0)
    assert b.mixed_with_junction_ratio >= b.mixed_ratio
