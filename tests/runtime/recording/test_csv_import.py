"""Generic CSV importer: column maps, drop rules, extra columns, limits, the CLI, the Oxford files."""

from __future__ import annotations

import json

import numpy as np
import pytest

from runtime.cli import main
from runtime.errors import RecordingError, UsageError
from runtime.recording import open_recording, read_extra
from runtime.recording.importers import import_csv, parse_column_map, read_csv_imu

OXFORD_COLUMNS = "t_ns,ax,ay,az,_,_,_"


def _oxford_like(path, n=50, t0_ns=1_012_461_540_465, first_zero=True):
    """Rows as in the Oxford files: ns since boot, accel, three cumulative step counts."""
    rng = np.random.default_rng(3)
    lines = []
    for i in range(n):
        t = t0_ns + i * 10_000_000 + int(rng.integers(-50_000, 50_000))
        a = (0.0, 0.0, 0.0) if (first_zero and i == 0) else tuple(rng.normal(0, 1, 3) + (0, 5, 8))
        lines.append(f"{t},{a[0]:.7g},{a[1]:.7g},{a[2]:.7g},{i // 10},{i // 9},0")
    path.write_text("\n".join(lines) + "\n")
    return path


def test_oxford_like_file_reads_with_column_map(tmp_path):
    src = _oxford_like(tmp_path / "ox.csv")
    samples, problems = read_csv_imu(src, OXFORD_COLUMNS.split(","), header=False)
    assert len(samples) == 49  # the all-zero first row is dropped
    assert samples[0].t_s == 0.0
    assert samples[-1].t_s == pytest.approx(0.48, abs=1e-3)
    assert all(s.gx == 0.0 and s.gz == 0.0 for s in samples)
    assert problems == [
        "ox.csv: 1 row dropped: 1 with an all-zero accelerometer (sensor not started) (first at line 1)",
        "ox.csv: no gyro columns; they read 0",
    ]


def test_time_units_and_relative_time(tmp_path):
    src = tmp_path / "a.csv"
    src.write_text("time_ms,ax,ay,az,gx,gy,gz\n1000,0,0,9.8,0,0,0\n1010,0,0,9.8,0,0,1\n1020.5,0,0,9.8,0,0,2\n")
    samples, problems = read_csv_imu(src, "t_ms,ax,ay,az,gx,gy,gz".split(","))
    assert [s.t_s for s in samples] == pytest.approx([0.0, 0.01, 0.0205])
    assert [s.gz for s in samples] == [0.0, 1.0, 2.0]
    assert problems == []


def test_header_names_are_the_default_map(tmp_path):
    src = tmp_path / "h.csv"
    src.write_text("t_s, ax ,ay,az,notes\n0.5,1,2,3,x\n0.6,1,2,3,y\n")
    samples, problems = read_csv_imu(src, None, header=True)
    assert [(s.t_s, s.ax, s.az) for s in samples] == [(0.0, 1.0, 3.0), (pytest.approx(0.1), 1.0, 3.0)]


def test_rate_without_time_column_and_delimiter(tmp_path):
    src = tmp_path / "r.csv"
    src.write_text("1;2;3\n1;2;3\nbad;2;3\n1;2;3\n")
    samples, problems = read_csv_imu(src, ["ax", "ay", "az"], header=False, rate_hz=50, delimiter=";")
    assert [s.t_s for s in samples] == pytest.approx([0.0, 0.02, 0.06])  # a dropped row leaves a gap
    assert "1 with NaN/non-numeric values (first at line 3)" in problems[0]
    with pytest.raises(UsageError, match="--rate"):
        read_csv_imu(src, ["ax", "ay", "az"], header=False, delimiter=";")


def test_bad_rows_are_dropped_with_reasons(tmp_path):
    src = tmp_path / "b.csv"
    src.write_text(
        "0,1,1,1\n"  # zero timestamp
        "10,1,1,1\n"
        "20,1,nan,1\n"
        "30,1,1\n"  # short
        "5,1,1,1\n"  # backwards
        "40,1,1,1\n"
        "40,1,1,1\n"  # repeat
        "50,1,1,1\n"
        "60,1,1"  # truncated last line without newline
    )
    samples, problems = read_csv_imu(src, ["t_ms", "ax", "ay", "az"], header=False)
    assert [s.t_s for s in samples] == pytest.approx([0.0, 0.03, 0.04])
    assert problems[0] == (
        "b.csv: 6 rows dropped: 1 with a zero timestamp (first at line 1), 1 with NaN/non-numeric values "
        "(first at line 3), 1 with the wrong number of fields (first at line 4), 2 with time going backwards "
        "or repeating (first at line 5), 1 cut short at the end of the file (truncated last line) (first at line 9)"
    )


def test_column_map_mistakes_are_reported_together():
    with pytest.raises(UsageError) as info:
        parse_column_map(["t_ns", "t_s", "ax", "ay", "gx", "gx", "Bad Name"], keep=["nope"])
    msg = str(info.value)
    for part in ("not a word", "used twice", "more than one time column", "ax, ay given without az",
                 "--keep names nope"):
        assert part in msg
    with pytest.raises(UsageError, match="neither ax,ay,az nor gx,gy,gz"):
        parse_column_map(["t_s", "_", "skip"])


def test_map_wider_than_file_and_limits(tmp_path):
    src = tmp_path / "w.csv"
    src.write_text("1,2,3\n")
    with pytest.raises(RecordingError, match="names 5 columns but the file has 3"):
        read_csv_imu(src, ["t_s", "ax", "ay", "az", "_"], header=False)
    with pytest.raises(RecordingError, match="over the limit"):
        import_csv(src, tmp_path / "rec", ["t_s", "ax", "ay"], header=False, max_bytes=3)
    long = tmp_path / "long.csv"
    long.write_text("t_s,ax,ay,az\n" + "1," * 6000 + "\n")
    with pytest.raises(RecordingError, match="line 2 is longer than 10000 characters"):
        read_csv_imu(long, None)


def test_binary_file_is_a_recording_error(tmp_path):
    src = tmp_path / "bin.csv"
    src.write_bytes(bytes(range(256)) * 8)
    with pytest.raises((RecordingError, UsageError)):
        import_csv(src, tmp_path / "rec", ["t_s", "ax", "ay", "az"], header=False)
    assert not (tmp_path / "rec").exists()


def test_import_keeps_extra_columns_and_refuses_overwrite(tmp_path):
    src = _oxford_like(tmp_path / "ox.csv", n=30)
    out = tmp_path / "rec"
    rep = import_csv(src, out, "t_ns,ax,ay,az,algo_steps,gt_steps,hw_steps".split(","), header=False, keep=["gt_steps"])
    assert rep.n_imu == 29 and rep.missing == ("gyro",) and rep.kept == ("gt_steps",)
    rec = open_recording(out)
    assert rec.meta.missing == ("gyro",) and rec.meta.source == "csv"
    extra = read_extra(rec)
    assert list(extra) == ["t_s", "gt_steps"]
    assert extra["gt_steps"].tolist() == [i // 9 for i in range(1, 30)]
    assert extra["t_s"] == pytest.approx(rec.imu_array()[:, 0])
    with pytest.raises(RecordingError, match="already exists"):
        import_csv(src, out, OXFORD_COLUMNS.split(","), header=False)
    assert read_extra(tmp_path) == {}


def test_cli_import_csv_text_and_json(tmp_path, capsys):
    src = _oxford_like(tmp_path / "ox.csv", n=101)
    out = tmp_path / "rec"
    assert main(["import", "csv", str(src), "--columns", OXFORD_COLUMNS, "--no-header", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "100 IMU samples, 0.99 s, 100.0 Hz, 0 frames" in text
    assert "not in the source (written as 0): gyro" in text
    assert "1 with an all-zero accelerometer" in text
    assert main(["import", "csv", str(src), "--columns", OXFORD_COLUMNS, "--no-header", "--out", str(out)]) == 2
    assert "already exists" in capsys.readouterr().err
    assert main(["import", "csv", str(src), "--columns", OXFORD_COLUMNS, "--no-header", "--out", str(out),
                 "--force", "--json"]) == 0
    lines = [json.loads(line) for line in capsys.readouterr().out.splitlines()]
    assert lines[-1]["summary"] is True and lines[-1]["n_imu"] == 100 and lines[-1]["missing"] == ["gyro"]
    assert "problem" in lines[0]
    assert main(["import", "csv", str(src), "--columns", "t_ns,ax", "--no-header", "--out", str(tmp_path / "x")]) == 2
    assert "bad column map" in capsys.readouterr().err


def test_killed_import_never_leaves_a_half_written_recording(tmp_path):
    """SIGKILL at some moment of an import: REC is either absent or complete, never partial."""
    import os
    import signal
    import subprocess
    import sys
    import time

    src = tmp_path / "big.csv"
    rng = np.random.default_rng(9)
    n = 120_000
    t = 1_000_000_000 + np.arange(n) * 10_000_000
    a = rng.normal(0, 1, (n, 3)) + (0, 0, 9.8)
    src.write_text("".join(f"{ti},{x:.6f},{y:.6f},{z:.6f}\n" for ti, (x, y, z) in zip(t, a)))
    out = tmp_path / "rec"
    for delay_s in (0.3, 1.0):
        proc = subprocess.Popen([sys.executable, "-m", "runtime.cli", "import", "csv", str(src), "--columns",
                                 "t_ns,ax,ay,az", "--no-header", "--out", str(out), "--force"],
                                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        time.sleep(delay_s)
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait()
        if out.exists():
            assert len(open_recording(out).imu_array()) == n
    # a later import completes and clears the staging folders the killed ones left behind
    import_csv(src, out, ["t_ns", "ax", "ay", "az"], header=False, overwrite=True)
    assert len(open_recording(out).imu_array()) == n
    assert sorted(p.name for p in tmp_path.iterdir()) == ["big.csv", "rec"]


def test_a_header_without_a_time_column_is_a_recording_error_naming_the_file(tmp_path):
    """Found by the fuzz test: a mangled header must blame the file, not the user's command line."""
    from runtime.errors import RecordingError
    from runtime.recording.importers import read_csv_imu

    src = tmp_path / "in.csv"
    src.write_text("ax,ay,az\n0,0,9.8\n")
    with pytest.raises(RecordingError, match="names no time column") as err:
        read_csv_imu(src, None, True)
    assert str(src) in str(err.value)


def _walk_rows(n=400, rate_hz=100.0, unit_scale=1.0):
    """A still-then-swaying phone: times [s] and specific force divided by ``unit_scale``."""
    rng = np.random.default_rng(8)
    t = np.arange(n) / rate_hz
    acc = np.column_stack([0.2 * np.sin(3 * t), 0.5 + 0 * t, 9.75 + 1.2 * np.sin(2 * np.pi * 1.8 * t)])
    acc = acc + rng.normal(0, 0.05, acc.shape)
    return t, acc / unit_scale


def test_csv_in_g_and_in_mps2_read_the_same(tmp_path):
    t, acc = _walk_rows()
    for name, scale in (("mps2.csv", 1.0), ("g.csv", 9.80665)):
        lines = ["t_s,ax,ay,az"] + [f"{ti:.6f},{a[0] / scale:.9g},{a[1] / scale:.9g},{a[2] / scale:.9g}"
                                   for ti, a in zip(t, acc)]
        (tmp_path / name).write_text("\n".join(lines) + "\n")
    s_m, p_m = read_csv_imu(tmp_path / "mps2.csv", None)
    s_g, p_g = read_csv_imu(tmp_path / "g.csv", None)
    assert [s.az for s in s_g] == pytest.approx([s.az for s in s_m], abs=1e-5)
    assert any("in units of g, converted to m/s^2" in p for p in p_g)
    assert not any("units of g" in p for p in p_m)


def test_nanoseconds_read_as_seconds_exit_2_with_the_unit_to_use(tmp_path, capsys):
    src = _oxford_like(tmp_path / "ox.csv", n=200)
    for argv in (["import", "csv", str(src), "--out", str(tmp_path / "rec"), "--columns", "t_s,ax,ay,az,_,_,_",
                  "--no-header"],
                 ["steps", str(src), "--format", "csv", "--columns", "t_s,ax,ay,az,_,_,_", "--no-header"]):
        assert main(argv) == 2
        err = capsys.readouterr().err
        assert "time column 't_s' gives a sample rate of 1e-07 Hz" in err, err
        assert "use t_ns in --columns instead of t_s" in err, err
    assert not (tmp_path / "rec").exists()


def test_milliseconds_read_as_nanoseconds_names_t_ms(tmp_path):
    src = tmp_path / "ms.csv"
    src.write_text("".join(f"{1000 + 10 * i},0,0.5,9.8\n" for i in range(50)))
    with pytest.raises(RecordingError) as exc:
        read_csv_imu(src, ["t_ns", "ax", "ay", "az"], header=False)
    assert "1e+08 Hz" in str(exc.value) and "use t_ms" in str(exc.value)


def test_a_first_row_of_numbers_is_data_not_a_header(tmp_path):
    src = _oxford_like(tmp_path / "ox.csv", n=50, first_zero=False)
    with_flag, _ = read_csv_imu(src, OXFORD_COLUMNS.split(","), header=False)
    detected, problems = read_csv_imu(src, OXFORD_COLUMNS.split(","), header=True)
    assert len(detected) == len(with_flag) == 50
    assert [s.az for s in detected] == [s.az for s in with_flag]
    assert any("line 1 is numbers, read as data" in p for p in problems)
    with pytest.raises(RecordingError, match="line 1 is numbers, not column names"):
        read_csv_imu(src, None, header=True)


def _hostile_rows(n=60):
    """Rows with every drop reason, a lone far-future timestamp and a kept column, in t_ms."""
    lines = ["t_ms,ax,ay,az,gt"]
    for i in range(n):
        t = 1000 + 10 * i
        lines.append(f"{t},0.1,0.5,{9.8 + 0.01 * i:.2f},{i // 3}")
        if i == 7:
            lines.append("1000000000,0.1,0.5,9.8,2")  # a lone clock glitch
        if i == 12:
            lines.append(f"{t - 30},0.1,0.5,9.8,4")  # backwards
        if i == 20:
            lines.append(f"{t + 5},0.1,nan,9.8,6")
        if i == 29:
            lines.append(f"{t + 5},0.1,0.5")  # short
        if i == 33:
            lines.append(f"{t},0.1,0.5,9.8,11")  # repeated time
    return "\n".join(lines) + "\n"


def test_a_streamed_import_writes_the_same_recording_in_any_chunk_size(tmp_path):
    """F10: rows go to the recording a chunk at a time; drops, the glitch test and the kept column
    work across chunk edges exactly as on the whole file."""
    src = tmp_path / "in.csv"
    src.write_text(_hostile_rows())
    reports, files = [], []
    for chunk_rows in (1000, 3, 4, 5, 7, 8):
        out = tmp_path / f"rec{chunk_rows}"
        reports.append(import_csv(src, out, None, keep=["gt"], chunk_rows=chunk_rows))
        files.append({name: (out / name).read_text() for name in ("imu.csv", "extra.csv", "meta.yaml")})
    whole = reports[0]
    assert whole.n_imu == 60 and whole.rate_hz == pytest.approx(100.0)
    assert whole.dropped == {"with a lone timestamp far ahead of the rows around it (a clock glitch)": 1,
                             "with time going backwards or repeating": 2, "with NaN/non-numeric values": 1,
                             "with the wrong number of fields": 1}
    for rep, f in zip(reports[1:], files[1:]):
        assert f == files[0]
        assert (rep.n_imu, rep.duration_s, rep.rate_hz, rep.dropped, rep.problems, rep.kept) == \
               (whole.n_imu, whole.duration_s, whole.rate_hz, whole.dropped, whole.problems, whole.kept)


def test_a_streamed_file_whose_units_change_part_way_is_refused_and_nothing_is_written(tmp_path):
    """The units are decided on the first chunk and checked on the whole file at its end."""
    from runtime.recording.importers import CsvStream

    rows = [f"{k * 10_000_000},0,0.1,{1.0 if k < 40 else 9.8}" for k in range(1, 200)]  # g, then m/s^2
    src = tmp_path / "mixed.csv"
    src.write_text("\n".join(rows) + "\n")
    with pytest.raises(RecordingError, match="acceleration unit changes part way"):
        import_csv(src, tmp_path / "rec", ["t_ns", "ax", "ay", "az"], header=False, chunk_rows=50)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["mixed.csv"]
    slow = tmp_path / "slow.csv"  # 100 Hz, then one row a minute: the median rate of the whole file is not a phone's
    slow.write_text("".join(f"{k * 10},0,0.1,9.8\n" for k in range(1, 40))
                    + "".join(f"{400 + k * 60_000},0,0.1,9.8\n" for k in range(1, 100)))
    with pytest.raises(RecordingError, match=r"gives a sample rate of 0.0167 Hz over its 138 rows"):
        with CsvStream(slow, ["t_ms", "ax", "ay", "az"], header=False, chunk_rows=30) as stream:
            for _ in stream.chunks():
                pass
    with pytest.raises(RecordingError, match="sample rate of 1e-07 Hz"):  # a wrong unit stops on the first chunk
        with CsvStream(src, ["t_s", "ax", "ay", "az"], header=False, chunk_rows=50) as stream:
            next(stream.chunks())


def test_the_median_sketch_is_exact_on_a_clock_and_close_on_anything():
    from runtime.recording.importers.csv_import import MedianSketch

    rng = np.random.default_rng(19)
    for data, tol in ((rng.integers(1, 50, 10_001) * 0.01, 0.0), (rng.lognormal(0, 1, 20_000), 5e-4)):
        sketch = MedianSketch()
        for part in np.array_split(data, 9):
            sketch.add(part)
        assert sketch.median() == pytest.approx(float(np.median(data)), rel=tol, abs=0.0 if tol else 1e-12)
