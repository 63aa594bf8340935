"""espeak-ng synthesis: real WAV files when espeak-ng is installed, clear errors otherwise."""

from __future__ import annotations

import wave

import pytest

from runtime.guidance import speech
from runtime.guidance.earcons import EARCONS, SAMPLE_RATE_HZ, earcon

needs_espeak = pytest.mark.skipif(not speech.available(), reason="espeak-ng not installed")


@needs_espeak
def test_synthesize_writes_a_playable_wav(tmp_path):
    out = speech.synthesize("Turn left now", tmp_path / "sub" / "turn.wav")
    with wave.open(str(out), "rb") as wav:
        assert wav.getnchannels() == 1
        assert wav.getsampwidth() == 2
        seconds = wav.getnframes() / wav.getframerate()
    assert 0.4 < seconds < 5.0
    assert not list((tmp_path / "sub").glob("*.tmp"))


@needs_espeak
def test_earcon_is_prepended(tmp_path):
    plain = speech.synthesize("Turn left now", tmp_path / "a.wav")
    cued = speech.synthesize("Turn left now", tmp_path / "b.wav", earcon=earcon("turn"))
    with wave.open(str(plain), "rb") as a, wave.open(str(cued), "rb") as b:
        assert b.getframerate() == a.getframerate() == SAMPLE_RATE_HZ
        extra = b.getnframes() - a.getnframes()
    assert extra == len(earcon("turn")) + int(speech.GAP_S * SAMPLE_RATE_HZ)


def test_failing_espeak_is_a_clear_error(tmp_path, monkeypatch):
    monkeypatch.setattr(speech, "ESPEAK", "false")  # exits 1 and writes nothing
    with pytest.raises(speech.SpeechError) as err:
        speech.synthesize("hello", tmp_path / "x.wav")
    assert "espeak-ng failed (exit 1)" in str(err.value)
    assert not (tmp_path / "x.wav").exists()


def test_empty_text_is_refused(tmp_path):
    with pytest.raises(speech.SpeechError):
        speech.synthesize("   ", tmp_path / "x.wav")


def test_missing_espeak_is_reported(tmp_path, monkeypatch):
    monkeypatch.setattr(speech, "ESPEAK", "espeak-ng-definitely-missing")
    assert not speech.available()
    with pytest.raises(speech.SpeechError) as err:
        speech.synthesize("hello", tmp_path / "x.wav")
    assert "not installed" in str(err.value)


def test_play_missing_file_is_an_error(tmp_path):
    with pytest.raises(speech.SpeechError) as err:
        speech.play(tmp_path / "nothing.wav")
    assert "not found" in str(err.value)


def test_earcons_are_distinct_and_in_range():
    sounds = {name: earcon(name) for name in EARCONS}
    assert len({s.tobytes() for s in sounds.values()}) == len(sounds)
    for s in sounds.values():
        assert s.dtype.name == "int16"
        assert abs(int(s[0])) < 200 and abs(int(s[-1])) < 2000  # faded, no click
    with pytest.raises(KeyError):
        earcon("nope")
