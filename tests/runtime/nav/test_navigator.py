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
    (far,) = [e for e in nav.events if e.kind == "turn" and e.extra["stage"] == "far"]
    # said about 6 m before the turn, earlier by 1.645 along-track sigmas: the distance said is the one left then
    left_m = far.extra["at_m"] - (nav.engine.route.length_m - far.residual_m)
    assert 6.0 <= left_m < 7.5 and far.text == f"In {round(left_m)} metres, turn right at Entrance hall."


def test_arrival_within_2_m_and_along_track_error(fused_walk):
    _, nav, acc = fused_walk
    assert _arrival(nav).text == "You have arrived at Museum shop, on your left."
    assert acc.arrival_to_goal_m <= 2.0 + 0.3
    assert acc.arrival_along_m < 0.3
    assert acc.right_edge_pct > 95.0


def test_pois_on_the_way_announced_once(fused_walk):
    _, nav, _ = fused_walk
    pois = [e.extra["poi_id"] for e in nav.events if e.kind == "poi"]
    assert sorted(pois) == ["tactile_map", "ticket_desk"]  # not the exit, where the walk starts


def test_markers_read_and_matcher_feeds_the_tracker(fused_walk):
    _, nav, _ = fused_walk
    assert "Entrance hall junction." in [e.text for e in nav.events if e.kind == "marker"]
    stats = nav.pipeline.stats
    assert stats.tape_seen > 50 and stats.tape_unmatched < 0.1 * stats.tape_seen


def test_wrong_branch_rerouted_with_the_pdr_tracker(museum):
    """To the shop (east at the hall), but the walker goes west and on down to the toilets: a new
    route on the west corridor, the wrong-way warning, another new route on the toilets' tape.
    PDR-only, so the IMU alone is simulated (no frames rendered)."""
    sim = simulate(museum.venue, ["tactile_map", "toilets"], SHORT, 4, graph=museum)
    nav = Navigator.create(museum.venue, museum, "shop", sim.camera, mode="pdr",
                           start=start_from_place(museum, "tactile_map", "shop"))
    for item in sim.imu_samples():
        nav.feed(item)
    reroutes = [e for e in nav.events if e.kind == "reroute"]
    assert [e.edge for e in reroutes] == ["hall_west", "west_toilets"]
    assert all(e.text.startswith("You have left the route. New route to Museum shop,") for e in reroutes)
    assert [e.kind for e in nav.events if e.kind == "wrong_way"] == ["wrong_way", "wrong_way"]
    route = nav.engine.route
    assert route.nodes[:2] == ("west_jn", "hall")
    assert route.pieces[-1].edge_id == "hall_east" and not nav.engine.arrived


def test_off_tape_guidance_points_to_the_tape(museum):
    """Frequent 1.5 m departures from the tape: every off-tape hint points the way the tape really
    is from the walker (relative to the way along it): a sweep's starting side from the pose, or a
    distance the camera measured in the last second, about as far as it is."""
    from runtime.guidance.phrases import lateral_side
    from runtime.nav.accuracy import truth_xy

    cfg = SHORT.with_(departures_per_min=8.0, departure_m=1.5, departure_s=4.0, frame_rate_hz=5.0)
    sim = simulate(museum.venue, ["entrance", "shop"], cfg, 1, graph=museum)
    nav = Navigator.create(museum.venue, museum, "shop", sim.camera, start=start_from_place(museum, "entrance", "shop"))
    for item in sim.stream():
        nav.feed(item)
    truth = list(sim.truth)
    off = [e for e in nav.events if e.kind == "off_tape"]
    assert len(off) >= 2
    for ev in off:
        tx, ty = truth_xy(truth, ev.t_s)
        tape = museum.nearest(float(tx), float(ty))  # both tapes of this walk are walked from->to
        if not ev.extra["side"]:
            assert ev.text == "Tape lost: sweep slowly left and right."
            continue
        assert ev.extra["side"] == lateral_side(tape.bearing_rad, (tx, ty), (tape.x_m, tape.y_m), min_m=0.0)
        assert ev.text.endswith(f"to your {ev.extra['side']}.")
        if ev.extra["source"] == "camera":
            assert abs(ev.extra["distance_m"] - tape.distance_m) < 0.5
        else:
            assert "distance_m" not in ev.extra and ev.text.startswith("Tape lost: sweep slowly")
    assert len([e for e in nav.events if e.kind == "back_on_tape"]) >= 1
