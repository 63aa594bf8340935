"""arianna validate / info / route through the real dispatcher, text and --json, with exit codes."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from runtime.cli import main

VENUES_DIR = Path(__file__).resolve().parents[3] / "venues"
FIXTURES = Path(__file__).parent / "fixtures"


def _json_lines(out: str) -> list[dict]:
    return [json.loads(line) for line in out.splitlines() if line.strip()]


@pytest.mark.parametrize("name", ["roma-tre-lab", "farm-cultural-park", "demo-museum"])
def test_validate_bundled_venues_exit_0(name: str, capsys):
    assert main(["validate", str(VENUES_DIR / name)]) == 0
    assert "0 error(s), 0 warning(s): ok" in capsys.readouterr().out


def test_validate_by_plain_id_and_by_file(capsys, monkeypatch, tmp_path):
    monkeypatch.chdir(tmp_path)  # not in the repo: the bundled venues are still found by id
    assert main(["validate", "demo-museum"]) == 0
    assert main(["validate", str(VENUES_DIR / "demo-museum" / "venue.yaml")]) == 0


def test_validate_json_lists_each_problem_then_a_summary(capsys):
    assert main(["validate", str(FIXTURES / "five_mistakes.yaml"), "--json"]) == 1
    rows = _json_lines(capsys.readouterr().out)
    assert len(rows) == 6 and rows[-1]["summary"] is True
    assert rows[-1]["errors"] == 5 and rows[-1]["ok"] is False
    assert {r["code"] for r in rows[:-1]} == {"wrong-type", "duplicate-id", "unknown-ref", "unknown-dictionary", "off-tape"}
    assert all(isinstance(r["line"], int) and r["element"] for r in rows[:-1])


def test_validate_strict_fails_on_warnings(capsys):
    path = str(FIXTURES / "bad" / "short_edge.yaml")
    assert main(["validate", path]) == 0
    assert main(["validate", path, "--strict"]) == 1
    assert "short-edge" in capsys.readouterr().out


def test_validate_bad_yaml_and_missing_venue_exit_2(capsys):
    assert main(["validate", str(FIXTURES / "bad" / "yaml_syntax.yaml")]) == 2  # unreadable input (issue 21 bug 10)
    out = capsys.readouterr().out
    assert "yaml-syntax" in out and "[(file)]" not in out and "yaml_syntax.yaml:" in out
    assert main(["validate", "/nonexistent/venue"]) == 2
    assert "no venue" in capsys.readouterr().err


def test_info_text_and_json(capsys):
    assert main(["info", str(VENUES_DIR / "demo-museum")]) == 0
    out = capsys.readouterr().out
    assert "Demo Museum (demo-museum)" in out and "tape 205.2 m" in out and "cafe: Cafe" in out
    assert main(["info", str(VENUES_DIR / "roma-tre-lab"), "--json"]) == 0
    rows = _json_lines(capsys.readouterr().out)
    s = rows[-1]
    assert s["summary"] and (s["nodes"], s["edges"], s["aruco"], s["destinations"]) == (7, 7, 6, 3)
    assert s["bbox_m"] == [-1.6, 0.0, 9.5, 12.9]
    assert [r["destination"] for r in rows[:-1]] == ["lab_door", "optitrack_desk", "workbench"]


def test_info_on_a_venue_with_errors_exits_2(capsys):
    assert main(["info", str(FIXTURES / "five_mistakes.yaml")]) == 2
    assert "5 error(s)" in capsys.readouterr().err


def test_route_text(capsys):
    assert main(["route", str(VENUES_DIR / "demo-museum"), "--from", "entrance", "--to", "Cafe"]) == 0
    out = capsys.readouterr().out
    assert "36.0 m" in out and "entrance -> hall -> east_jn -> cafe_end" in out
    assert "In 10 metres, turn right at Entrance hall." in out
    assert "You have arrived at Cafe, straight ahead." in out
    # the distance column is where each phrase is said (issue 20: it stood 10 m after "In 10 metres")
    assert "   0.0 m  In 10 metres, turn right at Entrance hall." in out
    assert "  10.0 m  In 15 metres, continue straight through the junction at East corridor." in out
    assert "  36.0 m  You have arrived at Cafe, straight ahead." in out


def test_route_json_length_matches_pieces(capsys):
    assert main(["route", "demo-museum", "--from", "entrance", "--to", "garden_door", "--json"]) == 0
    rows = _json_lines(capsys.readouterr().out)
    s = rows[-1]
    assert s["summary"] and s["nodes"][0] == "entrance" and s["nodes"][-1] == "garden_end"
    assert s["length_m"] == pytest.approx(10 + 15 + 18 + 12 + 8 + 2 * 65**0.5 + 10 + 8, abs=1e-3)
    assert rows[0]["kind"] == "start" and rows[-2]["kind"] == "arrive"


def test_route_unknown_place_exits_2(capsys):
    assert main(["route", "demo-museum", "--from", "entrance", "--to", "nowhere"]) == 2
    err = capsys.readouterr().err
    assert "nowhere" in err and "cafe (Cafe)" in err


def test_route_requires_from_and_to(capsys):
    with pytest.raises(SystemExit) as info:
        main(["route", "demo-museum", "--to", "cafe"])
    assert info.value.code == 2


def test_the_venue_core_imports_without_the_tui():
    import subprocess
    import sys

    code = ("import sys, runtime.venue.loader, runtime.venue.graph, runtime.venue.writer, runtime.guidance.wording, "
            "runtime.commands.validate, runtime.commands.info, runtime.commands.route; "
            "bad = [m for m in sys.modules if m.split('.')[0] in ('textual', 'authoring')]; print(bad)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"
