"""The whole navigator on simulated walks in demo-museum: simulator -> tracker -> matcher -> guidance.

Kept short (10 Hz frames, 3 s standing still, 18 m walk) so the module runs in seconds; one walk
per fixture, shared by the tests.
"""

from __future__ import annotations

import pytest

from runtime.nav.accuracy import nav_accuracy
from runtime.nav.navigator import Navigator
from runtime.nav.session import start_from_place
from runtime.sim import SimConfig, simulate

SHORT = SimConfig(stand_still_s=3.0, frame_rate_hz=10.0)


def _arrival(nav):
    found = [e for e in nav.events if e.kind == "arrival"]
    assert len(found) == 1, [e.kind for e in nav.events]
    return found[0]


@pytest.fixture(scope="module")
def fused_walk(museum):
    """entrance -> shop: 10 m north, right at the hall, 8 m east; seed 2."""
    sim = simulate(museum.venue, ["entrance", "shop"], SHORT, 2, graph=museum)
    nav = Navigator.create(museum.venue, museum, "shop", sim.camera, start=start_from_place(museum, "entrance", "shop"))
    for item in sim.stream():
        nav.feed(item)
    acc = nav_accuracy(museum, list(sim.truth), nav.track, nav.engine.turn_passes, _arrival(nav), nav.engine.goal)
    return sim, nav, acc


def test_turn_prompted_before_the_turn(fused_walk):
    _, nav, acc = fused_walk
    (passed,) = nav.engine.turn_passes
    assert passed.node_id == "hall" and passed.near_text == "Turn right now at Entrance hall."
    assert acc.turns == 1 and acc.all_turns_in_time
    far = [e.text for e in nav.events if e.kind == "turn" and e.extra["stage"] == "far"]
    assert far == ["In 6 metres, turn right at Entrance hall."]


def test_arrival_within_2_m_and_along_track_error(fused_walk):
    _, nav, acc = fused_walk
    assert _arrival(nav).text == "You have arrived at Museum shop, on your left."
    assert acc.arrival_to_goal_m <= 2.0 + 0.3
    assert acc.arrival_along_m < 0.3
    assert acc.right_edge_pct > 95.0


def test_pois_on_the_way_announced_once(fused_walk):
    _, nav, _ = fused_walk
    pois = [e.extra["poi_id"] for e in nav.events if e.kind == "poi"]
    assert sorted(pois) == ["exit", "tactile_map", "ticket_desk"]


def test_markers_read_and_matcher_feeds_the_tracker(fused_walk):
    _, nav, _ = fused_walk
    assert "Entrance hall junction." in [e.text for e in nav.events if e.kind == "marker"]
    stats = nav.pipeline.stats
    assert stats.tape_seen > 50 and stats.tape_unmatched < 0.1 * stats.tape_seen


def test_wrong_branch_rerouted_with_the_pdr_tracker(museum):
    """To the shop (east at the hall), but the walker goes west to the west corridor and back.
    PDR-only, so the IMU alone is simulated (no frames rendered)."""
    sim = simulate(museum.venue, ["tactile_map", "west_jn", "shop"], SHORT, 4, graph=museum)
    nav = Navigator.create(museum.venue, museum, "shop", sim.camera, mode="pdr",
                           start=start_from_place(museum, "tactile_map", "shop"))
    for item in sim.imu_samples():
        nav.feed(item)
    reroutes = [e for e in nav.events if e.kind == "reroute"]
    assert len(reroutes) == 1 and reroutes[0].edge == "hall_west"
    assert nav.engine.route.pieces[-1].edge_id == "hall_east"
    assert "hall" in nav.engine.route.nodes
    assert _arrival(nav).text == "You have arrived at Museum shop, on your left."
