"""Atomic file writes: temp file in the same folder, fsync, rename; optional ``.bak`` of the old file.

Every writer in the project goes through here, so that a crash or a kill at any moment leaves
either the old file or the new one, never half of one.
"""

from __future__ import annotations

import fcntl
import os
import shutil
import tempfile
from pathlib import Path

__all__ = ["atomic_write_bytes", "atomic_write_text", "atomic_replace_dir"]


def _fsync_dir(folder: Path) -> None:
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def _target_mode(dest: Path) -> int:
    """The mode the new file gets: the old file's, else what the umask allows (as ``open()`` would)."""
    try:
        return dest.stat().st_mode & 0o7777
    except FileNotFoundError:
        umask = os.umask(0)
        os.umask(umask)
        return 0o666 & ~umask


def _clear_stale_temps(dest: Path) -> None:
    """Remove temp files of earlier writes to ``dest`` that were killed before their rename.

    Every writer holds an exclusive ``flock`` on its temp file until it is renamed, and the kernel
    drops the lock when a process dies; a temp file whose lock can be taken is therefore stale,
    while one that a concurrent writer is still filling is left alone.
    """
    for tmp in dest.parent.glob(f".{dest.name}.*.tmp"):
        try:
            fd = os.open(tmp, os.O_RDONLY)
        except OSError:
            continue
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            continue  # a live writer holds it
        else:
            tmp.unlink(missing_ok=True)
        finally:
            os.close(fd)


def atomic_write_bytes(path: str | os.PathLike, data: bytes, *, backup: bool = False) -> Path:
    """Write ``data`` to ``path`` atomically.

    Args:
        path: destination file; its folder is created if missing.
        data: the complete new content.
        backup: keep the previous version as ``<path>.bak`` (itself replaced atomically).

    Returns:
        The destination path.
    """
    dest = Path(path)
    try:
        dest.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp_name = tempfile.mkstemp(prefix=f".{dest.name}.", suffix=".tmp", dir=dest.parent)
    except OSError as exc:
        raise _named(exc, dest) from None
    tmp = Path(tmp_name)
    fcntl.flock(fd, fcntl.LOCK_EX)  # held until the rename: marks the temp file as in use
    _clear_stale_temps(dest)
    try:
        os.chmod(tmp, _target_mode(dest))  # mkstemp makes 0600; keep the file readable as before
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        if backup and dest.exists():
            _backup(dest)
        os.replace(tmp, dest)
    except OSError as exc:  # disk full, read-only: the old file is untouched, the temp file goes
        tmp.unlink(missing_ok=True)
        raise _named(exc, dest) from None
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    _fsync_dir(dest.parent)
    return dest


def _named(exc: OSError, dest: Path) -> OSError:
    """The same error, naming the destination instead of an internal temp file."""
    name = exc.filename
    if name is None or str(name).endswith(".tmp"):
        return OSError(exc.errno, exc.strerror, str(dest))
    return exc


def _backup(dest: Path) -> None:
    """Copy ``dest`` to ``dest.bak`` atomically and durably; a failed copy leaves no temp file."""
    bak = dest.with_name(dest.name + ".bak")
    fd, tmp_name = tempfile.mkstemp(prefix=f".{bak.name}.", suffix=".tmp", dir=dest.parent)
    try:
        with os.fdopen(fd, "wb") as out, open(dest, "rb") as src:
            shutil.copyfileobj(src, out)
            out.flush()
            os.fsync(out.fileno())
        shutil.copystat(dest, tmp_name)
        os.replace(tmp_name, bak)
    except BaseException:
        Path(tmp_name).unlink(missing_ok=True)
        raise


def atomic_write_text(path: str | os.PathLike, text: str, *, backup: bool = False) -> Path:
    """UTF-8 text version of :func:`atomic_write_bytes`."""
    return atomic_write_bytes(path, text.encode("utf-8"), backup=backup)


def atomic_replace_dir(staging: str | os.PathLike, dest: str | os.PathLike) -> Path:
    """Move a fully written ``staging`` folder into place as ``dest``.

    An existing ``dest`` is renamed aside first and removed only after the new one is in place,
    so an interruption leaves either the old folder or the new one (plus a ``.old`` folder).
    """
    staging, dest = Path(staging), Path(dest)
    old = dest.with_name(dest.name + ".old")
    if old.exists():
        shutil.rmtree(old)
    if dest.exists():
        os.replace(dest, old)
    os.replace(staging, dest)
    _fsync_dir(dest.parent)
    if old.exists():
        shutil.rmtree(old)
    return dest
