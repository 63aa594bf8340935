"""The attack suite's harness: run the real ``arianna`` commands in subprocesses, under limits.

Every case builds its hostile input in ``tmp_path`` and calls :func:`run_cli`, which runs
``python -m runtime.cli ...`` with this interpreter, cwd the repository, an address-space and a
CPU-time limit (``resource.setrlimit`` in ``preexec_fn``) and a wall-clock timeout. The result
knows what the process printed and which files under the watched folder it created, changed or
removed, so that a case can assert "exit code, message, no traceback, nothing written outside the
output, nothing lost".
"""

from __future__ import annotations

import os
import resource
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
MIB = 1024 * 1024


def _snapshot(folder: Path | None) -> dict[str, tuple[int, int]]:
    """Relative path -> (size, mtime_ns) of every file under ``folder``."""
    if folder is None or not folder.exists():
        return {}
    out = {}
    for p in folder.rglob("*"):
        if p.is_file() and not p.is_symlink():
            st = p.stat()
            out[str(p.relative_to(folder))] = (st.st_size, st.st_mtime_ns)
    return out


#: the CLI, then its peak resident memory on stderr as "MAXRSS_KB <n>"
_WITH_RSS = ("import resource, sys\nfrom runtime.cli import main\nrc = main(sys.argv[1:])\n"
             "print('MAXRSS_KB', resource.getrusage(resource.RUSAGE_SELF).ru_maxrss, file=sys.stderr)\nsys.exit(rc)")


@dataclass
class Result:
    """What one command did: exit code, output, and the files it touched under the watched folder."""

    rc: int
    out: str
    err: str
    created: set[str]
    changed: set[str]
    removed: set[str]

    @property
    def text(self) -> str:
        return self.out + self.err

    @property
    def max_rss_mb(self) -> float:
        """Peak resident memory of a ``report_rss=True`` run [MiB]."""
        line = next(x for x in self.err.splitlines() if x.startswith("MAXRSS_KB "))
        return int(line.split()[1]) / 1024

    def assert_clean_error(self, rc: int = 2, *needles: str) -> None:
        """Exit ``rc``, no traceback, one ``arianna: error:`` line (or validate's report), each needle present."""
        assert "Traceback" not in self.text, self.text[-3000:]
        assert self.rc == rc, f"rc {self.rc} != {rc}\n{self.text[-3000:]}"
        for needle in needles:
            assert needle.lower() in self.text.lower(), f"{needle!r} not in\n{self.text[-3000:]}"


def _limits(mem_mb: int, cpu_s: int):
    def apply() -> None:
        resource.setrlimit(resource.RLIMIT_AS, (mem_mb * MIB, mem_mb * MIB))
        resource.setrlimit(resource.RLIMIT_CPU, (cpu_s, cpu_s))
        resource.setrlimit(resource.RLIMIT_CORE, (0, 0))

    return apply


def run_cli(*args: str | os.PathLike, watch: Path | None = None, mem_mb: int = 1536, cpu_s: int = 60,
            timeout_s: float = 90.0, env: dict[str, str] | None = None, stdin: str | None = None,
            report_rss: bool = False) -> Result:
    """Run ``arianna ARGS`` in a subprocess under limits; ``watch`` is the folder whose files are compared."""
    before = _snapshot(watch)
    full_env = {**os.environ, "PYTHONDONTWRITEBYTECODE": "1", "OPENBLAS_NUM_THREADS": "1",
                "OMP_NUM_THREADS": "1", "COLUMNS": "200", **(env or {})}
    head = [sys.executable, "-c", _WITH_RSS] if report_rss else [sys.executable, "-m", "runtime.cli"]
    proc = subprocess.run(
        [*head, *map(str, args)], cwd=REPO, env=full_env,
        capture_output=True, text=True, errors="replace", timeout=timeout_s,
        preexec_fn=_limits(mem_mb, cpu_s), input=stdin,
    )
    after = _snapshot(watch)
    return Result(
        proc.returncode, proc.stdout, proc.stderr,
        created=set(after) - set(before),
        changed={k for k in set(after) & set(before) if after[k] != before[k]},
        removed=set(before) - set(after),
    )


META = """format: arianna-recording/1
device: hostile-test
source: csv
imu_rate_hz: {rate}
camera: {{width: 192, height: 144, fx: {fx}, fy: 150.0, cx: 95.5, cy: 71.5, height_m: 1.1, pitch_deg: 20.0}}
venue_id: demo-museum
"""


def make_recording(folder: Path, *, n_imu: int = 300, n_frames: int = 0, fx: str = "150.0", rate: str = "100.0",
                   imu_rows: list[str] | None = None) -> Path:
    """A small, valid recording: a phone at rest (gravity on z) at 100 Hz, optional grey 192x144 frames."""
    import cv2
    import numpy as np

    folder.mkdir(parents=True, exist_ok=True)
    (folder / "meta.yaml").write_text(META.format(fx=fx, rate=rate))
    rows = imu_rows if imu_rows is not None else [f"{k / 100:.2f},0.0,0.0,9.81,0.0,0.0,0.0" for k in range(n_imu)]
    (folder / "imu.csv").write_text("t_s,ax,ay,az,gx,gy,gz\n" + "\n".join(rows) + "\n")
    if n_frames:
        (folder / "frames").mkdir(exist_ok=True)
        image = np.full((144, 192, 3), 128, np.uint8)
        for k in range(n_frames):
            cv2.imwrite(str(folder / "frames" / f"{k:06d}.png"), image)
        (folder / "frames.csv").write_text("t_s,frame\n" + "".join(f"{k * 0.1:.2f},{k}\n" for k in range(n_frames)))
    return folder


def png_header_only(path: Path, width: int, height: int) -> Path:
    """A PNG whose header says ``width`` x ``height`` with a tiny (unfinished) pixel stream.

    Decoding it would allocate the whole image first; a reader that checks the header refuses it
    without decoding, so the case stays small and fast.
    """
    import struct
    import zlib

    def chunk(kind: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))

    idat = zlib.compress(b"\x00" + bytes(3 * min(width, 4096)))
    path.write_bytes(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0))
                     + chunk(b"IDAT", idat) + chunk(b"IEND", b""))
    return path


def namespaces_available() -> bool:
    """True when this process may make a private mount namespace (root or user namespaces in a container)."""
    import shutil

    if shutil.which("unshare") is None or shutil.which("mount") is None:
        return False
    probe = subprocess.run(["unshare", "-m", "sh", "-c", "mount -t tmpfs -o size=64k tmpfs /mnt 2>/dev/null || "
                            "mount -t tmpfs -o size=64k tmpfs /tmp"], capture_output=True, timeout=30)
    return probe.returncode == 0


def run_in_namespace(setup: str, *args: str | os.PathLike, python: str | None = None, mem_mb: int = 1536,
                     cpu_s: int = 60, timeout_s: float = 120.0) -> Result:
    """Run ``setup`` (shell: mounts) then ``arianna ARGS`` (or ``python -c PYTHON``) in a private mount namespace.

    The mounts (a read-only bind, a 200 KB tmpfs) exist only for that process and vanish with it;
    ``setup`` can copy files in, and the command's trailing shell can copy results out.
    """
    import shlex

    if python is not None:
        command = f"{shlex.quote(sys.executable)} -c {shlex.quote(python)}"
    else:
        command = " ".join(shlex.quote(str(a)) for a in (sys.executable, "-m", "runtime.cli", *args))
    script = f"set -e\n{setup}\nset +e\n{command}\n"
    env = {**os.environ, "PYTHONDONTWRITEBYTECODE": "1", "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"}
    proc = subprocess.run(["unshare", "-m", "sh", "-c", script], cwd=REPO, env=env, capture_output=True, text=True,
                          errors="replace", timeout=timeout_s, preexec_fn=_limits(mem_mb, cpu_s))
    return Result(proc.returncode, proc.stdout, proc.stderr, set(), set(), set())
