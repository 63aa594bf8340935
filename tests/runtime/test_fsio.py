"""Atomic writes survive a real process being killed mid-write (SIGKILL at random moments)."""

from __future__ import annotations

import hashlib
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from runtime.fsio import atomic_replace_dir, atomic_write_bytes, atomic_write_text

WRITER = r"""
import sys, hashlib
from runtime.fsio import atomic_write_bytes
path = sys.argv[1]
i = 0
while True:
    i += 1
    body = (b"%08d" % i) * 400_000          # ~3 MB, each version distinct
    atomic_write_bytes(path, hashlib.sha256(body).hexdigest().encode() + b"\n" + body, backup=True)
    print(i, flush=True)
"""


def _intact(path: Path) -> bool:
    data = path.read_bytes()
    digest, _, body = data.partition(b"\n")
    return hashlib.sha256(body).hexdigest().encode() == digest


def test_killed_writer_never_leaves_a_half_written_file(tmp_path: Path) -> None:
    target = tmp_path / "venue.yaml"
    rng = np.random.default_rng(7)
    for _ in range(6):
        proc = subprocess.Popen([sys.executable, "-c", WRITER, str(target)], stdout=subprocess.PIPE)
        assert proc.stdout is not None
        proc.stdout.readline()  # at least one complete version exists
        time.sleep(float(rng.uniform(0.0, 0.3)))
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait()
        assert _intact(target), "the destination must hold a complete version after a kill"
        bak = target.with_name("venue.yaml.bak")
        if bak.exists():
            assert _intact(bak)


def test_backup_keeps_previous_version(tmp_path: Path) -> None:
    p = tmp_path / "a.txt"
    atomic_write_text(p, "one")
    atomic_write_text(p, "two", backup=True)
    assert p.read_text() == "two"
    assert (tmp_path / "a.txt.bak").read_text() == "one"
    assert not [f for f in tmp_path.iterdir() if f.name.endswith(".tmp")]


def test_failed_write_leaves_old_file_and_no_temp(tmp_path: Path) -> None:
    p = tmp_path / "a.txt"
    atomic_write_text(p, "old")

    try:
        atomic_write_bytes(p, None)  # type: ignore[arg-type]  # write() raises TypeError
    except TypeError:
        pass
    assert p.read_text() == "old"
    assert sorted(f.name for f in tmp_path.iterdir()) == ["a.txt"]


def test_replace_dir_swaps_whole_folder(tmp_path: Path) -> None:
    dest = tmp_path / "rec"
    dest.mkdir()
    (dest / "old.txt").write_text("old")
    staging = tmp_path / ".rec.staging"
    staging.mkdir()
    (staging / "new.txt").write_text("new")
    atomic_replace_dir(staging, dest)
    assert sorted(f.name for f in dest.iterdir()) == ["new.txt"]
    assert not staging.exists() and not (tmp_path / "rec.old").exists()


def test_new_files_follow_the_umask_and_replaced_files_keep_their_mode(tmp_path: Path) -> None:
    old = os.umask(0o022)
    try:
        p = atomic_write_text(tmp_path / "new.yaml", "x")
        assert p.stat().st_mode & 0o777 == 0o644
        os.chmod(p, 0o640)
        atomic_write_text(p, "y", backup=True)
        assert p.stat().st_mode & 0o777 == 0o640
    finally:
        os.umask(old)


def test_a_temp_file_of_a_live_writer_is_not_removed(tmp_path: Path) -> None:
    import fcntl

    dest = tmp_path / "venue.yaml"
    live = tmp_path / ".venue.yaml.live.tmp"
    fd = os.open(live, os.O_CREAT | os.O_WRONLY)
    fcntl.flock(fd, fcntl.LOCK_EX)  # as a concurrent writer holds it
    try:
        atomic_write_text(dest, "x")
        assert live.exists()
    finally:
        os.close(fd)
    atomic_write_text(dest, "y")  # once that writer is gone, its leftover is stale
    assert not live.exists()
