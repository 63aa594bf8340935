"""The validation cache gives the same problems as a full validation, and is never used for
other content, another validator, or a damaged entry; asset files are looked up every time."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from runtime.venue import checkcache, validate
from runtime.venue.loader import check_venue

from tests.conftest import VENUES_DIR

FIXTURES = Path(__file__).parent / "fixtures"
AUDIO_POI = """
  - {id: desk, name: Desk, description: The desk., x: 1.0, y: 0.0, side: left, audio: sounds/desk.ogg}
"""


@pytest.fixture
def cache(tmp_path, monkeypatch) -> Path:
    folder = tmp_path / "cache"
    monkeypatch.setenv("ARIANNA_CACHE_DIR", str(folder))
    return folder / "venue-checks"


@pytest.fixture
def full_runs(monkeypatch) -> list[int]:
    """Counts the full validations (cache misses)."""
    runs: list[int] = []
    real = validate.find_problems

    def counting(*args, **kwargs):
        runs.append(1)
        return real(*args, **kwargs)

    monkeypatch.setattr(validate, "find_problems", counting)
    return runs


def _venues() -> list[Path]:
    return [*sorted(VENUES_DIR.glob("*/venue.yaml")), FIXTURES / "five_mistakes.yaml",
            *sorted((FIXTURES / "bad").glob("*.yaml"))]


@pytest.mark.parametrize("path", _venues(), ids=lambda p: f"{p.parent.name}/{p.name}")
def test_a_hit_gives_the_full_validation_problem_for_problem(path, cache, full_runs):
    built, full = check_venue(path, cache=False)
    first = check_venue(path)[1]
    runs = len(full_runs)
    again = check_venue(path)[1]
    assert first == full and again == full
    if built is not None:  # a venue that builds is cached and hit
        assert len(full_runs) == runs, "the second load validated again"
        assert len(list(cache.glob("*.json"))) == 1


def test_edited_content_and_another_validator_miss(tmp_path, cache, full_runs, monkeypatch):
    venue = tmp_path / "v" / "venue.yaml"
    venue.parent.mkdir()
    text = (FIXTURES / "good.yaml").read_text()
    venue.write_text(text)
    assert check_venue(venue)[1] == []
    venue.write_text(text.replace("x: 1.0, y: 0.4", "x: 2.0, y: 3.0"))  # the POI 3 m off the tape
    problems = check_venue(venue)[1]
    assert [p.code for p in problems] == ["off-tape"] and len(full_runs) == 2
    check_venue(venue)
    assert len(full_runs) == 2
    checkcache.validator_fingerprint.cache_clear()
    monkeypatch.setattr(checkcache, "_VALIDATOR_MODULES", checkcache._VALIDATOR_MODULES[:-1])
    try:
        assert check_venue(venue)[1] == problems and len(full_runs) == 3
    finally:
        checkcache.validator_fingerprint.cache_clear()


def test_asset_files_are_looked_up_on_every_load(tmp_path, cache, full_runs):
    folder = tmp_path / "v"
    (folder / "sounds").mkdir(parents=True)
    (folder / "venue.yaml").write_text((FIXTURES / "good.yaml").read_text().rstrip("\n") + AUDIO_POI
                                       + "underlays:\n  - {file: sounds/plan.png, px_per_m: 10}\n")
    (folder / "sounds" / "desk.ogg").write_bytes(b"OggS")
    (folder / "sounds" / "plan.png").write_bytes(b"png")
    assert check_venue(folder)[1] == check_venue(folder, cache=False)[1] == []
    (folder / "sounds" / "desk.ogg").unlink()
    (folder / "sounds" / "plan.png").unlink()
    problems = check_venue(folder)[1]
    assert [p.code for p in problems] == ["missing-file"] * 2 and len(full_runs) == 2  # 1 miss; the full check
    assert problems == check_venue(folder, cache=False)[1]
    moved = tmp_path / "elsewhere"
    shutil.copytree(folder, moved)
    assert [p.file for p in check_venue(moved)[1]] == [str(moved / "venue.yaml")] * 2  # names this file


@pytest.mark.parametrize("damage", ["garbage", "other key", "bad item", "bad index", "empty"])
def test_a_damaged_entry_is_not_trusted(damage, cache, full_runs):
    path = FIXTURES / "five_mistakes.yaml"
    want = check_venue(path, cache=False)[1]
    check_venue(path)
    (entry,) = cache.glob("*.json")
    doc = json.loads(entry.read_text())
    if damage == "garbage":
        entry.write_bytes(b"\x00{not json")
    else:
        if damage == "other key":
            doc["key"] = "0" * 64
        elif damage == "bad item":
            doc["items"][0] = ["problem", "error", "line 3", "x", "m", "c"]
        elif damage == "bad index":
            doc["items"].append(["disk", "pois", 99, "audio", "a.ogg"])
        else:
            doc["items"] = [["problem"]]
        entry.write_text(json.dumps(doc))
    runs = len(full_runs)
    assert check_venue(path)[1] == want
    assert len(full_runs) == runs + 1


def test_no_cache_when_off_or_unwritable(tmp_path, monkeypatch):
    path = FIXTURES / "five_mistakes.yaml"
    want = check_venue(path, cache=False)[1]
    monkeypatch.setenv("ARIANNA_CACHE_DIR", "off")
    assert check_venue(path)[1] == want
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    monkeypatch.setenv("ARIANNA_CACHE_DIR", str(blocker))  # cannot hold a folder: nothing stored
    assert check_venue(path)[1] == want


def test_at_most_max_entries_are_kept(tmp_path, cache, monkeypatch):
    monkeypatch.setattr(checkcache, "MAX_ENTRIES", 3)
    text = (FIXTURES / "good.yaml").read_text()
    for k in range(5):
        venue = tmp_path / f"v{k}.yaml"
        venue.write_text(f"{text}\n# copy {k}\n")
        check_venue(venue)
    assert len(list(cache.glob("*.json"))) == 3


def test_no_cache_when_the_validator_source_cannot_be_read(cache, monkeypatch, full_runs):
    checkcache.validator_fingerprint.cache_clear()
    monkeypatch.setattr(checkcache, "_VALIDATOR_MODULES", ("no_such_module",))
    try:
        path = FIXTURES / "five_mistakes.yaml"
        assert check_venue(path)[1] == check_venue(path, cache=False)[1]
        assert not cache.exists()
    finally:
        checkcache.validator_fingerprint.cache_clear()
