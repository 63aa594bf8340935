"""Where the walks run: worker threads in the server process, or worker processes (one GIL each).

A session never touches its :class:`~runtime.serve.walk.Walk` directly: it calls
:meth:`Walks.create`, :meth:`Walks.feed` and :meth:`Walks.call` with its token, and gets plain
values back (events, the state snapshot, the recording's path). Two implementations:

* :class:`ThreadWalks` (``processes=0``): a thread pool in this process. Simple and what the tests
  use, but every navigator shares the server's GIL with the event loop: one core at most.
* :class:`ProcessWalks` (``processes=K``): K worker processes (:class:`_Worker`: a pipe the event
  loop reads itself), each with the venues loaded once and its own walks; a session stays in the
  process it started in (the least loaded), so its items are fed in order by one process. Feeds
  are batched per process: while a process works, the feeds of its sessions that arrive meanwhile
  wait and go together in its next request (one pickle and one round trip for many sessions when
  the server is busy, none waits when it is not). Items cross as plain tuples (a frame is its
  JPEG, ~10 kB; a frozen dataclass pickles about 10x slower than a tuple), answers as tuples too.

Both run the same functions (:func:`_create`, :func:`_feed`, :func:`_call`) on a store of walks.
"""

from __future__ import annotations

import asyncio
import multiprocessing
import os
from collections import deque
from concurrent.futures import Executor, ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from runtime.camera import CameraModel
from runtime.serve.timing import PendingFrame
from runtime.serve.venues import ServedVenue, load_served
from runtime.serve.walk import Walk
from runtime.values import ImuSample, PressureSample

__all__ = ["Walks", "ThreadWalks", "ProcessWalks", "FedResult", "make_walks"]

_CALLS = ("repeat", "change_destination", "where_text", "close", "abort")


@dataclass
class FedResult:
    """What a feed gives back across a process boundary."""

    events: list
    frame_arrivals_s: list[float]
    frames_bad: int
    snapshot: dict[str, Any]


class _Store:
    """The walks of one process (or one ThreadWalks) by session token."""

    def __init__(self, venues: dict[str, ServedVenue]) -> None:
        self.venues = venues
        self.walks: dict[str, Walk] = {}


_STORE: _Store | None = None  # a worker process's store (set by its initializer)


def _init_process(venue_paths: list[str]) -> None:
    global _STORE
    for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "OPENCV_FOR_THREADS_NUM"):
        os.environ.setdefault(var, "1")
    import cv2

    cv2.setNumThreads(1)
    import runtime.fusion.pipeline  # noqa: F401  (imported before the first visitor waits for it)

    _STORE = _Store(load_served(venue_paths))


def _create(store: _Store | None, token: str, venue_id: str, destination: str, start: str | None,
            camera: CameraModel, record_to: Path | None, device: str, extra: dict,
            language: str | None = None, profile: str = "shortest") -> dict[str, Any]:
    store = store or _STORE
    walk = Walk(store.venues[venue_id], destination, start, camera, record_to, device, extra, language, profile)
    store.walks[token] = walk
    return walk.snapshot


def _feed(store: _Store | None, token: str, items: list) -> FedResult:
    walk = (store or _STORE).walks[token]
    fed = walk.feed(items)
    return FedResult(fed.events, fed.frame_arrivals_s, fed.frames_bad, walk.snapshot)


def _wire(items: list) -> list[tuple]:
    """Items as tuples for the trip to a worker process: IMU (t_s, ax, ay, az, gx, gy, gz), a frame
    (t_s, jpeg, arrived_s), a barometer reading (t_s, hpa). The serve path has no magnetometer."""
    return [(i.t_s, i.data, i.arrived_s) if type(i) is PendingFrame else (i.t_s, i.hpa) if type(i) is PressureSample
            else (i.t_s, i.ax, i.ay, i.az, i.gx, i.gy, i.gz) for i in items]


def _unwire(rows: list[tuple]) -> list:
    return [PendingFrame(*r) if len(r) == 3 else PressureSample(*r) if len(r) == 2 else ImuSample(*r) for r in rows]


def _feed_many(store: _Store | None, batch: list[tuple[str, list[tuple]]]) -> list[tuple]:
    """Feed several walks of this process: per walk ``(events, arrivals, bad, snapshot)`` or the
    exception it raised (one failing walk does not fail the others of the batch)."""
    out: list[tuple] = []
    for token, rows in batch:
        try:
            r = _feed(store, token, _unwire(rows))
            out.append((r.events, r.frame_arrivals_s, r.frames_bad, r.snapshot))
        except Exception as exc:  # noqa: BLE001  (handed to that session: it ends with 'internal')
            out.append(exc)
    return out


def _call(store: _Store | None, token: str, name: str, args: tuple) -> tuple[Any, dict[str, Any]]:
    store = store or _STORE
    walk = store.walks[token]
    out = getattr(walk, name)(*args)
    if name in ("close", "abort"):
        del store.walks[token]
    return out, walk.snapshot


class Walks:
    """The interface a session uses (see the module docstring)."""

    def _where(self, token: str) -> tuple[Executor, _Store | None]:
        raise NotImplementedError

    async def create(self, token: str, venue_id: str, destination: str, start: str | None, camera: CameraModel,
                     record_to: Path | None, device: str, extra: dict, language: str | None = None,
                     profile: str = "shortest") -> dict[str, Any]:
        ex, store = self._assign(token)
        return await asyncio.get_running_loop().run_in_executor(
            ex, _create, store, token, venue_id, destination, start, camera, record_to, device, extra, language,
            profile)

    async def feed(self, token: str, items: list) -> FedResult:
        ex, store = self._where(token)
        return await asyncio.get_running_loop().run_in_executor(ex, _feed, store, token, items)

    async def call(self, token: str, name: str, *args: Any) -> tuple[Any, dict[str, Any]]:
        """``Walk.<name>(*args)`` (repeat, change_destination, where_text, close, abort) and the snapshot after."""
        if name not in _CALLS:
            raise ValueError(f"not a walk call: {name}")
        ex, store = self._where(token)
        try:
            return await asyncio.get_running_loop().run_in_executor(ex, _call, store, token, name, args)
        finally:
            if name in ("close", "abort"):
                self._release(token)

    def _assign(self, token: str) -> tuple[Executor, _Store | None]:
        raise NotImplementedError

    def _release(self, token: str) -> None:
        pass

    def warm_up(self) -> None:
        """Start the workers and their imports now, not when the first visitor comes."""

    def shutdown(self) -> None:
        raise NotImplementedError


class ThreadWalks(Walks):
    """Walks on a thread pool of this process."""

    def __init__(self, venues: dict[str, ServedVenue], threads: int) -> None:
        self.pool = ThreadPoolExecutor(threads, thread_name_prefix="walk")
        self.store = _Store(venues)

    def _assign(self, token: str) -> tuple[Executor, _Store]:
        return self.pool, self.store

    _where = _assign

    def warm_up(self) -> None:
        self.pool.submit(_warm_up)

    def shutdown(self) -> None:
        self.pool.shutdown(wait=True)


IN_FLIGHT = 2  # [requests] sent to a process at most: one it works on, one queued (it never idles between them)
QUEUED_MAX_BYTES = 96 * 1024  # [bytes] of frames a queued request may carry (a socket pair buffers ~180 kB)

_FUNCS = {"create": _create, "feed_many": _feed_many, "call": _call}


def _worker_main(conn, venue_paths: list[str]) -> None:
    """A navigator process: requests ``(name, args)`` in, ``(ok, value)`` out, in order, until EOF or exit."""
    import pickle

    _init_process(venue_paths)
    while True:
        try:
            req = conn.recv()
        except (EOFError, OSError):
            return
        if req is None:
            return
        name, args = req
        try:
            out = (True, _FUNCS[name](None, *args))
        except Exception as exc:  # noqa: BLE001  (handed to the caller)
            out = (False, exc)
        try:
            conn.send(out)
        except (pickle.PicklingError, TypeError, AttributeError):  # an answer that does not pickle
            conn.send((False, RuntimeError(f"{name}: {out[1]!r}"[:500])))
        except (BrokenPipeError, OSError):
            return


class _Worker:
    """One navigator process and its pipe, read by the event loop itself (no executor threads: a
    ProcessPoolExecutor round trip cost ~400 us of the server's CPU, this ~70 us, measured on the
    loaded 2-core machine). Answers come back in the order of the requests.

    Feeds are batched: while the process has IN_FLIGHT requests, the feeds of its sessions wait,
    and go together in one request when it answers (one pickle and one round trip for many
    sessions when the server is busy, no wait when it is not). A request queued behind the one the
    process works on carries at most QUEUED_MAX_BYTES of frames, so that its write never blocks the
    event loop on a full socket; a bigger batch waits until the process reads. Other requests
    (create, a control, close) are small and go at once.
    """

    def __init__(self, venue_paths: list[str]) -> None:
        ctx = multiprocessing.get_context("spawn")  # not fork: the server has threads and an event loop
        self.conn, child = ctx.Pipe(duplex=True)
        self.proc = ctx.Process(target=_worker_main, args=(child, venue_paths), daemon=True, name="arianna-walks")
        self.proc.start()
        child.close()
        self.waiting: deque[tuple[asyncio.Future | None, list | None]] = deque()  # (future, or the batch's)
        self.pending: list[tuple[str, list[tuple], asyncio.Future]] = []
        self.pending_bytes = 0
        self.broken = False
        self._loop: asyncio.AbstractEventLoop | None = None
        self.calls = 0

    def _reader(self) -> None:
        if self._loop is None:
            self._loop = asyncio.get_running_loop()
            self._loop.add_reader(self.conn.fileno(), self._readable)

    def request(self, name: str, *args: Any) -> asyncio.Future:
        """Send one request; the future of its answer."""
        self._reader()
        fut = self._loop.create_future()
        self._send((name, args), fut, None)
        return fut

    def feed(self, token: str, items: list) -> asyncio.Future:
        self._reader()
        fut = self._loop.create_future()
        rows = _wire(items)
        self.pending.append((token, rows, fut))
        self.pending_bytes += sum(len(r[1]) for r in rows if len(r) == 3)
        self._maybe_flush()
        return fut

    def _maybe_flush(self) -> None:
        """Send what waits when the process reads now (nothing waiting), or as the one request queued
        behind the one it works on when it fits the socket's buffer (the write cannot block)."""
        if self.pending and (not self.waiting or (len(self.waiting) < IN_FLIGHT
                                                  and self.pending_bytes <= QUEUED_MAX_BYTES)):
            batch, self.pending, self.pending_bytes = self.pending, [], 0
            self._send(("feed_many", ([(t, rows) for t, rows, _ in batch],)), None, batch)

    def _send(self, req: tuple, fut: asyncio.Future | None, batch: list | None) -> None:
        if self.broken:
            self._fail(fut, batch, RuntimeError("the navigator process is gone"))
            return
        try:
            self.conn.send(req)
        except (OSError, ValueError) as exc:  # its process died
            self._fail(fut, batch, exc)
            self._break()
            return
        self.calls += 1
        self.waiting.append((fut, batch))

    @staticmethod
    def _fail(fut, batch, exc: BaseException) -> None:
        for f in ([fut] if fut is not None else []) + [f for *_, f in batch or ()]:
            if not f.done():
                f.set_exception(exc)

    def _readable(self) -> None:
        try:
            ok, value = self.conn.recv()
        except (EOFError, OSError):
            self._break()
            return
        fut, batch = self.waiting.popleft()
        if batch is not None:
            results = value if ok else [value] * len(batch)
            for (_, _, f), r in zip(batch, results):
                if f.done():
                    continue
                if isinstance(r, BaseException):
                    f.set_exception(r)
                else:
                    f.set_result(FedResult(*r))
        elif not fut.done():
            fut.set_result(value) if ok else fut.set_exception(value)
        self._maybe_flush()

    def _break(self) -> None:
        """The process died (killed, out of memory): every request waiting fails."""
        if self.broken:
            return
        self.broken = True
        if self._loop is not None:
            self._loop.remove_reader(self.conn.fileno())
        err = RuntimeError("the navigator process is gone")
        while self.waiting:
            self._fail(*self.waiting.popleft(), err)
        pending, self.pending, self.pending_bytes = self.pending, [], 0
        self._fail(None, pending, err)

    def alive(self) -> bool:
        return not self.broken and self.proc.is_alive()

    def stop(self, timeout_s: float = 30.0) -> None:
        """Ask the process to end (after what it was asked before) and wait for it (any thread)."""
        try:
            self.conn.send(None)
        except (OSError, ValueError):
            pass
        self.proc.join(timeout_s)
        if self.proc.is_alive():
            self.proc.kill()
            self.proc.join(5.0)


class ProcessWalks(Walks):
    """Walks in worker processes; a session stays in the process it was created in."""

    def __init__(self, venues: dict[str, ServedVenue], processes: int) -> None:
        self._paths = [str(v.path) for v in venues.values()]
        self.workers = [_Worker(self._paths) for _ in range(processes)]
        self.load = [0] * processes
        self.home: dict[str, int] = {}

    async def create(self, token: str, venue_id: str, destination: str, start: str | None, camera: CameraModel,
                     record_to: Path | None, device: str, extra: dict, language: str | None = None,
                     profile: str = "shortest") -> dict[str, Any]:
        k = min(range(len(self.workers)), key=self.load.__getitem__)
        if not self.workers[k].alive():
            self._restart(k)
        self.load[k] += 1
        self.home[token] = k
        return await self.workers[k].request("create", token, venue_id, destination, start, camera, record_to,
                                             device, extra, language, profile)

    async def feed(self, token: str, items: list) -> FedResult:
        return await self._worker(token).feed(token, items)

    async def call(self, token: str, name: str, *args: Any) -> tuple[Any, dict[str, Any]]:
        if name not in _CALLS:
            raise ValueError(f"not a walk call: {name}")
        try:
            return await self._worker(token).request("call", token, name, args)
        finally:
            if name in ("close", "abort"):
                self._release(token)

    def _worker(self, token: str) -> _Worker:
        k = self.home.get(token, -1)
        if k < 0:
            raise RuntimeError("this walk was lost with its navigator process")
        w = self.workers[k]
        if not w.alive():  # its process died (killed, out of memory): its walks are lost,
            self._restart(k)  # the next walks get a new process
            raise RuntimeError("this walk was lost with its navigator process")
        return w

    def _restart(self, k: int) -> None:
        old = self.workers[k]
        old._break()
        self.workers[k] = _Worker(self._paths)
        for token in [t for t, h in self.home.items() if h == k]:
            self.home[token] = -1  # such a session's next call fails: it ends with 'internal'
        self.load[k] = 0
        old.proc.join(0.0)

    def _release(self, token: str) -> None:
        k = self.home.pop(token, None)
        if k is not None and k >= 0:
            self.load[k] -= 1

    def warm_up(self) -> None:
        """The processes start (and load the venues and the tracker) when made: nothing to wait for."""

    def shutdown(self) -> None:
        for w in self.workers:
            w.stop()


def make_walks(venues: dict[str, ServedVenue], *, processes: int = 0, threads: int | None = None) -> Walks:
    """ProcessWalks with ``processes`` > 0, else ThreadWalks with ``threads`` (default min(4, CPUs))."""
    if processes > 0:
        return ProcessWalks(venues, processes)
    return ThreadWalks(venues, threads or min(4, os.cpu_count() or 1))


def _warm_up() -> None:
    import cv2  # noqa: F401

    import runtime.fusion.pipeline  # noqa: F401
