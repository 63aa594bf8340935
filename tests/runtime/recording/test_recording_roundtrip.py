"""Writer -> reader round trips: IMU, PNG frames, video frames, truth, meta, atomic replace."""

from __future__ import annotations

import math

import numpy as np
import pytest

from runtime.camera import CameraModel
from runtime.errors import RecordingError
from runtime.recording import FORMAT, RecordingMeta, RecordingWriter, open_recording
from runtime.values import FrameSample, ImuSample, TruthSample


def _imu(n: int, rng: np.random.Generator) -> list[ImuSample]:
    t = np.cumsum(0.01 + rng.uniform(-0.003, 0.003, n))
    v = rng.normal(0, 1, (n, 6)) + np.array([0, 0, 9.81, 0, 0, 0])
    return [ImuSample(float(t[i]), *map(float, v[i])) for i in range(n)]


def _image(i: int, h: int = 144, w: int = 192) -> np.ndarray:
    """A frame whose content encodes its number (a bright bar at a number-dependent column)."""
    img = np.full((h, w, 3), 40, np.uint8)
    img[:, 10 + 7 * i : 14 + 7 * i] = (255, 200, 100)
    return img


META = RecordingMeta(device="test phone", source="test", imu_rate_hz=100.0,
                     camera=CameraModel(width=192, height=144, fx=140.0, fy=141.0, cx=95.0, cy=71.0,
                                        height_m=1.2, pitch_deg=25.0),
                     venue_id="demo-museum", route=("a", "b", "c"), extra={"seed": 7, "scenario": "s-path"})


def test_imu_truth_meta_round_trip(tmp_path):
    rng = np.random.default_rng(1)
    imu = _imu(500, rng)
    truth = [TruthSample(0.1 * i, 0.5 * i, -0.25 * i, 0.01 * i - 1.0) for i in range(40)]
    with RecordingWriter(tmp_path / "rec", META) as w:
        for s in imu:
            w.add_imu(s)
        for s in truth:
            w.add_truth(s)
    rec = open_recording(tmp_path / "rec")
    assert rec.meta == META
    assert rec.meta.extra == {"seed": 7, "scenario": "s-path"}
    assert rec.meta.format == FORMAT
    got = list(rec.imu())
    assert len(got) == 500
    for a, b in zip(got, imu):
        assert a.t_s == pytest.approx(b.t_s, abs=1e-6)
        for k in ("ax", "ay", "az", "gx", "gy", "gz"):
            assert getattr(a, k) == pytest.approx(getattr(b, k), rel=1e-6, abs=1e-12)
        assert math.isnan(a.mx)
    arr = rec.imu_array()
    assert arr.shape == (500, 7)
    assert arr[:, 0] == pytest.approx([s.t_s for s in imu], abs=1e-6)
    assert rec.has_truth
    t = rec.truth()
    assert len(t) == 40 and t[5].x_m == pytest.approx(2.5) and t[39].heading_rad == pytest.approx(-0.61)
    assert rec.duration_s == pytest.approx(imu[-1].t_s, abs=1e-6)
    assert rec.problems == []
    assert not rec.has_frames and list(rec.frames()) == []


@pytest.mark.parametrize("video", [False, True])
def test_frames_round_trip_and_merged_stream(tmp_path, video):
    rng = np.random.default_rng(2)
    imu = _imu(100, rng)
    with RecordingWriter(tmp_path / "rec", META, video=video) as w:
        for s in imu:
            w.add_imu(s)
        for i in range(10):
            w.add_frame(0.05 + 0.1 * i, _image(i))
    rec = open_recording(tmp_path / "rec")
    assert (tmp_path / "rec" / ("frames.avi" if video else "frames")).exists()
    assert rec.frame_times() == pytest.approx([0.05 + 0.1 * i for i in range(10)])
    frames = list(rec.frames())
    assert [f.index for f in frames] == list(range(10))
    for i, f in enumerate(frames):
        assert f.image.shape == (144, 192, 3)
        col = int(np.argmax(f.image[70, :, 2]))  # the red channel of the bar peaks at the bar
        assert 10 + 7 * i <= col <= 14 + 7 * i
        if not video:
            assert np.array_equal(f.image, _image(i))  # PNG is lossless
    small = next(rec.frames(width=96))
    assert small.image.shape == (72, 96, 3)
    stream = list(rec.stream())
    assert len(stream) == 110
    times = [s.t_s for s in stream]
    assert times == sorted(times)
    assert sum(isinstance(s, FrameSample) for s in stream) == 10
    assert rec.problems == []


def test_magnetometer_columns_round_trip_with_gaps(tmp_path):
    with RecordingWriter(tmp_path / "rec", META, magnetometer=True) as w:
        w.add_imu(ImuSample(0.0, 0, 0, 9.8, 0, 0, 0, 20.0, -5.0, 40.0))
        w.add_imu(ImuSample(0.01, 0, 0, 9.8, 0, 0, 0))  # no magnetometer reading: empty fields
    rec = open_recording(tmp_path / "rec")
    a, b = list(rec.imu())
    assert rec.has_magnetometer
    assert (a.mx, a.my, a.mz) == (20.0, -5.0, 40.0)
    assert math.isnan(b.mx) and b.az == pytest.approx(9.8)
    assert rec.problems == []


def test_exception_leaves_existing_recording_untouched(tmp_path):
    dest = tmp_path / "rec"
    with RecordingWriter(dest, META) as w:
        w.add_imu(ImuSample(0.0, 1, 2, 3, 4, 5, 6))
    before = (dest / "imu.csv").read_bytes()
    with pytest.raises(ZeroDivisionError):
        with RecordingWriter(dest, META) as w:
            w.add_imu(ImuSample(0.0, 9, 9, 9, 9, 9, 9))
            w.add_frame(0.0, _image(0))
            1 / 0
    assert (dest / "imu.csv").read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["rec"]  # staging folder removed


def test_clean_close_replaces_existing_recording(tmp_path):
    dest = tmp_path / "rec"
    for value in (1.0, 2.0):
        with RecordingWriter(dest, META) as w:
            w.add_imu(ImuSample(0.0, value, 0, 9.8, 0, 0, 0))
    assert next(open_recording(dest).imu()).ax == 2.0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["rec"]


def test_writer_refuses_bad_samples(tmp_path):
    with RecordingWriter(tmp_path / "rec", META) as w:
        w.add_imu(ImuSample(1.0, 0, 0, 9.8, 0, 0, 0))
        with pytest.raises(RecordingError, match="not after"):
            w.add_imu(ImuSample(1.0, 0, 0, 9.8, 0, 0, 0))
        with pytest.raises(RecordingError, match="not after"):
            w.add_imu(ImuSample(1.0000004, 0, 0, 9.8, 0, 0, 0))  # same time at 1 us
        with pytest.raises(RecordingError, match="non-finite"):
            w.add_imu(ImuSample(2.0, math.nan, 0, 9.8, 0, 0, 0))
        with pytest.raises(RecordingError, match="uint8"):
            w.add_frame(0.0, np.zeros((4, 4), dtype=np.float32))
    assert len(open_recording(tmp_path / "rec").imu_array()) == 1


def test_gray_frames_are_stored_as_bgr(tmp_path):
    with RecordingWriter(tmp_path / "rec", META) as w:
        w.add_imu(ImuSample(0.0, 0, 0, 9.8, 0, 0, 0))
        w.add_frame(0.0, np.full((8, 10), 77, np.uint8))
    (frame,) = open_recording(tmp_path / "rec").frames()
    assert frame.image.shape == (8, 10, 3) and int(frame.image[0, 0, 0]) == 77


def test_side_files_and_their_names(tmp_path):
    with RecordingWriter(tmp_path / "rec", META) as w:
        w.add_imu(ImuSample(0.0, 0, 0, 9.8, 0, 0, 0))
        w.write_text("truth_steps.csv", "t_s\n0.5\n")
        for bad in ("imu.csv", "../x", ".hidden", ""):
            with pytest.raises(RecordingError, match="plain file name"):
                w.write_text(bad, "x")
    assert (tmp_path / "rec" / "truth_steps.csv").read_text() == "t_s\n0.5\n"
    assert open_recording(tmp_path / "rec").problems == []


def test_stale_staging_of_a_killed_writer_is_removed(tmp_path):
    import subprocess
    import sys

    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True)
    stale = tmp_path / f".rec.staging-{int(dead.stdout)}-abcdef"
    stale.mkdir()
    (stale / "imu.csv").write_text("t_s,ax\n")
    unrelated = tmp_path / ".other.staging-1-abcdef"
    unrelated.mkdir()
    with RecordingWriter(tmp_path / "rec", META) as w:
        w.add_imu(ImuSample(0.0, 0, 0, 9.8, 0, 0, 0))
    assert not stale.exists() and unrelated.exists()


def test_unwritable_destination_is_a_recording_error(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    with pytest.raises(RecordingError, match="cannot write a recording here"):
        RecordingWriter(blocker / "rec", META)
