"""Many visitors: navigator CPU per session-second, and how many sessions fit on one core in real time.

The demo museum's walk (the bench's walk, :class:`~runtime.evaluation.bench_realtime.WalkSpec`) is
simulated once and held in memory; then, for each N:

* in one process, N navigators (each with its own tracker, matcher and guidance, sharing the venue
  and its graph as a server would) are fed the same items in turn; the CPU time of the feeding
  (``time.process_time``) over N x the walk's duration is the CPU per session-second, and its
  inverse the sessions one core runs in real time. The navigators' events must be identical (they
  share nothing that changes);
* in N processes (fresh ``spawn`` processes, one navigator each, started together), each process's
  CPU in the feeding over the walk's duration; the sessions per core from the mean.

CPU time, not wall time: the machine may be shared, and each figure is the work done.
"""

from __future__ import annotations

import multiprocessing as mp
import time
from dataclasses import dataclass

__all__ = ["SessionCost", "measure_sessions"]


@dataclass(frozen=True)
class SessionCost:
    """One N: CPU per session-second [s/s] and sessions per core, in one process and in N processes."""

    sessions: int
    walk_s: float
    one_process_cpu_per_s: float
    n_processes_cpu_per_s: float
    events_identical: bool
    rss_mb: float

    @property
    def per_core_one_process(self) -> float:
        return 1.0 / self.one_process_cpu_per_s

    @property
    def per_core_n_processes(self) -> float:
        return 1.0 / self.n_processes_cpu_per_s


def _record(duration_s: float, seed: int, path: str) -> None:
    """Simulate the walk once and keep its items in ``path`` (for this process and the others)."""
    import pickle

    from runtime.evaluation.bench_realtime import WalkSpec, _simulation

    spec = WalkSpec(duration_s, seed=seed)
    _, _, sim = _simulation(spec)
    with open(path, "wb") as f:
        pickle.dump((spec, sim.camera, list(sim.stream()), float(duration_s)), f, protocol=pickle.HIGHEST_PROTOCOL)


def _walk(path: str):
    """(spec, venue, graph, camera, items, walk duration [s]) of the recorded walk."""
    import pickle

    from runtime.venue.graph import VenueGraph
    from runtime.venue.loader import find_venue, load_venue

    with open(path, "rb") as f:
        spec, camera, items, walk_s = pickle.load(f)  # (our own scratch file, written just before)
    venue = load_venue(find_venue(spec.venue_id))
    return spec, venue, VenueGraph(venue), camera, items, walk_s


def _feed(navs, items) -> tuple[float, list[list[tuple]]]:
    """CPU seconds feeding every item to every navigator in turn, and each one's events."""
    events: list[list[tuple]] = [[] for _ in navs]
    c0 = time.process_time()
    for item in items:
        for k, nav in enumerate(navs):
            for ev in nav.feed(item):
                events[k].append((round(ev.t_s, 6), ev.kind, ev.text))
    return time.process_time() - c0, events


def _one_process(n: int, path: str) -> tuple[float, bool, float]:
    from runtime.evaluation.bench_machine import peak_rss_mb
    from runtime.evaluation.bench_realtime import _navigator

    spec, venue, graph, camera, items, walk_s = _walk(path)
    navs = [_navigator(venue, graph, spec, camera) for _ in range(n)]
    cpu_s, events = _feed(navs, items)
    return cpu_s / (n * walk_s), all(e == events[0] for e in events), peak_rss_mb()


def _single(path: str, start, results) -> None:
    from runtime.evaluation.bench_machine import limit_threads_here
    from runtime.evaluation.bench_realtime import _navigator

    limit_threads_here()
    spec, venue, graph, camera, items, walk_s = _walk(path)
    nav = _navigator(venue, graph, spec, camera)
    start.wait()  # every process feeds at the same time
    cpu_s, _ = _feed([nav], items)
    results.put(cpu_s / walk_s)


def _n_processes(n: int, path: str) -> float:
    import os

    from runtime.evaluation.bench_machine import single_thread_env

    ctx = mp.get_context("spawn")
    start, results = ctx.Barrier(n), ctx.Queue()
    saved = {k: os.environ.get(k) for k in single_thread_env()}
    os.environ.update(single_thread_env())
    try:
        procs = [ctx.Process(target=_single, args=(path, start, results), daemon=True) for _ in range(n)]
        for p in procs:
            p.start()
    finally:
        for k, v in saved.items():
            os.environ.pop(k, None) if v is None else os.environ.__setitem__(k, v)
    try:
        per = [results.get(timeout=3600.0) for _ in procs]
    finally:
        for p in procs:
            p.join(timeout=10.0)
            if p.is_alive():
                p.kill()
    return sum(per) / len(per)


def measure_sessions(counts: list[int], duration_s: float = 60.0, seed: int = 7, progress=None) -> list[SessionCost]:
    """The figures for every N of ``counts`` (the in-process one in this process)."""
    import os
    import tempfile

    from runtime.evaluation.bench_machine import limit_threads_here

    limit_threads_here()
    out = []
    with tempfile.TemporaryDirectory(prefix="arianna-bench-sessions-") as folder:
        path = os.path.join(folder, "walk.pickle")
        if progress is not None:
            progress(f"simulating the {duration_s:.0f} s walk")
        _record(duration_s, seed, path)
        for n in counts:
            if progress is not None:
                progress(f"{n} sessions in one process")
            one, same, rss = _one_process(n, path)
            if progress is not None:
                progress(f"{n} sessions in {n} processes")
            many = _n_processes(n, path)
            out.append(SessionCost(n, duration_s, one, many, same, rss))
    return out
