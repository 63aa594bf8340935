"""Indoor Location Competition and GetSensorData logfiles -> recordings with truth (issue 19)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from runtime.cli import main
from runtime.recording import open_recording
from runtime.recording.importers.logfile import EARTH_RADIUS_M, import_logfile


def _motion(t):
    acc = np.column_stack([0.2 * np.sin(3 * t), 0.6 + 0 * t, 9.76 + 1.5 * np.sin(2 * np.pi * 1.8 * t)])
    gyro = np.column_stack([0.01 + 0 * t, -0.02 + 0 * t, 0.3 * np.sin(0.5 * t)])
    mag = np.column_stack([20 + 0 * t, -5 + t, -40 + 0 * t])
    return acc, gyro, mag


def _ilc_file(path, n=500):
    t0_ms = 1574559495255
    t = np.arange(n) * 0.02
    acc, gyro, mag = _motion(t)
    lines = ["#\tstartTime:1574559495255", "#\tBrand:OPPO\tModel:PBCM10\tAndroidName:8.1.0"]
    for i in range(n):
        ms = t0_ms + int(round(t[i] * 1000))
        lines.append(f"{ms}\tTYPE_ACCELEROMETER\t{acc[i, 0]:.6f}\t{acc[i, 1]:.6f}\t{acc[i, 2]:.6f}\t3")
        lines.append(f"{ms - 2}\tTYPE_GYROSCOPE\t{gyro[i, 0]:.6f}\t{gyro[i, 1]:.6f}\t{gyro[i, 2]:.6f}\t3")
        lines.append(f"{ms + 1}\tTYPE_MAGNETIC_FIELD\t{mag[i, 0]:.4f}\t{mag[i, 1]:.4f}\t{mag[i, 2]:.4f}\t3")
        lines.append(f"{ms}\tTYPE_ROTATION_VECTOR\t0.1\t0.2\t0.3\t3")
        if i % 100 == 0:
            lines.append(f"{ms}\tTYPE_WAYPOINT\t{10 + i / 100:.3f}\t{20.0:.3f}")
    lines.append(f"{t0_ms + 3000}\tTYPE_ACCELEROMETER\tnot-a-number\t1\t2\t3")
    path.write_text("\n".join(lines) + "\n")
    return path


def test_indoor_location_file_imports_with_waypoints_and_magnetometer(tmp_path):
    src = _ilc_file(tmp_path / "walk.txt")
    rep = import_logfile("indoor-location", src, tmp_path / "rec")
    rec = open_recording(tmp_path / "rec")
    imu = rec.imu_array()
    acc, gyro, mag = _motion(imu[:, 0])
    assert rep.n_imu == imu.shape[0] >= 495 and rep.rate_hz == pytest.approx(50.0, rel=0.01)
    assert np.abs(imu[:, 1:4] - acc).max() < 1e-4
    assert np.abs(imu[:, 4:7] - gyro).max() < 2e-3  # interpolated from 2 ms apart
    samples = list(rec.imu())
    assert abs(samples[10].mx - mag[10, 0]) < 1e-3 and abs(samples[10].my - mag[10, 1]) < 0.05
    truth = rec.truth()
    assert [round(p.x_m, 3) for p in truth] == [10.0, 11.0, 12.0, 13.0, 14.0]
    assert [p.t_s for p in truth] == pytest.approx([0.0, 2.0, 4.0, 6.0, 8.0], abs=1e-6)
    assert all(p.heading_rad == pytest.approx(0.0) for p in truth)  # walking along +x
    assert rec.meta.device == "OPPO PBCM10" and rec.meta.source == "indoor-location"
    assert any("1 row dropped" in p for p in rep.problems)
    assert any("TYPE_ROTATION_VECTOR 500" in p for p in rep.problems)


def _gsd_file(path, n=400, lat0=40.31377, lon0=-3.48325):
    """A GetSensorData logfile as the app documents it: ';' fields, '%' comments, app and sensor clocks."""
    t = np.arange(n) * 0.01
    acc, gyro, mag = _motion(t)
    lines = ["% LogFile created by the 'GetSensorData' App for Android.",
             "% ACCE;AppTimestamp(s);SensorTimestamp(s);Acc_X(m/s^2);Acc_Y(m/s^2);Acc_Z(m/s^2);Accuracy(integer)",
             "% POSI;Timestamp(s);Counter;Latitude(degrees);Longitude(degrees);floorID;buildingID"]
    rng = np.random.default_rng(4)
    for i in range(n):
        app = 5.0 + t[i] + rng.uniform(0.0, 0.004)  # the app clock jitters
        sensor = 1234.5 + t[i]
        lines.append(f"ACCE;{app:.3f};{sensor:.5f};{acc[i, 0]:.5f};{acc[i, 1]:.5f};{acc[i, 2]:.5f};3")
        lines.append(f"GYRO;{app:.3f};{sensor + 0.002:.5f};{gyro[i, 0]:.5f};{gyro[i, 1]:.5f};{gyro[i, 2]:.5f};3")
        lines.append(f"MAGN;{app:.3f};{sensor:.5f};{mag[i, 0]:.4f};{mag[i, 1]:.4f};{mag[i, 2]:.4f};3")
        if i % 10 == 0:
            lines.append(f"PRES;{app:.3f};{sensor:.5f};951.2;0")
    dlat = math.degrees(10.0 / EARTH_RADIUS_M)  # 10 m north
    lines.append(f"POSI;5.000;1;{lat0:.9f};{lon0:.9f};0;0")
    lines.append(f"POSI;8.000;2;{lat0 + dlat:.9f};{lon0:.9f};0;0")
    path.write_text("\n".join(lines) + "\n")
    return path


def test_getsensordata_logfile_imports_with_posi_truth_in_metres(tmp_path, capsys):
    src = _gsd_file(tmp_path / "logfile.txt")
    assert main(["import", "getsensordata", str(src), "--out", str(tmp_path / "rec")]) == 0
    assert "2 truth points written" in capsys.readouterr().out
    rec = open_recording(tmp_path / "rec")
    imu = rec.imu_array()
    acc, _, _ = _motion(imu[:, 0])
    assert np.abs(np.diff(imu[:, 0]) - 0.01).max() < 1e-6  # the sensor clock, not the jittery app clock
    assert np.abs(imu[:, 1:4] - acc).max() < 1e-4
    truth = rec.truth()
    assert [(round(p.x_m, 3), round(p.y_m, 3)) for p in truth] == [(0.0, 0.0), (0.0, 10.0)]
    assert truth[1].t_s - truth[0].t_s == pytest.approx(3.0)
    assert truth[0].heading_rad == pytest.approx(math.pi / 2)  # north is +y
    assert rec.meta.source == "getsensordata"


def test_logfile_without_accelerometer_is_exit_2(tmp_path, capsys):
    src = tmp_path / "empty.txt"
    src.write_text("GYRO;1.0;1.0;0;0;0;3\n")
    assert main(["import", "getsensordata", str(src), "--out", str(tmp_path / "rec")]) == 2
    assert "no usable accelerometer lines" in capsys.readouterr().err
    assert not (tmp_path / "rec").exists()


def test_real_mall_walk_imports(shared_data, tmp_path):
    src = sorted((shared_data / "indoor-location-site1" / "path_data_files").glob("*.txt"))[0]
    rep = import_logfile("indoor-location", src, tmp_path / "rec")
    rec = open_recording(tmp_path / "rec")
    assert rep.rate_hz == pytest.approx(50.0, rel=0.05) and len(rec.truth()) >= 2
    assert 9.0 < np.median(np.linalg.norm(rec.imu_array()[:, 1:4], axis=1)) < 10.6


def test_getsensordata_posi_marks_without_a_position_are_skipped_and_counted(tmp_path, capsys):
    """The app writes POSI;t;counter;0;0;... for a mark whose position is assigned afterwards: never a truth point."""
    src = _gsd_file(tmp_path / "logfile.txt")
    src.write_text(src.read_text() + "POSI;6.500;3;0;0;0;0\n")
    assert main(["import", "getsensordata", str(src), "--out", str(tmp_path / "rec")]) == 0
    out = capsys.readouterr().out
    assert "2 truth points written" in out and "POSI without a position (0, 0) 1" in out
    truth = open_recording(tmp_path / "rec").truth()
    assert [(round(p.x_m, 3), round(p.y_m, 3)) for p in truth] == [(0.0, 0.0), (0.0, 10.0)]
