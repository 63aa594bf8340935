"""One bad fixture file per validation rule: the problem is found, with its element id and line.

Each file in fixtures/bad/ says in its first line which problem it holds and marks the offending
line with ``# <-- here``. Every error file must give exactly that one kind of error.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from runtime.cli import main
from runtime.errors import VenueError
from runtime.venue.loader import check_venue, load_venue

FIXTURES = Path(__file__).parent / "fixtures"
BAD = sorted((FIXTURES / "bad").glob("*.yaml"))
HEAD = re.compile(r"# bad fixture: expect (\w+) ([\w-]+) on element '([^']*)'")


def _expected(path: Path) -> tuple[str, str, str, int]:
    lines = path.read_text().splitlines()
    severity, code, element = HEAD.match(lines[0]).groups()
    line = next(i for i, text in enumerate(lines, 1) if text.endswith("# <-- here"))
    return severity, code, element, line


def test_the_base_fixture_is_clean():
    venue, problems = check_venue(FIXTURES / "good.yaml")
    assert venue is not None and problems == []


def test_there_is_a_fixture_for_each_rule():
    codes = {_expected(p)[1] for p in BAD}
    assert len(BAD) >= 40
    assert {"yaml-syntax", "missing-field", "wrong-type", "duplicate-id", "unknown-ref", "zero-length",
            "self-loop", "tapes-cross", "duplicate-marker", "unknown-dictionary", "off-tape", "out-of-range",
            "bad-color", "bad-enum", "disconnected", "no-description", "short-edge"} <= codes


@pytest.mark.parametrize("path", BAD, ids=[p.stem for p in BAD])
def test_bad_fixture_reports_its_problem(path: Path):
    severity, code, element, line = _expected(path)
    _, problems = check_venue(path)
    hits = [p for p in problems if p.code == code and p.severity == severity]
    assert hits, f"{code} not reported; got {[str(p) for p in problems]}"
    assert (hits[0].element, hits[0].line) == (element, line), str(hits[0])
    assert hits[0].file == str(path)
    errors = {p.code for p in problems if p.severity == "error"}
    assert errors == ({code} if severity == "error" else set()), [str(p) for p in problems]
    assert hits[0].message and not hits[0].message.endswith(" ")


def test_error_fixtures_do_not_load_and_warnings_do(tmp_path: Path):
    for path in BAD:
        severity = _expected(path)[0]
        if severity == "error":
            with pytest.raises(VenueError) as info:
                load_venue(path)
            assert info.value.problems
        else:
            assert load_venue(path).id == "tiny"


def test_five_mistakes_are_all_reported_in_one_run(capsys):
    path = FIXTURES / "five_mistakes.yaml"
    _, problems = check_venue(path)
    got = {(p.code, p.element, p.line) for p in problems if p.severity == "error"}
    assert got == {
        ("wrong-type", "b", 9),
        ("duplicate-id", "c", 12),
        ("unknown-ref", "bd", 17),
        ("unknown-dictionary", "m1", 21),
        ("off-tape", "door", 26),
    }
    assert main(["validate", str(path)]) == 1
    out = capsys.readouterr().out
    for line in (9, 12, 17, 21, 26):
        assert f"five_mistakes.yaml:{line}: error:" in out
    assert "5 error(s)" in out
