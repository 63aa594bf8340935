"""How the bench's walks reach the runtime: simulated in a child process, recorded, then replayed.

A walk of the real-time bench (:mod:`runtime.evaluation.bench_realtime`) is first *recorded*: a
simulator process (:func:`record_walk`, started by :class:`RecordedWalk`) renders the whole walk
and writes it to a scratch file, one pickled message per ``CHUNK_S`` of walk. Only then does the
measuring process replay the file (:meth:`RecordedWalk.messages`) into the navigator, without
waiting for anything between chunks, as ``arianna navigate --recording`` processes a recording:
the measured figure is seconds of recording processed per CPU second, the runtime's alone.

Why not stream from a simulator running at the same time: side by side on the other vCPU, the
simulator's rendering slowed the runtime's own CPU time by ~10-15 %; taking turns (the simulator
rendering the next second while the runtime waited) cost it more, since every turn left it with
cold caches after a wait: on the same 60 s walk, lockstep turns of 1 s read 43-64x, 10 s turns
~10-20 % more, the walk held in memory 75-97x, and the same walk replayed from a scratch file
75-92x (first run, with the imports' and detectors' warm-up) -- the turns measured the harness.

A chunk's frames travel in one buffer (:func:`pack`, read back by :func:`unpack`), so the
measuring process allocates one block per chunk and gives it back whole when the chunk is let go
(with glibc's mmap threshold fixed, see ``bench_realtime.fix_mmap_threshold``): its RSS shows the
runtime, not a heap high-water mark left by frames. The scratch file holds every frame (192 x 144
colour at 20 Hz: ~1.7 MB per second of walk, ~6 GB for the hour); its folder is made in the
system's temporary directory (``TMPDIR``) and removed at the end, also after Ctrl-C or an error.
Its name carries the measuring process's id; a bench that was killed outright (SIGKILL, power)
cannot clean up, so each new recording first removes the folders of processes that no longer
exist (:func:`remove_stale_scratch`). Free space is checked after that, and a walk that does not
fit says so before anything is simulated. The simulator syncs the file before the replay starts,
so that the kernel does not write gigabytes back while the runtime is timed, and the replay lets
the page cache drop what it has read.

:func:`send_in_chunks` and :func:`serve_simulation` are shared with the soak test, which streams
its walk live (the soak measures memory and errors, not CPU).
"""

from __future__ import annotations

import math
import os
import pickle
import shutil
import tempfile
import time
from collections.abc import Callable, Iterator
from typing import Self

import numpy as np

from runtime.values import FrameSample

__all__ = ["CHUNK_S", "RecordedWalk", "pack", "record_walk", "remove_stale_scratch", "scratch_bytes", "send_in_chunks",
           "serve_simulation", "unpack"]

CHUNK_S = 1.0  # [s of walk] items per message (20 frames of 192 x 144: ~1.7 MB)
SCRATCH_PREFIX = "arianna-bench-"  # scratch folders: SCRATCH_PREFIX + "<pid>-" + random
SCRATCH_MARGIN = 1.1  # [1] free space wanted beyond the estimated size of the recorded walk
DROP_CACHE_BYTES = 64 << 20  # [B] the replay lets the page cache drop what it has read, this much at a time
IMU_BYTES_PER_S = 100 * 200  # [B/s] pickled IMU samples at 100 Hz (~100 B each: twice that, to be safe)


def send_in_chunks(conn, items, chunk_s: float = CHUNK_S) -> None:
    """Send a time-ordered stream through a pipe as ``("items", [...])`` messages of ``chunk_s`` of walk each."""
    for chunk in _chunks(items, chunk_s):
        conn.send(("items", chunk))


def _chunks(items, chunk_s: float) -> Iterator[list]:
    chunk, until = [], chunk_s
    for item in items:
        if item.t_s >= until:
            yield chunk
            chunk, until = [], until + chunk_s
        chunk.append(item)
    yield chunk


def pack(chunk: list) -> tuple[str, list, bytearray]:
    """``("items", items, blob)``: the chunk with its frames' pixels in one buffer.

    Each uint8 FrameSample becomes ``(t_s, index, shape, offset)`` into ``blob``; :func:`unpack`
    makes the frames again as views of it.
    """
    out, parts, offset = [], [], 0
    for item in chunk:
        if isinstance(item, FrameSample) and isinstance(item.image, np.ndarray) and item.image.dtype == np.uint8:
            data = np.ascontiguousarray(item.image).tobytes()
            out.append((item.t_s, item.index, item.image.shape, offset))
            parts.append(data)
            offset += len(data)
        else:
            out.append(item)
    return "items", out, bytearray(b"".join(parts))


def unpack(msg: tuple) -> list:
    """The items of an ``("items", items[, blob])`` message, frames as (writable) views of the blob."""
    if len(msg) < 3:
        return msg[1]
    blob = msg[2]
    items = []
    for item in msg[1]:
        if isinstance(item, tuple):
            t_s, index, shape, offset = item
            n = int(np.prod(shape))
            items.append(FrameSample(t_s, index, np.frombuffer(blob, np.uint8, n, offset).reshape(shape)))
        else:
            items.append(item)
    return items


def serve_simulation(conn, body: Callable[[], None]) -> None:
    """Run a simulator process's ``body`` (which sends its messages through ``conn``), then close the pipe.

    The other end going away (or Ctrl-C) ends it quietly: there is nobody to report to. Any other
    exception is sent as ``("error", text)``, for the measuring process to report as the walk's.
    """
    try:
        body()
    except (BrokenPipeError, EOFError, KeyboardInterrupt):
        return
    except Exception as exc:
        try:
            conn.send(("error", f"{type(exc).__name__}: {exc}"))
        except OSError:
            pass
    finally:
        conn.close()


def scratch_bytes(duration_s: float, width: int, height: int, fps: float) -> int:
    """Estimated size of a recorded walk [B]: its colour frames plus the IMU samples."""
    return int(duration_s * (fps * width * height * 3 + IMU_BYTES_PER_S))


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:  # exists, but not ours to signal
        return True
    return True


def remove_stale_scratch(root: str | None = None) -> list[str]:
    """Remove the scratch folders in ``root`` (default: the temporary directory) whose process is gone; their paths."""
    root = root or tempfile.gettempdir()
    removed = []
    for name in sorted(os.listdir(root)):
        pid = name[len(SCRATCH_PREFIX):].split("-", 1)[0]
        path = os.path.join(root, name)
        if name.startswith(SCRATCH_PREFIX) and pid.isdigit() and not _alive(int(pid)) and os.path.isdir(path):
            shutil.rmtree(path, ignore_errors=True)
            removed.append(path)
    return removed


def _check_space(folder: str, need_b: int) -> None:
    free_b = shutil.disk_usage(folder).free
    if free_b < SCRATCH_MARGIN * need_b:
        raise RuntimeError(f"the walk is recorded to a scratch file of ~{need_b / 1e9:.1f} GB in {folder}, "
                           f"which has {free_b / 1e9:.1f} GB free: point TMPDIR at a disk with more room")


def record_walk(make_simulation: Callable[[], object], path: str, conn, every_s: float = 60.0) -> None:
    """Simulator process: render the walk of ``make_simulation()`` into the scratch file ``path``.

    The file holds pickled messages: ``("meta", camera, duration_s, distance_m)``, one
    ``("items", ...)`` per ``CHUNK_S`` (:func:`pack`), and ``("end", simulator CPU [s])``. Through
    ``conn`` go ``("recorded", walk time [s])`` every ``every_s`` of walk, then ``("done",)``, or
    ``("error", text)`` (:func:`serve_simulation`).
    """
    from runtime.evaluation.bench_machine import limit_threads_here

    limit_threads_here()

    def body() -> None:
        sim = make_simulation()
        cam = sim.camera
        with open(path, "wb") as f:
            pickle.dump(("meta", cam, sim.duration_s, sim.distance_m), f, protocol=pickle.HIGHEST_PROTOCOL)
            next_report = every_s
            for chunk in _chunks(sim.stream(), CHUNK_S):
                pickle.dump(pack(chunk), f, protocol=pickle.HIGHEST_PROTOCOL)
                if chunk and chunk[-1].t_s >= next_report:
                    conn.send(("recorded", next_report))
                    next_report += every_s
            pickle.dump(("end", time.process_time()), f, protocol=pickle.HIGHEST_PROTOCOL)
            f.flush()
            os.fsync(f.fileno())  # written back now, not by the kernel while the replay is timed
        conn.send(("done",))

    serve_simulation(conn, body)


class RecordedWalk:
    """A walk recorded by a simulator process into a scratch file, to be replayed; a context manager.

    ``with RecordedWalk(make_simulation, progress) as walk:`` starts the simulator process, waits
    for it to finish the recording (passing its progress on) and reads the file's meta
    (``camera``, ``duration_s``, ``distance_m``); :meth:`messages` then replays it. Leaving the
    block removes the scratch folder, whatever happened.

    Args:
        make_simulation: importable zero-argument callable (it is pickled into the simulator
            process; e.g. a ``functools.partial`` of a module function) returning a simulation
            with ``camera``, ``duration_s``, ``distance_m`` and ``stream()``.
        progress: called with a message every minute of walk recorded.
        need_bytes: the recording's estimated size (:func:`scratch_bytes`), checked against the
            scratch disk's free space before the simulator starts (None: not checked).
    """

    def __init__(self, make_simulation: Callable[[], object], progress: Callable[[str], None] | None = None,
                 need_bytes: int | None = None) -> None:
        self._make = make_simulation
        self._progress = progress
        self._need_bytes = need_bytes
        self._folder: str | None = None
        self._file = None
        self._start = 0  # [B] where the messages after the meta begin
        self.camera = None
        self.duration_s = math.nan
        self.distance_m = math.nan
        self.record_wall_s = math.nan

    @property
    def path(self) -> str:
        """The scratch file."""
        if self._folder is None:
            raise RuntimeError("RecordedWalk: not entered")
        return os.path.join(self._folder, "walk.pickle")

    def __enter__(self) -> Self:
        remove_stale_scratch()
        self._folder = tempfile.mkdtemp(prefix=f"{SCRATCH_PREFIX}{os.getpid()}-")
        try:
            if self._need_bytes is not None:
                _check_space(self._folder, self._need_bytes)
            self._record()
            self._file = open(self.path, "rb")
            kind, self.camera, self.duration_s, self.distance_m = pickle.load(self._file)
            self._start = self._file.tell()
            if kind != "meta":
                raise RuntimeError(f"recorded walk {self.path}: starts with {kind!r}, not its meta")
        except BaseException:
            self.__exit__(None, None, None)
            raise
        return self

    def _record(self) -> None:
        import multiprocessing as mp

        wall0 = time.perf_counter()
        ctx = mp.get_context("spawn")
        recv, send = ctx.Pipe(duplex=False)
        proc = ctx.Process(target=record_walk, args=(self._make, self.path, send), daemon=True)
        proc.start()
        send.close()
        try:
            while True:
                try:
                    msg = recv.recv()
                except EOFError:
                    raise RuntimeError(f"simulator: ended without finishing the recording "
                                       f"(exit code {proc.exitcode})") from None
                if msg[0] == "done":
                    break
                if msg[0] == "error":
                    raise RuntimeError(f"simulator: {msg[1]}")
                if self._progress is not None:
                    self._progress(f"recorded {msg[1] / 60:.0f} min of walk")
        finally:
            recv.close()
            proc.join(timeout=10.0)
            if proc.is_alive():
                proc.kill()
        self.record_wall_s = time.perf_counter() - wall0

    def messages(self) -> Iterator[tuple]:
        """The recorded messages after the meta: ``("items", ...)`` per chunk, then ``("end", simulator CPU [s])``.

        Each call replays the recording from its start (one replay at a time).

        Raises:
            RuntimeError: the file ends before its ``"end"`` message (truncated: disk full, killed).
        """
        if self._file is None:
            raise RuntimeError("RecordedWalk: not entered")
        self._file.seek(self._start)
        dropped = 0
        while True:
            try:
                msg = pickle.load(self._file)
            except EOFError:
                raise RuntimeError(f"recorded walk {self.path}: ends before its 'end' message (truncated)") from None
            pos = self._file.tell()
            if pos - dropped >= DROP_CACHE_BYTES and hasattr(os, "posix_fadvise"):
                os.posix_fadvise(self._file.fileno(), 0, pos, os.POSIX_FADV_DONTNEED)  # read once: not kept cached
                dropped = pos
            yield msg
            if msg[0] == "end":
                return

    def __exit__(self, *exc) -> None:
        if self._file is not None:
            self._file.close()
            self._file = None
        if self._folder is not None:
            shutil.rmtree(self._folder, ignore_errors=True)
            self._folder = None
