"""The authoring TUI under disk trouble and a second editor (issue 24: F1, F3, F4).

Driven in-process with Textual's pilot through the CLI's own factory. The failures are those the
operating system gives (``OSError`` with ENOSPC / EROFS), injected where the session writes, since
an in-process test cannot mount a full or read-only disk; tests/hostile/test_hostile_disk.py does
that on real mounts for the same code.
"""

from __future__ import annotations

import errno
import os
import shutil
import subprocess
import sys
import textwrap

from authoring.model import edits
from authoring.model.session import open_session
from authoring.screens.editor import EditorScreen
from runtime.venue.loader import load_venue
from tests.hostile.hostile_helpers import REPO

sys.path.insert(0, str(REPO / "tests" / "authoring"))
from authoring_tui_helpers import drive, fill, keys  # noqa: E402


def _messages(app) -> str:
    return "\n".join(n.message for n in app._notifications)


def _venue(tmp_path):
    folder = tmp_path / "museum"
    folder.mkdir()
    shutil.copy(REPO / "venues" / "demo-museum" / "venue.yaml", folder / "venue.yaml")
    return folder


def test_f4_a_read_only_folder_opens_read_only_with_a_notice_and_survives_edits(tmp_path, monkeypatch):
    folder = _venue(tmp_path)
    before = (folder / "venue.yaml").read_bytes()
    monkeypatch.setattr("authoring.model.session._unwritable", lambda folder: "Read-only file system")

    async def script(app, pilot):
        assert "READ-ONLY" in _messages(app) and "READ-ONLY" in app.sub_title
        await keys(pilot, "n")
        await fill(app, pilot, x="1", y="1")
        await keys(pilot, "ctrl+s")
        assert app.is_running and isinstance(app.screen, EditorScreen)
        assert "nothing can be saved there" in _messages(app)

    drive(folder, script)
    assert (folder / "venue.yaml").read_bytes() == before
    assert sorted(p.name for p in folder.iterdir()) == ["venue.yaml"]


def test_f3_disk_full_on_autosave_and_save_keeps_the_tui_running_and_says_so(tmp_path, monkeypatch):
    folder = _venue(tmp_path)
    before = (folder / "venue.yaml").read_bytes()

    def full(*args, **kwargs):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(folder / ".autosave" / "x"))

    monkeypatch.setattr("authoring.model.session.atomic_write_text", full)
    monkeypatch.setattr("authoring.model.session.write_venue", full)

    async def script(app, pilot):
        await keys(pilot, "n")
        await fill(app, pilot, x="1", y="1")
        assert "No space left on device" in _messages(app) and "autosave" in _messages(app)
        await keys(pilot, "ctrl+s")
        assert app.is_running and isinstance(app.screen, EditorScreen)
        assert "cannot write venue.yaml" in _messages(app)
        assert app.session.dirty  # the edit is still there

    drive(folder, script)
    assert (folder / "venue.yaml").read_bytes() == before


KILLED_EDITOR = textwrap.dedent("""
    import sys, time
    from authoring.model import edits
    from authoring.model.session import open_session
    s = open_session(sys.argv[1])
    s.apply("node", edits.add_node, 77.0, 7.0)
    print("edited", flush=True)
    time.sleep(60)
""")


def test_f1_two_editors_on_one_folder_a_killed_editors_edit_is_offered_back(tmp_path):
    folder = _venue(tmp_path)
    a = subprocess.Popen([sys.executable, "-c", KILLED_EDITOR, str(folder)], cwd=REPO, stdout=subprocess.PIPE, text=True)
    try:
        assert a.stdout.readline().strip() == "edited"
        b = open_session(folder)
        assert b.abandoned_autosaves() == []  # A is alive: its autosave is its own
        b.apply("poi", edits.add_node, 88.0, 8.0)
        b.save()  # B's save removes B's autosave only
    finally:
        a.kill()
        a.wait()
        a.stdout.close()
    assert any(n.x_m == 88.0 for n in load_venue(folder).nodes)

    async def script(app, pilot):
        await keys(pilot, "y")
        assert any(n.x_m == 77.0 for n in app.session.venue.nodes)
        await keys(pilot, "ctrl+s")

    drive(folder, script)
    nodes = load_venue(folder).nodes
    assert any(n.x_m == 77.0 for n in nodes)
    assert open_session(folder).abandoned_autosaves() == []


def test_f1_every_abandoned_autosave_is_found_newest_first(tmp_path):
    folder = _venue(tmp_path)
    for x in (100.0, 200.0, 300.0):
        s = open_session(folder)
        s.apply("node", edits.add_node, x, 1.0)
        del s  # killed: its lock goes with it
    found = open_session(folder).abandoned_autosaves()
    assert [max(n.x_m for n in v.nodes) for _, v in found] == [300.0, 200.0, 100.0]
