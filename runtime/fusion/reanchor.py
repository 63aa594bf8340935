"""Re-anchoring a lost track on marker fixes that agree with each other but not with the track.

The EKF gate refuses a marker fix far from the track, and its relock only counts fixes within
``relock_marker_max_m``, so that ONE swapped or mis-surveyed marker cannot drag the track. A track
that is really lost (many metres off) would then never come back. Two gated fixes from DIFFERENT
landmarks, the second at most ``reanchor_window_s`` after the first, re-anchor it when they agree
with the distance the track walked between them (rotation-invariant, so a wrong heading does not
stop it)::

    | |f2 - f1| - |p2 - p1| |  <=  reanchor_tol_m + reanchor_tol_frac * |p2 - p1|
    | wrap((g_f2 - g_f1) - (g_p2 - g_p1)) |  <=  reanchor_heading_tol_rad

with ``f`` the fixes' positions, ``g_f`` their headings, ``p``/``g_p`` the track's at the same
times. A single wrong marker followed by a right one does not pass (their difference holds the
wrong marker's error). Re-anchoring forgets the position and heading variances (cross terms set
to 0, variances 4 x the squared residual + a floor) so that the next update with the fix passes
the gate and sets them.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from runtime.fusion import models as m
from runtime.fusion.config import TrackerConfig
from runtime.fusion.ekf import Ekf
from runtime.values import MarkerFix

__all__ = ["GatedFix", "reanchor_agrees", "reanchor_covariance"]

POS_FLOOR_M2 = 1.0  # [m^2] position variance floor after a re-anchor
HEADING_FLOOR_RAD2 = 0.1  # [rad^2] heading variance floor after a re-anchor


class GatedFix(NamedTuple):
    """The last gated marker fix and the track's pose (x, y, heading) when it came."""

    t_s: float
    landmark_id: str
    fix: tuple[float, float, float]  # (x_m, y_m, heading_rad)
    track: tuple[float, float, float]  # (x_m, y_m, heading_rad)


def reanchor_agrees(cfg: TrackerConfig, prev: GatedFix | None, fix: MarkerFix, track_now: np.ndarray) -> bool:
    """Whether ``fix`` (gated) and ``prev`` (gated, another landmark) agree with each other.

    ``track_now`` is the track's (x, y, heading) at ``fix.t_s``.
    """
    if prev is None or prev.landmark_id == fix.landmark_id or not (0.0 < fix.t_s - prev.t_s <= cfg.reanchor_window_s):
        return False
    (fx0, fy0, fg0), (tx0, ty0, tg0) = prev.fix, prev.track
    fix_d_m = math.hypot(fix.x_m - fx0, fix.y_m - fy0)
    track_d_m = math.hypot(float(track_now[0]) - tx0, float(track_now[1]) - ty0)
    if abs(fix_d_m - track_d_m) > cfg.reanchor_tol_m + cfg.reanchor_tol_frac * track_d_m:
        return False
    if math.isfinite(fix.heading_rad) and math.isfinite(fg0):
        turn_err = m.wrap_angle((fix.heading_rad - fg0) - (float(track_now[2]) - tg0))
        if abs(turn_err) > cfg.reanchor_heading_tol_rad:
            return False
    return True


def reanchor_covariance(ekf: Ekf, fix: MarkerFix, track_now: np.ndarray) -> None:
    """Forget the position (and heading) the track was sure of, so that ``fix`` passes the gate."""
    P = ekf.P.copy()
    d2_m2 = (fix.x_m - float(track_now[0])) ** 2 + (fix.y_m - float(track_now[1])) ** 2
    var = {m.IX: 4.0 * d2_m2 + POS_FLOOR_M2, m.IY: 4.0 * d2_m2 + POS_FLOOR_M2}
    if math.isfinite(fix.heading_rad):
        var[m.IG] = 4.0 * float(m.wrap_angle(fix.heading_rad - float(track_now[2]))) ** 2 + HEADING_FLOOR_RAD2
    for i, v in var.items():
        P[i, :] = 0.0
        P[:, i] = 0.0
        P[i, i] = v
    ekf.set_state(ekf.x, P)
