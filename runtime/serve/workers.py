"""Where the walks run: worker threads in the server process, or worker processes (one GIL each).

A session never touches its :class:`~runtime.serve.walk.Walk` directly: it calls
:meth:`Walks.create`, :meth:`Walks.feed` and :meth:`Walks.call` with its token, and gets plain
values back (events, the state snapshot, the recording's path). Two implementations:

* :class:`ThreadWalks` (``processes=0``): a thread pool in this process. Simple and what the tests
  use, but every navigator shares the server's GIL with the event loop: one core at most.
* :class:`ProcessWalks` (``processes=K``): K worker processes, each with the venues loaded once
  and its own walks; a session stays in the process it started in (the least loaded), so its items
  are fed in order by one process. Feeds are batched per process: while a process has
  ``IN_FLIGHT`` calls (one working, one queued there), the feeds of its sessions that arrive
  meanwhile wait and go together in the next call (one pickle and one round trip for many
  sessions when the server is busy, none waits when it is not). Items cross as plain tuples (a frame is its JPEG, ~10 kB; a frozen dataclass
  pickles about 10x slower than a tuple), answers as tuples too.

Both run the same functions (:func:`_create`, :func:`_feed`, :func:`_call`) on a store of walks.
"""

from __future__ import annotations

import asyncio
import multiprocessing
import os
from concurrent.futures import Executor, ProcessPoolExecutor, ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from runtime.camera import CameraModel
from runtime.serve.timing import PendingFrame
from runtime.serve.venues import ServedVenue, load_served
from runtime.serve.walk import Walk
from runtime.values import ImuSample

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
            camera: CameraModel, record_to: Path | None, device: str, extra: dict) -> dict[str, Any]:
    store = store or _STORE
    walk = Walk(store.venues[venue_id], destination, start, camera, record_to, device, extra)
    store.walks[token] = walk
    return walk.snapshot


def _feed(store: _Store | None, token: str, items: list) -> FedResult:
    walk = (store or _STORE).walks[token]
    fed = walk.feed(items)
    return FedResult(fed.events, fed.frame_arrivals_s, fed.frames_bad, walk.snapshot)


def _wire(items: list) -> list[tuple]:
    """Items as tuples for the trip to a worker process: IMU (t_s, ax, ay, az, gx, gy, gz), a frame
    (t_s, jpeg, arrived_s). The serve path has no magnetometer."""
    return [(i.t_s, i.data, i.arrived_s) if type(i) is PendingFrame else (i.t_s, i.ax, i.ay, i.az, i.gx, i.gy, i.gz)
            for i in items]


def _unwire(rows: list[tuple]) -> list:
    return [PendingFrame(*r) if len(r) == 3 else ImuSample(*r) for r in rows]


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
                     record_to: Path | None, device: str, extra: dict) -> dict[str, Any]:
        ex, store = self._assign(token)
        return await asyncio.get_running_loop().run_in_executor(
            ex, _create, store, token, venue_id, destination, start, camera, record_to, device, extra)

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


IN_FLIGHT = 2  # [calls] sent to one worker process at most; the next waits there while one runs (no idle gap)


class _Batcher:
    """The feeds waiting for one worker process: at most IN_FLIGHT calls sent, the others go together next."""

    def __init__(self, ex: ProcessPoolExecutor) -> None:
        self.ex = ex
        self.pending: list[tuple[str, list[tuple], asyncio.Future]] = []
        self.busy = 0
        self.calls = 0
        self.fed = 0

    def feed(self, token: str, items: list) -> asyncio.Future:
        fut = asyncio.get_running_loop().create_future()
        self.pending.append((token, _wire(items), fut))
        if self.busy < IN_FLIGHT:
            self._send()
        return fut

    def _send(self) -> None:
        batch, self.pending = self.pending, []
        self.busy += 1
        self.calls += 1
        self.fed += len(batch)
        loop = asyncio.get_running_loop()
        try:
            cf = self.ex.submit(_feed_many, None, [(t, rows) for t, rows, _ in batch])
        except Exception as exc:  # a broken pool (its process died)
            self.busy -= 1
            for *_, fut in batch:
                if not fut.done():
                    fut.set_exception(exc)
            return
        cf.add_done_callback(lambda f: loop.call_soon_threadsafe(self._done, batch, f))

    def _done(self, batch: list, cf) -> None:
        self.busy -= 1
        try:
            results = cf.result()
        except BaseException as exc:  # noqa: BLE001  (the process died: every walk of the batch fails)
            results = [exc] * len(batch)
        for (_, _, fut), r in zip(batch, results):
            if fut.done():
                continue
            if isinstance(r, BaseException):
                fut.set_exception(r)
            else:
                fut.set_result(FedResult(*r))
        if self.pending and self.busy < IN_FLIGHT:
            self._send()


class ProcessWalks(Walks):
    """Walks in worker processes; a session stays in the process it was created in."""

    def __init__(self, venues: dict[str, ServedVenue], processes: int) -> None:
        paths = self._paths = [str(v.path) for v in venues.values()]
        spawn = multiprocessing.get_context("spawn")  # not fork: the server has threads and an event loop
        self.execs = [ProcessPoolExecutor(1, mp_context=spawn, initializer=_init_process, initargs=(paths,))
                      for _ in range(processes)]
        self.batchers = [_Batcher(ex) for ex in self.execs]
        self.load = [0] * processes
        self.home: dict[str, int] = {}

    async def feed(self, token: str, items: list) -> FedResult:
        self._where(token)  # (replaces a dead process)
        return await self.batchers[self.home[token]].feed(token, items)

    def _assign(self, token: str) -> tuple[Executor, None]:
        k = min(range(len(self.execs)), key=self.load.__getitem__)
        self.load[k] += 1
        self.home[token] = k
        return self.execs[k], None

    def _where(self, token: str) -> tuple[Executor, None]:
        k = self.home[token]
        if k < 0:
            raise RuntimeError("this walk was lost with its navigator process")
        ex = self.execs[k]
        if getattr(ex, "_broken", False):  # its process died (killed, out of memory): its walks are lost,
            self._restart(k)                # the next walks get a new process
            raise RuntimeError("this walk was lost with its navigator process")
        return ex, None

    def _restart(self, k: int) -> None:
        old, paths = self.execs[k], self._paths
        spawn = multiprocessing.get_context("spawn")
        self.execs[k] = ProcessPoolExecutor(1, mp_context=spawn, initializer=_init_process, initargs=(paths,))
        self.batchers[k] = _Batcher(self.execs[k])
        for token in [t for t, h in self.home.items() if h == k]:
            self.home[token] = -1  # such a session's next call fails: it ends with 'internal'
        self.load[k] = 0
        old.shutdown(wait=False, cancel_futures=True)

    def _release(self, token: str) -> None:
        k = self.home.pop(token, None)
        if k is not None and k >= 0:
            self.load[k] -= 1

    def warm_up(self) -> None:
        for ex in self.execs:
            ex.submit(os.getpid)  # starts the process (its initializer loads the venues and the tracker)

    def shutdown(self) -> None:
        for ex in self.execs:
            ex.shutdown(wait=True)


def make_walks(venues: dict[str, ServedVenue], *, processes: int = 0, threads: int | None = None) -> Walks:
    """ProcessWalks with ``processes`` > 0, else ThreadWalks with ``threads`` (default min(4, CPUs))."""
    if processes > 0:
        return ProcessWalks(venues, processes)
    return ThreadWalks(venues, threads or min(4, os.cpu_count() or 1))


def _warm_up() -> None:
    import cv2  # noqa: F401

    import runtime.fusion.pipeline  # noqa: F401
