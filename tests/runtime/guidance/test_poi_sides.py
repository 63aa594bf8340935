"""Every POI callout on the demo museum tells the true side, or none (issue 20).

The walks are the simulator's true paths (seeded wander, rounded corners, departures from the tape,
pauses) for 14 legs that together walk every edge of the demo museum in both directions, on 10
seeds. The guidance engine is driven with poses at the true floor point, their heading off by a
seeded error like the fused tracker's (a few degrees, now and then 10 or more), through the real
map matcher. Only the IMU and the camera are skipped (the side must not depend on them).

For every POI said with a side, the truth decides, both when the sentence starts and 1.5 s later
(still speaking): the POI's offset from the line the walker really walks (the direction of the
true path over the surrounding second) must lie on the side said (within ``TOL_M``); "straight
ahead" must be ahead of the walker within ``AHEAD_LATERAL_M`` of that line; "behind you" behind.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from runtime.guidance.engine import GuidanceEngine
from runtime.mapmatch import MapMatcher
from runtime.sim.config import SimConfig
from runtime.sim.path import build_path
from runtime.sim.phone import phone_track
from runtime.sim.route import plan_walk, rests_for
from runtime.sim.walker import walk_timeline
from runtime.venue.graph import VenueGraph
from runtime.venue.loader import find_venue, load_venue
from tests.synthetic_poses import pose_at

# every edge of the demo museum in both directions (the via POIs take the east gallery)
LEGS = [("exit", "toilets"), ("toilets", "mosaic"), ("mosaic", "portrait"), ("portrait", "garden_door"),
        ("garden_door", "seascape"), ("seascape", "cafe"), ("cafe", "exit"), ("exit", "cafe"),
        ("cafe", "seascape"), ("seascape", "garden_door"), ("garden_door", "portrait"), ("portrait", "mosaic"),
        ("mosaic", "toilets"), ("toilets", "exit")]
SEEDS = range(10)
RATE_HZ = 10.0
TOL_M = 0.2  # [m] a POI this close to the walker's line may be called either side
AHEAD_LATERAL_M = 0.6  # [m] "straight ahead" within this of the walker's line
HERE_M = 2.5  # [m] "You are at" holds this close (1.5 s of walking past it)
SPEAKING_S = 1.5  # [s] the side must still hold this long after the sentence starts


@pytest.fixture(scope="module")
def museum() -> VenueGraph:
    return VenueGraph(load_venue(find_venue("demo-museum")))


def _true_walk(graph: VenueGraph, leg: tuple[str, str], seed: int):
    """The simulator's true floor path (no IMU, no frames): t_s, x_m, y_m arrays at 100 Hz."""
    cfg = SimConfig(stand_still_s=1.0, end_still_s=1.0)
    plan = plan_walk(graph.venue, graph, list(leg), cfg)
    rng = np.random.default_rng(seed)
    path = build_path(list(plan.passes), cfg, rng)
    starts = [0.0] + list(path.pass_ends_m[:-1])
    lengths = [b - a for a, b in zip(starts, path.pass_ends_m)]
    tl = walk_timeline(path, rests_for(plan, path.pass_ends_m, lengths, cfg), cfg, rng, cfg.weinberg_beta_m)
    track = phone_track(tl, path, cfg, rng)
    return track.t_s, track.x_m, track.y_m


def _walk_direction(t, x, y, t_s: float) -> float | None:
    """Direction of the true path over the second around ``t_s`` (None when standing)."""
    x0, y0 = np.interp(t_s - 0.5, t, x), np.interp(t_s - 0.5, t, y)
    x1, y1 = np.interp(t_s + 0.5, t, x), np.interp(t_s + 0.5, t, y)
    if math.hypot(x1 - x0, y1 - y0) < 0.3:
        return None
    return math.atan2(y1 - y0, x1 - x0)


def _side_holds(side: str, poi, t, x, y, t_s: float) -> bool:
    h = _walk_direction(t, x, y, t_s)
    if h is None:  # standing: look at the last direction walked
        h = _walk_direction(t, x, y, t_s - 1.0) or 0.0
    dx, dy = poi.x_m - np.interp(t_s, t, x), poi.y_m - np.interp(t_s, t, y)
    lateral = math.cos(h) * dy - math.sin(h) * dx
    forward = math.cos(h) * dx + math.sin(h) * dy
    if side == "left":
        return lateral > -TOL_M
    if side == "right":
        return lateral < TOL_M
    if side == "ahead":
        return forward > 0.0 and abs(lateral) <= AHEAD_LATERAL_M
    if side == "behind":
        return forward < 0.0
    if side == "here":
        return math.hypot(dx, dy) <= HERE_M
    return side == ""


def _drive(graph: VenueGraph, leg: tuple[str, str], seed: int):
    t, x, y = _true_walk(graph, leg, seed)
    rng = np.random.default_rng(1000 + seed)
    engine, matcher = GuidanceEngine(graph, leg[1]), MapMatcher(graph)
    ts = np.arange(0.0, t[-1], 1.0 / RATE_HZ)
    px, py = np.interp(ts, t, x), np.interp(ts, t, y)
    dx, dy = np.interp(ts + 0.5, t, x) - np.interp(ts - 0.5, t, x), np.interp(ts + 0.5, t, y) - np.interp(ts - 0.5, t, y)
    err = np.zeros(len(ts))  # a slow heading error, ~8 deg std
    for k, e in enumerate(rng.normal(0.0, math.radians(2.0), len(ts))):
        err[k] = (0.97 * err[k - 1] if k else 0.0) + e
    h = 0.0
    for k, t_s in enumerate(ts):
        if math.hypot(dx[k], dy[k]) >= 0.3:  # standing: the last direction walked
            h = math.atan2(dy[k], dx[k])
        pose = pose_at(float(t_s), float(px[k]), float(py[k]), h + float(err[k]), 0.2)
        engine.update(pose, matcher.update(pose, True), True)
    return engine, (t, x, y)


def test_every_poi_side_said_is_true_on_every_edge_both_ways(museum):
    wrong, said = [], 0
    for leg in LEGS:
        for seed in SEEDS:
            engine, (t, x, y) = _drive(museum, leg, seed)
            for ev in (e for e in engine.events if e.kind == "poi"):
                said += 1
                poi = museum.venue.poi(ev.extra["poi_id"])
                side = ev.extra["side"]
                if not all(_side_holds(side, poi, t, x, y, ev.t_s + dt) for dt in (0.0, SPEAKING_S)):
                    wrong.append(f"{leg} seed {seed} t={ev.t_s:.1f}: {ev.text}")
    assert said > 100  # the walks do pass the POIs
    assert not wrong, "\n".join(wrong)
