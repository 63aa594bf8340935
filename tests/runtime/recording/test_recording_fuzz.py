"""Garbage, truncated and binary input: readers and importers only ever raise RecordingError."""

from __future__ import annotations

import math
import shutil
import tempfile
from pathlib import Path

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from runtime.errors import RecordingError
from runtime.recording import RecordingMeta, RecordingWriter, open_recording
from runtime.recording.importers import import_phyphox, import_sensorlogger, read_csv_imu
from runtime.values import FrameSample, ImuSample

SETTINGS = settings(max_examples=120, deadline=None, derandomize=True,
                    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])

# CSV-ish text: digits, separators, signs, nan/inf words, newlines, odd characters
_ALPHABET = st.sampled_from(list("0123456789.,,,-+eE \n\n\r\t;\"'x") + ["nan", "inf", "-inf", "NaN", "\x00", "é", "1e400"])
csv_text = st.lists(_ALPHABET, max_size=300).map("".join)
good_line = st.builds(lambda t, v: f"{t:.4f}," + ",".join(f"{x:.3f}" for x in v),
                      st.floats(-10, 1e4, allow_nan=False), st.lists(st.floats(-50, 50), min_size=6, max_size=6))


def _mangle(data: st.DataObject, lines: list[str]) -> bytes:
    """Valid lines with garbage spliced in and maybe cut short anywhere."""
    text = "\n".join(lines)
    if data.draw(st.booleans()):
        pos = data.draw(st.integers(0, len(text)))
        text = text[:pos] + data.draw(csv_text) + text[pos:]
    raw = text.encode("utf-8", errors="surrogatepass")
    if data.draw(st.booleans()):
        raw = raw[: data.draw(st.integers(0, len(raw)))]
    if data.draw(st.booleans()):
        raw += data.draw(st.binary(max_size=40))
    return raw


@SETTINGS
@given(data=st.data())
def test_read_csv_imu_only_raises_recording_error(data):
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "in.csv"
        header = data.draw(st.booleans())
        lines = (["t_s,ax,ay,az,gx,gy,gz"] if header else []) + data.draw(st.lists(good_line, max_size=30))
        path.write_bytes(_mangle(data, lines))
        columns = data.draw(st.sampled_from([["t_s", "ax", "ay", "az", "gx", "gy", "gz"],
                                             ["t_ms", "ax", "ay", "az"], ["t_ns", "_", "ax", "ay", "az"], None]))
        try:
            samples, problems = read_csv_imu(path, columns if columns or header else ["t_s", "ax", "ay", "az"], header)
        except RecordingError:
            return
        times = [s.t_s for s in samples]
        assert times == sorted(set(times))
        assert all(math.isfinite(v) for s in samples for v in (s.t_s, s.ax, s.ay, s.az, s.gx, s.gy, s.gz))
        assert all(isinstance(p, str) for p in problems)


def _base_recording(folder: Path) -> None:
    import numpy as np

    with RecordingWriter(folder, RecordingMeta(source="fuzz")) as w:
        for i in range(5):
            w.add_imu(ImuSample(0.01 * i, 0, 0, 9.8, 0, 0, 0))
        for i in range(2):
            w.add_frame(0.02 * i, np.zeros((6, 8, 3), np.uint8))
        from runtime.values import TruthSample

        w.add_truth(TruthSample(0.0, 0.0, 0.0, 0.0))


@SETTINGS
@given(data=st.data())
def test_open_recording_only_raises_recording_error(data):
    with tempfile.TemporaryDirectory() as tmp:
        rec = Path(tmp) / "rec"
        _base_recording(rec)
        target = data.draw(st.sampled_from(["imu.csv", "meta.yaml", "frames.csv", "truth.csv", "frames/000001.png"]))
        original = (rec / target).read_bytes().decode("latin-1").splitlines()
        (rec / target).write_bytes(_mangle(data, original))
        try:
            r = open_recording(rec)
            items = list(r.stream())
            r.imu_array(), r.truth(), r.duration_s, r.frame_times()
        except RecordingError:
            return
        times = [s.t_s for s in items if isinstance(s, ImuSample)]
        assert times == sorted(set(times)) and times
        assert all(isinstance(s, (ImuSample, FrameSample)) for s in items)
        assert math.isfinite(r.duration_s)


@SETTINGS
@given(data=st.data(), which=st.sampled_from(["sensorlogger", "phyphox"]))
def test_phone_importers_only_raise_recording_error(data, which):
    tmp = Path(tempfile.mkdtemp())
    try:
        src = tmp / "export"
        src.mkdir()
        if which == "sensorlogger":
            lines = ["time,seconds_elapsed,z,y,x"] + [f"{1_700_000_000_000_000_000 + i * 10_000_000},{i / 100},9.8,0.1,0.2"
                                                      for i in range(20)]
            names = ["TotalAcceleration.csv", "Gyroscope.csv"]
        else:
            lines = ['"Time (s)","Acceleration x (m/s^2)","Acceleration y (m/s^2)","Acceleration z (m/s^2)"'] + [
                f"{i / 100},0.1,0.2,9.8" for i in range(20)]
            names = ["Accelerometer.csv"]
        for name in names:
            (src / name).write_bytes(_mangle(data, lines))
        fn = import_sensorlogger if which == "sensorlogger" else import_phyphox
        try:
            rep = fn(src, tmp / "rec")
        except RecordingError:
            assert not (tmp / "rec").exists()
            return
        assert rep.n_imu == len(open_recording(tmp / "rec").imu_array())
    finally:
        shutil.rmtree(tmp)
