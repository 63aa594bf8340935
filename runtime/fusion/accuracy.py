"""Tracker accuracy against ground truth, as the paper measures it (section VII).

* checkpoint error: at each step event ``t_k`` the distance between the estimated position (the
  latest pose at or before ``t_k``) and the true position at ``t_k`` (linear interpolation of the
  truth); reported as mean, max and RMS;
* end error: the distance between the last pose and the truth at the end of the walk, also as a
  percentage of the walked distance (the length of the true path).

>>> from runtime.values import TruthSample
>>> truth = [TruthSample(0.0, 0.0, 0.0, 0.0), TruthSample(10.0, 10.0, 0.0, 0.0)]
>>> poses = [_pose(5.0, 5.0, 0.3), _pose(10.0, 10.0, 0.4)]
>>> s = score_track(poses, truth, [5.0, 10.0])
>>> round(s.checkpoint_mean_m, 3), round(s.end_error_m, 3), round(s.end_error_pct, 2)
(0.35, 0.4, 4.0)
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from runtime.values import Pose, TruthSample

__all__ = ["TrackScores", "score_track", "truth_at"]


@dataclass(frozen=True, slots=True)
class TrackScores:
    """Accuracy figures of one track.

    Attributes:
        checkpoints: number of step events scored.
        checkpoint_mean_m, checkpoint_max_m, checkpoint_rms_m: checkpoint errors [m].
        end_error_m: end error [m]; end_error_pct: end error as % of ``distance_m``.
        distance_m: length of the true path [m].
        duration_s: time covered by the truth [s].
    """

    checkpoints: int
    checkpoint_mean_m: float
    checkpoint_max_m: float
    checkpoint_rms_m: float
    end_error_m: float
    end_error_pct: float
    distance_m: float
    duration_s: float

    def as_dict(self) -> dict[str, float | int]:
        """JSON-ready figures (rounded to mm / 0.01 %)."""
        return {
            "checkpoints": self.checkpoints,
            "checkpoint_mean_m": round(self.checkpoint_mean_m, 3),
            "checkpoint_max_m": round(self.checkpoint_max_m, 3),
            "checkpoint_rms_m": round(self.checkpoint_rms_m, 3),
            "end_error_m": round(self.end_error_m, 3),
            "end_error_pct": round(self.end_error_pct, 2),
            "distance_m": round(self.distance_m, 2),
            "duration_s": round(self.duration_s, 2),
        }


def truth_at(truth: Sequence[TruthSample], t_s: np.ndarray) -> np.ndarray:
    """True positions (N, 2) at times ``t_s`` (clamped to the truth's time span)."""
    tt = np.array([s.t_s for s in truth])
    xs = np.array([s.x_m for s in truth])
    ys = np.array([s.y_m for s in truth])
    t = np.asarray(t_s, dtype=float)
    return np.column_stack([np.interp(t, tt, xs), np.interp(t, tt, ys)])


def score_track(poses: Sequence[Pose], truth: Sequence[TruthSample], step_times: Sequence[float] | None = None) -> TrackScores:
    """Checkpoint and end errors of ``poses`` against ``truth``.

    Args:
        poses: the tracker's poses in time order.
        truth: ground truth in time order.
        step_times: checkpoint times [s] (the step events); None scores every pose.

    Raises:
        ValueError: no poses or no truth.
    """
    if not poses or not truth:
        raise ValueError("score_track needs at least one pose and one truth sample")
    pt = np.array([p.t_s for p in poses])
    pxy = np.array([[p.x_m, p.y_m] for p in poses])
    checks = pt if step_times is None else np.asarray(list(step_times), dtype=float)
    checks = checks[(checks >= pt[0]) & (checks >= truth[0].t_s)]
    idx = np.searchsorted(pt, checks + 1e-9, side="right") - 1
    errs = np.linalg.norm(pxy[idx] - truth_at(truth, checks), axis=1) if len(checks) else np.zeros(0)
    txy = np.array([[s.x_m, s.y_m] for s in truth])
    distance = float(np.sum(np.linalg.norm(np.diff(txy, axis=0), axis=1))) if len(txy) > 1 else 0.0
    end = float(np.linalg.norm(pxy[-1] - truth_at(truth, np.array([max(pt[-1], truth[-1].t_s)]))[0]))
    return TrackScores(
        checkpoints=int(len(errs)),
        checkpoint_mean_m=float(errs.mean()) if len(errs) else math.nan,
        checkpoint_max_m=float(errs.max()) if len(errs) else math.nan,
        checkpoint_rms_m=float(math.sqrt(float(np.mean(errs**2)))) if len(errs) else math.nan,
        end_error_m=end,
        end_error_pct=100.0 * end / distance if distance > 0 else math.nan,
        distance_m=distance,
        duration_s=float(truth[-1].t_s - truth[0].t_s),
    )


def _pose(t_s: float, x_m: float, y_m: float) -> Pose:  # for the docstring example
    return Pose(t_s=t_s, x_m=x_m, y_m=y_m, step_m=0.0, heading_rad=0.0, beta_m=0.5, cov=(0.0,) * 25)
