"""Vibration patterns: valid Android waveforms, all distinct, the on-tape one looped."""

from __future__ import annotations

import pytest

from runtime.guidance.haptics import ON_TAPE, PATTERNS, pattern


def test_patterns_are_valid_waveforms():
    for p in PATTERNS.values():
        assert p.timings_ms[0] == 0  # starts with an (empty) off time: vibrate at once
        assert all(isinstance(t, int) and t >= 0 for t in p.timings_ms)
        assert p.on_ms > 0
        assert -1 <= p.repeat < len(p.timings_ms)


def test_patterns_are_distinct():
    assert len({p.timings_ms for p in PATTERNS.values()}) == len(PATTERNS)


def test_only_on_tape_loops_and_feels_continuous():
    assert ON_TAPE.repeat == 0
    assert ON_TAPE.duration_ms <= 200  # pulses at >= 5 Hz read as one buzz
    assert [p.name for p in PATTERNS.values() if p.repeat >= 0] == ["on_tape"]


def test_pattern_lookup():
    assert pattern("arrival") == PATTERNS["arrival"].timings_ms
    with pytest.raises(KeyError, match="known"):
        pattern("buzz")
