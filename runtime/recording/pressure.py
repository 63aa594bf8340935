"""``pressure.csv``: the optional barometer stream of a recording (format v1, issue 22).

Layout: header ``t_s,hpa``; one row per reading, times on the same clock as ``imu.csv``, the
pressure in hectopascal. Like every stream, it is monotonic after loading: a reader drops (and
counts) out-of-order, duplicate, non-finite and implausible rows (outside 300-1100 hPa) instead of
failing. A recording without the file has no barometer; nothing else changes.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path

from runtime.errors import RecordingError
from runtime.values import PressureSample

__all__ = ["PRESSURE_FILE", "PressureStream", "read_pressure", "pressure_csv", "height_change_m"]

PRESSURE_FILE = "pressure.csv"
PLAUSIBLE_HPA = (300.0, 1100.0)


@dataclass(frozen=True, slots=True)
class PressureStream:
    """The readings, in time order, and how many rows were dropped."""

    samples: tuple[PressureSample, ...]
    dropped: int = 0


def read_pressure(recording: "os.PathLike | str | object") -> PressureStream | None:
    """The barometer stream of a recording (or of its folder), None when it has none.

    Raises:
        RecordingError: the file exists but its header is not ``t_s,hpa``.
    """
    folder = Path(getattr(recording, "path", recording))
    path = folder / PRESSURE_FILE
    if not path.is_file():
        return None
    out: list[PressureSample] = []
    dropped = 0
    last = -math.inf
    with open(path, encoding="utf-8", errors="replace") as fh:
        header = fh.readline().strip().replace(" ", "")
        if header != "t_s,hpa":
            raise RecordingError(f"bad header {header[:40]!r} (expected 't_s,hpa')", where=f"{path}:1",
                                 hint="write the barometer stream as t_s,hpa rows (seconds, hectopascal)")
        for line in fh:
            parts = line.strip().split(",")
            try:
                t, hpa = float(parts[0]), float(parts[1])
            except (ValueError, IndexError):
                dropped += 1
                continue
            if not (math.isfinite(t) and math.isfinite(hpa)) or t <= last or not PLAUSIBLE_HPA[0] <= hpa <= PLAUSIBLE_HPA[1]:
                dropped += 1
                continue
            out.append(PressureSample(t, hpa))
            last = t
    return PressureStream(tuple(out), dropped)


def pressure_csv(samples: list[PressureSample] | tuple[PressureSample, ...]) -> str:
    """The text of ``pressure.csv`` for ``samples``."""
    return "t_s,hpa\n" + "".join(f"{s.t_s:.6f},{s.hpa:.5f}\n" for s in samples)


def height_change_m(p0_hpa: float, p_hpa: float) -> float:
    """The height gained going from pressure ``p0`` to ``p`` (the international barometric formula's
    difference form; about 8.3 m per hPa near sea level) [m]."""
    return 44330.8 * (1.0 - (p_hpa / p0_hpa) ** (1.0 / 5.25588))
