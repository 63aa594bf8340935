"""Edit session: undo/redo, save and load with the runtime, on-disk change guard, autosave recovery."""

from __future__ import annotations

import pytest

from authoring.errors import DiskConflictError, EditError
from authoring.model import edits
from authoring.model.session import open_session
from runtime.venue.loader import load_venue


def _build(session) -> None:
    a = session.apply("node", edits.add_node, 0, 0)
    session.apply("bearing", edits.add_node_from, a, 90, 8)
    session.apply("poi", edits.add_poi, "Office", 6, 1, description="the office door")


def test_new_venue_undo_redo_and_dirty(tmp_path):
    s = open_session(tmp_path / "site")
    assert s.is_new and not s.dirty and s.venue.id == "site"
    _build(s)
    assert s.dirty and len(s.venue.pois) == 1
    assert s.undo() == "poi" and not s.venue.pois
    assert s.redo() == "poi" and len(s.venue.pois) == 1
    s.undo()
    s.apply("node", edits.add_node, 1, 1)
    assert s.redo() is None  # a new edit clears redo
    with pytest.raises(EditError):
        s.apply("bad", edits.add_node, "x", 0)
    assert len(s.venue.nodes) == 3


def test_save_then_runtime_loads_the_same_venue(tmp_path):
    s = open_session(tmp_path / "site")
    _build(s)
    path = s.save()
    assert not s.dirty and path.name == "venue.yaml"
    loaded = load_venue(tmp_path / "site")
    assert loaded == s.venue
    s.apply("move", edits.move_node, "n2", 9, 0)
    s.save()
    backup = tmp_path / "site" / ".arianna" / "venue.yaml.bak"
    assert s.last_backup == backup and load_venue(backup).node("n2").x_m == 8  # the previous version
    assert (tmp_path / "site" / ".arianna" / ".gitignore").read_text().splitlines()[-1] == "*"
    assert sorted(p.name for p in (tmp_path / "site").iterdir()) == [".arianna", "venue.yaml"]
    assert open_session(tmp_path / "site").venue.node("n2").x_m == 9


def test_disk_change_guard_reload_or_keep_both(tmp_path):
    s = open_session(tmp_path / "site")
    _build(s)
    s.save()
    other = open_session(tmp_path / "site")
    other.apply("their node", edits.add_node, 50, 50)
    other.save()
    s.apply("my node", edits.add_node, -5, -5)
    with pytest.raises(DiskConflictError, match="changed on disk"):
        s.save()
    copy = s.keep_mine()
    assert copy is not None and copy.name.startswith("venue.theirs-") and copy.parent.name == ".arianna"
    assert any(n.x_m == 50 for n in load_venue(copy).nodes)
    assert any(n.x_m == -5 for n in load_venue(tmp_path / "site").nodes)
    other.apply("again", edits.add_node, 60, 60)
    with pytest.raises(DiskConflictError):
        other.save()
    other.reload()
    assert any(n.x_m == -5 for n in other.venue.nodes) and not other.dirty
    assert other.undo() == "reload from disk" and any(n.x_m == 60 for n in other.venue.nodes)


def test_autosave_is_offered_after_a_crash_and_removed_after_save(tmp_path):
    s = open_session(tmp_path / "site")
    _build(s)
    assert s.autosave_path.exists()
    del s  # the editor "crashes": nothing saved
    again = open_session(tmp_path / "site")
    recovered = again.recovery()
    assert recovered is not None and len(recovered.pois) == 1
    again.restore(recovered)
    again.save()
    assert not again.autosave_path.exists()
    assert open_session(tmp_path / "site").recovery() is None


def test_refuses_a_folder_with_other_files(tmp_path):
    (tmp_path / "notes.txt").write_text("hello")
    with pytest.raises(EditError, match="no venue.yaml"):
        open_session(tmp_path)


def test_validation_problems_come_from_the_runtime(tmp_path):
    s = open_session(tmp_path / "site")
    assert any(p.severity == "error" for p in s.problems())
    _build(s)
    assert not [p for p in s.problems() if p.severity == "error"]


def test_an_unparsable_venue_is_refused_with_its_problems(tmp_path):
    from runtime.errors import VenueError

    (tmp_path / "venue.yaml").write_text("id: [unclosed\n")
    with pytest.raises(VenueError, match="cannot open") as info:
        open_session(tmp_path)
    assert info.value.problems and info.value.problems[0].line is not None
