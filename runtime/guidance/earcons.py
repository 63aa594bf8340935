"""Short earcons (tones) played before every spoken message, as int16 sample arrays.

Each earcon is one or two sine tones of ``TONE_S`` seconds with 10 ms raised-cosine fades, so it
does not click. The sample rate matches espeak-ng's output (22 050 Hz), so that
:func:`runtime.guidance.speech.synthesize` can place it in front of the speech in one WAV.

Example::

    >>> len(earcon("info")) > 0
    True
"""

from __future__ import annotations

import numpy as np

__all__ = ["EARCONS", "SAMPLE_RATE_HZ", "earcon"]

SAMPLE_RATE_HZ = 22050  # [Hz] espeak-ng's output rate
TONE_S = 0.09  # [s] length of one tone
FADE_S = 0.01  # [s] fade in and out
AMPLITUDE = 0.35  # [-] of full scale

#: earcon name -> tone frequencies [Hz] played one after the other
EARCONS: dict[str, tuple[float, ...]] = {
    "info": (880.0,),  # progress, POI, marker, start
    "turn": (660.0, 990.0),  # rising: act soon
    "alert": (990.0, 660.0),  # falling: off the tape, wrong way, uncertain
    "arrive": (660.0, 880.0, 1320.0),  # arpeggio: done
}


def _tone(freq_hz: float, rate_hz: int) -> np.ndarray:
    n = int(TONE_S * rate_hz)
    t_s = np.arange(n) / rate_hz
    env = np.ones(n)
    k = max(1, int(FADE_S * rate_hz))
    ramp = 0.5 - 0.5 * np.cos(np.linspace(0.0, np.pi, k))
    env[:k] = ramp
    env[-k:] = ramp[::-1]
    return AMPLITUDE * env * np.sin(2.0 * np.pi * freq_hz * t_s)


def earcon(name: str, rate_hz: int = SAMPLE_RATE_HZ) -> np.ndarray:
    """The named earcon as int16 samples at ``rate_hz`` (KeyError lists the names)."""
    if name not in EARCONS:
        raise KeyError(f"unknown earcon {name!r}; known: {', '.join(EARCONS)}")
    wave_f = np.concatenate([_tone(f, rate_hz) for f in EARCONS[name]])
    return np.round(wave_f * 32767.0).astype(np.int16)
