"""Correct a tape observation for the phone's actual pitch, roll and height.

The detectors map pixels to the floor with the camera model's *nominal* pitch and height; when the
hand tilts the phone, the same pixels show other floor points (a roll of 1 degree moves the tape
by about ``h tan 1 deg`` ~ 2 cm at 1.1 m). When the attitude is known (from the IMU's gravity
estimate), the fitted centreline is moved into the true floor frame through

    T = H_true^-1 H_nominal        (nominal floor -> pixel -> true floor)

which maps lines to lines: two points of the centreline (about the middle of the view) are
mapped and the angle and offset recomputed from them; the band width is scaled by the local
stretch across the tape.
"""

from __future__ import annotations

import functools
import math
from dataclasses import replace

import numpy as np

from runtime.camera import CameraModel
from runtime.values import JunctionObservation, TapeObservation
from runtime.vision.geometry import angle_of, device_offset, direction, right_normal

__all__ = ["correct_for_attitude", "correct_junction"]

HALF_SPAN_M = 0.3  # [m] the two centreline points mapped lie this far either side of mid-view


@functools.lru_cache(maxsize=16)
def _view_centre(camera: CameraModel) -> tuple[float, float]:
    """Nominal floor point (right_m, fwd_m) seen at the image centre (computed once per camera)."""
    cx, cy, _ = camera.unproject(np.array([(camera.width - 1) / 2.0]), np.array([(camera.height - 1) / 2.0]))
    return float(cx[0]), float(cy[0])


def _map(t: np.ndarray, p: np.ndarray) -> np.ndarray | None:
    q = t @ np.array([p[0], p[1], 1.0])
    return None if abs(q[2]) < 1e-9 else q[:2] / q[2]


def correct_for_attitude(
    obs: TapeObservation, camera: CameraModel, pitch_rad: float, roll_rad: float = 0.0, height_m: float | None = None
) -> TapeObservation:
    """The observation re-expressed for the true pitch, roll (and height) of the phone."""
    if not obs.visible:
        return obs
    h_nom = camera.floor_to_pixel()
    t = np.linalg.inv(camera.floor_to_pixel(pitch_rad, roll_rad, height_m)) @ h_nom
    d, n = direction(obs.angle_rad), right_normal(obs.angle_rad)
    foot = device_offset(obs.offset_m, obs.angle_rad) * n
    mid_s = float((np.array(_view_centre(camera)) - foot) @ d)
    a, b = _map(t, foot + (mid_s - HALF_SPAN_M) * d), _map(t, foot + (mid_s + HALF_SPAN_M) * d)
    c = _map(t, foot + mid_s * d + obs.band_width_m * n) if math.isfinite(obs.band_width_m) else None
    if a is None or b is None:
        return obs
    angle = angle_of(*(b - a))
    n_new = right_normal(angle)
    offset = float(a @ n_new)
    width = obs.band_width_m
    m = _map(t, foot + mid_s * d)
    if c is not None and m is not None:
        width = abs(float((c - m) @ n_new))
    return replace(obs, angle_rad=angle, offset_m=device_offset(offset, angle), band_width_m=width)


def correct_junction(
    j: JunctionObservation, camera: CameraModel, pitch_rad: float, roll_rad: float = 0.0, height_m: float | None = None
) -> JunctionObservation:
    """A junction observation moved into the true floor frame (crossing point and branch directions)."""
    t = np.linalg.inv(camera.floor_to_pixel(pitch_rad, roll_rad, height_m)) @ camera.floor_to_pixel()
    cross = np.array([j.right_m, j.fwd_m])
    c = _map(t, cross)
    if c is None:
        return j
    angles = []
    for a in j.angles_rad:
        b = _map(t, cross + HALF_SPAN_M * direction(a))
        angles.append(a if b is None else angle_of(*(b - c)))
    return replace(j, angles_rad=tuple(sorted(angles)), fwd_m=float(c[1]), right_m=float(c[0]))
