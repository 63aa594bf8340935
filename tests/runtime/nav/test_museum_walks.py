"""Guidance on walks through demo-museum, with seeded noisy poses standing in for the tracker.

The tracker itself is exercised in test_navigator.py; here the poses are truth plus a bounded
random drift and white noise, so the map matcher and the guidance engine are tested on the real
venue's routes, turns and POIs.
"""

from __future__ import annotations

import pytest
from nav_helpers import navigate_poses, noisy_poses, route_walk

from runtime.guidance.wording import turn_phrase
from runtime.nav.accuracy import nav_accuracy, turn_checks


def _arrival(engine):
    (ev,) = [e for e in engine.events if e.kind == "arrival"]
    return ev


@pytest.fixture(scope="module")
def to_mosaic(museum):
    """entrance -> hall (right) -> east corridor -> east wing (left) -> crossing (left) -> court."""
    truth = route_walk(museum, ["entrance", "mosaic"])
    engine, track = navigate_poses(museum, "mosaic", noisy_poses(truth, seed=3))
    return truth, engine, track


def test_the_route_is_the_expected_one(museum, to_mosaic):
    _, engine, _ = to_mosaic
    assert engine.route.nodes == ("entrance", "hall", "east_jn", "east_wing", "cross", "court_end")


def test_right_instruction_before_every_turn(museum, to_mosaic):
    truth, engine, _ = to_mosaic
    route = museum.route("entrance", "mosaic")
    expected = [t for t in route.turns if abs(t.angle_rad) > engine.config.straight_rad or t.branches > 2]
    assert [p.node_id for p in engine.turn_passes] == [t.node_id for t in expected]
    for turn, passed in zip(expected, engine.turn_passes):
        assert turn_phrase(turn.angle_rad).capitalize() in passed.near_text
    checks = turn_checks(museum, truth, engine.turn_passes)
    assert checks and all(c.ok for c in checks), checks
    far = [e for e in engine.events if e.kind == "turn" and e.extra["stage"] == "far"]
    assert far[0].text == "In 6 metres, turn right at Entrance hall."


def test_arrival_within_2_m_and_along_track_error_under_30_cm(museum, to_mosaic):
    truth, engine, track = to_mosaic
    arrival = _arrival(engine)
    assert arrival.text == "You have arrived at Sculpture court, straight ahead."
    acc = nav_accuracy(museum, truth, track, engine.turn_passes, arrival, engine.goal)
    assert acc.arrival_to_goal_m <= 2.0 + 0.3
    assert acc.arrival_along_m < 0.3
    assert acc.right_edge_pct > 95.0 and acc.all_turns_in_time


def test_every_poi_on_the_way_announced_once(museum, to_mosaic):
    _, engine, _ = to_mosaic
    announced = [e.extra["poi_id"] for e in engine.events if e.kind == "poi"]
    # on this route: tactile map, ticket desk (hall), shop, lift; not the far ones, nor the exit
    # where the walk starts ("You are at Main exit" was the first sentence at the entrance)
    assert sorted(announced) == sorted({"tactile_map", "ticket_desk", "shop", "lift"})
    sides = {e.extra["poi_id"]: e.extra["side"] for e in engine.events if e.kind == "poi"}
    assert sides["tactile_map"] == "left" and sides["lift"] == "right" and sides["shop"] == "left"
    # the desk, 2 m before the hall's turn, is said either before the turn or, when the sentence would
    # run into the turn, once the walker is past it, where it is behind them
    assert sides["ticket_desk"] in ("right", "behind")


def test_wrong_branch_is_rerouted(museum):
    """Route to the cafe (east at the hall), but the walker goes 4 m west first, then comes back."""
    truth = route_walk(museum, ["entrance", museum.position("hall_west", 4.0), "cafe"])
    engine, track = navigate_poses(museum, "cafe", noisy_poses(truth, seed=5))
    reroutes = [e for e in engine.events if e.kind == "reroute"]
    assert len(reroutes) == 1 and reroutes[0].edge == "hall_west"
    assert reroutes[0].text.startswith("You have left the route. New route to Cafe, ")
    assert 26.0 < reroutes[0].extra["route_m"] < 28.5  # 1-2.5 m back to the hall, then 26 m
    assert engine.route.nodes == ("hall", "east_jn", "cafe_end")
    assert _arrival(engine).text == "You have arrived at Cafe, straight ahead."
    acc = nav_accuracy(museum, truth, track, engine.turn_passes, _arrival(engine), engine.goal)
    assert acc.all_turns_in_time


@pytest.mark.parametrize("dx, side", [(0.5, "left"), (-0.3, "right")])
def test_off_tape_guidance_points_to_the_tape(museum, dx, side):
    """Walking north up the entrance tape with a known cross-track while the camera misses it: the
    pose says where to sweep first, never how far (only the camera may)."""
    truth = route_walk(museum, ["entrance", "hall"])
    poses = noisy_poses(truth, seed=9, white_m=0.0, drift_m=0.0, shift=lambda t: (dx, 0.0) if 2.0 <= t < 6.0 else (0, 0))
    engine, _ = navigate_poses(museum, "cafe", poses, visible=lambda t: not 2.0 <= t < 6.0)
    off = [e for e in engine.events if e.kind == "off_tape"]
    assert len(off) == 1
    assert off[0].text == f"Tape lost: sweep slowly left and right, starting to your {side}."
    assert [e.kind for e in engine.events if e.kind == "back_on_tape"] == ["back_on_tape"]
