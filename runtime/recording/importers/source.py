"""A phone export as given by the user: a folder or a zip file, with size limits.

Members are found by file name, case-insensitively, anywhere in the export (apps and users often
wrap the files in one more folder); the shallowest match wins. Every member is size-checked
before it is read (a zip can declare a small file and inflate to a huge one: the declared size is
checked, and reading stops at the limit).
"""

from __future__ import annotations

import os
import shutil
import zipfile
from pathlib import Path, PurePosixPath
from typing import BinaryIO

from runtime.errors import RecordingError
from runtime.recording import rows as R

__all__ = ["ExportSource"]


class ExportSource:
    """Read-only view of a folder or zip export.

    Args:
        path: the folder or ``.zip`` file.
        max_bytes: largest member accepted [bytes].
        what: name of the export kind for messages ("Sensor Logger export").
    """

    def __init__(self, path: str | os.PathLike, *, max_bytes: int = R.MAX_INPUT_BYTES, what: str = "export") -> None:
        self.path = Path(path)
        self.max_bytes = max_bytes
        self._zip: zipfile.ZipFile | None = None
        if self.path.is_dir():
            self._members = sorted(
                p.relative_to(self.path).as_posix() for p in self.path.rglob("*") if p.is_file()
            )
        elif self.path.is_file():
            try:
                self._zip = zipfile.ZipFile(self.path)
                self._members = sorted(i.filename for i in self._zip.infolist() if not i.is_dir())
            except (zipfile.BadZipFile, OSError, ValueError) as exc:
                raise RecordingError(f"not a folder or a zip file ({exc})", where=str(self.path),
                                     hint=f"give the {what} as its folder or as the zip the app exported") from exc
        else:
            raise RecordingError("does not exist", where=str(self.path))

    def __enter__(self) -> "ExportSource":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        """Close the zip file, if any."""
        if self._zip is not None:
            self._zip.close()
            self._zip = None

    @property
    def members(self) -> list[str]:
        """Relative POSIX paths of every file in the export."""
        return list(self._members)

    def find(self, *names: str) -> str | None:
        """The shallowest member whose file name is one of ``names`` (case-insensitive), tried in order."""
        for name in names:
            hits = [m for m in self._members if PurePosixPath(m).name.lower() == name.lower()
                    and not PurePosixPath(m).name.startswith("._")]
            if hits:
                return min(hits, key=lambda m: (m.count("/"), m))
        return None

    def where(self, member: str) -> str:
        """``export/member`` for messages."""
        return f"{self.path}/{member}" if self._zip is None else f"{self.path}!{member}"

    def size(self, member: str) -> int:
        """Size of a member [bytes]."""
        if self._zip is not None:
            return self._zip.getinfo(member).file_size
        return (self.path / member).stat().st_size

    def open(self, member: str) -> BinaryIO:
        """Open a member for binary reading after checking its size."""
        size = self.size(member)
        if size > self.max_bytes:
            raise RecordingError(f"file is {size / 1e6:.0f} MB, over the limit of {self.max_bytes / 1e6:.0f} MB",
                                 where=self.where(member), hint="raise the limit with --max-mb")
        try:
            if self._zip is not None:
                return self._zip.open(member)  # type: ignore[return-value]
            return open(self.path / member, "rb")
        except (OSError, zipfile.BadZipFile, RuntimeError, NotImplementedError) as exc:
            raise RecordingError(f"cannot read: {exc}", where=self.where(member)) from exc

    def read_bytes(self, member: str, limit: int = 1_000_000) -> bytes:
        """Whole content of a small member (at most ``limit`` bytes are read)."""
        with self.open(member) as fh:
            try:
                return fh.read(limit)
            except (OSError, zipfile.BadZipFile, EOFError) as exc:
                raise RecordingError(f"cannot read: {exc}", where=self.where(member)) from exc

    def local_path(self, member: str, tmp_dir: Path) -> Path:
        """A real file path for ``member`` (zip members are copied into ``tmp_dir``), e.g. for OpenCV."""
        if self._zip is None:
            return self.path / member
        dest = tmp_dir / PurePosixPath(member).name
        with self.open(member) as src, open(dest, "wb") as dst:
            try:
                shutil.copyfileobj(src, dst, length=1 << 20)
            except (OSError, zipfile.BadZipFile, EOFError) as exc:
                raise RecordingError(f"cannot extract: {exc}", where=self.where(member)) from exc
        return dest
