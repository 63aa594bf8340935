"""Disk full and read-only (issue 24: F3, F4, F18's .bak on ENOSPC), on real mounts.

Each case runs in a private mount namespace (``unshare -m``): a read-only bind mount of a folder,
or a 200 KB tmpfs filled up. The mounts exist only for the one process and vanish with it, so the
machine is never touched; where namespaces are not allowed the cases are skipped, with the reason.
"""

from __future__ import annotations

import json
import shlex

import pytest

from tests.hostile.hostile_helpers import REPO, make_recording, namespaces_available, run_in_namespace

pytestmark = pytest.mark.skipif(not namespaces_available(),
                                reason="needs a private mount namespace (unshare -m) for read-only and full disks")


def _read_only(folder) -> str:
    q = shlex.quote(str(folder))
    return f"mount --bind {q} {q}\nmount -o remount,bind,ro {q} {q}"


@pytest.mark.parametrize("case", ["export", "markers", "import-geojson", "navigate-audio"])
def test_f4_commands_writing_to_a_read_only_folder_say_so_and_exit_2(tmp_path, case):
    ro = tmp_path / "ro"
    ro.mkdir()
    (ro / "keep.txt").write_text("mine")
    demo = REPO / "venues" / "demo-museum"
    args = {
        "export": ["export", demo, "--geojson", ro / "out.geojson"],
        "markers": ["markers", demo, "--out", ro / "sheets.pdf"],
        "import-geojson": ["import-geojson", REPO / "tests" / "hostile" / "tiny.geojson", "--out", ro / "venue"],
        "navigate-audio": ["navigate", demo, "--recording", make_recording(tmp_path / "rec", n_imu=100),
                           "--to", "cafe", "--start", "entrance", "--audio-dir", ro / "audio"],
    }[case]
    r = run_in_namespace(_read_only(ro), *args)
    r.assert_clean_error(2, "read-only file system", str(ro))
    assert sorted(p.name for p in ro.iterdir()) == ["keep.txt"]


EDIT_UNTIL_FULL = r"""
import hashlib, json, sys
from pathlib import Path
from authoring.model import edits
from authoring.model.session import open_session
from runtime.errors import AriannaError
folder = Path(sys.argv[1] if len(sys.argv) > 1 else {folder!r})
before = hashlib.sha256((folder / "venue.yaml").read_bytes()).hexdigest()
s = open_session(folder)
reports = []
s.report = reports.append
for k in range(400):
    s.apply("node", edits.add_node, float(k), 1.0 + k)
    if reports:
        break
try:
    s.save()
    saved = "saved"
except AriannaError as exc:
    saved = str(exc)
after = hashlib.sha256((folder / "venue.yaml").read_bytes()).hexdigest()
left = sorted(p.name for p in folder.rglob("*") if p.name.endswith(".tmp"))
print(json.dumps({{"reports": reports, "saved": saved, "unchanged": before == after, "temps": left,
                  "edits": len(s.venue.nodes)}}))
"""


def test_f3_disk_full_while_editing_and_saving_is_reported_and_loses_nothing(tmp_path):
    mnt = tmp_path / "mnt"
    mnt.mkdir()
    q = shlex.quote(str(mnt))
    demo = shlex.quote(str(REPO / "venues" / "demo-museum" / "venue.yaml"))
    setup = (f"mount -t tmpfs -o size=200k tmpfs {q}\nmkdir {q}/v\ncp {demo} {q}/v/venue.yaml\n"
             f"dd if=/dev/zero of={q}/filler bs=4k count=100 2>/dev/null || true\n"
             f"dd if=/dev/zero of={q}/filler2 bs=1k count=200 2>/dev/null || true")
    r = run_in_namespace(setup, python=EDIT_UNTIL_FULL.format(folder=str(mnt / "v")))
    assert r.rc == 0 and "Traceback" not in r.text, r.text[-3000:]
    out = json.loads(r.out.splitlines()[-1])
    assert out["reports"] and "No space left on device" in out["reports"][0] and "autosave" in out["reports"][0]
    assert "No space left on device" in out["saved"] and "your edits are still here" in out["saved"]
    assert out["unchanged"] and out["temps"] == []
    assert out["edits"] > 0  # the edits are still in the session


BACKUP_ON_FULL = r"""
import hashlib, json, os
from pathlib import Path
from runtime.fsio import atomic_write_bytes
folder = Path({folder!r})
dest = folder / "venue.yaml"
old = dest.read_bytes()
new = old.replace(b"Demo Museum", b"Demo Museum!")
page = os.statvfs(folder).f_bsize
free = os.statvfs(folder).f_bavail * page
room = -(-len(new) // page) * page + page // 2  # the new file fits, its .bak copy does not
with open(folder / "filler", "wb") as fh:
    fh.write(b"\0" * max(0, free - room))
try:
    atomic_write_bytes(dest, new, backup=True)
    outcome = "written"
except OSError as exc:
    outcome = f"{{exc.errno}} {{exc.filename}}"
print(json.dumps({{"outcome": outcome, "old_kept": dest.read_bytes() == old,
                  "left": sorted(p.name for p in folder.iterdir() if p.name not in ("venue.yaml", "filler"))}}))
"""


def test_f18_enospc_while_copying_the_backup_leaves_no_temp_file(tmp_path):
    mnt = tmp_path / "mnt"
    mnt.mkdir()
    q = shlex.quote(str(mnt))
    demo = shlex.quote(str(REPO / "venues" / "demo-museum" / "venue.yaml"))
    setup = f"mount -t tmpfs -o size=200k tmpfs {q}\ncp {demo} {q}/venue.yaml"
    r = run_in_namespace(setup, python=BACKUP_ON_FULL.format(folder=str(mnt)))
    assert r.rc == 0 and "Traceback" not in r.text, r.text[-3000:]
    out = json.loads(r.out.splitlines()[-1])
    assert out["outcome"].startswith("28 ") and out["outcome"].endswith("venue.yaml"), out
    assert out["old_kept"] and out["left"] == [], out


OPEN_READ_ONLY = r"""
import json
from pathlib import Path
from authoring.model import edits
from authoring.model.session import open_session
from runtime.errors import AriannaError
s = open_session({folder!r})
s.apply("node", edits.add_node, 5.0, 5.0)
try:
    s.save()
    saved = "saved"
except AriannaError as exc:
    saved = str(exc)
print(json.dumps({{"read_only": s.read_only, "saved": saved, "dirty": s.dirty}}))
"""


def test_f4_the_editor_session_opens_a_read_only_folder_read_only(tmp_path):
    folder = tmp_path / "venue"
    folder.mkdir()
    (folder / "venue.yaml").write_bytes((REPO / "venues" / "demo-museum" / "venue.yaml").read_bytes())
    r = run_in_namespace(_read_only(folder), python=OPEN_READ_ONLY.format(folder=str(folder)))
    assert r.rc == 0 and "Traceback" not in r.text, r.text[-3000:]
    out = json.loads(r.out.splitlines()[-1])
    assert out["read_only"] == "Read-only file system" and out["dirty"]
    assert "read-only" in out["saved"] and "copy the folder" in out["saved"]
    assert sorted(p.name for p in folder.iterdir()) == ["venue.yaml"]
