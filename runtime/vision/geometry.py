"""Floor-frame direction conventions shared by the tape detectors.

The phone's floor frame is ``(right, fwd)`` (device +x and +y projected on the floor). A tape
direction is reported as ``angle`` relative to device +y, counter-clockwise positive:

    d(angle) = (-sin angle, cos angle)        (the unit direction in (right, fwd))
    n_r(angle) = (cos angle, sin angle)        (its right-hand normal)
    n_l(angle) = -n_r(angle)

so ``angle = atan2(-d_right, d_fwd)``. Inside the detectors the lateral offset of the tape is the
signed distance ``o_n`` of its centreline from the camera's floor point along ``n_r`` (smooth in
the angle). :class:`runtime.values.TapeObservation` reports it in the *device* sense, + when the
centreline's nearest point lies on the device's right (``x > 0``), as the fusion's measurement
model reads it:

    offset_m = o_n  if cos(angle) >= 0  else  -o_n          (:func:`device_offset`, an involution)

The two agree while the phone points along the tape's left-colour direction and differ in sign
while it points against it.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = [
    "angle_of",
    "device_offset",
    "direction",
    "fold_to_prior",
    "principal_axis",
    "right_normal",
    "wrap_angle",
]


def wrap_angle(a_rad: float) -> float:
    """Wrap to (-pi, pi]."""
    w = math.remainder(a_rad, 2.0 * math.pi)
    return math.pi if w == -math.pi else w


def direction(angle_rad: float) -> np.ndarray:
    """Unit tape direction (right, fwd) for an angle relative to device +y (CCW +)."""
    return np.array([-math.sin(angle_rad), math.cos(angle_rad)])


def right_normal(angle_rad: float) -> np.ndarray:
    """Unit normal to the right of the tape direction, (right, fwd)."""
    return np.array([math.cos(angle_rad), math.sin(angle_rad)])


def angle_of(d_right: float, d_fwd: float) -> float:
    """Angle relative to device +y (CCW +) of a floor direction vector."""
    return math.atan2(-d_right, d_fwd)


def principal_axis(cov: np.ndarray) -> tuple[float, float, float]:
    """(angle_rad of the major axis relative to device +y, var_major, var_minor) of a 2x2 covariance.

    The axis is a line: the angle is returned folded into (-pi/2, pi/2].
    """
    cxx, cxy, cyy = float(cov[0, 0]), float(cov[0, 1]), float(cov[1, 1])
    theta = 0.5 * math.atan2(2.0 * cxy, cxx - cyy)  # major axis angle from +right
    half_tr, det_term = 0.5 * (cxx + cyy), math.hypot(0.5 * (cxx - cyy), cxy)
    a = angle_of(math.cos(theta), math.sin(theta))
    return fold_to_prior(a, 0.0), half_tr + det_term, max(half_tr - det_term, 0.0)


def device_offset(offset_m: float, angle_rad: float) -> float:
    """Offset along the tape's right normal <-> offset in the device sense (the same map both ways)."""
    return offset_m if math.cos(angle_rad) >= 0.0 else -offset_m


def fold_to_prior(angle_rad: float, prior_rad: float) -> float:
    """The one of ``angle`` and ``angle + pi`` closer to ``prior`` (resolving a line's ambiguity)."""
    a = wrap_angle(angle_rad)
    b = wrap_angle(angle_rad + math.pi)
    return a if abs(wrap_angle(a - prior_rad)) <= abs(wrap_angle(b - prior_rad)) else b
