"""Venues with several levels: the level views, routes by profile across floors, their spoken steps,
and the reason given when a profile leaves no route (issue 22)."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import pytest

from runtime.cli import main
from runtime.guidance.floors import level_route_instructions
from runtime.venue.graph import VenueGraph
from runtime.venue.levelroute import LevelRouter, NoRoute
from runtime.venue.levels import on_level
from runtime.venue.loader import check_venue, load_venue
from runtime.venue.writer import venue_to_yaml
from runtime.venue.loader import parse_venue

VENUES = Path(__file__).resolve().parents[3] / "venues"


@pytest.fixture(scope="module")
def library():
    return load_venue(VENUES / "civic-library")


def test_a_one_floor_venue_is_its_own_level_view():
    v = load_venue(VENUES / "roma-tre-lab")
    assert on_level(v, "") is v and not v.multi_level
    assert LevelRouter(v).route("s_start", "s_end").floors[0].route == VenueGraph(v).route("s_start", "s_end")


def test_each_level_view_holds_that_floor_only(library):
    ground, first = on_level(library, "0"), on_level(library, "1")
    assert {n.level for n in ground.nodes} == {"0"} and {n.level for n in first.nodes} == {"1"}
    assert len(ground.nodes) + len(first.nodes) == len(library.nodes)
    assert len(ground.edges) + len(first.edges) == len(library.edges)
    assert {m.id for m in first.landmarks} == {"m_lift_1", "m_stairs_1", "m_escalator_1", "m_landing"}
    assert {p.id for p in first.pois} == {"reading_room", "map_room"}  # on an edge: its edge's level
    # the lift's doors are one above the other: the floors overlap in x, y, and each view finds its own tape
    assert VenueGraph(ground).nearest(5.0, 5.0).edge_id == "lobby_lift"
    assert VenueGraph(first).nearest(5.0, 5.0).edge_id == "landing_lift"
    with pytest.raises(KeyError):
        on_level(library, "7")


@pytest.mark.parametrize("profile, connector, lines", [
    ("shortest", "escalator", ["In 5 metres, the escalator. The tape ends at its foot.",
                               "The escalator, going up to level 1, First floor, handrails on both sides. "
                               "Step on when you feel the steps moving."]),
    ("avoid-stairs", "escalator", ["In 5 metres, the escalator. The tape ends at its foot."]),
    ("avoid-escalators", "stairs", ["In 5 metres, the stairs. The tape ends at its foot.",
                                    "The stairs to level 1, First floor: 18 steps up, handrail on your right.",
                                    "At the top of the stairs, turn around: the tape starts again behind you."]),
    ("lift-only", "lift", ["In 5 metres, the lift. The tape ends at its door.",
                           "At the lift. The call button is to the right of the door, at waist height. "
                           "Press the up button to call it.",
                           "When the doors open at level 1, First floor, turn around and leave the lift by the door "
                           "behind you. The tape starts at the door."]),
])
def test_route_with_each_profile_takes_the_right_connector(library, profile, connector, lines):
    router = LevelRouter(library)
    route = router.route("entrance", "Reading room desks", profile)
    assert [leg.connector.id for leg in route.connectors] == [connector]
    assert [leg.level for leg in route.floors] == ["0", "1"]
    texts = [i.text for i in level_route_instructions(router, route, "Reading room desks")]
    for line in lines:
        assert line in texts
    assert texts[0].startswith("Follow the tape for 5 metres")
    assert texts[-1] in ("You have arrived at Reading room desks, on your left.",
                         "You have arrived at Reading room desks, on your right.")
    assert not any(t.startswith("You have arrived") for t in texts[:-1])  # no arrival at the connector
    if connector == "lift":
        assert any("Press the button for level 1, First floor." in t for t in texts)


def test_the_lift_wait_makes_shortest_not_naive(library):
    """The lift's way has the least tape, but its wait makes it the slowest."""
    router = LevelRouter(library)
    by = {p: router.route("entrance", "reading_room", p) for p in ("shortest", "lift-only")}
    assert by["lift-only"].length_m < by["shortest"].length_m
    assert by["lift-only"].cost_s > by["shortest"].cost_s


def test_an_up_escalator_is_never_taken_down_and_stairs_going_down_swap_the_handrail(library):
    router = LevelRouter(library)
    down = router.route("Map room", "entrance", "shortest")
    assert [leg.connector.id for leg in down.connectors] == ["stairs"]
    texts = [i.text for i in level_route_instructions(router, down, "entrance")]
    # the tape reaches the top heading west, the flight goes down east: turned round, the rail is on the left
    assert ("Turn around: the stairs go down behind you. The stairs to level 0, Ground floor: 18 steps down, "
            "handrail on your left.") in texts
    # the stairs climb west and the tape upstairs leads east; coming down, it goes on east
    assert "At the bottom of the stairs, the tape starts again ahead of you." in texts
    assert [leg.connector.id for leg in router.route("map_room", "entrance", "avoid-stairs").connectors] == ["lift"]


def test_a_route_on_one_floor_of_a_venue_with_levels_takes_no_connector(library):
    route = LevelRouter(library).route("entrance", "Toilets", "lift-only")
    assert route.connectors == () and route.length_m == pytest.approx(15.0)


def test_no_route_under_the_profile_says_why(library, tmp_path):
    no_lift = dataclasses.replace(library, connectors=tuple(k for k in library.connectors if k.kind != "lift"),
                                  lines={})
    with pytest.raises(NoRoute) as info:
        LevelRouter(no_lift).route("entrance", "Reading room desks", "lift-only")
    msg = str(info.value)
    assert "profile lift-only" in msg and "level '1' (First floor)" in msg
    assert "escalator 'escalator'" in msg and "stairs 'stairs'" in msg
    # the same through the command line: exit 2 and the reason
    folder = tmp_path / "no-lift"
    folder.mkdir()
    (folder / "venue.yaml").write_text(venue_to_yaml(no_lift))
    assert not [p for p in check_venue(folder)[1] if p.severity == "error"]
    assert main(["route", str(folder), "--from", "entrance", "--to", "reading_room", "--profile", "lift-only"]) == 2


def test_route_command_prints_the_connector_and_the_steps(capsys):
    assert main(["route", "civic-library", "--from", "entrance", "--to", "map_room", "--profile", "lift-only",
                 "--json"]) == 0
    out = [json.loads(line) for line in capsys.readouterr().out.splitlines()]
    summary = out[-1]
    assert summary["profile"] == "lift-only" and summary["connectors"] == ["lift"]
    assert [leg.get("level") or leg["connector"] for leg in summary["legs"]] == ["0", "lift", "1"]
    kinds = [o["kind"] for o in out[:-1]]
    assert kinds.count("connector") == 3 and "approach" in kinds and kinds[-1] == "arrive"
    approach = next(o for o in out[:-1] if o["kind"] == "approach")
    assert approach["spoken_at_m"] < approach["at_m"]  # said before the lift, at the last turn
    assert main(["route", "civic-library", "--from", "entrance", "--to", "map_room", "--profile", "stairs-please"]) == 2


def test_the_writer_keeps_levels_and_connectors(library):
    again, problems, _ = parse_venue(venue_to_yaml(library), "again.yaml")
    assert problems == [] and again == dataclasses.replace(library, source="again.yaml")


def test_one_floor_paths_refuse_a_walk_across_levels_and_take_a_walk_on_one(tmp_path, capsys):
    from runtime.serve.venues import load_served
    from runtime.errors import UsageError
    from runtime.venue.levelroute import one_plane

    assert main(["simulate", "civic-library", "--from", "entrance", "--via", "info_desk", "--to", "map_room",
                 "--out", str(tmp_path / "rec")]) == 2  # (a walk across levels has no via places yet)
    assert "on different levels" in capsys.readouterr().err
    view = one_plane(load_venue(VENUES / "civic-library"), ["entrance", "info_desk"], "test")
    assert {n.level for n in view.nodes} == {"0"} and view.id == "civic-library"
    served = load_served(["civic-library"])["civic-library"]  # the live server takes it (tests/runtime/serve/test_serve_levels.py)
    assert [lv["id"] for lv in served.summary()["levels"]] == ["0", "1"]


def test_a_lift_kind_in_capitals_is_named_not_taken_for_stairs(tmp_path):
    text = (Path(__file__).parent / "fixtures" / "good_levels.yaml").read_text().replace("kind: lift,", "kind: Lift,")
    (tmp_path / "venue.yaml").write_text(text)
    problems = check_venue(tmp_path)[1]
    bad = [p for p in problems if p.code == "bad-enum"]
    assert bad and "write 'lift'" in bad[0].message
    assert not any(p.code == "missing-field" for p in problems)  # not "missing from/to" as if it were stairs
