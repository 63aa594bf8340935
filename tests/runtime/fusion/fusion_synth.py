"""Synthetic walks along a polyline for tracker tests: IMU, tape/flow observations and truth.

The walker starts standing (``still_s``), then follows the polyline at ``step_m * cadence_hz`` as
a unicycle steering by pure pursuit (``lookahead_m``, at most ``turn_rate`` rad/s), optionally
``cross_m`` to the left of the tape, and stops after a whole number of step cycles. The phone's
vertical acceleration has one sine cycle per step with range ``(step_m / beta_m) ** 4``. Vision
observations are computed from the truth exactly as the camera defines them (angle of the
left-color direction relative to device +y, perpendicular offset + to the right), plus noise.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from runtime.values import FlowObservation, ImuSample, MarkerFix, TapeObservation, TruthSample
from runtime.venue.graph import TapePosition

G = 9.80665


@dataclass
class Walk:
    imu: list[ImuSample]
    truth: list[TruthSample]
    tapes: list[tuple[TapeObservation, TapePosition]]
    flows: list[FlowObservation]
    step_times: list[float]
    distance_m: float
    start: tuple[float, float, float]
    fixes: list[MarkerFix] = field(default_factory=list)

    def events(self):
        """IMU samples and vision items merged in time order (frames after IMU at equal times)."""
        items = [(s.t_s, 0, i, s) for i, s in enumerate(self.imu)]
        items += [(o.t_s, 1, i, ("tape", o, p)) for i, (o, p) in enumerate(self.tapes)]
        items += [(f.t_s, 2, i, ("flow", f)) for i, f in enumerate(self.flows)]
        items += [(f.t_s, 3, i, ("marker", f)) for i, f in enumerate(self.fixes)]
        items.sort(key=lambda it: (it[0], it[1], it[2]))
        return [it[3] for it in items]


def _segments(points):
    segs = []
    for (x0, y0), (x1, y1) in zip(points, points[1:]):
        segs.append((x0, y0, math.atan2(y1 - y0, x1 - x0), math.hypot(x1 - x0, y1 - y0)))
    return segs


def _on_path(segs, d):
    """Point, segment bearing and segment index at distance d along the path."""
    for k, (x0, y0, b, length) in enumerate(segs):
        if d <= length or k == len(segs) - 1:
            d = min(d, length)
            return x0 + d * math.cos(b), y0 + d * math.sin(b), b, k
        d -= length
    raise AssertionError


def _project(segs, x, y, hint):
    """Nearest point of the path to (x, y) among segments hint-1..hint+1: (d_along, px, py, b, k, c)."""
    best = None
    start = 0.0
    for k, (x0, y0, b, length) in enumerate(segs):
        if abs(k - hint) <= 1:
            u = (x - x0) * math.cos(b) + (y - y0) * math.sin(b)
            u = min(max(u, 0.0), length)
            px, py = x0 + u * math.cos(b), y0 + u * math.sin(b)
            dist = math.hypot(x - px, y - py)
            c = -(x - x0) * math.sin(b) + (y - y0) * math.cos(b)
            if best is None or dist < best[0] - 1e-9:
                best = (dist, start + u, px, py, b, k, c)
        start += length
    return best[1:]


def _walk_path(segs, speed, dt, lookahead_m, turn_rate, cross_m):
    """Unicycle walker following the path by pure pursuit: (x, y, heading, yaw rate) per sample."""
    total = sum(s[3] for s in segs)
    x, y = segs[0][0] - cross_m * math.sin(segs[0][2]), segs[0][1] + cross_m * math.cos(segs[0][2])
    h = segs[0][2]
    out, k = [], 0
    while True:
        d, _, _, _, k, _ = _project(segs, x, y, k)
        if d >= total - 1e-6 or len(out) > 10**6:
            break
        tx, ty, b, _ = _on_path(segs, min(d + lookahead_m, total + lookahead_m))
        if d + lookahead_m > total:  # aim past the end along the last segment
            extra = d + lookahead_m - total
            tx, ty = tx + extra * math.cos(b), ty + extra * math.sin(b)
        tx, ty = tx - cross_m * math.sin(b), ty + cross_m * math.cos(b)
        err = (math.atan2(ty - y, tx - x) - h + math.pi) % (2 * math.pi) - math.pi
        w = max(-turn_rate, min(turn_rate, 2.0 * err))
        out.append((x, y, h, w))
        h += w * dt
        x += speed * dt * math.cos(h)
        y += speed * dt * math.sin(h)
    return out


def synth_path_walk(seed: int, points, *, still_s: float = 5.0, end_still_s: float = 2.0, step_m: float = 0.7,
                    beta_m: float = 0.5, cadence_hz: float = 1.8, pitch_deg: float = 20.0,
                    bias=(0.0, 0.0, 0.0), bias_drift_radps=0.0, acc_noise: float = 0.0, gyro_noise: float = 0.0,
                    heading_noise_rad: float = 0.0, offset_noise_m: float = 0.0, flow_noise_m: float = 0.0,
                    cross_m: float = 0.0, turn_rate: float = 1.5, lookahead_m: float = 0.8,
                    flipped: bool = False) -> Walk:
    rng = np.random.default_rng(seed)
    segs = _segments(points)
    dt = 0.01
    # two passes: the walk takes a whole number of step cycles, so that the end has no half step
    track = _walk_path(segs, step_m * cadence_hz, dt, lookahead_m, turn_rate, cross_m)
    n_steps = max(1, round(len(track) * dt * cadence_hz))
    speed = step_m * cadence_hz * len(track) * dt * cadence_hz / n_steps
    track = _walk_path(segs, speed, dt, lookahead_m, turn_rate, cross_m)
    cadence = n_steps / (len(track) * dt)
    step_true = speed / cadence
    p = math.radians(pitch_deg)
    up = np.array([0.0, math.sin(p), math.cos(p)])
    fwd_dev = np.array([0.0, math.cos(p), -math.sin(p)])
    amp = (step_true / beta_m) ** 4 / 2.0
    n_still, n_end = int(round(still_s / dt)), int(round(end_still_s / dt))
    x_end, y_end, h_end, _ = track[-1]
    rows = [(*track[0][:3], 0.0, False)] * n_still + [(*r, True) for r in track]
    rows += [(x_end, y_end, h_end, 0.0, False)] * n_end
    imu, truth, tapes, flows = [], [], [], []
    prev, hint = None, 0
    for i, (x, y, h, w, walking) in enumerate(rows):
        t = i * dt
        tw = t - still_s
        a_v = amp * math.sin(2 * math.pi * cadence * tw) if walking else 0.0
        a_f = 0.8 * math.sin(2 * math.pi * cadence * tw + 1.0) if walking else 0.0
        f = (G + a_v) * up + a_f * fwd_dev + (rng.normal(0.0, acc_noise, 3) if acc_noise else 0.0)
        gb = np.asarray(bias) + up * bias_drift_radps * t
        g = w * up + gb + (rng.normal(0.0, gyro_noise, 3) if gyro_noise else 0.0)
        imu.append(ImuSample(t, *map(float, f), *map(float, g)))
        truth.append(TruthSample(t, x, y, h))
        if i % 5:
            continue
        _, px, py, b, hint, c = _project(segs, x, y, hint)
        theta_l = b + (math.pi if flipped else 0.0)
        alpha = (theta_l - h + math.pi) % (2 * math.pi) - math.pi
        c_l = -c if flipped else c
        offset = c_l * (1.0 if math.cos(alpha) >= 0 else -1.0)
        obs = TapeObservation(t, True, alpha + (rng.normal(0.0, heading_noise_rad) if heading_noise_rad else 0.0),
                              offset + (rng.normal(0.0, offset_noise_m) if offset_noise_m else 0.0), 0.05, 1.0)
        tapes.append((obs, TapePosition(f"e{hint}", 0.0, px, py, b, abs(c), c)))
        if prev is not None:
            disp = math.hypot(x - prev[0], y - prev[1])
            noisy = disp + (rng.normal(0.0, flow_noise_m) if flow_noise_m else 0.0)
            flows.append(FlowObservation(t, t - prev[2], noisy, 0.0, noisy / (t - prev[2]), 0.0, True, 50))
        prev = (x, y, t)
    step_times = [still_s + (j + 0.75) / cadence for j in range(n_steps)]
    return Walk(imu, truth, tapes, flows, step_times, n_steps * step_true, (rows[0][0], rows[0][1], rows[0][2]))


def run_tracker(tracker, walk: Walk, *, skip=lambda item: False):
    """Feed a walk's events to a tracker; returns every pose it produced."""
    poses = []
    for item in walk.events():
        if skip(item):
            continue
        if isinstance(item, ImuSample):
            pose = tracker.on_imu(item)
        elif item[0] == "tape":
            pose = tracker.on_tape(item[1], item[2])
        elif item[0] == "flow":
            pose = tracker.on_flow(item[1])
        else:
            pose = tracker.on_marker(item[1])
        if pose is not None:
            poses.append(pose)
    poses.append(tracker.pose())
    return poses
