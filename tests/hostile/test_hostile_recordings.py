"""Hostile recordings, images and phone exports (issue 24: F6, F10, F11, F12, F13, F14 and parts of F18).

Each case is built here, small, and run through the real command under a 1 GiB address-space
limit: a decoder that trusted an image's header would need more than that.
"""

from __future__ import annotations

import json

import pytest

from tests.hostile.hostile_helpers import make_recording, png_header_only, run_cli

MEM_MB = 1024  # [MiB] decoding a 20000x20000 image needs 1.2 GB


def test_f6_a_20000x20000_png_given_to_vision_is_refused_from_its_header(tmp_path):
    image = png_header_only(tmp_path / "huge.png", 20000, 20000)
    r = run_cli("vision", image, mem_mb=MEM_MB, watch=tmp_path)
    r.assert_clean_error(2, "20000x20000", "--max-pixels", str(image))
    assert not r.created


def test_f6_max_pixels_lowers_the_limit(tmp_path):
    image = png_header_only(tmp_path / "wide.png", 4000, 3000)
    r = run_cli("vision", image, "--max-pixels", "1000000", mem_mb=MEM_MB)
    r.assert_clean_error(2, "4000x3000", "1,000,000")


def test_f6_a_huge_frame_in_a_recording_is_dropped_counted_and_reported(tmp_path):
    rec = make_recording(tmp_path / "rec", n_frames=3)
    png_header_only(rec / "frames" / "000001.png", 20000, 20000)
    r = run_cli("vision", rec, "--json", mem_mb=MEM_MB)
    assert r.rc == 0 and "Traceback" not in r.text, r.text[-2000:]
    summary = json.loads(r.out.splitlines()[-1])
    assert summary["frames"] == 2
    assert summary["dropped_frames"] == 1
    assert "larger than 50,000,000 pixels" in " ".join(summary["problems"])


def test_f14_a_frame_index_of_twenty_digits_is_a_dropped_row(tmp_path):
    rec = make_recording(tmp_path / "rec", n_frames=2)
    (rec / "frames.csv").write_text("t_s,frame\n0.0,0\n0.1,99999999999999999999\n0.2,1\n")
    r = run_cli("vision", rec, "--json", mem_mb=MEM_MB)
    assert r.rc == 0 and "Traceback" not in r.text, r.text[-2000:]
    summary = json.loads(r.out.splitlines()[-1])
    assert summary["frames"] == 2
    assert any("frame index over" in p and "line 3" in p for p in summary["problems"])


ABSURD = [("fx", "1.0e-300", "camera.fx"), ("fx", "1.0e+300", "camera.fx"), ("rate", "1.0e+300", "imu_rate_hz")]


@pytest.mark.parametrize(("key", "value", "named"), ABSURD)
def test_f13_f14_absurd_meta_values_are_refused_naming_the_key(tmp_path, key, value, named):
    rec = make_recording(tmp_path / "rec", **{key: value})
    r = run_cli("navigate", "demo-museum", "--recording", rec, "--to", "cafe", "--start", "entrance",
                mem_mb=MEM_MB, watch=tmp_path)
    r.assert_clean_error(2, "meta.yaml", named, "physical range")
    assert "overflow" not in r.err.lower()
    assert not (r.created | r.changed | r.removed)


def test_f13_every_absurd_camera_value_is_named_at_once(tmp_path):
    rec = make_recording(tmp_path / "rec")
    (rec / "meta.yaml").write_text(
        "format: arianna-recording/1\nimu_rate_hz: 100\ncamera: {width: 100000000, height: 144, fx: 150, fy: 150, "
        "cx: -1.0e300, cy: 71.5, height_m: -1.1, pitch_deg: 720}\n")
    r = run_cli("vision", rec, mem_mb=MEM_MB)
    r.assert_clean_error(2, "camera.width", "camera.cx", "camera.height_m", "camera.pitch_deg")


def test_f14_an_empty_csv_delimiter_is_a_usage_error(tmp_path):
    src = tmp_path / "data.csv"
    src.write_text("t_s,ax,ay,az,gx,gy,gz\n" + "".join(f"{k / 100},0,0,9.81,0,0,0\n" for k in range(50)))
    r = run_cli("import", "csv", src, "--out", tmp_path / "rec", "--delimiter", "", watch=tmp_path)
    r.assert_clean_error(2, "--delimiter")
    assert not r.created


def test_f18_an_import_rate_of_1e_300_is_a_usage_error(tmp_path):
    src = tmp_path / "data.csv"
    src.write_text("ax,ay,az,gx,gy,gz\n" + "0,0,9.81,0,0,0\n" * 50)
    r = run_cli("import", "csv", src, "--out", tmp_path / "rec", "--rate", "1e-300", watch=tmp_path)
    r.assert_clean_error(2, "--rate", "Hz")
    assert not r.created


def test_f14_a_sensor_logger_metadata_field_over_131072_characters(tmp_path):
    export = tmp_path / "export"
    export.mkdir()
    (export / "Metadata.csv").write_text("version,device name\n3," + "x" * 200_000 + "\n")
    rows = "".join(f"{1_700_000_000_000_000_000 + k * 10_000_000},{k * 0.01:.2f},9.81,0.0,0.0\n" for k in range(200))
    (export / "TotalAcceleration.csv").write_text("time,seconds_elapsed,z,y,x\n" + rows)
    (export / "Gyroscope.csv").write_text("time,seconds_elapsed,z,y,x\n" + rows.replace("9.81", "0.0"))
    r = run_cli("import", "sensorlogger", export, "--out", tmp_path / "rec", mem_mb=MEM_MB)
    assert r.rc == 0 and "Traceback" not in r.text, r.text[-2000:]
    assert (tmp_path / "rec" / "imu.csv").is_file()


def test_f14_a_5000_digit_integer_in_geojson_is_named(tmp_path):
    src = tmp_path / "big.geojson"
    src.write_text('{"type": "FeatureCollection", "features": [{"type": "Feature", "properties": {}, '
                   '"geometry": {"type": "Point", "coordinates": [' + "9" * 5000 + ', 0]}}]}')
    r = run_cli("import-geojson", src, "--out", tmp_path / "v", watch=tmp_path)
    r.assert_clean_error(2, "big.geojson", "number")
    assert not r.created


def _rows_with_glitch(n: int = 600, line: int = 7) -> list[str]:
    rows = [f"{k / 100:.2f},0.0,0.0,9.81,0.0,0.0,0.0" for k in range(n)]
    rows[line - 2] = "1000000000.0,0.0,0.0,9.81,0.0,0.0,0.0"  # line 1 is the header
    return rows


def test_f12_one_far_future_timestamp_costs_one_row_in_steps_and_navigate(tmp_path):
    rec = make_recording(tmp_path / "rec", imu_rows=_rows_with_glitch())
    r = run_cli("steps", rec, "--json", mem_mb=MEM_MB)
    assert r.rc == 0 and "Traceback" not in r.text, r.text[-2000:]
    assert "1000000000" not in r.out.splitlines()[-1]
    assert "1 row dropped" in r.text and "clock glitch" in r.text and "line 7" in r.text
    r = run_cli("navigate", "demo-museum", "--recording", rec, "--to", "cafe", "--start", "entrance", "--json",
                mem_mb=MEM_MB)
    assert r.rc == 0 and "Traceback" not in r.text, r.text[-2000:]
    summary = json.loads(r.out.splitlines()[-1])
    assert summary["dropped_imu_rows"] == 1
    assert any("clock glitch" in p and "line 7" in p for p in summary["problems"])


def test_f12_the_csv_importer_drops_the_lone_glitch_only(tmp_path):
    src = tmp_path / "data.csv"
    src.write_text("t_s,ax,ay,az,gx,gy,gz\n" + "\n".join(_rows_with_glitch()[1:]) + "\n")
    r = run_cli("import", "csv", src, "--out", tmp_path / "rec", "--json", mem_mb=MEM_MB)
    assert r.rc == 0 and "Traceback" not in r.text, r.text[-2000:]
    summary = json.loads(r.out.splitlines()[-1])
    assert summary["n_imu"] == 598, summary


def _walking_rows(n: int) -> list[str]:
    import math

    return [f"{k / 100:.2f},{0.3 * math.sin(k / 10):.3f},0.0,{9.81 + 2 * math.sin(k * 2 * math.pi / 55):.3f},0,0,0"
            for k in range(n)]


def test_f10_steps_streams_a_recording_memory_does_not_grow_with_its_length(tmp_path):
    """12x more rows must not cost memory: the samples are never all held (10 M rows needed 3.44 GB)."""
    peaks = []
    for n in (10_000, 120_000):
        rec = make_recording(tmp_path / f"rec{n}", imu_rows=_walking_rows(n))
        r = run_cli("steps", rec, "--json", report_rss=True, mem_mb=MEM_MB)
        assert r.rc == 0 and "Traceback" not in r.text, r.text[-2000:]
        assert json.loads(r.out.splitlines()[-1])["duration_s"] == pytest.approx((n - 1) / 100)
        peaks.append(r.max_rss_mb)
    assert peaks[1] - peaks[0] < 8.0, peaks  # a list of 110 000 more ImuSamples alone is ~20 MB


def _walking_csv(path, n: int):
    """An IMU CSV of ``n`` rows (epoch nanoseconds, 100 Hz) of a swaying, stepping phone."""
    rows = _walking_rows(n)
    with open(path, "w") as fh:
        fh.write("t_ns,ax,ay,az,gx,gy,gz\n")
        for k, row in enumerate(rows):
            fh.write(f"{1_600_000_000_000_000_000 + k * 10_000_000}," + row.split(",", 1)[1] + "\n")
    return path


@pytest.mark.parametrize("command", ["import", "steps"])
def test_f10_a_csv_is_streamed_memory_does_not_grow_with_its_length(tmp_path, command):
    """12x more rows must not cost memory in `import csv` or `steps FILE.csv` (10 M rows took 4.98 and
    3.44 GB): rows are read, checked and written a chunk (32 768 rows) at a time, here 1 then 2 chunks."""
    peaks = []
    for n in (3_000, 36_000):
        src = _walking_csv(tmp_path / f"walk{n}.csv", n)
        if command == "import":
            out = tmp_path / f"rec{n}"
            r = run_cli("import", "csv", src, "--out", out, "--json", report_rss=True, mem_mb=MEM_MB)
            assert r.rc == 0 and "Traceback" not in r.text, r.text[-2000:]
            summary = json.loads(r.out.splitlines()[-1])
            assert (summary["n_imu"], summary["rate_hz"]) == (n, 100.0)
            assert sum(1 for _ in open(out / "imu.csv")) == n + 1
        else:
            r = run_cli("steps", src, "--columns", "t_ns,ax,ay,az,gx,gy,gz", "--json", report_rss=True,
                        mem_mb=MEM_MB)
            assert r.rc == 0 and "Traceback" not in r.text, r.text[-2000:]
            assert json.loads(r.out.splitlines()[-1])["duration_s"] == pytest.approx((n - 1) / 100)
        peaks.append(r.max_rss_mb)
    assert peaks[1] - peaks[0] < 10.0, peaks  # read whole, 33 000 more rows cost 18 MB (streamed: ~5)


def test_f10_a_streamed_csv_keeps_the_importers_clear_errors(tmp_path):
    """Nanoseconds read as seconds: exit 2 with the unit to use, nothing written (the chunk edges' own
    checks are in tests/runtime/recording/test_csv_import.py)."""
    src = _walking_csv(tmp_path / "walk.csv", 3_000)
    r = run_cli("import", "csv", src, "--out", tmp_path / "rec", "--columns", "t_s,ax,ay,az,gx,gy,gz",
                mem_mb=MEM_MB, watch=tmp_path)
    r.assert_clean_error(2, "time column 't_s' gives a sample rate of 1e-07 Hz", "use t_ns in --columns")
    assert not (r.created or r.changed or r.removed)
    r = run_cli("steps", src, "--columns", "t_s,ax,ay,az,gx,gy,gz", mem_mb=MEM_MB)
    r.assert_clean_error(2, "use t_ns in --columns instead of t_s")


def test_f11_a_truncated_video_reports_the_frames_it_lost(tmp_path):
    import cv2
    import numpy as np

    path = tmp_path / "walk.avi"
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), 10, (192, 144))
    rng = np.random.default_rng(24)
    for _ in range(40):
        writer.write(rng.integers(0, 255, (144, 192, 3), dtype=np.uint8))
    writer.release()
    path.write_bytes(path.read_bytes()[: path.stat().st_size // 2])  # the copy was cut off half way
    r = run_cli("vision", path, "--json", mem_mb=MEM_MB)
    assert r.rc == 0 and "Traceback" not in r.text, r.text[-2000:]
    summary = json.loads(r.out.splitlines()[-1])
    assert 0 < summary["frames"] < 40 and summary["dropped_frames"] == 40 - summary["frames"]
    assert "could not be decoded" in summary["problems"][0]
    text = run_cli("vision", path, mem_mb=MEM_MB)
    assert "frame(s) dropped" in text.out and "note: walk.avi" in text.out
