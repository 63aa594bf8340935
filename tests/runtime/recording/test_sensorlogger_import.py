"""Sensor Logger importer on realistic fixtures generated here: Android folder, iOS zip,
Accelerometer + Gravity variant, camera video, broken exports."""

from __future__ import annotations

import zipfile

import numpy as np
import pytest

from runtime.cli import main
from runtime.errors import RecordingError
from runtime.recording import open_recording
from runtime.recording.importers.sensorlogger import G0, import_sensorlogger

EPOCH_NS = 1_700_000_000_123_456_789  # [ns] beyond float precision on purpose


def motion(t_s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """True specific force with gravity (Android convention), its gravity part, and the angular rate."""
    lin = np.column_stack([0.3 * np.sin(2 * np.pi * t_s), 0.2 + 0 * t_s, 1.5 * np.sin(2 * np.pi * 1.8 * t_s)])
    grav = np.column_stack([0 * t_s, 0.8 + 0 * t_s, 9.77 + 0 * t_s])
    gyro = np.column_stack([0.05 * np.cos(t_s), -0.02 + 0 * t_s, 0.4 * np.sin(0.5 * t_s)])
    return lin + grav, grav, gyro


def _sensor_csv(t_s: np.ndarray, xyz: np.ndarray, clock: str = "both") -> str:
    lines = {"both": "time,seconds_elapsed,z,y,x", "time": "time,z,y,x", "elapsed": "seconds_elapsed,z,y,x"}[clock]
    lines = [lines]
    for t, (x, y, z) in zip(t_s, xyz):
        ns = f"{EPOCH_NS + int(round(t * 1e9))}," if clock != "elapsed" else ""
        el = f"{t + 12.5:.9f}," if clock != "time" else ""
        lines.append(f"{ns}{el}{z:.9g},{y:.9g},{x:.9g}")
    return "\n".join(lines) + "\n"


def _metadata(platform: str) -> str:
    return ("version,device name,recording epoch time,recording time,recording timezone,platform,appVersion,"
            "device id,sensors,sampleRateMs\n"
            f"3,Test Phone,1700000000123,2023-11-14_22-13-20,UTC,{platform},1.30.0,abc,"
            "\"Accelerometer|Gyroscope\",10\n")


def _export(platform: str, *, variant: str, n: int = 300, seed: int = 5, clock: str = "both") -> dict[str, str]:
    rng = np.random.default_rng(seed)
    t_acc = np.arange(n) * 0.01 + rng.uniform(-0.001, 0.001, n)
    t_acc[0] = 0.0  # the recording's clock starts at the first accelerometer sample
    t_gyr = np.arange(-2, n + 2) * 0.01 + 0.004
    total, grav, _ = motion(t_acc)
    _, grav_g, gyro = motion(t_gyr)
    files = {"Metadata.csv": _metadata(platform), "Gyroscope.csv": _sensor_csv(t_gyr, gyro, clock)}
    ios = (lambda a: a / -G0) if platform == "ios" else (lambda a: a)
    if variant == "total":
        files["TotalAcceleration.csv"] = _sensor_csv(t_acc, ios(total), clock)
    else:
        files["Accelerometer.csv"] = _sensor_csv(t_acc, ios(total - grav), clock)
        files["Gravity.csv"] = _sensor_csv(t_gyr, ios(grav_g), clock)
    files["Orientation.csv"] = "time,seconds_elapsed,qz,qy,qx,qw,roll,pitch,yaw\n"
    return files


def _check(out, n_expected: int, platform: str):
    rec = open_recording(out)
    imu = rec.imu_array()
    assert imu.shape[0] == n_expected
    total, _, gyro = motion(imu[:, 0])
    assert np.abs(imu[:, 1:4] - total).max() < 0.01  # m/s^2, Android sign, gravity included
    assert np.abs(imu[:, 4:7] - gyro).max() < 2e-3  # linear interpolation of a smooth rate
    assert imu[0, 0] == pytest.approx(0.0, abs=1e-6)
    assert rec.meta.source == "sensorlogger" and rec.meta.device == "Test Phone"
    assert rec.meta.extra["platform"] == platform and rec.meta.missing == ()
    return rec


def test_android_folder_total_acceleration(tmp_path):
    src = tmp_path / "export"
    src.mkdir()
    for name, text in _export("android", variant="total").items():
        (src / name).write_text(text)
    rep = import_sensorlogger(src, tmp_path / "rec")
    assert rep.n_imu == 300 and rep.rate_hz == pytest.approx(100, abs=2) and rep.n_frames == 0
    _check(tmp_path / "rec", 300, "android")


def test_ios_zip_in_subfolder_is_converted_to_android_convention(tmp_path):
    src = tmp_path / "2023-11-14_22-13-20.zip"
    with zipfile.ZipFile(src, "w") as zf:
        for name, text in _export("ios", variant="total").items():
            zf.writestr(f"2023-11-14_22-13-20/{name}", text)
    rep = import_sensorlogger(src, tmp_path / "rec")
    assert any("iOS export" in p for p in rep.problems)
    rec = _check(tmp_path / "rec", 300, "ios")
    assert np.median(rec.imu_array()[:, 3]) > 9.0  # flat-ish phone reads +g on z


@pytest.mark.parametrize("platform", ["android", "ios"])
def test_accelerometer_plus_gravity_variant(tmp_path, platform):
    src = tmp_path / "export"
    src.mkdir()
    for name, text in _export(platform, variant="lin+grav").items():
        (src / name).write_text(text)
    import_sensorlogger(src, tmp_path / "rec")
    _check(tmp_path / "rec", 300, platform)


@pytest.mark.parametrize("clock", ["time", "elapsed"])
def test_either_time_column_alone(tmp_path, clock):
    src = tmp_path / "export"
    src.mkdir()
    for name, text in _export("android", variant="lin+grav", clock=clock).items():
        (src / name).write_text(text)
    import_sensorlogger(src, tmp_path / "rec")
    _check(tmp_path / "rec", 300, "android")


def test_mixed_time_columns_use_seconds_elapsed(tmp_path):
    src = tmp_path / "export"
    src.mkdir()
    files = _export("android", variant="total")
    files["Gyroscope.csv"] = _export("android", variant="total", clock="elapsed")["Gyroscope.csv"]
    for name, text in files.items():
        (src / name).write_text(text)
    import_sensorlogger(src, tmp_path / "rec")
    _check(tmp_path / "rec", 300, "android")


def test_platform_guessed_without_metadata(tmp_path):
    src = tmp_path / "export"
    src.mkdir()
    for name, text in _export("ios", variant="total").items():
        if name != "Metadata.csv":
            (src / name).write_text(text)
    rep = import_sensorlogger(src, tmp_path / "rec")
    assert any("guessed ios" in p for p in rep.problems)
    assert np.median(open_recording(tmp_path / "rec").imu_array()[:, 3]) > 9.0


def test_gyro_span_trims_and_bad_rows_are_counted(tmp_path):
    files = _export("android", variant="total")
    lines = files["TotalAcceleration.csv"].splitlines()
    lines[10] = lines[10].replace(lines[10].split(",")[2], "NaN")
    lines[20] = lines[19]  # repeated time
    files["TotalAcceleration.csv"] = "\n".join(lines) + "\n"
    g = files["Gyroscope.csv"].splitlines()
    files["Gyroscope.csv"] = "\n".join(g[:1] + g[1:200]) + "\n"  # gyro stops at ~1.97 s
    src = tmp_path / "export"
    src.mkdir()
    for name, text in files.items():
        (src / name).write_text(text)
    rep = import_sensorlogger(src, tmp_path / "rec")
    assert rep.dropped == {"with NaN/non-numeric values": 1, "with time going backwards or repeating": 1}
    assert any("TotalAcceleration.csv: 2 rows dropped" in p and "(first at line 11)" in p for p in rep.problems)
    assert any("outside the gyroscope/gravity time span trimmed" in p for p in rep.problems)
    assert 190 <= rep.n_imu <= 200


def test_camera_video_becomes_frames(tmp_path):
    import cv2

    src = tmp_path / "export"
    src.mkdir()
    for name, text in _export("android", variant="total").items():
        (src / name).write_text(text)
    vw = cv2.VideoWriter(str(src / "Camera.avi"), cv2.VideoWriter_fourcc(*"MJPG"), 10.0, (64, 48))
    for i in range(12):
        vw.write(np.full((48, 64, 3), 20 * i, np.uint8))
    vw.release()
    (src / "Microphone.mp4").write_bytes(b"not a video: must be ignored")
    rep = import_sensorlogger(src, tmp_path / "rec", frame_width=32)
    assert rep.n_frames == 12
    rec = open_recording(tmp_path / "rec")
    frames = list(rec.frames())
    assert len(frames) == 12 and frames[0].image.shape == (24, 32, 3)
    assert rec.frame_times() == pytest.approx(np.arange(12) / 10.0, abs=1e-3)
    assert int(frames[5].image.mean()) == pytest.approx(100, abs=4)


def test_broken_exports_give_recording_errors(tmp_path):
    src = tmp_path / "export"
    src.mkdir()
    (src / "Gyroscope.csv").write_text("time,seconds_elapsed,z,y,x\n")
    with pytest.raises(RecordingError, match="need TotalAcceleration.csv, or Accelerometer.csv plus Gravity.csv"):
        import_sensorlogger(src, tmp_path / "rec")
    (src / "TotalAcceleration.csv").write_text("time,seconds_elapsed,a,b,c\n1,2,3,4,5\n")
    with pytest.raises(RecordingError, match="has no column for x, y, z"):
        import_sensorlogger(src, tmp_path / "rec")
    bad_zip = tmp_path / "e.zip"
    bad_zip.write_bytes(b"PK\x03\x04 truncated garbage")
    with pytest.raises(RecordingError, match="not a folder or a zip"):
        import_sensorlogger(bad_zip, tmp_path / "rec")
    assert not (tmp_path / "rec").exists()


def test_cli_sensorlogger(tmp_path, capsys):
    src = tmp_path / "export"
    src.mkdir()
    for name, text in _export("android", variant="total").items():
        (src / name).write_text(text)
    assert main(["import", "sensorlogger", str(src), "--out", str(tmp_path / "rec")]) == 0
    assert "300 IMU samples, 2.99 s" in capsys.readouterr().out
    assert main(["import", "sensorlogger", str(src), "--out", str(tmp_path / "rec2"), "--columns", "t_s"]) == 2


@pytest.mark.parametrize("variant", ["total", "lin+grav"])
def test_ios_export_in_mps2_and_in_g_import_to_the_same_values(tmp_path, variant):
    """Recent iOS exports are already in m/s^2 (Gravity.csv reads 9.807); older ones in g (issue 19)."""
    files_g = _export("ios", variant=variant)
    files_mps2 = {name: text for name, text in files_g.items()}
    for name, text in _export("android", variant=variant).items():  # same motion, m/s^2, then iOS sign
        if name.endswith("Acceleration.csv") or name in ("Accelerometer.csv", "Gravity.csv"):
            files_mps2[name] = _negate_values(text)
    arrays = []
    for tag, files in (("g", files_g), ("mps2", files_mps2)):
        src = tmp_path / f"export-{tag}"
        src.mkdir()
        for name, text in files.items():
            (src / name).write_text(text)
        rep = import_sensorlogger(src, tmp_path / f"rec-{tag}")
        assert any("iOS export" in p for p in rep.problems)
        arrays.append(_check(tmp_path / f"rec-{tag}", 300, "ios").imu_array())
    np.testing.assert_allclose(arrays[0], arrays[1], atol=1e-4)
    assert 9.0 < np.median(np.linalg.norm(arrays[1][:, 1:4], axis=1)) < 10.5


def _negate_values(csv_text: str) -> str:
    """Negate the z, y, x columns of a Sensor Logger CSV (the iOS sign), keeping the times."""
    head, *rows = csv_text.strip().splitlines()
    n_time = head.split(",").index("z")
    out = [head]
    for row in rows:
        f = row.split(",")
        out.append(",".join(f[:n_time] + [f"{-float(v):.9g}" for v in f[n_time:]]))
    return "\n".join(out) + "\n"


def test_seconds_read_as_nanoseconds_rate_is_refused(tmp_path, capsys):
    src = tmp_path / "export"
    src.mkdir()
    files = _export("android", variant="total", clock="time")
    for name, text in files.items():  # times written in seconds in the ns column: 1e-9 s per sample
        if name != "Metadata.csv" and "time," in text:
            head, *rows = text.strip().splitlines()
            text = "\n".join([head] + [f"{i}," + r.split(",", 1)[1] for i, r in enumerate(rows)]) + "\n"
        (src / name).write_text(text)
    assert main(["import", "sensorlogger", str(src), "--out", str(tmp_path / "rec")]) == 2
    err = capsys.readouterr().err
    assert "sample rate of 1e+09 Hz" in err and "'time'" in err
    assert not (tmp_path / "rec").exists()


def test_the_barometer_is_imported_on_the_accelerometer_clock(tmp_path):
    """Issue 22: Barometer.csv (time, seconds_elapsed, relativeAltitude, pressure in hPa) -> pressure.csv."""
    from runtime.recording.pressure import read_pressure

    files = _export("android", variant="total")
    t_b = np.arange(-3, 30) * 0.1 + 0.05
    rows = ["time,seconds_elapsed,relativeAltitude,pressure"]
    rows += [f"{EPOCH_NS + int(round(t * 1e9))},{t + 12.5:.9f},{-0.1 * k:.3f},{1009.5 + 0.01 * k:.4f}"
             for k, t in enumerate(t_b)]
    rows.append(f"{EPOCH_NS + int(round(1.0 * 1e9))},13.5,0.0,1009.6")  # back in time: dropped
    files["Barometer.csv"] = "\n".join(rows) + "\n"
    src = tmp_path / "export"
    src.mkdir()
    for name, text in files.items():
        (src / name).write_text(text)
    rep = import_sensorlogger(src, tmp_path / "rec")
    stream = read_pressure(tmp_path / "rec")
    assert stream is not None and len(stream.samples) == len(t_b)
    assert stream.samples[3].t_s == pytest.approx(0.05, abs=1e-6)  # the clock of the first accelerometer sample
    assert stream.samples[0].hpa == pytest.approx(1009.5)
    assert any("Barometer.csv" in p and "1 " in p for p in rep.problems), rep.problems  # said, not silent
