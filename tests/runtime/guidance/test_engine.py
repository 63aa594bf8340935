"""The guidance engine on a hand-built venue with synthetic pose sequences (seeded, noiseless)."""

from __future__ import annotations

import math

import pytest
from guidance_helpers import run_walk

from runtime.errors import UsageError
from runtime.guidance import haptics
from runtime.guidance.config import GuidanceConfig
from runtime.guidance.engine import find_poi
from runtime.values import MarkerFix

TO_CAFE = [(0, 0), (0, 10), (10, 10)]


def kinds(engine, *wanted):
    return [e for e in engine.events if e.kind in wanted]


def test_walk_to_the_cafe_gets_every_instruction_in_order(hall):
    eng = run_walk(hall, "cafe", TO_CAFE)
    spoken = [e for e in eng.events if e.text]
    assert spoken[0].kind == "start" and spoken[0].text.startswith("Route to Cafe, 20 metres.")
    turns = kinds(eng, "turn")
    assert [t.text for t in turns] == ["In 6 metres, turn right at Hall.", "Turn right now at Hall."]
    assert [t.haptic for t in turns] == [haptics.TURN_AHEAD.timings_ms, haptics.TURN_NOW.timings_ms]
    assert all(t.pose[1] < 10.0 for t in turns)  # both before the junction
    assert turns[0].residual_m == pytest.approx(16.0, abs=0.3)
    assert eng.turn_passes[0].node_id == "J" and eng.turn_passes[0].near_t_s < eng.turn_passes[0].t_s
    (arrival,) = kinds(eng, "arrival")
    assert arrival.text == "You have arrived at Cafe, on your left."
    assert arrival.residual_m <= 2.0 and arrival.haptic == haptics.ARRIVAL.timings_ms
    assert arrival is eng.events[-1] and eng.arrived
    assert not kinds(eng, "near_goal")  # sure enough at this sigma: no "should be close" first
    assert [e.text for e in kinds(eng, "message")] == ["Hall ahead.", "East corridor, towards the cafe."]
    assert all(e.earcon for e in spoken)


def test_every_poi_on_the_way_once_with_its_side(hall):
    eng = run_walk(hall, "cafe", TO_CAFE)
    pois = kinds(eng, "poi")
    assert [(p.extra["poi_id"], p.extra["side"]) for p in pois] == [("desk", "right"), ("poster", "right")]
    assert pois[0].text == "You are passing Ticket desk, on your right. Audio guides here."
    # the destination is not a POI callout, and the shed is nowhere near the way
    assert eng.repeat_last(99.0).text == pois[-1].text


def test_poi_waits_for_the_minimum_interval(hall):
    eng = run_walk(hall, "cafe", TO_CAFE, config=GuidanceConfig(poi_min_interval_s=6.0))
    pois = kinds(eng, "poi")
    assert len(pois) == 2
    assert pois[1].t_s - pois[0].t_s >= 6.0 - 1e-6


def test_wrong_branch_reroutes_once_and_says_wrong_way(hall):
    eng = run_walk(hall, "cafe", [(0, 0), (0, 10), (-7, 10)])
    reroutes = kinds(eng, "reroute")
    assert len(reroutes) == 1 and eng.reroutes == 1
    assert reroutes[0].edge == "j_w" and -2.5 < reroutes[0].pose[0] < -0.9
    assert reroutes[0].text.startswith("You have left the route. New route to Cafe")
    assert [p.pieces[0].edge_id for p in [eng.route]] == ["j_w"] and not eng.route.pieces[0].forward
    (wrong,) = kinds(eng, "wrong_way")
    assert wrong.text == "You are walking away from Cafe. Turn around."
    assert wrong.pose[0] <= reroutes[0].pose[0] - 4.8  # 5 m walked against the new route
    assert not eng.arrived


@pytest.mark.parametrize("dx, side", [(0.4, "left"), (-0.6, "right")])
def test_tape_lost_sends_a_sweep_the_pose_only_says_where_to_start(hall, dx, side):
    """Walking north 0.4 m east of the tape, the camera loses it at 3 s: the pose puts the tape on
    the left, which is where to sweep first; no distance (only the camera may give one)."""
    eng = run_walk(hall, "garden", [(0, 0), (0, 9)], shift=(dx, 0.0), visible=lambda t: not 3.0 <= t < 6.5)
    off = kinds(eng, "off_tape")
    assert off and off[0].t_s == pytest.approx(5.0, abs=0.11)
    assert off[0].text == f"Tape lost: sweep slowly left and right, starting to your {side}."
    assert "distance_m" not in off[0].extra and off[0].extra["source"] == "pose"
    assert off[0].haptic == haptics.OFF_TAPE.timings_ms and off[0].earcon == "alert"
    (back,) = kinds(eng, "back_on_tape")
    # once the camera has had it for the debounce time (a single frame of a worn stretch is not enough)
    assert back.text == "You are back on the tape." and back.t_s == pytest.approx(6.8, abs=0.15)
    states = [e.kind for e in kinds(eng, "on_tape", "tape_lost")]
    assert states == ["on_tape", "tape_lost", "on_tape"]


def test_short_tape_dropout_says_nothing(hall):
    eng = run_walk(hall, "garden", [(0, 0), (0, 9)], visible=lambda t: not 3.0 <= t < 4.5)
    assert not kinds(eng, "off_tape", "back_on_tape")


def test_a_large_sigma_prompts_earlier_with_about(hall):
    """Sigma 3 m (2.1 m along the route): the far prompt 3.5 m earlier, both "about", no "now"."""
    eng = run_walk(hall, "cafe", TO_CAFE, sigma=lambda t: 3.0)
    turns = kinds(eng, "turn")
    assert [t.extra["stage"] for t in turns] == ["far", "near"]
    assert turns[0].text == "In about 9 metres, turn right at Hall." and turns[0].pose[1] <= 0.7
    assert turns[1].text == "In about 5 metres, turn right at Hall." and 4.4 <= turns[1].pose[1] <= 4.7
    assert not kinds(eng, "uncertain")


def test_uncertain_position_gives_no_turn_instruction(hall):
    """Sigma 12 m (8.5 m along the route): not even sure to be before the junction 10 m ahead."""
    eng = run_walk(hall, "cafe", TO_CAFE, sigma=lambda t: 12.0)
    assert not kinds(eng, "turn")
    (unc,) = kinds(eng, "uncertain")
    assert unc.text == "Position uncertain, walk on to the next marker."


def test_a_turn_5_m_after_a_junction_is_prompted_once_that_junction_is_behind():
    """Junctions 5 m apart (the civic library's lobby and desk): the desk's far prompt falls due
    before the lobby is passed. It waits for the lobby, then says the distance; no "Position
    uncertain" to a walker whose sigma is 0.2 m (it said that, and the prompt was lost)."""
    from runtime.venue.graph import VenueGraph
    from runtime.venue.model import Edge, Node, Poi, Venue

    venue = Venue(
        id="two", name="Two junctions",
        nodes=(Node("S", 0, 0, "end"), Node("L", 0, 5, "junction", "Lobby"), Node("W", -5, 5, "end"),
               Node("D", 0, 10, "junction", "Desk"), Node("N", 0, 15, "end"), Node("T", 5, 10, "end")),
        edges=(Edge("sl", "S", "L"), Edge("lw", "L", "W"), Edge("ld", "L", "D"), Edge("dn", "D", "N"),
               Edge("dt", "D", "T")),
        pois=(Poi("toilets", "Toilets", 5.0, 10.0, side="ahead", destination=True),),
    )
    eng = run_walk(VenueGraph(venue), "toilets", [(0, 0), (0, 10), (5, 10)])
    turns = kinds(eng, "turn")
    assert [t.text for t in turns] == ["Continue straight on at Lobby.", "In 5 metres, turn right at Desk.",
                                       "Turn right now at Desk."]
    assert 5.0 < turns[1].pose[1] < 6.0  # just past the lobby
    assert not kinds(eng, "uncertain")


def test_progress_with_residual_on_a_long_straight(hall):
    eng = run_walk(hall, "garden", [(0, 0), (0, 20)])
    (prog,) = kinds(eng, "progress")
    assert prog.text == "Keep walking straight on, 8 metres to Garden."
    # the junction is passed straight on: one near prompt, no far prompt
    assert [t.text for t in kinds(eng, "turn")] == ["Continue straight on at Hall."]
    assert kinds(eng, "arrival")[0].text == "You have arrived at Garden, straight ahead."


def test_close_turns_are_combined(zigzag):
    eng = run_walk(zigzag, "top", [(0, 0), (0, 10), (3, 10), (3, 20)])
    texts = [t.text for t in kinds(eng, "turn")]
    assert texts[0] == "In 6 metres, turn right, then turn left."
    assert texts[1] == "Turn right now, then in 3 metres turn left."
    assert texts[2] == "Turn left now."
    assert len(texts) == 3


def test_marker_read_once(hall):
    fix = MarkerFix(0.0, "m_j", 0.0, 9.0, math.pi / 2, (0.01, 0, 0, 0, 0.01, 0, 0, 0, 0.01), 0.5)
    quiet = MarkerFix(0.0, "m_quiet", 0.0, 2.0, math.pi / 2, (0.01, 0, 0, 0, 0.01, 0, 0, 0, 0.01), 0.5)
    eng = run_walk(hall, "garden", [(0, 0), (0, 9)], fixes=lambda t: (fix, quiet) if t > 6.0 else ())
    assert [e.text for e in kinds(eng, "marker")] == ["Hall junction."]


def test_find_poi_by_id_or_name(hall):
    assert find_poi(hall.venue, "cafe").id == "cafe"
    assert find_poi(hall.venue, "ticket DESK").id == "desk"
    with pytest.raises(UsageError) as err:
        find_poi(hall.venue, "moon")
    assert "cafe (Cafe)" in str(err.value)


def test_config_overrides_are_checked():
    assert GuidanceConfig().with_overrides({"arrive_m": 1}).arrive_m == 1.0
    with pytest.raises(UsageError, match="known settings"):
        GuidanceConfig().with_overrides({"arrival_m": 1})
    with pytest.raises(UsageError, match="non-negative"):
        GuidanceConfig().with_overrides({"arrive_m": -1})


def _lagging_walk(graph, junction_seen: bool):
    """Walk S -> J -> E at 1 m/s with the tracker 2.5 m behind along the route; the camera sees the
    junction when the walker is within 1.5 m of it."""
    from guidance_helpers import pose_at

    from runtime.guidance.engine import GuidanceEngine
    from runtime.mapmatch import MapMatcher
    from runtime.values import JunctionObservation

    route = graph.route("S", "cafe")
    matcher, engine = MapMatcher(graph), GuidanceEngine(graph, "cafe")
    for k in range(int((route.length_m - 0.5) * 10)):
        true_m = 2.5 + k / 10
        p = graph.route_point(route, true_m - 2.5)
        pose = pose_at(k / 10, p.x_m, p.y_m, p.bearing_rad)
        ahead_m = 10.0 - true_m
        jn = JunctionObservation(k / 10, (0.0, -1.57), ahead_m, 0.0, 0.9) if junction_seen and 0 < ahead_m <= 1.5 else None
        engine.update(pose, matcher.update(pose, True), True, (), jn)
    (near,) = [e for e in engine.events if e.kind == "turn" and e.extra["stage"] == "near"]
    return near.pose[1] + 2.5  # the walker's true position along the first tape then


def test_junction_in_view_brings_the_turn_prompt_forward(hall):
    """Without the camera the "now" prompt comes when the walker is already 0.5 m from the node
    (less the 95 % lead of the stated sigma, 1.645 x 0.14 m along the route); with the junction in
    view it comes when the junction appears 1.5 m ahead."""
    assert _lagging_walk(hall, junction_seen=False) == pytest.approx(10.5 - 0.23, abs=0.15)
    assert _lagging_walk(hall, junction_seen=True) == pytest.approx(8.5, abs=0.15)


def test_guidance_yaml_beside_the_venue(tmp_path):
    from runtime.guidance.config import venue_guidance_config

    venue_yaml = tmp_path / "venue.yaml"
    assert venue_guidance_config(venue_yaml) == GuidanceConfig()
    (tmp_path / "guidance.yaml").write_text("turn_far_m: 8\npoi_min_interval_s: 6\n")
    cfg = venue_guidance_config(venue_yaml)
    assert (cfg.turn_far_m, cfg.poi_min_interval_s, cfg.arrive_m) == (8.0, 6.0, 2.0)
    (tmp_path / "guidance.yaml").write_text("turn_far: 8\n")
    with pytest.raises(UsageError) as err:
        venue_guidance_config(venue_yaml)
    assert "guidance.yaml" in str(err.value) and "turn_far_m" in str(err.value)
    (tmp_path / "guidance.yaml").write_text("[1, 2]\n")
    with pytest.raises(UsageError, match="mapping"):
        venue_guidance_config(venue_yaml)


def test_an_oversized_guidance_yaml_is_refused_with_a_message(tmp_path):
    from runtime.guidance.config import venue_guidance_config
    from runtime.venue.yamlsrc import MAX_BYTES

    venue_yaml = tmp_path / "venue.yaml"
    venue_yaml.write_text("x")
    (tmp_path / "guidance.yaml").write_bytes(b"# " + b"x" * MAX_BYTES + b"\nturn_far_m: 8\n")
    with pytest.raises(UsageError, match="more than") as err:
        venue_guidance_config(venue_yaml)
    assert err.value.where == str(tmp_path / "guidance.yaml")


def _drifting_walk(hall, seen):
    """On the tape in truth, the pose drifting 2 m east while the camera has lost the tape (3-11 s);
    ``seen(t)``: the camera's tape observation at t (None: nothing)."""
    from runtime.guidance.engine import GuidanceEngine
    from runtime.mapmatch import MapMatcher
    from tests.synthetic_poses import pose_at, walk

    eng, matcher = GuidanceEngine(hall, "garden"), MapMatcher(hall)
    for t_s, x, y, h in walk([(0, 0), (0, 12)], speed_mps=1.0):
        drift = min(max(t_s - 3.0, 0.0) * 0.25, 2.0)
        pose = pose_at(t_s, x + drift, y, h - math.radians(15.0) * (drift > 0), 0.4)
        obs = seen(t_s)
        visible = not 3.0 <= t_s < 11.0 or (obs is not None and obs.visible)
        eng.update(pose, matcher.update(pose, visible), visible, tape=obs)
    return eng


def test_no_off_tape_distance_from_a_drifting_pose(hall):
    """Issue 20: 'The tape is 2 metres to your right' with the walker on the tape (0.02 m)."""
    eng = _drifting_walk(hall, lambda t: None)
    off = kinds(eng, "off_tape")
    assert len(off) >= 2
    assert all(e.text.startswith("Tape lost: sweep slowly left and right") for e in off)
    assert not any("metre" in e.text for e in off)


def test_off_tape_distance_from_what_the_camera_measured_in_the_last_second(hall):
    """Single frames of a worn stretch see the tape 0.3 m to the left at 6.0 s: said at the prompt
    within the second after, never later."""
    from runtime.values import TapeObservation

    def seen(t_s):
        if abs(t_s - 4.5) < 0.05:
            return TapeObservation(t_s, True, 0.0, -0.3, 0.05, 0.6)
        return None

    eng = _drifting_walk(hall, seen)
    off = kinds(eng, "off_tape")
    assert off[0].t_s == pytest.approx(5.0, abs=0.11)  # 2 s after the loss at 3 s
    assert off[0].text == "The tape is 30 centimetres to your left."
    assert off[0].extra["source"] == "camera" and off[0].extra["distance_m"] == pytest.approx(0.3)
    assert all(e.text.startswith("Tape lost") for e in off[1:])  # 6 s later the offset is old


def test_no_tape_haptics_without_a_camera(hall):
    """PDR-only: no camera, so no on-tape buzz and no off-tape hint, whatever the pose says."""
    from runtime.guidance.engine import GuidanceEngine
    from tests.synthetic_poses import pose_at, walk

    eng = GuidanceEngine(hall, "garden")
    for t_s, x, y, h in walk([(0, 0), (0, 9)]):
        pose = pose_at(t_s, x + 1.0, y, h)
        from runtime.values import MapMatch
        eng.update(pose, MapMatch(t_s, "s_j", y, 0.0, y, math.pi / 2, -1.0, 0.9), None)
    assert not kinds(eng, "on_tape", "tape_lost", "off_tape", "back_on_tape")
    assert kinds(eng, "start")[0].haptic == haptics.ATTENTION.timings_ms
