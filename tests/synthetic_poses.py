"""Synthetic fused poses and noiseless walks along a polyline, shared by the map-matching and guidance tests."""

from __future__ import annotations

import math

from runtime.values import Pose


def pose_at(t_s: float, x_m: float, y_m: float, heading_rad: float, sigma_m: float = 0.2) -> Pose:
    """A fused pose with an isotropic position sigma."""
    cov = [0.0] * 25
    cov[0] = cov[6] = sigma_m**2 / 2.0
    cov[12], cov[18], cov[24] = 0.01, 0.01, 0.001
    return Pose(t_s, x_m, y_m, 0.7, heading_rad, 0.5, tuple(cov))


def walk(points: list[tuple[float, float]], speed_mps: float = 1.0, rate_hz: float = 10.0):
    """Noiseless (t_s, x_m, y_m, heading_rad) samples walking a polyline at constant speed."""
    out = []
    t_s = 0.0
    for (x0, y0), (x1, y1) in zip(points, points[1:]):
        seg_m = math.hypot(x1 - x0, y1 - y0)
        heading = math.atan2(y1 - y0, x1 - x0)
        n = max(1, int(round(seg_m / speed_mps * rate_hz)))
        for k in range(n):
            f = k / n
            out.append((t_s, x0 + f * (x1 - x0), y0 + f * (y1 - y0), heading))
            t_s += 1.0 / rate_hz
    x, y = points[-1]
    out.append((t_s, x, y, out[-1][3]))
    return out
