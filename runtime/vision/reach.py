"""Whether a venue landmark may be in the camera's view: the vision stage's map-aided marker hint.

The marker pass is the vision stage's only search for something the map places at a few known
spots; the tracker knows where the phone is and how sure it is. A landmark at ``M`` can give a
fix only when it is within ``MAX_FIX_DISTANCE_M`` (3 m) of the phone on the floor
(:mod:`runtime.vision.markers`); the phone is within ``k`` sigma of the tracked position ``p``
with the pose's position sigma ``sigma = sqrt(var_x + var_y)`` (:attr:`Pose.pos_sigma_m`). So a
landmark may be in view when

    |M - p| <= MAX_FIX_DISTANCE_M + k sigma,      k = SIGMA_MARGIN = 3,

and none is when every landmark is farther. The answer is a hint, not a gate: with no pose (the
start is not known yet), a non-finite one or a sigma that is not finite the answer is None
("don't know": the pass runs at its full rate), and where no landmark may be in view the pass
still runs at a slow background rate (:mod:`runtime.vision.rates`), for markers the venue file
does not know or a track that is wrong with a small sigma. A venue without landmarks: False.
"""

from __future__ import annotations

import math
from collections.abc import Iterable

from runtime.values import Pose
from runtime.venue.model import Landmark
from runtime.vision.markers import MAX_FIX_DISTANCE_M

__all__ = ["SIGMA_MARGIN", "markers_near"]

SIGMA_MARGIN = 3.0  # [sigmas] position uncertainty added to the markers' reach


def markers_near(pose: Pose | None, landmarks: Iterable[Landmark], reach_m: float = MAX_FIX_DISTANCE_M,
                 k_sigma: float = SIGMA_MARGIN) -> bool | None:
    """Whether a landmark may be close enough to the phone to be seen and give a fix.

    Args:
        pose: the tracked pose (venue frame), or None when the position is not known.
        landmarks: the venue's landmarks (ArUco and QR alike).
        reach_m: farthest floor distance at which a marker gives a fix [m].
        k_sigma: how many position sigmas are added to ``reach_m``.

    Returns:
        True when a landmark is within ``reach_m + k_sigma * pose.pos_sigma_m`` of the pose,
        False when none is, None when the pose cannot tell (no pose, NaN or infinite values).
    """
    if pose is None:
        return None
    x_m, y_m, sigma_m = pose.x_m, pose.y_m, pose.pos_sigma_m
    r_m = reach_m + k_sigma * sigma_m
    if not (math.isfinite(x_m) and math.isfinite(y_m) and math.isfinite(r_m)):
        return None
    r2_m2 = r_m * r_m
    for lm in landmarks:
        dx_m, dy_m = lm.x_m - x_m, lm.y_m - y_m
        if dx_m * dx_m + dy_m * dy_m <= r2_m2:
            return True
    return False
