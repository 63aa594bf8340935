"""Broken recordings: fatal problems in one message, bad rows dropped and counted with line numbers."""

from __future__ import annotations

import numpy as np
import pytest

from runtime.errors import RecordingError
from runtime.recording import RecordingMeta, RecordingWriter, open_recording
from runtime.values import ImuSample, TruthSample


def _write(path, n_imu=20, n_frames=0, truth=False, video=False):
    with RecordingWriter(path, RecordingMeta(source="test"), video=video) as w:
        for i in range(n_imu):
            w.add_imu(ImuSample(0.01 * i, 0.0, 0.0, 9.81, 0.0, 0.0, 0.1))
        for i in range(n_frames):
            w.add_frame(0.05 * i, np.full((12, 16, 3), 10 * i, np.uint8))
        if truth:
            w.add_truth(TruthSample(0.0, 0.0, 0.0, 0.0))
    return path


def _imu_text(rows: list[str]) -> str:
    return "t_s,ax,ay,az,gx,gy,gz\n" + "".join(r + "\n" for r in rows)


def _good_row(t: float) -> str:
    return f"{t:.6f},0,0,9.81,0,0,0"


def test_every_fatal_problem_in_one_message(tmp_path):
    rec = _write(tmp_path / "rec", n_frames=3, truth=True)
    (rec / "meta.yaml").write_text("format: arianna-recording/9\nimu_rate_hz: fast\n")
    (rec / "imu.csv").write_text("time,ax,ay,az\n0,0,0,9.8\n")
    (rec / "truth.csv").write_text("t_s,x,y\n")
    (rec / "frames" / "000001.png").unlink()
    with pytest.raises(RecordingError) as info:
        open_recording(rec)
    msg = str(info.value)
    assert "5 problems" in msg
    assert "unknown format version 'arianna-recording/9'" in msg
    assert "imu_rate_hz must be a number" in msg
    assert "imu.csv: line 1: bad header" in msg and "missing column(s) t_s, gx, gy, gz" in msg
    assert "truth.csv: line 1: bad header" in msg and "heading" in msg
    assert "frames/000001.png (line 3)" in msg
    assert str(rec) in msg


def test_missing_files_are_fatal(tmp_path):
    rec = _write(tmp_path / "rec")
    (rec / "meta.yaml").unlink()
    (rec / "imu.csv").unlink()
    with pytest.raises(RecordingError, match=r"(?s)meta.yaml is missing.*imu.csv is missing"):
        open_recording(rec)
    with pytest.raises(RecordingError, match="does not exist"):
        open_recording(tmp_path / "nothing")
    (tmp_path / "file.csv").write_text("x")
    with pytest.raises(RecordingError, match="is a file"):
        open_recording(tmp_path / "file.csv")


def test_meta_yaml_garbage_is_reported(tmp_path):
    rec = _write(tmp_path / "rec")
    (rec / "meta.yaml").write_text("format: [unclosed\n  - : :\n")
    with pytest.raises(RecordingError, match="meta.yaml is not valid YAML at line"):
        open_recording(rec)
    (rec / "meta.yaml").write_bytes(b"\xff\xfe\x00garbage")
    with pytest.raises(RecordingError, match="meta.yaml is not UTF-8"):
        open_recording(rec)
    (rec / "meta.yaml").write_text("- just\n- a list\n")
    with pytest.raises(RecordingError, match="expected a mapping"):
        open_recording(rec)


def test_nan_inf_and_non_numeric_rows_are_dropped_and_counted(tmp_path):
    rec = _write(tmp_path / "rec")
    rows = [_good_row(0.01 * i) for i in range(10)]
    rows[2] = "0.020000,nan,0,9.81,0,0,0"  # line 4
    rows[5] = "0.050000,0,inf,9.81,0,0,0"  # line 7
    rows[7] = "0.070000,0,0,abc,0,0,0"  # line 9
    rows[8] = "0.080000,0,0,,0,0,0"  # line 10
    (rec / "imu.csv").write_text(_imu_text(rows))
    r = open_recording(rec)
    got = r.imu_array()
    assert got.shape == (6, 7)
    assert not np.isnan(got).any()
    assert r.problems == ["imu.csv: 4 rows dropped: 4 with NaN/non-numeric values (first at line 4)"]


def test_time_reversals_and_duplicates_are_dropped(tmp_path):
    rec = _write(tmp_path / "rec")
    times = [0.0, 0.01, 0.02, 0.02, 0.03, 0.015, 0.04, 0.05]
    rows = [_good_row(t) for t in times]
    rows.insert(3, "0.025,1,2")  # line 5: wrong number of fields
    (rec / "imu.csv").write_text(_imu_text(rows))
    r = open_recording(rec)
    assert [s.t_s for s in r.imu()] == pytest.approx([0.0, 0.01, 0.02, 0.03, 0.04, 0.05])
    assert r.problems == [
        "imu.csv: 3 rows dropped: 1 with the wrong number of fields (first at line 5), "
        "2 with time going backwards or repeating (first at line 6)"
    ]


def test_truncated_last_line_is_dropped(tmp_path):
    rec = _write(tmp_path / "rec")
    text = _imu_text([_good_row(0.01 * i) for i in range(5)]) + "0.050000,0,0,9.8"
    (rec / "imu.csv").write_text(text)
    r = open_recording(rec)
    assert len(r.imu_array()) == 5
    assert r.problems == ["imu.csv: 1 row dropped: 1 cut short at the end of the file (truncated last line) (first at line 7)"]
    assert r.duration_s == pytest.approx(0.04)


def test_problems_update_while_iterating(tmp_path):
    rec = _write(tmp_path / "rec")
    rows = [_good_row(0.01 * i) for i in range(6)]
    rows[1] = "x,0,0,9.81,0,0,0"
    (rec / "imu.csv").write_text(_imu_text(rows))
    r = open_recording(rec)
    assert r.problems == []
    it = r.imu()
    next(it), next(it)
    assert r.problems == ["imu.csv: 1 row dropped: 1 with NaN/non-numeric values (first at line 3)"]
    list(it)
    list(r.imu())  # a second pass does not double the count
    assert r.problems == ["imu.csv: 1 row dropped: 1 with NaN/non-numeric values (first at line 3)"]


def test_imu_without_usable_rows_is_fatal(tmp_path):
    rec = _write(tmp_path / "rec")
    (rec / "imu.csv").write_text(_imu_text(["nan,0,0,0,0,0,0", "1,2"]))
    with pytest.raises(RecordingError, match="imu.csv has no usable IMU sample.*2 rows dropped"):
        open_recording(rec)
    (rec / "imu.csv").write_text("t_s,ax,ay,az,gx,gy,gz\n")
    with pytest.raises(RecordingError, match="no data rows"):
        open_recording(rec)
    (rec / "imu.csv").write_bytes(b"\x89PNG\r\n\x1a\n\x00\x00\x00binary")
    with pytest.raises(RecordingError, match="imu.csv: line 1 is not a text CSV header"):
        open_recording(rec)


def test_frames_listed_but_missing_are_fatal(tmp_path):
    rec = _write(tmp_path / "rec", n_frames=9)
    for i in (2, 3, 4, 5, 6, 7):
        (rec / "frames" / f"{i:06d}.png").unlink()
    with pytest.raises(RecordingError) as info:
        open_recording(rec)
    msg = str(info.value)
    assert "frames.csv lists 6 frame(s) that do not exist: frames/000002.png (line 4)" in msg
    assert "and 1 more" in msg


def test_video_frames_past_the_end_are_fatal(tmp_path):
    rec = _write(tmp_path / "rec", n_frames=4, video=True)
    with open(rec / "frames.csv", "a") as fh:
        fh.write("0.500000,9\n")
    with pytest.raises(RecordingError, match=r"1 frame\(s\) past the end of frames.avi \(4 frames\), first at line 6"):
        open_recording(rec)


def test_frames_csv_without_frames_is_fatal_and_frames_without_csv_ignored(tmp_path):
    rec = _write(tmp_path / "rec", n_frames=2)
    (rec / "frames.csv").rename(rec / "frames.csv.bak")
    r = open_recording(rec)
    assert not r.has_frames
    assert r.problems == ["frames.csv is missing, so the frames have no times and are ignored"]
    (rec / "frames.csv.bak").rename(rec / "frames.csv")
    for p in (rec / "frames").iterdir():
        p.unlink()
    (rec / "frames").rmdir()
    with pytest.raises(RecordingError, match="neither a frames/ folder nor frames.mp4/frames.avi"):
        open_recording(rec)


def test_corrupt_png_is_skipped_and_counted(tmp_path):
    rec = _write(tmp_path / "rec", n_frames=5)
    (rec / "frames" / "000003.png").write_bytes(b"\x89PNG\r\n\x1a\nnot really a png")
    r = open_recording(rec)
    frames = list(r.frames())
    assert [f.index for f in frames] == [0, 1, 2, 4]
    assert r.problems == ["frames.csv: 1 frame dropped: 1 that could not be decoded (first at line 5)"]
    assert sum(1 for _ in r.stream()) == 20 + 4


def test_bad_frames_csv_rows_are_dropped(tmp_path):
    rec = _write(tmp_path / "rec", n_frames=4)
    (rec / "frames.csv").write_text("t_s,frame\n0.0,0\n0.05,1.5\n0.04,2\nnan,3\n0.2,3\n")
    r = open_recording(rec)
    assert [f.index for f in r.frames()] == [0, 3]
    assert r.problems == [
        "frames.csv: 3 rows dropped: 2 with NaN/non-numeric values (first at line 3), "
        "1 with time going backwards or repeating (first at line 4)"
    ]


def test_truncated_video_frames_are_skipped_and_counted(tmp_path):
    rng = np.random.default_rng(4)
    with RecordingWriter(tmp_path / "rec", RecordingMeta(source="test"), video=True) as w:
        w.add_imu(ImuSample(0.0, 0.0, 0.0, 9.81, 0.0, 0.0, 0.0))
        for i in range(10):
            w.add_frame(0.05 * i, rng.integers(0, 255, (48, 64, 3), dtype=np.uint8))
    video = tmp_path / "rec" / "frames.avi"
    data = video.read_bytes()
    video.write_bytes(data[: int(len(data) * 0.6)])
    r = open_recording(tmp_path / "rec")
    indices = [f.index for f in r.frames()]
    assert 3 <= len(indices) < 10 and indices == list(range(len(indices)))
    lost = 10 - len(indices)
    assert r.problems == [f"frames.csv: {lost} frames dropped: {lost} that could not be decoded "
                          f"(first at line {len(indices) + 2})"]


def test_long_and_binary_lines_are_dropped_not_loaded(tmp_path):
    rec = _write(tmp_path / "rec")
    text = _imu_text([_good_row(0.0), "9" * 25_000, "0.01\x00,0,0,9.81,0,0,0", _good_row(0.02)]).encode()
    (rec / "imu.csv").write_bytes(text.replace(b"\x00", b"\x00\xff"))
    r = open_recording(rec)
    assert [s.t_s for s in r.imu()] == [0.0, 0.02]
    assert r.problems == ["imu.csv: 2 rows dropped: 1 longer than 10000 characters (first at line 3), "
                          "1 with binary (non-text) bytes (first at line 4)"]
