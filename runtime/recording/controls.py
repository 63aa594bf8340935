"""``controls.csv``: what the walker asked for during a recorded walk, where in the sensor stream.

A live walk (``arianna serve --record``) can change its destination mid-walk. For ``arianna
navigate`` to replay such a walk to the same events, the change must happen at the same place in
the stream of items the navigator is fed, not merely at the same time (an IMU sample and a frame
may share a time). Layout (format ``arianna-recording/1``, optional file)::

    t_s,after,action,value
    12.345000,imu,destination,cafe

* ``t_s``, ``after``: the control took effect once the navigator had been fed the item of stream
  ``after`` (``imu`` or ``frame``) at walk time ``t_s`` (6 decimals, the clock of ``imu.csv``),
  and before the next item; ``t_s`` empty and ``after`` ``start``: before the first item. In the
  merged stream an IMU sample comes before a frame of the same time.
* ``action``, ``value``: ``destination`` with a POI id (guide there from here on). Other actions
  are kept for the record and not replayed (none yet).

Rows are in the order the controls happened; their positions never go back.
"""

from __future__ import annotations

import math
import os
import re
from dataclasses import dataclass
from pathlib import Path

from runtime.errors import RecordingError
from runtime.fsio import atomic_write_text

__all__ = ["CONTROLS_FILE", "HEADER", "RecordedControl", "check_control", "item_key", "read_controls", "write_controls"]

CONTROLS_FILE = "controls.csv"
HEADER = "t_s,after,action,value"
_STREAMS = {"start": -1, "imu": 0, "frame": 1}  # the order of items of equal time in the merged stream
_WORD = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
_VALUE = re.compile(r"^[^,\r\n\"]*$")
MAX_ROWS = 10_000  # [rows] more controls than any walk has: not a controls file


@dataclass(frozen=True, slots=True)
class RecordedControl:
    """One control of a recorded walk (see the module docstring)."""

    t_s: float | None
    after: str
    action: str
    value: str

    @property
    def key(self) -> tuple[float, int]:
        """Its position in the merged stream: it applies before the first item whose key is greater."""
        return (-math.inf, -1) if self.t_s is None else (self.t_s, _STREAMS[self.after])


def item_key(t_s: float, is_frame: bool) -> tuple[float, int]:
    """The stream position of an item (compare with :attr:`RecordedControl.key`)."""
    return (t_s, 1 if is_frame else 0)


def _row(c: RecordedControl) -> str:
    t = "" if c.t_s is None else f"{c.t_s:.6f}"
    return f"{t},{c.after},{c.action},{c.value}"


def write_controls(folder: str | os.PathLike, controls: list[RecordedControl]) -> None:
    """Write ``controls.csv`` into ``folder`` atomically (nothing when there are no controls)."""
    if not controls:
        return
    for c in controls:
        check_control(c, where=str(Path(folder) / CONTROLS_FILE))
    atomic_write_text(Path(folder) / CONTROLS_FILE, "\n".join([HEADER, *map(_row, controls)]) + "\n")


def check_control(c: RecordedControl, where: str) -> None:
    if c.after not in _STREAMS or (c.t_s is None) != (c.after == "start"):
        raise RecordingError(f"a control's position is 'after' one of imu, frame (with a time) or start (without), "
                             f"not {c.after!r} with t_s {c.t_s!r}", where=where)
    if c.t_s is not None and not (math.isfinite(c.t_s) and c.t_s >= 0.0):
        raise RecordingError(f"a control's t_s must be a time in seconds, not {c.t_s!r}", where=where)
    if not _WORD.match(c.action) or not _VALUE.match(c.value) or len(c.value) > 200:
        raise RecordingError(f"a control is a plain word and a value without commas or quotes, not "
                             f"{c.action!r} {c.value!r}", where=where)


def read_controls(folder: str | os.PathLike) -> list[RecordedControl]:
    """The controls of a recording folder, in order; [] when it has no ``controls.csv``.

    Raises:
        RecordingError: a bad header or row (file and line in ``where``), or positions that go back.
    """
    path = Path(folder) / CONTROLS_FILE
    if not path.is_file():
        return []
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise RecordingError(f"cannot read the controls: {exc}", where=str(path)) from exc
    lines = text.splitlines()
    if not lines or lines[0].strip() != HEADER:
        raise RecordingError(f"bad header (expected {HEADER!r})", where=f"{path}:1",
                             hint="controls.csv is written by arianna serve --record; remove it to replay without")
    if len(lines) > MAX_ROWS + 1:
        raise RecordingError(f"more than {MAX_ROWS} controls", where=str(path))
    out: list[RecordedControl] = []
    for n, line in enumerate(lines[1:], start=2):
        if not line.strip():
            continue
        fields = line.split(",")
        where = f"{path}:{n}"
        if len(fields) != 4:
            raise RecordingError(f"a row has {len(fields)} fields, not 4 ({HEADER})", where=where)
        t_text, after, action, value = (f.strip() for f in fields)
        try:
            t_s = float(t_text) if t_text else None
        except ValueError:
            raise RecordingError(f"t_s {t_text!r} is not a number", where=where) from None
        c = RecordedControl(t_s, after, action, value)
        check_control(c, where)
        if out and c.key < out[-1].key:
            raise RecordingError("a control's position is before the previous one's", where=where)
        out.append(c)
    return out
