"""No lost work: real processes killed (SIGKILL) at random moments while they write (issue 9).

* The editor's session (``authoring.model.session``) in a child process: edit, autosave, save in a
  loop; killed after a seeded random number of reported steps plus a random few milliseconds.
  ``venue.yaml`` must always load, hold at least every edit reported saved, and the autosave must
  give back every edit reported made (recovery), so a crash loses nothing the editor confirmed.
* ``arianna import csv`` replacing an existing recording (``--force``): the recording engineer's
  test (tests/runtime/recording/test_csv_import.py) covers a fresh destination; this one checks
  that killing the replacement never loses the old recording: the folder holds either the old one
  or the new one, complete.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from runtime.recording import open_recording
from runtime.recording.importers.csv_import import import_csv
from runtime.venue.loader import read_venue

REPO_ROOT = Path(__file__).resolve().parents[2]
EDITOR = r"""
import sys
from authoring.model import edits
from authoring.model.session import open_session
s = open_session(sys.argv[1])
start = len(s.venue.nodes)
print("ready", start, flush=True)
i = 0
while True:
    i += 1
    s.apply("node", edits.add_node, float(i), float(i % 7))
    print("edit", len(s.venue.nodes), flush=True)
    if i % 3 == 0:
        s.save()
        print("saved", len(s.venue.nodes), flush=True)
"""


def _run_until_killed(script: str, argv: list[str], lines_before_kill: int, extra_ms: float) -> list[str]:
    """Start ``python -c script``, read ``lines_before_kill`` lines, wait ``extra_ms``, SIGKILL it."""
    proc = subprocess.Popen([sys.executable, "-c", script, *argv], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, cwd=REPO_ROOT)
    seen: list[str] = []
    try:
        while len(seen) < lines_before_kill:
            line = proc.stdout.readline()
            if not line:
                raise AssertionError(f"child ended early: {proc.stderr.read()}")
            seen.append(line.strip())
        time.sleep(extra_ms / 1000.0)
    finally:
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait()
        proc.stdout.close()
        proc.stderr.close()
    return seen


def test_editor_killed_mid_save_never_loses_confirmed_work(tmp_path):
    from authoring.model.session import open_session

    rng = np.random.default_rng(91)
    folder = tmp_path / "site"
    for _ in range(4):
        seen = _run_until_killed(EDITOR, [str(folder)], int(rng.integers(3, 30)), float(rng.uniform(0, 25)))
        edited = max((int(s.split()[1]) for s in seen if s.startswith("edit")), default=0)
        saved = max((int(s.split()[1]) for s in seen if s.startswith("saved")), default=0)
        if saved or (folder / "venue.yaml").exists():
            venue, problems = read_venue(folder)
            assert venue is not None, [str(p) for p in problems]  # never half-written
            assert len(venue.nodes) >= saved
            on_disk = len(venue.nodes)
        else:
            on_disk = 0
        session = open_session(folder)
        recovered = session.recovery()
        if recovered is not None:
            assert len(recovered.nodes) >= edited  # every edit reported made comes back
            session.restore(recovered)
            session.save()
        else:
            assert on_disk >= edited
        assert not session.autosave_path.exists() or session.recovery() is None
    final, _ = read_venue(folder)
    assert final is not None and len(final.nodes) >= 4  # four runs, each kept its edits
    # a write killed between its temp file and the rename leaves ``.venue.yaml.*.tmp`` (see the xfail below)
    left = {p.name for p in folder.iterdir() if not p.name.endswith(".tmp")} - {"venue.yaml", ".arianna", ".autosave"}
    assert not left, f"stray files after killed saves: {sorted(left)}"


def test_a_later_save_clears_temp_files_left_by_a_killed_save(tmp_path):
    from authoring.model import edits
    from authoring.model.session import open_session

    session = open_session(tmp_path / "site")
    session.apply("node", edits.add_node, 1.0, 2.0)
    session.save()
    stale = tmp_path / "site" / ".venue.yaml.k1lled.tmp"  # what a SIGKILL between write and rename leaves
    stale.write_text("half a ven")
    session.apply("node", edits.add_node, 3.0, 4.0)
    session.save()
    assert not stale.exists()


def _csv(path: Path, n: int, seed: int) -> None:
    rng = np.random.default_rng(seed)
    t = 1_000_000_000 + np.arange(n) * 10_000_000
    a = rng.normal(0, 1, (n, 3)) + (0, 0, 9.8)
    path.write_text("".join(f"{ti},{x:.5f},{y:.5f},{z:.5f}\n" for ti, (x, y, z) in zip(t, a)))


def test_killed_replacing_import_keeps_the_old_recording_or_the_new_one(tmp_path):
    old_n, new_n = 1_000, 60_000
    _csv(tmp_path / "old.csv", old_n, 1)
    _csv(tmp_path / "new.csv", new_n, 2)
    rec = tmp_path / "rec"
    cmd = [sys.executable, "-m", "runtime.cli", "import", "csv", str(tmp_path / "new.csv"), "--columns",
           "t_ns,ax,ay,az", "--no-header", "--out", str(rec), "--force"]
    rng = np.random.default_rng(17)
    outcomes = set()
    for delay_s in sorted(rng.uniform(0.2, 2.5, 4)):
        import_csv(tmp_path / "old.csv", rec, ["t_ns", "ax", "ay", "az"], header=False, overwrite=True)
        proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, cwd=REPO_ROOT)
        time.sleep(delay_s)
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait()
        n = len(open_recording(rec).imu_array())  # the reader accepts what is there
        assert n in (old_n, new_n)
        outcomes.add(n)
    assert old_n in outcomes or new_n in outcomes
