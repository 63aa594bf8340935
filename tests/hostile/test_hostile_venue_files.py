"""Hostile venue files (issue 24: F2, F5): run the real commands on a damaged copy of the demo venue."""

from __future__ import annotations

import pytest

from tests.hostile.hostile_helpers import run_cli

LONG_NAME = "a" * 300 + ".ogg"


def _add_audio(folder, name: str) -> None:
    path = folder / "venue.yaml"
    text = path.read_text()
    path.write_text(text.replace("    destination: true\n", f"    destination: true\n    audio: {name}\n", 1))


@pytest.mark.parametrize("command", [["validate"], ["info"], ["route", "--from", "entrance_hall", "--to", "court"]])
def test_f5_an_audio_name_over_255_characters_is_named_not_a_crash(demo_copy, command):
    _add_audio(demo_copy, LONG_NAME)
    r = run_cli(command[0], demo_copy, *command[1:], watch=demo_copy)
    r.assert_clean_error(1 if command[0] == "validate" else 2, "venue.yaml:", "too long for a file path", "audio")
    assert not (r.created | r.changed | r.removed)


def test_f5_export_refuses_the_venue_with_the_long_name(demo_copy, tmp_path):
    _add_audio(demo_copy, LONG_NAME)
    r = run_cli("export", demo_copy, "--geojson", tmp_path / "out.geojson", watch=tmp_path)
    assert "Traceback" not in r.text and r.rc in (1, 2), r.text
    assert "too long for a file path" in r.text


def test_f2_a_second_pois_list_is_an_error_naming_both_lines(demo_copy):
    path = demo_copy / "venue.yaml"
    text = path.read_text()
    first = text.splitlines().index("pois:") + 1
    path.write_text(text + "pois:\n  - {id: only, name: Only, x: 0.0, y: 0.0}\n")
    second = len(text.splitlines()) + 1
    for command in (["validate"], ["info"]):
        r = run_cli(command[0], demo_copy)
        r.assert_clean_error(2, f"line {first} and at line {second}", "'pois'")


def test_f2_a_repeated_coordinate_key_is_an_error(demo_copy):
    path = demo_copy / "venue.yaml"
    text = path.read_text()
    assert "    x: 0.4\n" in text
    path.write_text(text.replace("    x: 0.4\n", "    x: 0.4\n    x: 5.0\n", 1))
    r = run_cli("validate", demo_copy)
    r.assert_clean_error(2, "key 'x' is given twice", "duplicate-key")


def test_f2_a_flow_mapping_with_a_repeated_key_on_one_line(demo_copy):
    path = demo_copy / "venue.yaml"
    path.write_text(path.read_text() + "extra_pois_test: {x: 0.0, x: 5.0}\n")
    r = run_cli("validate", demo_copy)
    r.assert_clean_error(2, "key 'x' is given twice")
