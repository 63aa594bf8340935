"""Every real Oxford step counter file imports through the CLI with a column map (../shared/data)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from runtime.cli import main
from runtime.recording import open_recording, read_extra

# final ground-truth step totals from ../shared/data/README.md
GT_TOTALS = {"hand": 326, "frontpocket": 327, "backpocket": 343, "bag": 346, "neckpouch": 346, "armband": 335}


def test_every_oxford_file_imports(shared_data, tmp_path, capsys):
    files = sorted((shared_data / "oxford-step-counter").glob("*.csv"))
    assert len(files) == 6
    for src in files:
        position = src.name.split("_")[1]
        raw = np.loadtxt(src, delimiter=",")
        out = tmp_path / position
        code = main(["import", "csv", str(src), "--columns", "t_ns,ax,ay,az,algo_steps,gt_steps,hw_steps",
                     "--keep", "gt_steps", "--no-header", "--out", str(out), "--json"])
        assert code == 0
        summary = json.loads(capsys.readouterr().out.splitlines()[-1])
        rec = open_recording(out)
        imu = rec.imu_array()
        # expected: every row except all-zero accelerometer rows and non-increasing timestamps
        t_ns = raw[:, 0]
        valid = ~np.all(raw[:, 1:4] == 0, axis=1)
        increasing = np.concatenate([[True], np.diff(t_ns) > 0])
        assert imu.shape[0] == summary["n_imu"] == int(np.count_nonzero(valid & increasing))
        kept_t = t_ns[valid & increasing]
        assert rec.duration_s == pytest.approx((kept_t[-1] - kept_t[0]) * 1e-9, abs=2e-6)
        assert 180 < rec.duration_s < 215
        assert summary["rate_hz"] == pytest.approx(100.0, abs=1.0)
        assert 9.0 < np.median(np.linalg.norm(imu[:, 1:4], axis=1)) < 11.5  # gravity plus walking
        assert np.all(imu[:, 4:7] == 0) and rec.meta.missing == ("gyro",)
        assert read_extra(rec)["gt_steps"][-1] == GT_TOTALS[position]
        assert rec.problems == []
