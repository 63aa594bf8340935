"""Loader details: line keys, POIs placed on edges, no cascades from broken elements, hints."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from runtime.errors import UsageError
from runtime.venue.loader import check_venue, find_venue, parse_venue, read_venue

FIXTURES = Path(__file__).parent / "fixtures"
HEAD = "format: arianna-venue/1\nid: t\nname: T\n"


def test_lines_map_elements_and_keys():
    venue, problems = read_venue(FIXTURES / "good.yaml")
    assert problems == []
    lines = venue.lines
    assert (lines["id"], lines["tape"], lines["tape.left_color"]) == (3, 6, 6)
    assert lines["nodes.a"] == 8 and lines["nodes.d.x"] == 11 and lines["edges.bd"] == 15
    assert lines["landmarks.q1.payload"] == 18 and lines["pois.door.side"] == 20
    assert venue.source == str(FIXTURES / "good.yaml")


def test_poi_on_an_edge_gets_its_coordinates():
    text = HEAD + ("nodes:\n  - {id: a, x: 0, y: 0}\n  - {id: b, x: 3, y: 4}\nedges:\n"
                   "  - {id: ab, from: a, to: b, points: [[3, 0]]}\npois:\n  - {id: p, name: P, edge: ab, offset_m: 4.5}\n")
    venue, problems, broken = parse_venue(text)
    assert problems == [] and broken == frozenset()
    (p,) = venue.pois
    assert (p.x_m, p.y_m, p.edge, p.offset_m) == (3.0, 1.5, "ab", 4.5)


def test_a_broken_node_is_left_out_without_cascading_reference_errors(tmp_path: Path):
    text = HEAD + ("nodes:\n  - {id: a, x: 0, y: 0}\n  - {id: b, x: [1], y: 0}\n  - {id: c, x: 0, y: 5}\n"
                   "edges:\n  - {id: ab, from: a, to: b}\n  - {id: ac, from: a, to: c}\n")
    (tmp_path / "venue.yaml").write_text(text)
    venue, problems = check_venue(tmp_path)
    assert [n.id for n in venue.nodes] == ["a", "c"]
    assert [(p.code, p.element, p.line) for p in problems if p.severity == "error"] == [("wrong-type", "b", 6)]


def test_optional_field_of_the_wrong_type_keeps_the_element_with_its_default():
    text = HEAD + "nodes:\n  - {id: a, x: 0, y: 0}\n  - {id: b, x: 4, y: 0}\nedges:\n  - {id: ab, from: a, to: b, bidirectional: sometimes}\n"
    venue, problems, broken = parse_venue(text)
    assert venue.edges[0].bidirectional is True and not broken
    assert [(p.code, p.element, p.line) for p in problems] == [("wrong-type", "ab", 8)]


@pytest.mark.parametrize(("value", "hint"), [("1e3", "1.0e+3"), ("five", None)])
def test_exponent_without_a_point_gets_a_hint(value: str, hint: str | None):
    _, problems, _ = parse_venue(HEAD + f"nodes:\n  - {{id: a, x: {value}, y: 0}}\n")
    (p,) = problems
    assert p.code == "wrong-type" and ((hint in p.message) if hint else "e+3" not in p.message)


def test_an_unquoted_comma_in_a_flow_mapping_gets_a_hint():
    text = HEAD + "landmarks:\n  - {id: q, kind: qr, payload: p, x: 0, y: 0, text: Hello, world.}\n"
    _, problems, _ = parse_venue(text)
    assert any(p.code == "unknown-key" and "in quotes" in p.message and p.line == 5 for p in problems)


def test_numbers_as_free_text_are_accepted_but_not_as_ids():
    text = HEAD + "nodes:\n  - {id: 7, x: 0, y: 0}\n  - {id: b, x: 4, y: 0, name: 2024}\n"
    venue, problems, _ = parse_venue(text)
    assert [n.name for n in venue.nodes] == ["2024"]
    assert [(p.code, p.element) for p in problems] == [("wrong-type", "nodes[0]")]


def test_nan_passes_the_loader_and_the_validator_names_it(tmp_path: Path):
    (tmp_path / "venue.yaml").write_text(HEAD + "nodes:\n  - {id: a, x: .nan, y: 0}\n  - {id: b, x: 4, y: 0}\n"
                                                "edges:\n  - {id: ab, from: a, to: b}\n")
    venue, problems = check_venue(tmp_path)
    assert math.isnan(venue.nodes[0].x_m)
    assert [(p.code, p.element, p.line) for p in problems] == [("not-finite", "a", 5)]


def test_find_venue_by_folder_file_or_bundled_id(tmp_path: Path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert find_venue("demo-museum").parts[-2:] == ("demo-museum", "venue.yaml")
    (tmp_path / "venues" / "mine").mkdir(parents=True)
    (tmp_path / "venues" / "mine" / "venue.yaml").write_text("x")
    assert find_venue("mine") == tmp_path / "venues" / "mine" / "venue.yaml"
    with pytest.raises(UsageError, match="no venue 'nope'"):
        find_venue("nope")
    with pytest.raises(UsageError, match="no venue at"):
        read_venue(tmp_path / "empty-folder")


def test_enum_in_the_wrong_case_gets_a_hint(tmp_path: Path):
    (tmp_path / "venue.yaml").write_text(HEAD + "nodes:\n  - {id: a, x: 0, y: 0, kind: End}\n  - {id: b, x: 4, y: 0}\n"
                                                "edges:\n  - {id: ab, from: a, to: b, colors: [Red, white]}\n")
    _, problems = check_venue(tmp_path)
    assert [(p.code, p.element, p.line) for p in problems] == [("bad-enum", "a", 5), ("bad-color", "ab", 8)]
    assert "write 'end'" in problems[0].message and "write 'red'" in problems[1].message
