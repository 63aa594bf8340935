"""``extra.csv``: per-sample columns kept from an import that are not IMU data (e.g. ``gt_steps``).

Layout: header ``t_s,<name>,...``; one row per kept input sample, times on the same clock as
``imu.csv``; an empty field is NaN. The PDR engineer compares step counts with ``gt_steps`` here.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from runtime.errors import RecordingError
from runtime.recording import rows as R

__all__ = ["read_extra"]


def read_extra(recording: "os.PathLike | str | object") -> dict[str, np.ndarray]:
    """Columns of ``extra.csv`` (``"t_s"`` included) as float arrays; empty dict when there is none.

    Args:
        recording: a :class:`~runtime.recording.Recording` or the path of a recording folder.
    """
    folder = Path(getattr(recording, "path", recording))
    path = folder / "extra.csv"
    if not path.is_file():
        return {}
    with R.open_binary(path) as fh:
        lines = R.iter_lines(fh, where=str(path))
        first = next(lines, None)
        if first is None or first.binary or first.too_long or not first.text.startswith("t_s"):
            raise RecordingError("bad header (expected 't_s,<column>,...')", where=f"{path}:1")
        names = R.split_header(first.text)
        cols: list[list[float]] = [[] for _ in names]
        for line in lines:
            fields = line.text.split(",") if not (line.too_long or line.binary) else []
            if len(fields) != len(names):
                continue
            values = [R.parse_floats([f]) for f in fields]
            if values[0] is None:
                continue
            for col, v in zip(cols, values):
                col.append(v[0] if v else np.nan)
    return {name: np.asarray(col, dtype=float) for name, col in zip(names, cols)}
