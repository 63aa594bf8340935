"""The soak's online bookkeeping: error of every pose, marker passages with what led to them, RSS.

Position error e(t) = |p(t) - truth(t)| of every pose the navigator used (truth interpolated on the
simulator's 100 Hz grid). A *passage* is the first marker fix of a landmark after ``PASSAGE_GAP_S``
without one; its error is that of the last pose before the fix. Each passage also records what the
walker did since the previous passage (of any landmark), from the truth and the guidance events:

* walked_m: length of the true path; since_s: time;
* stopped_s: time the truth stood still (speed under ``STILL_MPS`` on the 100 Hz grid);
* turned_deg: sum of the truth's heading changes, sampled every ``TURN_SAMPLE_S``, counting only
  changes over ``TURN_MIN_DEG`` per sample (corners and turnarounds, not the hand's sway);
* sigma_m: the tracker's own position sigma on that last pose; events: guidance events by kind;
* along_m / cross_m: that pose's error split along the truth's heading (+ ahead of the walker) and
  across it (+ to its left), which tells a lost or gained distance from a sideways jump.

Memory: the bookkeeping lives in the navigating process, whose memory the soak measures, so it
allocates up front and does not grow: the errors of the first ``WINDOW_S`` of the walk and of the
last ``WINDOW_S`` are kept in two fixed numpy buffers of ``WINDOW_S * MAX_POSE_RATE_HZ`` entries
(the last one a ring: the oldest entry is overwritten), the per-minute figures are running sums.
(Python lists or deques of float pairs would keep growing until the two windows no longer
overlap, 20 min into the walk, which the memory slope would count.) Only the passage list grows,
by one small record per marker passage (about 150 an hour, ~40 kB).
"""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from runtime.evaluation.soak_sim import SimTruth

__all__ = ["PASSAGE_GAP_S", "STILL_MPS", "WINDOW_S", "Passage", "PoseError", "SoakWatch", "WatchFigures"]

WINDOW_S = 600.0  # [s] first and last window compared for error growth
PASSAGE_GAP_S = 5.0  # [s] marker fixes of one landmark closer than this are one passage
STILL_MPS = 0.2  # [m/s] truth slower than this stands still
TURN_SAMPLE_S = 1.0  # [s] truth heading sampled this often for turned_deg
TURN_MIN_DEG = 10.0  # [deg] per sample: smaller heading changes are sway, not a turn
MAX_POSE_RATE_HZ = 20.0  # [Hz] error buffers hold a window at this pose rate (the navigator uses <= 10 Hz)


class PoseError(NamedTuple):
    """One pose's error against the truth [m], with the tracker's own sigma [m]."""

    error_m: float
    sigma_m: float
    along_m: float  # along the truth's heading (+ ahead of the walker)
    cross_m: float  # across it (+ to its left)


NO_POSE = PoseError(math.nan, math.nan, math.nan, math.nan)


@dataclass(frozen=True, slots=True)
class Passage:
    """One marker passage: the error just before its fix and what the walker did since the last one."""

    t_s: float
    landmark: str
    error_m: float
    previous: str  # landmark of the previous passage ("" at the start of the walk)
    since_s: float
    walked_m: float
    stopped_s: float
    turned_deg: float
    sigma_m: float
    events: str  # guidance events since the previous passage, "kind n, ..." ("" for none)
    along_m: float = math.nan  # [m] error along the truth's heading (+ ahead)
    cross_m: float = math.nan  # [m] error across it (+ left)

    def line(self) -> str:
        """One text line: when, where, how large, and what came before."""
        return (f"t={self.t_s:6.0f} s {self.landmark:<12} error {self.error_m:4.2f} m (along {self.along_m:+5.2f}, "
                f"across {self.cross_m:+5.2f}; sigma {self.sigma_m:4.2f} m); "
                f"since {self.previous or 'start'}: {self.since_s:4.0f} s, {self.walked_m:4.1f} m walked, "
                f"stopped {self.stopped_s:3.0f} s, turned {self.turned_deg:4.0f} deg; events: {self.events or 'none'}")


@dataclass
class WatchFigures:
    """What the bookkeeping found (errors [m], times [s])."""

    poses: int = 0
    max_error_m: float = 0.0
    max_error_t_s: float = math.nan
    passages: list[Passage] = field(default_factory=list)
    first_window: tuple[float, float] = (math.nan, math.nan)  # (mean, max) error
    last_window: tuple[float, float] = (math.nan, math.nan)
    window_s: float = WINDOW_S
    max_gap_m: float = 0.0  # [m] longest true path between two passages


class SoakWatch:
    """Online bookkeeping of one soak walk against its truth (see the module docstring)."""

    def __init__(self, truth: SimTruth) -> None:
        self.truth = truth
        self.fig = WatchFigures()
        self.last = NO_POSE  # the last pose's error
        size = int(WINDOW_S * MAX_POSE_RATE_HZ)
        self._first = np.full((size, 2), np.nan)  # (t_s, error) within WINDOW_S of the start, in order
        self._last = np.full((size, 2), np.nan)  # ring of the latest (t_s, error)
        self._n_first = self._n_last = 0  # entries written
        self._minute = (0, 0.0, 0.0)  # poses, sum of errors [m], max error [m] since the last minute line
        self._fix_t: dict[str, float] = {}
        self._events: Counter[str] = Counter()
        self._prev = ("", float(truth.t_s[0]))  # landmark and time of the previous passage

    def pose(self, pose) -> None:
        """Score one pose the navigator used."""
        tx, ty = self.truth.at(pose.t_s)
        err = math.hypot(pose.x_m - tx, pose.y_m - ty)
        f = self.fig
        f.poses += 1
        if err > f.max_error_m:
            f.max_error_m, f.max_error_t_s = err, pose.t_s
        if pose.t_s - self.truth.t_s[0] <= WINDOW_S and self._n_first < len(self._first):
            self._first[self._n_first] = (pose.t_s, err)
            self._n_first += 1
        self._last[self._n_last % len(self._last)] = (pose.t_s, err)
        self._n_last += 1
        n, total, worst = self._minute
        self._minute = (n + 1, total + err, max(worst, err))
        yaw = self._yaw(pose.t_s)
        c, s = math.cos(yaw), math.sin(yaw)
        dx, dy = pose.x_m - tx, pose.y_m - ty
        self.last = PoseError(err, float(getattr(pose, "pos_sigma_m", math.nan)), dx * c + dy * s, -dx * s + dy * c)

    def events(self, events) -> None:
        """Guidance events emitted (counted by kind until the next passage)."""
        self._events.update(e.kind for e in events)

    def fixes(self, t_s: float, landmark_ids, before: PoseError) -> None:
        """Marker fixes seen in a frame at ``t_s``; ``before``: the error of the last pose before the fix."""
        for lm in landmark_ids:
            if t_s - self._fix_t.get(lm, -math.inf) > PASSAGE_GAP_S and math.isfinite(before.error_m):
                self._passage(t_s, lm, before)
            self._fix_t[lm] = t_s

    def _passage(self, t_s: float, landmark: str, before: PoseError) -> None:
        prev_lm, prev_t = self._prev
        walked_m, stopped_s, turned_deg = self._since(prev_t, t_s)
        events = ", ".join(f"{k} {n}" for k, n in sorted(self._events.items()))
        self.fig.passages.append(Passage(t_s, landmark, before.error_m, prev_lm, t_s - prev_t, walked_m, stopped_s,
                                         turned_deg, before.sigma_m, events, before.along_m, before.cross_m))
        self.fig.max_gap_m = max(self.fig.max_gap_m, walked_m)
        self._prev = (landmark, t_s)
        self._events.clear()

    def _yaw(self, t_s: float) -> float:
        """The truth's heading at the grid sample nearest before ``t_s`` [rad]."""
        return float(self.truth.yaw_rad[min(max(self.truth.index(t_s) - 1, 0), len(self.truth.yaw_rad) - 1)])

    def _since(self, t0_s: float, t1_s: float) -> tuple[float, float, float]:
        """Truth between two times: path length [m], time standing still [s], turns [deg]."""
        tr = self.truth
        a, b = max(tr.index(t0_s) - 1, 0), tr.index(t1_s)
        if b - a < 2:
            return 0.0, 0.0, 0.0
        t, x, y = tr.t_s[a:b], tr.x_m[a:b], tr.y_m[a:b]
        dt, ds = np.diff(t), np.hypot(np.diff(x), np.diff(y))
        still = ds < STILL_MPS * dt
        grid = np.arange(t[0], t[-1], TURN_SAMPLE_S)
        dyaw = np.degrees(np.abs(np.diff(np.unwrap(np.interp(grid, t, np.unwrap(tr.yaw_rad[a:b]))))))
        return float(np.sum(ds)), float(np.sum(dt[still])), float(np.sum(dyaw[dyaw > TURN_MIN_DEG]))

    def minute_line(self, t_s: float) -> str:
        """Progress text: the last minute's mean and max error, passages so far (and resets the minute)."""
        n, total, worst = self._minute
        self._minute = (0, 0.0, 0.0)
        f = self.fig
        worst_fix = max((p.error_m for p in f.passages), default=math.nan)
        mean, worst = (total / n, worst) if n else (math.nan, math.nan)
        return (f"t={t_s / 60:4.0f} min  error last min mean {mean:5.2f} max {worst:5.2f} m  "
                f"overall max {f.max_error_m:5.2f} m  marker passages {len(f.passages)} (max error before a fix "
                f"{worst_fix:5.2f} m)")

    def windows(self, end_s: float) -> None:
        """First and last window figures up to ``end_s``; a walk shorter than three windows uses a third of it."""
        f = self.fig
        t0 = float(self.truth.t_s[0])
        w = f.window_s = min(WINDOW_S, (end_s - t0) / 3.0)
        first = self._first[: self._n_first]
        firsts = first[first[:, 0] <= t0 + w, 1]
        lasts = self._last[self._last[:, 0] >= end_s - w, 1]  # unwritten entries are NaN: never selected
        if firsts.size:
            f.first_window = (float(np.mean(firsts)), float(np.max(firsts)))
        if lasts.size:
            f.last_window = (float(np.mean(lasts)), float(np.max(lasts)))
