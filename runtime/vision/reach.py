"""Whether a venue landmark may be in the camera's view: the vision stage's map-aided marker hint.

The marker pass is the vision stage's only search for something the map places at a few known
spots; the tracker knows where the phone is and how sure it is. A landmark at ``M`` can give a
fix only when it is within ``MAX_FIX_DISTANCE_M`` (3 m) of the phone on the floor
(:mod:`runtime.vision.markers`); the phone is within ``k`` sigma of the tracked position ``p``
with the pose's position sigma ``sigma = sqrt(var_x + var_y)`` (:attr:`Pose.pos_sigma_m`). So a
landmark may be in view when

    |M - p| <= MAX_FIX_DISTANCE_M + k sigma,      k = SIGMA_MARGIN = 3,

and none is when every landmark is farther -- or behind the phone: the camera looks ahead and
down, and a phone held flat at 1.25 m (the simulator's highest) with the working camera's
+-25.6 deg along the walk (72 px at fy = 150 px) sees the floor at most 0.60 m behind the point
below it (``VIEW_BEHIND_M`` = 0.75 m with a marker's half side). With the heading ``psi`` and its
sigma ``sigma_psi``, a landmark at ``d = M - p`` counts only when its forward distance

    d . (cos psi, sin psi) >= -(VIEW_BEHIND_M + k sigma + |d| sin(min(k sigma_psi, pi / 2)))

(the last term: how far a heading error of ``k sigma_psi`` moves the landmark along the view;
an unknown heading keeps every landmark within reach). On the bench's 200 s demo walk this
leaves 401 of the 472 marker passes, with the same 27 fixes.

The answer is a hint, not a gate: with no pose (the start is not known yet), a non-finite one or
a sigma that is not finite the answer is None ("don't know": the pass runs at its full rate),
and where no landmark may be in view the pass still runs at a slow background rate
(:mod:`runtime.vision.rates`), for markers the venue file does not know or a track that is wrong
with a small sigma. A venue without landmarks: False.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable

from runtime.values import Pose
from runtime.venue.model import Landmark
from runtime.vision.markers import MAX_FIX_DISTANCE_M

__all__ = ["SIGMA_MARGIN", "VIEW_BEHIND_M", "markers_near"]

SIGMA_MARGIN = 3.0  # [sigmas] position (and heading) uncertainty added to the markers' reach
VIEW_BEHIND_M = 0.75  # [m] farthest a landmark behind the phone can be in view (phone held flat)


def markers_near(pose: Pose | None, landmarks: Iterable[Landmark] | Callable[[float, float, float], Iterable[Landmark]],
                 reach_m: float = MAX_FIX_DISTANCE_M, k_sigma: float = SIGMA_MARGIN) -> bool | None:
    """Whether a landmark may be close enough to the phone to be seen and give a fix.

    Args:
        pose: the tracked pose (venue frame), or None when the position is not known.
        landmarks: the venue's landmarks (ArUco and QR alike), or a function ``(x_m, y_m, r_m)`` giving
            at least those within the square of half-side ``r_m`` around a point (a spatial
            index: ``VenueGraph.landmarks_near``), so that not every landmark is looked at.
        reach_m: farthest floor distance at which a marker gives a fix [m].
        k_sigma: how many position sigmas are added to ``reach_m``.

    Returns:
        True when a landmark is within ``reach_m + k_sigma * pose.pos_sigma_m`` of the pose and not
        behind it (see the module docstring), False when none is, None when the pose cannot tell
        (no pose, NaN or infinite position or sigma).
    """
    if pose is None:
        return None
    x_m, y_m, sigma_m = pose.x_m, pose.y_m, pose.pos_sigma_m
    r_m = reach_m + k_sigma * sigma_m
    if not (math.isfinite(x_m) and math.isfinite(y_m) and math.isfinite(r_m)):
        return None
    r2_m2 = r_m * r_m
    behind_m = VIEW_BEHIND_M + k_sigma * sigma_m
    c, s, turn = _heading(pose, k_sigma)
    if callable(landmarks):
        landmarks = landmarks(x_m, y_m, r_m)
    for lm in landmarks:
        dx_m, dy_m = lm.x_m - x_m, lm.y_m - y_m
        d2_m2 = dx_m * dx_m + dy_m * dy_m
        if d2_m2 <= r2_m2 and dx_m * c + dy_m * s >= -(behind_m + math.sqrt(d2_m2) * turn):
            return True
    return False


def _heading(pose: Pose, k_sigma: float) -> tuple[float, float, float]:
    """(cos psi, sin psi, sin(min(k sigma_psi, pi / 2))) of the pose; an unknown heading: (1, 0, 1)."""
    var_rad2 = pose.cov[18] if len(pose.cov) == 25 else math.nan  # (heading, heading) of the 5x5 covariance
    psi_rad = pose.heading_rad
    if not (math.isfinite(psi_rad) and math.isfinite(var_rad2)):
        return 1.0, 0.0, 1.0  # every landmark within reach counts (forward >= -|d|)
    return math.cos(psi_rad), math.sin(psi_rad), math.sin(min(k_sigma * math.sqrt(max(var_rad2, 0.0)), math.pi / 2))
