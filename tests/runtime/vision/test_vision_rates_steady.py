"""The tape at steady_tape_hz while a straight tape is walked along; full rate from the first observation that is not steady."""

from __future__ import annotations

import itertools
import math

import pytest

from runtime.values import FrameSample, JunctionObservation, TapeObservation
from runtime.vision.pipeline import VisionPipeline
from runtime.vision.rates import (
    EVERY_FRAME,
    REALTIME,
    STEADY_RUN,
    STEADY_TURN_RAD,
    SteadyTape,
    VisionRates,
)

from .fakewalk import CAM, VENUE
from .synth import Scene, TapeRay, render

FULL = CAM.scaled(320, 240)  # (the tape stage works at 192x144 whatever the size)
FRAME_S = 0.05  # [s] 20 Hz stream
TAPE = TapeRay(0.0, 0.0, math.pi / 2, length_m=12.0, both_ways=False)  # north from the origin


def _obs(angle_rad: float = 0.0, confidence: float = 0.9, visible: bool = True, resolved: bool = True) -> TapeObservation:
    return TapeObservation(0.0, visible, angle_rad, 0.0, 0.05, confidence, "mixed", resolved)


def test_steady_after_a_run_of_confident_junction_free_observations_in_line() -> None:
    s = SteadyTape()
    assert [s.update(_obs(0.01 * k), None) for k in range(STEADY_RUN + 1)] == [False] * (STEADY_RUN - 1) + [True, True]
    for spoiler in (_obs(confidence=0.5), _obs(resolved=False), _obs(visible=False, angle_rad=math.nan)):
        s = SteadyTape()
        for _ in range(STEADY_RUN):
            s.update(_obs(), None)
        assert s.steady and not s.update(spoiler, None) and not s.steady
        assert [s.update(_obs(), None) for _ in range(STEADY_RUN)][-1]  # a new run of STEADY_RUN
    s = SteadyTape()
    for _ in range(STEADY_RUN):
        s.update(_obs(), None)
    assert not s.update(_obs(), JunctionObservation(0.0, (0.0, math.pi / 2), 0.5, 0.0, 0.8))
    s.reset()
    assert not s.steady


def test_a_turn_starts_a_new_run_and_the_direction_wraps_around() -> None:
    s = SteadyTape()
    for _ in range(STEADY_RUN):
        s.update(_obs(math.pi - 0.01), None)
    assert s.update(_obs(-math.pi + 0.01), None)  # 0.02 rad across +-pi: in line
    assert not s.update(_obs(-math.pi + 0.01 + 1.5 * STEADY_TURN_RAD), None)  # a turn
    assert [s.update(_obs(-math.pi + 0.01 + 1.5 * STEADY_TURN_RAD), None) for _ in range(STEADY_RUN - 1)][-1]


def _fresh_frames(pipe: VisionPipeline, pose, n: int) -> list[int]:
    fresh = []
    for k in range(n):
        x, y, heading = pose(k)
        img = render(FULL, Scene([TAPE], []), x, y, heading, ss=1)
        if pipe.process(FrameSample(k * FRAME_S, k, img), still=False).tape_fresh:
            fresh.append(k)
    return fresh


def test_walking_a_straight_tape_the_tape_slows_to_the_steady_rate() -> None:
    fresh = _fresh_frames(VisionPipeline(FULL, VENUE, markers=False), lambda k: (0.0, 1.8 + 0.05 * k, math.pi / 2), 24)
    assert fresh == [0, 2, 4, 8, 12, 16, 20]  # 10 Hz for STEADY_RUN sightings, then 5 Hz on the 10 Hz ticks
    every = VisionPipeline(FULL, VENUE, markers=False, rates=EVERY_FRAME)
    assert _fresh_frames(every, lambda k: (0.0, 1.8 + 0.05 * k, math.pi / 2), 8) == list(range(8))


def test_a_turn_or_the_tape_lost_brings_the_full_rate_back() -> None:
    def turning(k: int):  # straight along the tape, then the phone turns 20 deg per 0.1 s from frame 12
        return 0.0, 1.8 + 0.05 * k, math.pi / 2 + (math.radians(10.0) * (k - 11) if k > 11 else 0.0)

    fresh = _fresh_frames(VisionPipeline(FULL, VENUE, markers=False), turning, 20)
    assert fresh[:5] == [0, 2, 4, 8, 12] and fresh[5:] == [14, 16, 18]  # the sighting at 12 has turned: 10 Hz

    def off_the_end(k: int):  # the tape ends 12 m north; the walker passes its end at frame ~12
        return 0.0, 10.0 + 0.25 * k, math.pi / 2

    fresh = _fresh_frames(VisionPipeline(FULL, VENUE, markers=False), off_the_end, 24)
    gaps = [b - a for a, b in itertools.pairwise(fresh)]
    assert 4 in gaps and gaps[-3:] == [2, 2, 2]  # steady, then no tape: 10 Hz


def test_the_steady_rate_is_a_rate() -> None:
    assert REALTIME.steady_tape_hz == 5.0 and math.isinf(EVERY_FRAME.steady_tape_hz)
    with pytest.raises(ValueError):
        VisionRates(steady_tape_hz=0.0)
