"""Android vibration patterns for the navigator.

A pattern is what ``Vibrator.vibrate(VibrationEffect.createWaveform(timings, repeat))`` takes:
``timings`` alternate off/on durations in milliseconds, starting with an off time; ``repeat`` is
the index to loop from (-1 plays once). As in the paper, the phone vibrates *continuously* while
the camera sees the tape (a soft, steady pulse train, looped), and stops when the tape is lost, so
losing the vibration already tells the user they have left the path. On top of that, short one-shot
patterns that cannot be confused with it or with each other mark a turn ahead, a turn now, leaving
the tape and arrival.

GuidanceEvent.haptic carries the ``timings`` tuple; :data:`PATTERNS` gives the repeat index too.

Example::

    >>> PATTERNS["on_tape"].timings_ms
    (0, 40, 110)
    >>> PATTERNS["on_tape"].repeat
    0
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["ARRIVAL", "ATTENTION", "OFF_TAPE", "ON_TAPE", "PATTERNS", "TURN_AHEAD", "TURN_NOW", "HapticPattern", "pattern"]


@dataclass(frozen=True, slots=True)
class HapticPattern:
    """One vibration waveform.

    Attributes:
        name: what it means ("on_tape", "turn_ahead", ...).
        timings_ms: alternating off/on durations [ms], starting with off.
        repeat: index into ``timings_ms`` to loop from; -1 plays once.
    """

    name: str
    timings_ms: tuple[int, ...]
    repeat: int = -1

    @property
    def duration_ms(self) -> int:
        """Length of one pass through the pattern [ms]."""
        return sum(self.timings_ms)

    @property
    def on_ms(self) -> int:
        """Total vibrating time in one pass [ms]."""
        return sum(self.timings_ms[1::2])


#: looped while the tape is in view: 40 ms pulses at ~6.7 Hz, felt as one continuous buzz
ON_TAPE = HapticPattern("on_tape", (0, 40, 110), repeat=0)
#: the tape is lost: three short sharp pulses, then silence (the continuous buzz stops)
OFF_TAPE = HapticPattern("off_tape", (0, 80, 80, 80, 80, 80))
#: a turn in a few metres: two medium pulses
TURN_AHEAD = HapticPattern("turn_ahead", (0, 200, 150, 200))
#: turn here: one long pulse
TURN_NOW = HapticPattern("turn_now", (0, 600))
#: arrived: long-short-long, clearly final
ARRIVAL = HapticPattern("arrival", (0, 500, 150, 150, 150, 500))
#: something to listen to (POI, marker, wrong way, uncertainty): one short tap
ATTENTION = HapticPattern("attention", (0, 60))

PATTERNS: dict[str, HapticPattern] = {p.name: p for p in (ON_TAPE, OFF_TAPE, TURN_AHEAD, TURN_NOW, ARRIVAL, ATTENTION)}


def pattern(name: str) -> tuple[int, ...]:
    """The timings [ms] of the named pattern (KeyError lists the names)."""
    try:
        return PATTERNS[name].timings_ms
    except KeyError:
        raise KeyError(f"unknown haptic pattern {name!r}; known: {', '.join(PATTERNS)}") from None
