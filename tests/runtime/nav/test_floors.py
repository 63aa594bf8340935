"""Walks across levels (issue 22's "Done when"): by lift and by stairs from level 0 to a
destination on level 1, every instruction in time; a walk whose marker on the new level is missing
stays uncertain about the level until one is read, or until the barometer says so.

Two simulated walks in the two-level civic library (seeded), each navigated with and without its
barometer stream. "In time": every turn prompt of the route ("... at Upper landing") is said before
the true walk comes within 0.5 m of that junction, and what to do at a connector is said before the
walker takes it.
"""

from __future__ import annotations

import heapq
import math
from pathlib import Path

import pytest

from runtime.nav.floors import UNCERTAIN_TEXT, LevelNavigator
from runtime.recording import open_recording
from runtime.recording.pressure import read_pressure
from runtime.sim.config import SimConfig
from runtime.sim.levels import simulate_levels
from runtime.venue.loader import load_venue

VENUE = Path(__file__).resolve().parents[3] / "venues" / "civic-library"


@pytest.fixture(scope="module")
def library():
    return load_venue(VENUE)


@pytest.fixture(scope="module")
def walks(library, tmp_path_factory):
    root = tmp_path_factory.mktemp("floors")
    cfg = SimConfig(stand_still_s=4.0)  # (a shorter wait at the start: fewer frames to render)
    lift = simulate_levels(library, "entrance", "map_room", root / "lift", cfg, 3, profile="lift-only",
                           hide_markers=("m_lift_1",))
    stairs = simulate_levels(library, "entrance", "map_room", root / "stairs", cfg, 4, profile="avoid-escalators")
    return {"lift": lift, "stairs": stairs}


def _navigate(library, walk, profile, barometer=True):
    rec = open_recording(walk.path)
    nav = LevelNavigator(library, "entrance", "map_room", rec.meta.camera, profile=profile)
    items = rec.stream()
    pressure = read_pressure(rec) if barometer else None
    if pressure is not None:
        items = heapq.merge(items, pressure.samples, key=lambda s: s.t_s)
    events = list(nav.run(items))
    return nav, events, rec.truth()


def _level_spans(walk):
    ts = [t for t, _ in walk.levels] + [walk.duration_s + 1.0]
    return {lv: (a, b) for (a, lv), b in zip(walk.levels, ts[1:])}


def _reached(library, truth, node_id, span):
    n = library.node(node_id)
    near = [s.t_s for s in truth if span[0] <= s.t_s < span[1] and math.hypot(s.x_m - n.x_m, s.y_m - n.y_m) <= 0.5]
    return near[0] if near else math.inf


def _assert_in_time(library, walk, events, truth):
    spans = _level_spans(walk)
    turns = {"0": ["lobby"], "1": ["landing", "reading"]}
    for level, nodes in turns.items():
        for node in nodes:
            name = library.node(node).name
            said = [e.t_s for e in events if e.kind == "turn" and f"at {name}" in e.text]
            assert said, f"no prompt for the turn at {name}"
            assert said[0] < _reached(library, truth, node, spans[level]), (name, said[0])
    ride = next(lv for lv in spans if lv.startswith("~"))
    told = [e.t_s for e in events if e.kind == "connector" and e.extra.get("stage") == "door"]
    assert told and max(told) <= spans[ride][0] + 0.5  # said at its door, before taking it
    later = [e.t_s for e in events if e.kind == "connector" and e.extra.get("stage") != "door"]
    assert all(spans[ride][0] < t <= spans[ride][1] + 0.5 for t in later)  # a lift's inside / way out: in it


@pytest.mark.parametrize("which, profile", [("lift", "lift-only"), ("stairs", "avoid-escalators")])
def test_a_walk_to_level_1_arrives_with_every_instruction_in_time(library, walks, which, profile):
    """(The lift walk's marker at the lift door upstairs is missing: its barometer says level 1 first.)"""
    walk = walks[which]
    nav, events, truth = _navigate(library, walk, profile)
    assert nav.arrived and events[-1].kind == "arrival" and "Map room" in events[-1].text
    _assert_in_time(library, walk, events, truth)
    # the connector announced ahead, as a turn is ("In 5 metres, the lift."), once, before its door
    approach = [e for e in events if e.kind == "approach"]
    assert len(approach) == 1, [e.text for e in approach]
    name = "the lift" if which == "lift" else "the stairs"
    assert approach[0].text.startswith("In ") and f"metres, {name}. The tape ends at its" in approach[0].text
    door = library.node(walk.connectors[0] + "_0")
    at = min(truth, key=lambda s: abs(s.t_s - approach[0].t_s))
    assert 2.5 <= math.hypot(at.x_m - door.x_m, at.y_m - door.y_m) <= 8.0  # ahead of the door, not at it
    assert approach[0].t_s < next(e.t_s for e in events if e.kind == "connector")
    texts = [e.text for e in events if e.kind == "connector"]
    if which == "lift":
        assert any("Press the button for level 1, First floor." in t for t in texts)
    else:
        assert "The stairs to level 1, First floor: 18 steps up, handrail on your right." in texts
    # the level is said once, on evidence (here the barometer), never before the walker is up there
    (t_conf, level, how), = nav.confirmations
    spans = _level_spans(walk)
    assert level == "1" and how == "barometer"
    assert spans["~" + walk.connectors[0]][0] + 5.0 < t_conf <= spans["1"][0] + 1.0
    said = [e for e in events if e.kind == "level"]
    assert [e.text for e in said] == ["You are on level 1, First floor."] and said[0].t_s == t_conf
    at_door = next(e.t_s for e in events if e.kind == "connector")
    between = [e for e in events if at_door <= e.t_s < t_conf]
    assert {e.kind for e in between} <= {"connector", "uncertain"}  # nothing guided while the floor is unknown
    assert any(e.text == UNCERTAIN_TEXT for e in between)


def test_stairs_without_a_barometer_are_confirmed_by_the_marker_at_the_top(library, walks):
    nav, events, truth = _navigate(library, walks["stairs"], "avoid-escalators", barometer=False)
    (t_conf, level, how), = nav.confirmations
    assert (level, how) == ("1", "marker") and nav.arrived
    _assert_in_time(library, walks["stairs"], events, truth)


def test_a_missing_marker_leaves_the_level_uncertain_until_the_next_one_is_read(library, walks):
    """The lift walk's marker at the lift door on level 1 is missing and there is no barometer: the
    walk stays "uncertain" (no guidance, no level said) until the landing's marker is read."""
    walk = walks["lift"]
    nav, events, truth = _navigate(library, walk, "lift-only", barometer=False)
    (t_conf, level, how), = nav.confirmations
    assert (level, how) == ("1", "marker")
    landing = library.landmark("m_landing")
    passed = min(s.t_s for s in truth if s.t_s >= _level_spans(walk)["1"][0]
                 and math.hypot(s.x_m - landing.x_m, s.y_m - landing.y_m) <= 1.5)
    assert t_conf >= passed  # not before the landing's marker could be in view (the camera looks ~1 m ahead)
    ride = _level_spans(walk)["~lift"][0]
    between = [e for e in events if ride <= e.t_s < t_conf]
    assert {e.kind for e in between} <= {"connector", "uncertain"} and any(e.kind == "uncertain" for e in between)
    assert not any(e.kind == "level" and e.t_s < t_conf for e in events)


class _Seen:
    """A vision stage's answer for one frame: a marker fix (or none) and no tape."""

    def __init__(self, fix):
        self.fixes = (fix,) if fix is not None else ()
        self.tape = type("Tape", (), {"visible": False})()
        self.tape_fresh = True


def test_a_start_level_marker_by_the_door_says_nothing_one_away_from_it_replans(library):
    """At the lift door (level 0) a ground-floor marker is no news; read 5 m away, the lift was not
    taken: "still on" level 0 and a new route from there (which leads back to the lift)."""
    from runtime.camera import camera_from_fov
    from runtime.values import FrameSample, MarkerFix

    nav = LevelNavigator(library, "entrance", "map_room", camera_from_fov(192, 144), profile="lift-only", mode="pdr")
    leg = nav._legs[0]
    nav._nav = None
    nav._arrived_at_connector(type("E", (), {"t_s": 20.0, "haptic": (), "residual_m": 0.0, "edge": "",
                                             "offset_m": 0.0, "pose": (5.0, 5.0, 0.0)})())
    assert nav._connector is leg and nav.level == ""

    class Vision:
        def __init__(self, fix):
            self.fix = fix

        def process(self, frame):
            return _Seen(self.fix)

    frame = FrameSample(21.0, 0, None)
    near = MarkerFix(21.0, "m_lobby", 4.0, 5.0, 0.0, (0.0,) * 9, 0.5)  # 1 m from lift_0 (5, 5)
    nav._evidence_vision = Vision(near)
    assert nav.feed(frame) == [] and nav._connector is leg and not nav.confirmations
    far = MarkerFix(22.0, "m_lobby", 0.0, 4.3, 1.57, (0.0,) * 9, 0.5)  # back at the lobby, 5 m away
    nav._evidence_vision = Vision(far)
    said = nav.feed(FrameSample(22.0, 1, None))
    assert [e.text for e in said][:2] == ["You are still on level 0, Ground floor.", "New route from here."]
    # every event has a tone the audio can play ("marker" was none: `navigate --audio-dir` across
    # levels stopped with a KeyError traceback at the first level confirmed)
    from runtime.guidance.earcons import earcon
    for e in said:
        assert len(earcon(e.earcon or "info")) > 0
    assert nav.level == "0" and [c.connector.id for c in nav.route.connectors] == ["lift"]
