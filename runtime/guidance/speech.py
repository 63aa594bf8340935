"""Text to speech through the ``espeak-ng`` program, and playback of the WAV files it writes.

Speech is optional: :func:`available` says whether ``espeak-ng`` is on the ``PATH``; callers print
text events and one clear "speech is off" message when it is not. :func:`synthesize` renders one
utterance to a WAV file (16-bit mono PCM, espeak's 22 050 Hz), written atomically; with an
``earcon`` (an int16 sample array at the same rate, see :mod:`runtime.guidance.earcons`) the short
sound is placed in front of the speech in the same file. :func:`play` hands a WAV to the first
player found (``paplay``, ``aplay``, sox's ``play``).

Example::

    >>> from runtime.guidance import speech
    >>> if speech.available():                       # doctest: +SKIP
    ...     speech.synthesize("Turn left now", "turn.wav")
"""

from __future__ import annotations

import io
import os
import shutil
import subprocess
import tempfile
import wave
from pathlib import Path

import numpy as np

from runtime.errors import AriannaError
from runtime.fsio import atomic_write_bytes

__all__ = ["DEFAULT_SPEED_WPM", "SpeechError", "available", "play", "player", "synthesize"]

ESPEAK = "espeak-ng"
DEFAULT_SPEED_WPM = 165  # [words/min] a little under espeak's 175: clearer for navigation prompts
SYNTH_TIMEOUT_S = 30.0  # [s] one utterance never takes this long
PLAYERS = (("paplay", ()), ("aplay", ("-q",)), ("play", ("-q",)))
GAP_S = 0.08  # [s] silence between the earcon and the speech


class SpeechError(AriannaError):
    """Speech could not be produced or played (espeak-ng or an audio player missing or failing)."""


def available() -> bool:
    """True when ``espeak-ng`` is installed (found on the ``PATH``)."""
    return shutil.which(ESPEAK) is not None


def player() -> list[str] | None:
    """The command line prefix of the first audio player found, or None."""
    for name, opts in PLAYERS:
        exe = shutil.which(name)
        if exe:
            return [exe, *opts]
    return None


def _run_espeak(text: str, out: Path, voice: str, speed_wpm: int) -> None:
    cmd = [ESPEAK, "-v", voice, "-s", str(int(speed_wpm)), "-w", str(out), "--", text]
    try:
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=SYNTH_TIMEOUT_S, check=False)
    except FileNotFoundError as exc:
        raise SpeechError("espeak-ng is not installed", hint="install it (apt install espeak-ng) or run without audio") from exc
    except subprocess.TimeoutExpired as exc:
        raise SpeechError(f"espeak-ng did not finish within {SYNTH_TIMEOUT_S:.0f} s", where=text[:60]) from exc
    if proc.returncode != 0 or not out.exists():
        detail = (proc.stderr or proc.stdout or "").strip().splitlines()
        raise SpeechError(
            f"espeak-ng failed (exit {proc.returncode}): {detail[0] if detail else 'no output'}",
            where=f"voice {voice!r}",
            hint="check the voice name with `espeak-ng --voices`",
        )


def _with_earcon(wav_bytes: bytes, earcon: np.ndarray) -> bytes:
    """The WAV ``wav_bytes`` with ``earcon`` (int16 samples at the file's rate) and a gap in front."""
    with wave.open(io.BytesIO(wav_bytes), "rb") as src:
        params = src.getparams()
        speech_pcm = src.readframes(src.getnframes())
    if params.sampwidth != 2 or params.nchannels != 1:
        raise SpeechError(f"unexpected espeak-ng output: {params.nchannels} channel(s), {8 * params.sampwidth} bit")
    gap = np.zeros(int(GAP_S * params.framerate), dtype="<i2")
    buf = io.BytesIO()
    with wave.open(buf, "wb") as dst:
        dst.setnchannels(1)
        dst.setsampwidth(2)
        dst.setframerate(params.framerate)
        dst.writeframes(np.asarray(earcon, dtype="<i2").tobytes() + gap.tobytes() + speech_pcm)
    return buf.getvalue()


def synthesize(
    text: str,
    wav_path: str | os.PathLike,
    voice: str = "en",
    speed_wpm: int = DEFAULT_SPEED_WPM,
    earcon: np.ndarray | None = None,
) -> Path:
    """Render ``text`` to a WAV file with espeak-ng (atomic write).

    Args:
        text: what to say (plain text, not SSML).
        wav_path: destination file; its folder is created.
        voice: espeak-ng voice name, e.g. "en", "en-gb", "it".
        speed_wpm: speaking rate [words per minute].
        earcon: optional int16 samples at espeak's rate (22 050 Hz) played before the speech.

    Returns:
        The path written.

    Raises:
        SpeechError: espeak-ng missing, failing, or the text empty.
    """
    if not text.strip():
        raise SpeechError("nothing to say: the text is empty", where=str(wav_path))
    if not available():
        raise SpeechError("espeak-ng is not installed", hint="install it (apt install espeak-ng) or run without audio")
    with tempfile.TemporaryDirectory(prefix="arianna-tts-") as tmp:
        raw = Path(tmp) / "speech.wav"
        _run_espeak(text, raw, voice, speed_wpm)
        data = raw.read_bytes()
    if earcon is not None and len(earcon):
        data = _with_earcon(data, earcon)
    return atomic_write_bytes(wav_path, data)


def play(wav_path: str | os.PathLike) -> None:
    """Play a WAV file and wait until it has finished.

    Raises:
        SpeechError: no audio player installed, the file missing, or the player failing (no sound
            device, for instance).
    """
    path = Path(wav_path)
    if not path.is_file():
        raise SpeechError("audio file not found", where=str(path))
    cmd = player()
    if cmd is None:
        raise SpeechError("no audio player found (paplay, aplay or sox's play)", hint="install pulseaudio-utils, alsa-utils or sox")
    proc = subprocess.run([*cmd, str(path)], capture_output=True, text=True, check=False)
    if proc.returncode != 0:
        detail = (proc.stderr or "").strip().splitlines()
        raise SpeechError(
            f"{Path(cmd[0]).name} could not play the file: {detail[-1] if detail else f'exit {proc.returncode}'}",
            where=str(path),
            hint="check that a sound device is available, or use --audio-dir without --speak",
        )
