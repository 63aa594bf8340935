"""Many POIs (issue 23): the callouts test only those a grid files near the walker, and queue exactly
what testing every POI queues, in the same order."""

from __future__ import annotations

import math

import numpy as np

from runtime.guidance.pois import SCAN_MAX, PoiCallouts
from runtime.venue.model import Poi


def _reference(pois, walk):
    """Queue order by testing every POI left at every point (the callouts' rule)."""
    left, queued = list(pois), []
    for x, y in walk:
        near = [p for p in left if math.hypot(p.x_m - x, p.y_m - y) <= p.radius_m]
        queued.extend(near)
        left = [p for p in left if p not in near]
    return queued


def test_grid_callouts_queue_what_a_scan_queues():
    rng = np.random.default_rng(4)
    pts = rng.uniform(0.0, 200.0, (SCAN_MAX * 20, 2)).tolist()
    pois = [Poi(f"p{k}", f"P {k}", x, y, radius_m=float(rng.uniform(0.5, 6.0))) for k, (x, y) in enumerate(pts)]
    t = np.linspace(0.0, 1.0, 3000)
    walk = list(zip((10 + 180 * t).tolist(), (100 + 80 * np.sin(7 * t)).tolist()))
    calls = PoiCallouts(pois)
    got = []
    for x, y in walk:
        calls.reach(x, y)
        got.extend(p for p in calls.queue if p not in got)
    want = _reference(pois, walk)
    assert len(want) > 50 and got == want
