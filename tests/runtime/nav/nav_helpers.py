"""Walks along demo-museum routes as ground truth, and seeded noisy poses standing in for the tracker."""

from __future__ import annotations

import math

import numpy as np

from runtime.guidance.engine import GuidanceEngine
from runtime.mapmatch import MapMatcher
from runtime.nav.navigator import NavRecord
from runtime.values import Pose, TruthSample


def route_walk(graph, stops, speed_mps: float = 1.2, rate_hz: float = 10.0) -> list[TruthSample]:
    """Truth samples walking the shortest routes between consecutive ``stops`` at constant speed."""
    out: list[TruthSample] = []
    t_s = 0.0
    for a, b in zip(stops, stops[1:]):
        route = graph.route(a, b)
        n = max(1, int(route.length_m / speed_mps * rate_hz))
        for k in range(n):
            p = graph.route_point(route, route.length_m * k / n)
            out.append(TruthSample(t_s, p.x_m, p.y_m, p.bearing_rad))
            t_s += 1.0 / rate_hz
    end = graph.route_point(route, route.length_m)
    out.append(TruthSample(t_s, end.x_m, end.y_m, end.bearing_rad))
    return out


def noisy_poses(truth, seed: int, white_m: float = 0.05, drift_m: float = 0.1, heading_rad: float = 0.05,
                sigma_m: float = 0.3, shift=lambda t_s: (0.0, 0.0)) -> list[Pose]:
    """Poses = truth + slow random drift (bounded) + white noise, heading noise; seeded."""
    rng = np.random.default_rng(seed)
    cov = [0.0] * 25
    cov[0] = cov[6] = sigma_m**2 / 2.0
    cov[12], cov[18], cov[24] = 0.01, 0.01, 0.001
    drift = np.zeros(2)
    out = []
    for s in truth:
        drift = 0.98 * drift + rng.normal(0.0, drift_m * 0.2, 2)
        dx, dy = shift(s.t_s)
        x = s.x_m + drift[0] + rng.normal(0.0, white_m) + dx
        y = s.y_m + drift[1] + rng.normal(0.0, white_m) + dy
        h = s.heading_rad + rng.normal(0.0, heading_rad)
        out.append(Pose(s.t_s, x, y, 0.7, math.remainder(h, 2 * math.pi), 0.5, tuple(cov)))
    return out


def navigate_poses(graph, destination, poses, visible=lambda t_s: True):
    """Run matcher + engine over poses; returns (engine, track)."""
    matcher = MapMatcher(graph)
    engine = GuidanceEngine(graph, destination)
    track = []
    for pose in poses:
        seen = visible(pose.t_s)
        match = matcher.update(pose, seen)
        track.append(NavRecord(pose, match, seen))
        engine.update(pose, match, seen)
    return engine, track
