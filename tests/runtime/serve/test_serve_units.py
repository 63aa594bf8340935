"""The live server's pure parts: message validation, image headers, haptics, camera, clock and merge."""

from __future__ import annotations

import json
import math

import cv2
import numpy as np
import pytest

from runtime.camera import DEFAULT_CAMERA
from runtime.guidance.haptics import ON_TAPE, TURN_AHEAD
from runtime.serve.client import frame_message
from runtime.serve.messages import haptic_message, priority_of
from runtime.serve.protocol import CameraSpec, Control, Hello, ImuBatch, Limits, ProtocolError, image_size, parse_frame, parse_text
from runtime.serve.timing import ClockEstimator, Merger, PendingFrame, WalkClock
from runtime.serve.venues import camera_from_spec
from runtime.serve.walk import round7
from runtime.values import ImuSample

L = Limits()
HELLO = {"type": "hello", "protocol": 1, "venue": "demo-museum", "camera": {"width": 192, "height": 144}, "t_ms": 5.0}


def _code(text) -> str:
    with pytest.raises(ProtocolError) as exc:
        parse_text(text if isinstance(text, str) else json.dumps(text), L)
    return exc.value.code


def test_hello_is_parsed_with_its_defaults():
    h = parse_text(json.dumps(HELLO), L)
    assert isinstance(h, Hello) and h.destination is None and h.camera == CameraSpec(192, 144) and h.t_ms == 5.0


@pytest.mark.parametrize("change, code", [
    ({"protocol": 2}, "bad_version"), ({"protocol": True}, "bad_version"), ({"venue": None}, "bad_message"),
    ({"camera": {"width": 192}}, "bad_message"), ({"camera": {"width": 99999, "height": 144}}, "bad_value"),
    ({"camera": {"width": 192.5, "height": 144}}, "bad_value"), ({"t_ms": "now"}, "bad_message"),
    ({"venue": "x" * 500}, "bad_value"), ({"start": "a\nb"}, "bad_value"), ({"orientation": "upside"}, "bad_value"),
    ({"camera": {"width": 192, "height": 144, "fov_deg": 400}}, "bad_value"),
])
def test_a_bad_hello_says_what_is_wrong(change, code):
    assert _code({**HELLO, **change}) == code


def test_bad_version_is_fatal_and_lists_the_supported_one():
    with pytest.raises(ProtocolError) as exc:
        parse_text(json.dumps({**HELLO, "protocol": 7}), L)
    assert exc.value.fatal and exc.value.to_message()["supported"] == [1]


@pytest.mark.parametrize("text, code", [
    ("{", "bad_json"), ("[]", "bad_json"), ('"hello"', "bad_json"), ("[" * 5000, "bad_json"),
    ('{"type": 5}', "bad_message"), ('{"type": "imu", "samples": {}}', "bad_message"),
    ('{"type": "imu", "samples": [[0, NaN, 0, 0, 0, 0, 0]]}', "bad_value"),
    ('{"type": "imu", "samples": [[0, Infinity, 0, 0, 0, 0, 0]]}', "bad_value"),
    ('{"type": "imu", "samples": [[0, 1, 2]]}', "bad_value"), ('{"type": "imu", "samples": [[0, 1, 2, 3, 4, 5, true]]}', "bad_value"),
    ('{"type": "imu", "samples": [[0, 5000, 0, 0, 0, 0, 0]]}', "bad_value"),
    ('{"type": "imu", "samples": [[0, 0, 0, 9.8, 0, 0, 0], [1, 0, 0, 9.8, 0, -Infinity, 0]]}', "bad_value"),
    ('{"type": "imu", "samples": [[0, 1e308, 1e308, 0, 0, 0, 0]]}', "bad_value"),
    ('{"type": "imu", "samples": [[0, 1' + "0" * 400 + ', 0, 0, 0, 0, 0]]}', "bad_value"),
    ('{"type": "imu", "samples": [[0, "1", 0, 0, 0, 0, 0]]}', "bad_value"),
    ('{"type": "imu", "samples": [[0, 0, 0, 0, 0, 0, 101]]}', "bad_value"),
    ('{"type": "control", "action": "explode"}', "bad_message"), ('{"type": "ping"}', "bad_message"),
    ('{"type": "orientation", "value": "sideways"}', "bad_value"),
    (json.dumps({"type": "imu", "samples": [[0.0] * 7] * 401}), "too_big"), ("x" * 70000, "too_big"),
], ids=lambda v: v if v in ("bad_json", "bad_message", "bad_value", "too_big") else "")
def test_bad_messages_get_their_code(text, code):  # ids: the code only (some texts are long)
    assert _code(text) == code


def test_good_messages():
    batch = parse_text(json.dumps({"type": "imu", "samples": [[1.5, 0, 0.1, 9.8, 0, 0, 0.2]]}), L)
    assert isinstance(batch, ImuBatch) and batch.rows == ((1.5, 0.0, 0.1, 9.8, 0.0, 0.0, 0.2),)
    assert parse_text('{"type": "control", "action": "where"}', L) == Control("where")


def _jpeg(w=192, h=144) -> bytes:
    ok, buf = cv2.imencode(".jpg", np.full((h, w, 3), 120, np.uint8))
    return buf.tobytes()


def test_image_size_comes_from_the_header_without_decoding():
    assert image_size(_jpeg(192, 144)) == (192, 144)
    ok, png = cv2.imencode(".png", np.zeros((72, 96, 3), np.uint8))
    assert image_size(png.tobytes()) == (96, 72)
    assert image_size(b"\xff\xd8\xff\xe0\x00") is None and image_size(b"GIF89a") is None
    bomb = bytearray(_jpeg(192, 144))  # a tiny message claiming a 60000 x 60000 image
    i = bomb.index(b"\xff\xc0")
    bomb[i + 5:i + 9] = (60000).to_bytes(2, "big") * 2
    assert image_size(bytes(bomb)) == (60000, 60000)
    with pytest.raises(ProtocolError) as exc:
        parse_frame(frame_message(1.0, 192, 144, bytes(bomb)), L)
    assert exc.value.code == "bad_frame"


def test_a_frame_message_round_trips():
    jpeg = _jpeg()
    f = parse_frame(frame_message(1234.5, 192, 144, jpeg), L)
    assert (f.t_ms, f.width, f.height, f.data) == (1234.5, 192, 144, jpeg)
    for bad in (frame_message(math.nan, 192, 144, jpeg), b"ARF1" + b"\0" * 5):
        with pytest.raises(ProtocolError):
            parse_frame(bad, L)


def test_haptics_become_vibrate_patterns():
    assert haptic_message(ON_TAPE.timings_ms) == {"name": "on_tape", "pattern_ms": [40, 110], "repeat": 0}
    assert haptic_message(TURN_AHEAD.timings_ms) == {"name": "turn_ahead", "pattern_ms": [200, 150, 200], "repeat": -1}
    assert haptic_message((100, 50)) == {"name": "custom", "pattern_ms": [0, 100, 50], "repeat": -1}
    assert haptic_message(()) is None
    assert priority_of("turn") == "high" and priority_of("poi") == "low" and priority_of("marker") == "normal"


def test_camera_from_the_hello():
    assert camera_from_spec(CameraSpec(192, 144)) == DEFAULT_CAMERA
    wide = camera_from_spec(CameraSpec(320, 180))
    assert wide.fx == wide.fy == pytest.approx(250.0) and (wide.cx, wide.cy) == (159.5, 89.5)
    fov = camera_from_spec(CameraSpec(200, 100, fov_deg=90.0, height_m=1.3, pitch_deg=30.0))
    assert fov.fx == pytest.approx(100.0) and fov.height_m == 1.3 and fov.pitch_deg == 30.0
    k = camera_from_spec(CameraSpec(192, 144, intrinsics=(140.0, 141.0, 90.0, 70.0)))
    assert (k.fx, k.fy, k.cx, k.cy) == (140.0, 141.0, 90.0, 70.0)


def test_a_calibrated_camera_is_used_when_the_hello_gives_no_intrinsics(tmp_path, monkeypatch):
    """arianna serve --camera FILE, or the phone model's calibration (calibrate-camera --device), lens included."""
    from runtime.camera_file import device_camera_path, read_camera_file

    monkeypatch.setenv("ARIANNA_CAMERAS", str(tmp_path))
    cal = tmp_path / "cal.yml"
    cal.write_text("%YAML:1.0\n---\nimage_width: 640\nimage_height: 480\ncamera_matrix: !!opencv-matrix\n"
                   "   rows: 3\n   cols: 3\n   dt: d\n   data: [ 520., 0., 320., 0., 522., 240., 0., 0., 1. ]\n"
                   "distortion_coefficients: !!opencv-matrix\n   rows: 1\n   cols: 5\n   dt: d\n"
                   "   data: [ -0.28, 0.09, 0., 0., 0. ]\n", encoding="utf-8")
    file = read_camera_file(cal)
    m = camera_from_spec(CameraSpec(192, 144, fov_deg=60.0, pitch_deg=25.0), file)
    assert m.fx == pytest.approx(520 * 192 / 640) and m.distorted and m.pitch_deg == 25.0  # the file wins over the fov
    k = camera_from_spec(CameraSpec(192, 144, intrinsics=(140.0, 141.0, 90.0, 70.0)), file)
    assert (k.fx, k.dist) == (140.0, ())  # the hello's own intrinsics (a replay) win
    portrait = camera_from_spec(CameraSpec(144, 192, fov_deg=60.0), file)  # another aspect: the file does not fit
    assert portrait.fx == pytest.approx(72 / math.tan(math.radians(30))) and not portrait.distorted
    device_camera_path("Pixel 7").write_text(cal.read_text(encoding="utf-8"), encoding="utf-8")
    phone = camera_from_spec(CameraSpec(192, 144), None, "Pixel 7")
    assert phone.fx == pytest.approx(156.0) and phone.distorted
    assert camera_from_spec(CameraSpec(192, 144), None, "Unknown Phone") == DEFAULT_CAMERA


def test_the_walk_clock_gives_recording_times():
    clock = WalkClock(0.0)
    assert clock.t_s(0.000415 * 1000.0) == 0.000415 and clock.t_s(12345.6789) == 12.345679
    first = WalkClock()
    assert first.t_s(5000.0) == 0.0 and first.t_s(5100.0) == 0.1
    first.rebase(10.0, 30.0)
    assert first.t_s(1010.0) == 31.0
    assert round7(9.80665123456) == 9.806651


def test_clock_offset_and_jitter():
    est = ClockEstimator()
    assert all(math.isnan(v) for v in est.estimate())
    rng = np.random.default_rng(1)
    for i in range(200):
        est.add(1000.0 + i * 50.0 + 300.0 + rng.uniform(0, 20), 1000.0 + i * 50.0)
    offset, jitter = est.estimate()
    assert 300.0 <= offset < 301.0 and 15.0 < jitter <= 20.0


def _imu(t):
    return ImuSample(t, 0.0, 0.0, 9.8, 0.0, 0.0, 0.0)


def _frame(t, now=0.0):
    return PendingFrame(t, b"", now)


def test_merge_is_in_time_order_imu_first_at_equal_times():
    m = Merger()
    assert m.add_frame(_frame(0.05), 0.0) and m.ready() == []  # waits for the IMU to pass 0.05
    for t in (0.01, 0.02, 0.05, 0.06):
        m.add_imu(_imu(t), 0.01)
    out = m.ready()
    assert [(type(i).__name__, i.t_s) for i in out] == [("ImuSample", 0.01), ("ImuSample", 0.02), ("ImuSample", 0.05),
                                                        ("PendingFrame", 0.05)]
    assert m.waiting == 1  # the IMU at 0.06 waits for the next frame
    assert not m.add_imu(_imu(0.06), 0.02) and not m.add_frame(_frame(0.04), 0.02)  # repeated, behind what was fed
    assert (m.imu_late, m.frames_late) == (1, 1)
    assert [i.t_s for i in m.ready(flush=True)] == [0.06]


def test_merge_does_not_wait_for_a_silent_stream_or_past_the_hold():
    m = Merger()
    for k in range(5):  # frames only, for more than the stale time: no IMU to wait for
        m.add_frame(_frame(k * 0.1), k * 0.4)
    assert len(m.ready()) >= 3
    m2 = Merger()
    m2.add_frame(_frame(0.0), 0.0)
    m2.add_imu(_imu(0.001), 0.0)
    m2.ready()
    m2.add_frame(_frame(0.1), 0.1)
    assert [i.t_s for i in m2.ready()] == [0.001]  # the frame at 0.1 waits for the IMU to pass it
    m2.add_frame(_frame(0.2), 0.105)
    assert m2.ready() == []
    m2.add_frame(_frame(0.4), 0.11)  # frames 0.3 s ahead of the IMU: the oldest goes on
    assert [i.t_s for i in m2.ready()] == [0.1]


def test_a_broken_calibration_of_the_phone_model_is_logged_not_ignored(tmp_path, monkeypatch, caplog) -> None:
    """A kept calibration that cannot be used (here a NaN hold) falls back to the field of view, and
    the server's log says which file and why (it was swallowed without a word)."""
    import logging

    from runtime.camera_file import device_camera_path

    monkeypatch.setenv("ARIANNA_CAMERAS", str(tmp_path))
    path = device_camera_path("Broken Phone")
    path.write_text("%YAML:1.0\n---\nimage_width: 192\nimage_height: 144\ncamera_matrix: !!opencv-matrix\n"
                    "   rows: 3\n   cols: 3\n   dt: d\n   data: [ 150., 0., 95.5, 0., 150., 71.5, 0., 0., 1. ]\n"
                    "height_m: .Nan\n", encoding="utf-8")
    with caplog.at_level(logging.WARNING, logger="arianna.serve"):
        cam = camera_from_spec(CameraSpec(192, 144), device="Broken Phone")
    assert cam == DEFAULT_CAMERA  # the default field of view, as without a calibration
    assert any(str(path) in r.getMessage() and "height_m" in r.getMessage() for r in caplog.records)
