"""phyphox importer on realistic exports generated here: zip and folder, header spellings, units,
semicolon/decimal-comma CSVs, linear-acceleration-only and broken exports."""

from __future__ import annotations

import math
import zipfile

import numpy as np
import pytest

from runtime.cli import main
from runtime.errors import RecordingError
from runtime.recording import open_recording
from runtime.recording.importers.phyphox import classify_header, import_phyphox

ACC_HEADER = '"Time (s)","Acceleration x (m/s^2)","Acceleration y (m/s^2)","Acceleration z (m/s^2)"'
GYR_HEADER = '"Time (s)","Gyroscope x (rad/s)","Gyroscope y (rad/s)","Gyroscope z (rad/s)"'


def truth(t_s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    acc = np.column_stack([0.2 * np.sin(3 * t_s), 1.1 + 0 * t_s, 9.7 + 1.2 * np.sin(2 * np.pi * 2 * t_s)])
    gyr = np.column_stack([0.1 * np.cos(t_s), 0.02 + 0 * t_s, -0.3 * np.sin(0.7 * t_s)])
    return acc, gyr


def _csv(header: str, t_s: np.ndarray, v: np.ndarray, sep: str = ",", decimal: str = ".") -> str:
    def num(x: float) -> str:
        return f"{x:.9E}".replace(".", decimal)

    return header.replace(",", sep) + "\n" + "".join(
        sep.join(num(x) for x in (t, *row)) + "\n" for t, row in zip(t_s, v))


def _files(n: int = 400, *, sep: str = ",", decimal: str = ".", gyro_deg: bool = False) -> dict[str, str]:
    t_acc = 0.0031 + np.arange(n) * 0.0025  # phones often log the accelerometer at ~400 Hz
    t_gyr = np.arange(-1, n // 2 + 2) * 0.005
    acc, _ = truth(t_acc)
    _, gyr = truth(t_gyr)
    gh = GYR_HEADER
    if gyro_deg:
        gyr = np.degrees(gyr)
        gh = GYR_HEADER.replace("rad/s", "deg/s")
    return {
        "Accelerometer.csv": _csv(ACC_HEADER, t_acc, acc, sep, decimal),
        "Gyroscope.csv": _csv(gh, t_gyr, gyr, sep, decimal),
        "meta/device.csv": '"property","value"\n"deviceModel","Pixel 7"\n"deviceBrand","google"\n',
        "meta/time.csv": '"event","experiment time","system time","system time text"\n"START",0,1700000000,x\n',
    }


def _check(out, n: int):
    rec = open_recording(out)
    imu = rec.imu_array()
    assert imu.shape[0] == n
    acc, _ = truth(imu[:, 0] + 0.0031)
    _, gyr = truth(imu[:, 0] + 0.0031)
    assert np.abs(imu[:, 1:4] - acc).max() < 1e-5
    assert np.abs(imu[:, 4:7] - gyr).max() < 1e-4
    assert rec.meta.source == "phyphox" and rec.meta.device == "google Pixel 7"
    assert rec.meta.imu_rate_hz == pytest.approx(400, rel=0.01)
    return rec


def test_zip_export(tmp_path):
    src = tmp_path / "Acceleration 2024-01-01 10-00-00.zip"
    with zipfile.ZipFile(src, "w") as zf:
        for name, text in _files().items():
            zf.writestr(name, text)
    rep = import_phyphox(src, tmp_path / "rec")
    assert rep.n_imu == 400 and rep.problems == [] and rep.missing == ()
    _check(tmp_path / "rec", 400)


def test_folder_semicolon_decimal_comma_and_deg_per_s(tmp_path):
    src = tmp_path / "export"
    (src / "meta").mkdir(parents=True)
    for name, text in _files(sep=";", decimal=",", gyro_deg=True).items():
        (src / name).write_text(text)
    import_phyphox(src, tmp_path / "rec")
    _check(tmp_path / "rec", 400)


def test_gyro_span_trims_accelerometer(tmp_path):
    files = _files()
    files["Gyroscope.csv"] = "\n".join(files["Gyroscope.csv"].splitlines()[:101]) + "\n"  # gyro ends at 0.49 s
    src = tmp_path / "export"
    (src / "meta").mkdir(parents=True)
    for name, text in files.items():
        (src / name).write_text(text)
    rep = import_phyphox(src, tmp_path / "rec")
    assert rep.n_imu == int(np.count_nonzero(0.0031 + np.arange(400) * 0.0025 <= 0.49 + 1e-9))
    assert any("trimmed" in p for p in rep.problems)


def test_accelerometer_only_and_single_raw_data_file(tmp_path):
    src = tmp_path / "export"
    src.mkdir()
    t = np.arange(50) * 0.01
    acc, _ = truth(t)
    header = ('"Time (s)","Linear Acceleration x (m/s^2)","ACCELERATION X (M/S²)","acceleration y (m/s²)",'
              '"Acceleration z (m/s²)","Absolute acceleration (m/s^2)"')
    body = "".join(f"{ti},0,{a[0]},{a[1]},{a[2]},{np.linalg.norm(a)}\n" for ti, a in zip(t, acc))
    (src / "Raw Data.csv").write_text(header + "\n" + body)
    rep = import_phyphox(src, tmp_path / "rec")
    assert rep.n_imu == 50 and rep.missing == ("gyro",)
    rec = open_recording(tmp_path / "rec")
    assert rec.meta.missing == ("gyro",)
    assert np.abs(rec.imu_array()[:, 1:4] - acc).max() < 1e-5  # 7 significant digits in imu.csv


@pytest.mark.parametrize(
    "name, expected",
    [
        ('"Time (s)"', ("t", 1.0)),
        ("Acceleration x (m/s^2)", ("acc_x", 1.0)),
        ("acceleration Y (m/s²)", ("acc_y", 1.0)),
        ("Acceleration z (ms^-2)", ("acc_z", 1.0)),
        ("Acceleration z (g)", ("acc_z", 9.80665)),
        ("Gyroscope x (rad/s)", ("gyro_x", 1.0)),
        ("Angular velocity z (°/s)", ("gyro_z", math.pi / 180)),
        ("Magnetic field y (µT)", ("mag_y", 1.0)),
        ("Magnetic Field x (μT)", ("mag_x", 1.0)),
        ("Linear Acceleration x (m/s^2)", ("lin_x", 1.0)),
        ("Absolute acceleration (m/s^2)", None),
        ("Acceleration (m/s^2)", None),
        ("Temperature (°C)", None),
    ],
)
def test_header_matching(name, expected):
    assert classify_header(name) == (pytest.approx(expected) if expected else None)


def test_unknown_unit_is_a_clear_error(tmp_path):
    src = tmp_path / "export"
    src.mkdir()
    (src / "Accelerometer.csv").write_text('"Time (s)","Acceleration x (furlong/s^2)","Acceleration y (m/s^2)",'
                                          '"Acceleration z (m/s^2)"\n0,1,2,3\n')
    with pytest.raises(RecordingError, match=r"Accelerometer.csv:1: column .*unknown unit 'furlong/s\^2'"):
        import_phyphox(src, tmp_path / "rec")


def test_linear_acceleration_only_is_refused(tmp_path):
    src = tmp_path / "export"
    src.mkdir()
    (src / "Linear Acceleration.csv").write_text(
        '"Time (s)","Linear Acceleration x (m/s^2)","Linear Acceleration y (m/s^2)","Linear Acceleration z (m/s^2)"\n'
        "0,0.1,0.2,0.3\n0.01,0.1,0.2,0.3\n")
    with pytest.raises(RecordingError, match="only linear acceleration"):
        import_phyphox(src, tmp_path / "rec")
    (src / "Linear Acceleration.csv").write_bytes(b"\x00\x01\x02binary\xff\xfe")
    with pytest.raises(RecordingError):
        import_phyphox(src, tmp_path / "rec")


def test_cli_phyphox_json(tmp_path, capsys):
    import json

    src = tmp_path / "export"
    (src / "meta").mkdir(parents=True)
    for name, text in _files(n=200).items():
        (src / name).write_text(text)
    assert main(["import", "phyphox", str(src), "--out", str(tmp_path / "rec"), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out.splitlines()[-1])
    assert summary["summary"] and summary["n_imu"] == 200 and summary["format"] == "phyphox"


def test_a_pressure_file_becomes_the_barometer_stream_on_the_accelerometer_clock(tmp_path):
    """Issue 22: phyphox's "Pressure (hPa)" (here in kPa) -> pressure.csv in hPa, timed from the first
    accelerometer sample like the IMU; a recording without it has no barometer."""
    from runtime.recording.pressure import read_pressure

    files = _files()
    t_p = 0.0031 + np.arange(12) * 0.08
    files["Pressure.csv"] = _csv('"Time (s)","Pressure (kPa)"', t_p, (101.3 - 0.001 * np.arange(12))[:, None])
    src = tmp_path / "exp"
    src.mkdir()
    for name, text in files.items():
        (src / name).parent.mkdir(parents=True, exist_ok=True)
        (src / name).write_text(text)
    import_phyphox(src, tmp_path / "rec")
    stream = read_pressure(tmp_path / "rec")
    assert stream is not None and len(stream.samples) == 12 and stream.dropped == 0
    assert stream.samples[0].t_s == pytest.approx(0.0, abs=1e-6) and stream.samples[1].t_s == pytest.approx(0.08)
    assert stream.samples[0].hpa == pytest.approx(1013.0) and stream.samples[-1].hpa == pytest.approx(1012.89)
    del files["Pressure.csv"]
    (src / "Pressure.csv").unlink()
    import_phyphox(src, tmp_path / "rec2")
    assert read_pressure(tmp_path / "rec2") is None
