"""``arianna navigate`` on a walk across levels takes the same output options as a one-floor walk:
``--audio-dir`` renders every spoken event (it was silently ignored across levels: nothing was
written, and ``--speak`` played nothing)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from runtime.cli import main
from runtime.guidance import speech
from runtime.recording.meta import RecordingMeta
from runtime.recording.writer import RecordingWriter
from runtime.values import ImuSample

VENUE = Path(__file__).resolve().parents[3] / "venues" / "civic-library"


def _standing(path: Path, seconds: float = 2.0) -> Path:
    """A phone held still at the entrance: IMU only, 100 Hz."""
    with RecordingWriter(path, RecordingMeta(source="test", venue_id="civic-library", route=["entrance", "map_room"]),
                         video=False) as w:
        for k in range(int(seconds * 100)):
            w.add_imu(ImuSample(k / 100.0, 0.0, 0.0, 9.80665, 0.0, 0.0, 0.0))
    return path


@pytest.mark.skipif(not speech.available(), reason="espeak-ng is not installed")
def test_a_walk_across_levels_renders_its_spoken_events(tmp_path, capsys) -> None:
    rec = _standing(tmp_path / "rec")
    audio = tmp_path / "audio"
    rc = main(["navigate", str(VENUE), "--recording", str(rec), "--to", "map_room", "--needs", "lift-only",
               "--pdr-only", "--audio-dir", str(audio), "--json"])
    lines = [json.loads(x) for x in capsys.readouterr().out.splitlines()]
    spoken = [e for e in lines if not e.get("summary") and e.get("text")]
    assert rc == 1 and lines[-1]["summary"] and not lines[-1]["arrived"]  # standing still: not arrived
    assert spoken and spoken[0]["text"].startswith("Route to Map room, on level 1, First floor: first the lift")
    assert all("audio" in e and Path(e["audio"]).is_file() for e in spoken)
    assert sorted(p.name for p in audio.glob("*.wav")) == sorted(Path(e["audio"]).name for e in spoken)


@pytest.mark.skipif(not speech.available(), reason="espeak-ng is not installed")
def test_a_walk_across_levels_speaks_with_no_voice_given(tmp_path, capsys) -> None:
    """``--voice`` left unset (None once it defaults to the language's voice): English, not a failed render."""
    import argparse

    from runtime.commands import navigate

    rec = _standing(tmp_path / "rec", 1.0)
    parser = argparse.ArgumentParser()
    navigate.add_arguments(parser)
    args = parser.parse_args([str(VENUE), "--recording", str(rec), "--to", "map_room", "--pdr-only",
                              "--audio-dir", str(tmp_path / "audio")])
    args.voice = None
    assert navigate.run(args) == 1  # not arrived: the phone stood still
    assert list((tmp_path / "audio").glob("*.wav"))
