"""Underlays in venue.yaml (issue 21): a floor plan the editor traces over, kept in the venue folder,
checked like any other file the venue refers to, and saved without disturbing the author's text."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import pytest

from runtime.venue.loader import check_venue, load_venue, parse_venue
from runtime.venue.model import Underlay
from runtime.venue.roundtrip import patch_venue_text
from runtime.venue.writer import venue_to_yaml

BASE = """\
format: arianna-venue/1
id: plan
name: Plan   # a comment that must stay
units: metres
{underlays}
nodes:
  - {{id: a, x: 0.0, y: 0.0, kind: end}}
  - {{id: b, x: 10.0, y: 0.0, kind: end}}
edges:
  - {{id: e1, from: a, to: b}}
"""


def _venue(tmp_path: Path, underlays: str, files: tuple[str, ...] = ()) -> Path:
    for name in files:
        (tmp_path / name).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / name).write_bytes(b"x")
    path = tmp_path / "venue.yaml"
    path.write_text(BASE.format(underlays=underlays), encoding="utf-8")
    return path


def _problems(path: Path) -> list[tuple[str, str, int | None]]:
    _venue_, problems = check_venue(path)
    return [(p.severity, p.code, p.line) for p in problems]


def test_an_image_and_a_geojson_underlay_load(tmp_path):
    path = _venue(tmp_path, "underlays:\n  - {file: plans/floor.png, px_per_m: 3.336, top_left: [0.0, 176.4]}\n"
                  "  - file: plans/map.geojson\n", ("plans/floor.png", "plans/map.geojson"))
    venue = load_venue(path)
    assert venue.underlays == (Underlay("plans/floor.png", 3.336, (0.0, 176.4), 0.0), Underlay("plans/map.geojson"))
    assert [u.kind for u in venue.underlays] == ["image", "geojson"]
    assert _problems(path) == []
    built, _, _ = parse_venue(venue_to_yaml(venue), str(path))
    assert built == venue  # the writer writes what the loader reads


@pytest.mark.parametrize(("underlays", "files", "code", "severity", "line"), [
    ("underlays:\n  - {file: /tmp/floor.png, px_per_m: 3}\n", (), "unsafe-path", "error", 6),
    ("underlays:\n  - {file: ../floor.png, px_per_m: 3}\n", (), "unsafe-path", "error", 6),
    ("underlays:\n  - {file: plans/floor.png, px_per_m: 3}\n", (), "missing-file", "warning", 6),
    ("underlays:\n  - {file: plans/floor.tiff, px_per_m: 3}\n", ("plans/floor.tiff",), "bad-underlay", "error", 6),
    ("underlays:\n  - {file: floor.png}\n", ("floor.png",), "missing-field", "error", 6),
    ("underlays:\n  - {file: floor.png, px_per_m: -2}\n", ("floor.png",), "out-of-range", "error", 6),
    ("underlays:\n  - {file: floor.png, px_per_m: 2, rotation_deg: 1000}\n", ("floor.png",), "out-of-range", "error", 6),
    ("underlays:\n  - {file: map.json, px_per_m: 2}\n", ("map.json",), "ignored-field", "warning", 6),
    ("underlays:\n  - {file: floor.png, px_per_m: 2, scale: 3}\n", ("floor.png",), "unknown-key", "error", 6),
    ("underlays: plans/floor.png\n", (), "wrong-type", "error", 5),
])
def test_bad_underlays_are_named_with_their_line(tmp_path, underlays, files, code, severity, line):
    path = _venue(tmp_path, underlays, files)
    found = _problems(path)
    assert (severity, code, line) in found, found


def test_adding_moving_and_removing_an_underlay_changes_only_its_lines(tmp_path):
    path = _venue(tmp_path, "")
    text = path.read_text(encoding="utf-8")
    venue = load_venue(path)
    placed = replace(venue, underlays=(Underlay("plans/floor.png", 3.336, (0.0, 176.4)),))
    added = patch_venue_text(text, venue, placed)
    assert added is not None and "# a comment that must stay" in added
    assert [s for s in added.splitlines() if s not in text.splitlines()] == [
        "underlays:", "  - {file: plans/floor.png, px_per_m: 3.336, top_left: [0.0, 176.4]}"]
    moved = replace(placed, underlays=(Underlay("plans/floor.png", 3.3, (1.5, 176.4), 90.0),))
    again = patch_venue_text(added, placed, moved)
    assert [s for s in again.splitlines() if s not in added.splitlines()] == [
        "  - {file: plans/floor.png, px_per_m: 3.3, top_left: [1.5, 176.4], rotation_deg: 90.0}"]
    assert patch_venue_text(again, moved, venue) == text
