"""Round-trip saves: every edit kind on every bundled venue changes only the lines of the edit (issue 21)."""

from __future__ import annotations

import difflib
import re
from dataclasses import replace
from pathlib import Path

import pytest

from runtime.venue.loader import load_venue, parse_venue
from runtime.venue.model import EdgeMessages, Node, Poi
from runtime.venue.roundtrip import patch_venue_text
from runtime.venue.writer import venue_to_yaml

VENUES_DIR = Path(__file__).resolve().parents[3] / "venues"
BUNDLED = ["demo-museum", "farm-cultural-park", "roma-tre-lab"]


def _diff(a: str, b: str) -> tuple[list[str], list[str]]:
    lines = [s for s in difflib.unified_diff(a.splitlines(), b.splitlines(), lineterm="", n=0) if s[:3] not in ("---", "+++", "@@ ")]
    return [s[1:] for s in lines if s.startswith("-")], [s[1:] for s in lines if s.startswith("+")]


def _with(venue, section, items):
    return replace(venue, **{section: tuple(items)})


def _edits(v):
    """(label, new venue, lines removed, lines added) for one of each edit kind."""
    n, e, lm, p = v.nodes[1], v.edges[1], v.landmarks[0], v.pois[0]
    new_node = Node("n_new", 1.5, 2.5)
    new_poi = Poi("poi_new", "Water fountain", n.x_m, n.y_m, "by the wall", side="ahead", radius_m=2.0)
    yield "move node", _with(v, "nodes", [replace(x, x_m=x.x_m + 0.25) if x is n else x for x in v.nodes]), 1, 1
    yield "rename node", _with(v, "nodes", [replace(x, name="Renamed") if x is n else x for x in v.nodes]), 1, 1
    yield "add node", _with(v, "nodes", [*v.nodes, new_node]), 0, 1
    yield "tape colors", _with(v, "edges", [replace(x, colors=("red", "green")) if x is e else x for x in v.edges]), None, None
    yield "tape message", _with(v, "edges", [replace(x, messages=EdgeMessages("Go on.", x.messages.backward)) if x is e else x for x in v.edges]), None, None
    yield "landmark text", _with(v, "landmarks", [replace(x, text="A new text.") if x is lm else x for x in v.landmarks]), None, None
    yield "poi name", _with(v, "pois", [replace(x, name="Renamed POI") if x is p else x for x in v.pois]), 1, 1
    yield "add poi", _with(v, "pois", [*v.pois, new_poi]), 0, None
    yield "delete poi", _with(v, "pois", v.pois[1:]), None, 0
    yield "venue name", replace(v, name="Another name"), 1, 1


@pytest.mark.parametrize("name", BUNDLED)
def test_each_edit_kind_changes_only_its_own_lines(name):
    path = VENUES_DIR / name / "venue.yaml"
    text = path.read_text(encoding="utf-8")
    venue = load_venue(path)
    assert patch_venue_text(text, venue, venue) == text  # nothing changed: not one byte
    comments = [s for s in text.splitlines() if s.lstrip().startswith("#")]
    for label, new, removed, added in _edits(venue):
        out = patch_venue_text(text, venue, new)
        assert out is not None, label
        built, problems, _ = parse_venue(out, str(path))
        assert built == new, label
        minus, plus = _diff(text, out)
        if removed is not None:
            assert len(minus) == removed, (label, minus)
        if added is not None:
            assert len(plus) == added, (label, plus)
        assert len(minus) + len(plus) <= 16, (label, minus, plus)  # at most one element's lines, both ways
        assert "environment: indoor" not in "\n".join(plus) and "destination: false" not in "\n".join(plus), label
        assert [s for s in out.splitlines() if s.lstrip().startswith("#")] == comments, label


def test_new_elements_follow_their_neighbours_style_and_leave_defaults_out():
    path = VENUES_DIR / "demo-museum" / "venue.yaml"
    text, venue = path.read_text(encoding="utf-8"), load_venue(path)
    node = Node("n_new", 1.5, 2.5)
    out = patch_venue_text(text, venue, _with(venue, "nodes", [*venue.nodes[:3], node, *venue.nodes[3:]]))
    lines = out.splitlines()
    at = lines.index("  - {id: n_new, x: 1.5, y: 2.5, kind: junction}")  # flow, like the other nodes
    assert lines[at - 1].startswith(f"  - {{id: {venue.nodes[2].id},")  # after the node before it


def test_a_file_that_cannot_be_patched_faithfully_gives_none(tmp_path):
    path = VENUES_DIR / "roma-tre-lab" / "venue.yaml"
    text, venue = path.read_text(encoding="utf-8"), load_venue(path)
    other = load_venue(VENUES_DIR / "demo-museum")
    assert patch_venue_text(text, other, venue) is None  # the text does not hold the venue it is said to
    assert patch_venue_text("- just\n- a list\n", venue, venue) is None
    assert venue_to_yaml(venue)  # the caller's fallback


def test_renaming_an_id_changes_only_the_lines_that_name_it():
    from authoring.model.edits import rename

    path = VENUES_DIR / "demo-museum" / "venue.yaml"
    text, venue = path.read_text(encoding="utf-8"), load_venue(path)
    new = rename(venue, "node", "hall", "main_hall")
    out = patch_venue_text(text, venue, new)
    minus, plus = _diff(text, out)
    naming = [s for s in text.splitlines() if re.search(r"\bhall\b(?! ahead)", s) and ("id: hall" in s or "from: hall" in s or "to: hall" in s)]
    assert len(minus) == len(plus) == len(naming) and all("main_hall" in s for s in plus)
    assert parse_venue(out)[0] == new


def test_connectors_deleted_and_new_ones_added_in_their_places_keep_the_rest_of_the_file():
    """The editor's delete-then-`C` on civic-library (the lift and the stairs made again): the new
    connectors are new elements, not renames of the deleted ones at the same index; the file is
    patched (its comments kept), not rewritten whole."""
    from runtime.venue.model import Connector

    path = VENUES_DIR / "civic-library" / "venue.yaml"
    text, venue = path.read_text(encoding="utf-8"), load_venue(path)
    assert [k.id for k in venue.connectors] == ["lift", "stairs", "escalator"]
    escalator = venue.connectors[2]
    lift = Connector("lift1", "lift", ("lift_0", "lift_1"), wait_s=45.0, call="The call button is to the left of the door.")
    stairs = Connector("stairs1", "stairs", ("stairs_0", "stairs_1"), name="the main stairs", steps=18, handrail="left")
    new = _with(venue, "connectors", [escalator, lift, stairs])
    out = patch_venue_text(text, venue, new)
    assert out is not None
    assert parse_venue(out)[0] == new
    assert "# ground floor" in out and out.startswith("# ARIANNA bundled venue with two levels")
    minus, plus = _diff(text, out)
    assert all(s.startswith("    ") or s.startswith("  - id:") for s in minus + plus)  # connector lines only
    assert "  - id: lift1" in plus and "  - id: stairs1" in plus and "  - id: lift" in minus
