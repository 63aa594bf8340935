"""How sure the navigator is of where the walker is along the route, from the pose's covariance.

The along-route sigma s is the position covariance P (the pose's x, y block) seen along the
route's walking direction u: s = sqrt(u' P u). The walker's true remaining distance to a place is
taken as Gaussian around the tracked one r with sigma s. Then:

* a turn prompt is brought forward by ``Z_BEFORE`` * s (the walker is still before the turn with
  95 % probability when it is said), and is given only when the probability of being before that
  junction and past the previous node, P = Phi(r / s) - Phi((r - gap) / s), is at least
  ``P_RIGHT_JUNCTION`` (otherwise "Position uncertain" as before);
* distances are spoken "about N metres" once s reaches ``ABOUT_SIGMA_M`` (PDR-only tracking,
  a long stretch without the camera);
* arrival is said only when the probability of being within ``arrive_m`` of the destination,
  Phi((d - r) / s) - Phi((-d - r) / s), is at least ``P_ARRIVED``; nearer than ``arrive_m`` with
  a sigma so large that even at the destination it could not be said, "X should be close, about N
  metres" (with a small sigma the arrival follows a few decimetres later: nothing is said before).

Example::

    >>> round(p_between(3.0, 15.0, 1.0), 3), round(p_within(0.5, 2.0, 3.0), 2)
    (0.999, 0.49)
"""

from __future__ import annotations

import math

from runtime.values import Pose

__all__ = ["ABOUT_SIGMA_M", "P_ARRIVED", "P_RIGHT_JUNCTION", "Z_BEFORE", "along_sigma_m", "p_between",
           "p_within"]

Z_BEFORE = 1.645  # [-] one-sided 95 % quantile: prompts this many sigmas early
P_RIGHT_JUNCTION = 0.9  # [-] a turn prompt needs this probability of being before the right junction
P_ARRIVED = 0.8  # [-] "You have arrived" needs this probability of being within arrive_m
ABOUT_SIGMA_M = 0.5  # [m] from this along-route sigma on, distances are "about N metres"


def _phi(z: float) -> float:
    return 0.5 * (1.0 + math.erf(z / math.sqrt(2.0)))


def along_sigma_m(pose: Pose, bearing_rad: float) -> float:
    """The position sigma along ``bearing_rad`` [m] (the pose's x, y covariance block)."""
    c, s = math.cos(bearing_rad), math.sin(bearing_rad)
    cov = pose.cov
    var = c * c * cov[0] + 2.0 * c * s * cov[1] + s * s * cov[6]
    return math.sqrt(max(var, 0.0))


def p_between(remaining_m: float, gap_m: float, sigma_m: float) -> float:
    """P(0 < true remaining < gap): before the place ``remaining_m`` ahead and past the one
    ``gap_m`` before it."""
    if sigma_m <= 1e-9:
        return 1.0 if 0.0 < remaining_m < gap_m else 0.0
    return _phi(remaining_m / sigma_m) - _phi((remaining_m - gap_m) / sigma_m)


def p_within(remaining_m: float, within_m: float, sigma_m: float) -> float:
    """P(|true remaining| <= within_m)."""
    if sigma_m <= 1e-9:
        return 1.0 if abs(remaining_m) <= within_m else 0.0
    return _phi((within_m - remaining_m) / sigma_m) - _phi((-within_m - remaining_m) / sigma_m)
