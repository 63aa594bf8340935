"""Synthetic poses, noiseless walks and a pose-driven navigator loop for the guidance tests."""

from __future__ import annotations

from tests.synthetic_poses import pose_at, walk

__all__ = ["pose_at", "walk", "run_walk"]


def run_walk(graph, destination, points, *, visible=lambda t_s: True, shift=(0.0, 0.0),
             sigma=lambda t_s: 0.2, fixes=lambda t_s: (), config=None, rate_hz=10.0):
    """Walk ``points`` with poses shifted by ``shift`` through a MapMatcher and a GuidanceEngine."""
    from runtime.guidance.engine import GuidanceEngine
    from runtime.mapmatch import MapMatcher

    matcher = MapMatcher(graph)
    engine = GuidanceEngine(graph, destination, config)
    for t_s, x, y, h in walk(points, rate_hz=rate_hz):
        pose = pose_at(t_s, x + shift[0], y + shift[1], h, sigma(t_s))
        seen = visible(t_s)
        engine.update(pose, matcher.update(pose, seen), seen, fixes(t_s))
    return engine
