"""What ``arianna navigate`` and ``arianna demo`` print and write: event lines, audio files, summaries.

* :func:`event_dict` / :func:`event_line`: one guidance event as a JSON-ready dict
  ``{t_s, kind, text, haptic, residual_m, edge, offset_m, pose, ...}`` or a text line;
* :class:`AudioOut`: one WAV per spoken event (earcon + espeak-ng speech) into a folder, optionally
  played; without espeak-ng, one clear "speech is off" note and text only;
* :func:`accuracy_lines`: the accuracy summary as text.
"""

from __future__ import annotations

import math
import sys
import tempfile
from pathlib import Path

from runtime.errors import file_access_error
from runtime.guidance import speech
from runtime.guidance.earcons import earcon
from runtime.nav.accuracy import NavAccuracy
from runtime.values import GuidanceEvent

__all__ = ["AudioOut", "accuracy_lines", "event_dict", "event_line", "finite"]


def finite(value: float, digits: int = 3) -> float | None:
    """``value`` rounded, or None when NaN/inf (JSON has no NaN)."""
    return round(float(value), digits) if value is not None and math.isfinite(value) else None


def event_dict(ev: GuidanceEvent, audio: Path | None = None) -> dict:
    """The JSON line of one event."""
    out = {
        "t_s": finite(ev.t_s), "kind": ev.kind, "text": ev.text, "haptic": list(ev.haptic),
        "residual_m": finite(ev.residual_m), "edge": ev.edge, "offset_m": finite(ev.offset_m),
        "pose": [finite(v) for v in ev.pose], "earcon": ev.earcon,
    }
    extra = {k: (finite(v) if isinstance(v, float) else v) for k, v in ev.extra.items()}
    if extra:
        out["extra"] = extra
    if audio is not None:
        out["audio"] = str(audio)
    return out


def event_line(ev: GuidanceEvent) -> str:
    """'  12.3 s  [turn     ] 16 m left  In 6 metres, turn right at Entrance hall.'"""
    left = f"{ev.residual_m:5.1f} m left" if math.isfinite(ev.residual_m) else "          "
    body = ev.text or f"(haptic {ev.kind.replace('_', ' ')})"
    return f"{ev.t_s:7.1f} s  [{ev.kind:<12}] {left}  {body}"


def _check_writable(folder: Path) -> None:
    """Make sure files can be written in ``folder`` (or where it will be made), before the walk starts.

    Nothing is left behind: the probe is an unnamed temporary file in the folder or its nearest
    existing parent.
    """
    target = folder
    while not target.exists() and target != target.parent:
        target = target.parent
    try:
        if not target.is_dir():
            raise NotADirectoryError(20, "Not a directory", str(target))
        with tempfile.TemporaryFile(dir=target):
            pass
    except OSError as exc:
        if exc.filename is None:
            exc.filename = str(folder)
        raise file_access_error(exc, "write the spoken events' WAV files there (--audio-dir)") from None


class AudioOut:
    """Renders spoken events to WAV files (and plays them with ``play=True``).

    Attributes:
        enabled: False when espeak-ng is missing (then :attr:`note` says so, once).
        folder: where the files go (a temporary folder when only playing).
        written: the files written.
    """

    def __init__(self, folder: str | Path | None, play: bool = False, voice: str = "en") -> None:
        self.play = play
        self.voice = voice
        self.enabled = speech.available()
        self.note = "" if self.enabled else (
            "speech is off: espeak-ng is not installed (apt install espeak-ng); events are printed as text only")
        self._tmp = None
        if folder is None and play and self.enabled:
            self._tmp = tempfile.TemporaryDirectory(prefix="arianna-speech-")
            folder = self._tmp.name
        self.folder = Path(folder) if folder is not None else None
        if self.folder is not None and self._tmp is None:
            _check_writable(self.folder)
        self.written: list[Path] = []
        self._play_failed = False

    def say(self, ev: GuidanceEvent) -> Path | None:
        """Render (and play) one event; returns the WAV path, None for silent events or no speech."""
        if not ev.text or not self.enabled or self.folder is None:
            return None
        path = self.folder / f"{len(self.written):03d}_{ev.t_s:08.2f}s_{ev.kind}.wav"
        speech.synthesize(ev.text, path, voice=self.voice, earcon=earcon(ev.earcon or "info"))
        self.written.append(path)
        if self.play and not self._play_failed:
            try:
                speech.play(path)
            except speech.SpeechError as exc:
                self._play_failed = True
                print(f"arianna: warning: {exc}; not playing further audio", file=sys.stderr)
        return path

    def close(self) -> None:
        """Remove the temporary folder, if one was made for playing only."""
        if self._tmp is not None:
            self._tmp.cleanup()
            self._tmp = None


def accuracy_lines(name: str, acc: NavAccuracy) -> list[str]:
    """Human-readable accuracy figures of one walk."""
    def m(v: float) -> str:
        return f"{v:.2f} m" if math.isfinite(v) else "n/a"

    turns = f"{acc.turns_in_time}/{acc.turns} turn prompts before the turn"
    return [
        f"{name}: end error {m(acc.end_m)} ({acc.end_pct:.1f}% of {acc.distance_m:.1f} m walked)",
        f"{' ' * len(name)}  map-matched along-track RMS on the walked path {m(acc.walked_along_rms_m)} "
        f"(max {m(acc.walked_along_max_m)}; on the right tape only {m(acc.along_rms_m)}), "
        f"cross-track RMS {m(acc.cross_rms_m)}, on the right tape {acc.right_edge_pct:.0f}% of the time",
        f"{' ' * len(name)}  stated position sigma covers the true error {acc.sigma1_pct:.0f}% of the time at "
        f"1 sigma, {acc.sigma2_pct:.0f}% at 2 sigma",
        f"{' ' * len(name)}  at arrival: along-track error {m(acc.arrival_along_m)}, "
        f"{m(acc.arrival_to_goal_m)} from the destination; {turns}",
    ]
