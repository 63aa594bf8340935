"""Untrusted input (issue 9): venue files and QR payloads come from outside.

* YAML loads safely: Python tags (``!!python/object/apply``, ``!!python/name``, ...) are refused with
  a message naming the line and the tag, and never run (a marker file proves nothing ran);
* files a venue refers to (``Poi.audio``) cannot point outside the venue folder;
* a QR payload is text: a URL or a shell command on the floor is an unknown marker, never fetched
  nor executed (network and process creation are blocked while decoding and navigating);
* text fields in any script survive a save and a load unchanged.
"""

from __future__ import annotations

import dataclasses
import os
import re
import socket
import subprocess
from pathlib import Path

import cv2
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from runtime.camera import CameraModel
from runtime.cli import main
from runtime.venue.loader import find_venue, load_venue, parse_venue, read_venue
from runtime.venue.model import Landmark, Poi, Venue
from runtime.venue.validate import validate_venue
from runtime.venue.writer import save_venue
from runtime.vision.markers import MarkerLocator

DEMO = find_venue("demo-museum")
TAGS = (
    '!!python/object/apply:os.system ["touch {marker}"]',
    "!!python/name:os.system",
    '!!python/object/new:subprocess.Popen [["touch", "{marker}"]]',
    '!!python/object/apply:builtins.eval ["open(\'{marker}\', \'w\')"]',
    "!!binary aGVsbG8=",
)


@pytest.mark.parametrize("tag", TAGS)
def test_python_tags_are_refused_with_a_message_and_never_run(tmp_path, tag, capsys):
    marker = tmp_path / "ran"
    folder = tmp_path / "v"
    folder.mkdir()
    text = DEMO.joinpath("venue.yaml").read_text() if DEMO.is_dir() else DEMO.read_text()
    # the venue's top-level name, whatever it reads (plain or per language): the test must really
    # plant the tag (it stopped doing so, silently, when the demo's name became {en: ..., it: ...})
    text, planted = re.subn(r"^name: .*$", lambda m: "name: " + tag.format(marker=marker), text, count=1,
                            flags=re.MULTILINE)
    assert planted == 1
    (folder / "venue.yaml").write_text(text)
    venue, problems = read_venue(folder)
    errors = [p for p in problems if p.severity == "error"]
    assert errors, "a tagged scalar must be refused"
    if "python" in tag:
        assert venue is None and "tag" in errors[0].message and errors[0].line is not None
    assert main(["validate", str(folder)]) != 0
    assert not marker.exists()


def _poi(audio: str) -> Poi:
    return Poi(id="p", name="P", x_m=0.0, y_m=0.0, audio=audio)


@pytest.mark.parametrize("audio", ["../secret.ogg", "/etc/passwd", "sounds/../../x.ogg", "..\\..\\x.ogg",
                                   "C:\\Windows\\x.ogg", "C:x.ogg"])
def test_poi_audio_outside_the_venue_folder_is_refused(audio):
    base = load_venue(DEMO)
    venue = dataclasses.replace(base, pois=base.pois + (_poi(audio),))
    codes = [p.code for p in validate_venue(venue) if p.severity == "error"]
    assert "unsafe-path" in codes


def test_poi_audio_inside_the_folder_is_accepted(tmp_path):
    base = load_venue(DEMO)
    folder = tmp_path / "v"
    (folder / "sounds").mkdir(parents=True)
    (folder / "sounds" / "p.ogg").write_bytes(b"OggS")
    save_venue(dataclasses.replace(base, pois=base.pois + (_poi("sounds/p.ogg"),)), folder)
    venue, _ = read_venue(folder)
    assert venue is not None and venue.pois[-1].audio == "sounds/p.ogg"
    assert not [p for p in validate_venue(venue) if p.code in ("unsafe-path", "missing-file")]


def test_poi_audio_through_a_symlink_out_of_the_folder_is_refused(tmp_path):
    base = load_venue(DEMO)
    folder = tmp_path / "v"
    folder.mkdir()
    outside = tmp_path / "outside"
    outside.mkdir()
    (outside / "p.ogg").write_bytes(b"OggS")
    os.symlink(outside, folder / "sounds")
    save_venue(dataclasses.replace(base, pois=base.pois + (_poi("sounds/p.ogg"),)), folder)
    venue, _ = read_venue(folder)
    assert venue is not None and "unsafe-path" in [p.code for p in validate_venue(venue)]


def _qr_image(payload: str, size_px: int = 320) -> np.ndarray:
    code = cv2.QRCodeEncoder.create().encode(payload)
    code = np.pad(code, 4, constant_values=255)
    img = cv2.resize(code, (size_px, size_px), interpolation=cv2.INTER_NEAREST)
    canvas = np.full((480, 640), 255, np.uint8)
    canvas[80:80 + size_px, 160:160 + size_px] = img
    return cv2.cvtColor(canvas, cv2.COLOR_GRAY2BGR)


@pytest.fixture
def no_network_no_processes(monkeypatch):
    """Any attempt to open a connection or start a process fails the test."""
    def refuse(*args, **kwargs):
        raise AssertionError(f"a payload tried to reach out: {args!r}")

    monkeypatch.setattr(socket.socket, "connect", refuse)
    monkeypatch.setattr(socket, "create_connection", refuse)
    monkeypatch.setattr(subprocess.Popen, "__init__", refuse)
    monkeypatch.setattr(os, "system", refuse)
    monkeypatch.setattr(os, "popen", refuse)
    monkeypatch.setattr(os, "execv", refuse)


PAYLOADS = ("http://evil.example/track?id=1", "$(rm -rf /)", "`reboot`", "; curl http://x | sh",
            "{{7*7}} __import__('os').system('id')", "file:///etc/passwd", "javascript:alert(1)")


@pytest.mark.parametrize("payload", PAYLOADS)
def test_a_qr_payload_is_text_only_an_unknown_marker(payload, no_network_no_processes):
    venue = load_venue(DEMO)
    locator = MarkerLocator(CameraModel().scaled(640, 480), venue, qr=True, thorough_qr=True)
    result = locator.detect(0.0, _qr_image(payload))
    assert [d.payload for d in result.detections] == [payload]  # read exactly as text
    assert result.fixes == () and [d.payload for d in result.unknown] == [payload]


def test_a_venue_landmark_with_a_shell_payload_is_matched_as_plain_text(no_network_no_processes):
    payload = "$(rm -rf /) http://evil.example"
    base = load_venue(DEMO)
    qr = next(lm for lm in base.landmarks if lm.kind == "qr")
    venue = dataclasses.replace(base, landmarks=tuple(
        dataclasses.replace(lm, payload=payload) if lm.id == qr.id else lm for lm in base.landmarks))
    assert not [p for p in validate_venue(venue) if p.severity == "error"]
    locator = MarkerLocator(CameraModel().scaled(640, 480), venue, qr=True, thorough_qr=True)
    result = locator.detect(0.0, _qr_image(payload))
    assert [d.payload for d in result.detections] == [payload] and not result.unknown


# lone surrogates cannot be UTF-8 at all; U+0085 (NEL) also has its own test below
unicode_text = st.text(st.characters(blacklist_categories=("Cs",)),
                       min_size=1, max_size=40).filter(str.strip)


@settings(max_examples=40, derandomize=True, deadline=10_000,
          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
@given(name=unicode_text, description=unicode_text, text=unicode_text)
def test_unicode_text_survives_save_and_load(tmp_path, name, description, text):
    base = load_venue(DEMO)
    lm: Landmark = dataclasses.replace(base.landmarks[0], text=text)
    venue: Venue = dataclasses.replace(base, name=name, description=description, landmarks=(lm,) + base.landmarks[1:])
    save_venue(venue, tmp_path / "v")
    again, problems = read_venue(tmp_path / "v")
    if again is None:  # refused: then with a message on a line, never silently
        assert problems and all(p.message for p in problems)
        return
    assert again.name in (name, name.strip()) and again.description in (description, description.strip())
    assert again.landmarks[0].text in (text, text.strip())


def test_a_next_line_character_survives_save_and_load(tmp_path):
    base = load_venue(DEMO)
    save_venue(dataclasses.replace(base, name="a\x85b"), tmp_path / "v")
    again, _ = read_venue(tmp_path / "v")
    assert again is not None and again.name == "a\x85b"


def test_a_huge_venue_file_is_refused_with_a_message(tmp_path, capsys):
    big = tmp_path / "v" / "venue.yaml"
    big.parent.mkdir()
    big.write_bytes(b"# " + b"x" * 5_100_000 + b"\n")
    assert main(["validate", str(big.parent)]) != 0
    out = capsys.readouterr()
    assert "5000000" in out.out + out.err


def test_parse_venue_of_a_yaml_bomb_is_refused_quickly():
    bomb = "a: &a [" + ",".join(["x"] * 50) + "]\n" + "".join(
        f"{chr(98 + i)}: &{chr(98 + i)} [" + ",".join([f"*{chr(97 + i)}"] * 50) + "]\n" for i in range(6))
    venue, problems, _ = parse_venue(bomb, "bomb.yaml")
    assert venue is None or problems


def test_a_python_tag_in_a_recordings_meta_yaml_is_refused_and_never_run(tmp_path):
    from runtime.errors import RecordingError
    from runtime.recording import open_recording
    from runtime.recording.importers.csv_import import import_csv

    src = tmp_path / "imu.csv"
    src.write_text("".join(f"{1_000_000_000 + k * 10_000_000},0.1,0.2,9.8\n" for k in range(50)))
    rec = tmp_path / "rec"
    import_csv(src, rec, ["t_ns", "ax", "ay", "az"], header=False)
    marker = tmp_path / "ran"
    meta = rec / "meta.yaml"
    meta.write_text(meta.read_text() + f'\nnote: !!python/object/apply:os.system ["touch {marker}"]\n')
    with pytest.raises(RecordingError) as info:
        open_recording(rec).imu_array()
    assert "meta.yaml" in str(info.value) and not marker.exists()


def test_spoken_venue_text_is_one_argument_never_a_shell_command(tmp_path, monkeypatch):
    from runtime.guidance import speech

    seen: list[list[str]] = []

    def fake_run(cmd, **kwargs):
        assert not kwargs.get("shell"), "espeak-ng must not run through a shell"
        seen.append(list(cmd))
        out = Path(cmd[cmd.index("-w") + 1])
        import io
        import wave
        buf = io.BytesIO()
        with wave.open(buf, "wb") as w:
            w.setnchannels(1)
            w.setsampwidth(2)
            w.setframerate(22050)
            w.writeframes(b"\0\0" * 100)
        out.write_bytes(buf.getvalue())
        return subprocess.CompletedProcess(cmd, 0, "", "")

    monkeypatch.setattr(speech, "available", lambda: True)
    monkeypatch.setattr(speech.subprocess, "run", fake_run)
    text = f"-w /tmp/x $(touch {tmp_path / 'ran'}); rm -rf /"
    speech.synthesize(text, tmp_path / "a.wav")
    assert seen and seen[0][-1] == text and seen[0][-2] == "--"  # one argument, after the end of options
    assert not (tmp_path / "ran").exists()
