"""What venue size costs: load, validate, route, graph build, map matcher, per-update matching, memory.

For each size (a synthetic campus of :mod:`runtime.evaluation.campus`, or the bundled demo museum
as the small reference), one fresh one-thread process writes the venue to a temporary folder and
measures, in this order and each once unless said, in CPU time of its one thread (on a machine
shared with other work, wall time would count their load too):

* load: ``read_venue`` (YAML parse and build) [s]; validate: ``validate_venue`` [s] (what the first
  command after an edit pays); validate, cached: the same from the validation cache, as every later
  command gets it (``checkcache.cached_problems`` on a hit: hash of the file, read, replay) [s];
* graph: ``VenueGraph(venue)`` [s]; route: the median of ``ROUTES`` ``graph.route`` queries between
  seeded far-apart places [s];
* nearest / candidates: median per call over the walk's poses [us]; candidates per pose: their
  mean number within the 3 m radius (the venue's density near the walk, which sets the per-query
  and per-update costs: not a cost itself, so not judged);
* matcher: ``MapMatcher(graph)`` construction [s]; update p50 / p99: per ``MapMatcher.update`` call
  over ``WALKS`` seeded walks of 60-200 m (poses at 10 Hz) [us];
* memory: the process's peak RSS at the end [MB] (the interpreter and imports included);
* per 1 000 edges: load, validate (in full and cached), graph build, route and matcher build
  divided by the number of edges, times 1 000 [s]. These stages are linear in the venue (each reads,
  checks, builds or, for a route between far-apart places of a venue this small, searches every
  tape), so a venue 70 times the museum's can only be compared with it per edge; the per-query
  figures (nearest, candidates, update) are compared as they are.

Each figure is sent to the parent as it is measured; a size whose process runs past its time limit
is stopped and the figures not reached are reported as missing, with the stage it was in. The
growth order of a figure is the least-squares slope of log(figure) against log(edges) over the
campus sizes measured (1 = linear; 0 = constant).
"""

from __future__ import annotations

import math
import multiprocessing as mp
import os
import queue
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

__all__ = ["FIGURES", "PER_EDGE", "VenueCost", "measure_sizes", "growth_order", "measure_one"]

ROUTES = 5
WALKS = 3
DEMO = "demo"  # the size name of the bundled demo museum
#: figure name -> (label, unit)
FIGURES = {
    "load_s": ("load", "s"), "validate_s": ("validate", "s"), "validate_cached_s": ("validate, cached", "s"),
    "graph_s": ("graph build", "s"),
    "route_s": ("route", "s"), "nearest_us": ("nearest", "us"), "candidates_us": ("candidates", "us"),
    "cands_mean": ("candidates per pose", "-"), "matcher_s": ("matcher build", "s"), "update_p50_us": ("update p50", "us"), "update_p99_us": ("update p99", "us"),
    "peak_rss_mb": ("memory", "MB"),
}
#: stages linear in the venue: their figures per 1 000 edges are added as ``<name>_per_ke``
PER_EDGE = ("load_s", "validate_s", "validate_cached_s", "graph_s", "route_s", "matcher_s")
FIGURES.update({f"{name}_per_ke": (f"{FIGURES[name][0]} per 1 000 e", FIGURES[name][1]) for name in PER_EDGE})


@dataclass
class VenueCost:
    """The figures of one venue size (missing ones absent); ``stopped`` names the stage a time limit ended."""

    size: str
    edges: int = 0
    figures: dict[str, float] = field(default_factory=dict)
    matched: list[str] = field(default_factory=list)
    stopped: str = ""
    error: str = ""


def _venue_text(size: str) -> tuple[str, str]:
    """(venue.yaml text, id) of a size name."""
    if size == DEMO:
        from runtime.venue.loader import find_venue

        path = find_venue("demo-museum")
        return path.read_text(encoding="utf-8"), "demo-museum"
    from runtime.evaluation.campus import campus_venue, campus_yaml

    v = campus_venue(int(size))
    return campus_yaml(v), v.id


def _timed(fn, *args):
    """(result, CPU time of this thread [s]): on a shared machine wall time counts the other
    processes' load too (the bench pins one thread, so this is the work done)."""
    t0 = time.thread_time()
    out = fn(*args)
    return out, time.thread_time() - t0


def _percentile(values: list[float], q: float) -> float:
    import numpy as np

    return float(np.percentile(np.asarray(values), q)) if values else math.nan


def measure_one(size: str, folder: str, send) -> None:
    """Measure one size in this process, calling ``send(name, value)`` for every figure."""
    from runtime.evaluation.bench_machine import peak_rss_mb
    from runtime.evaluation.campus import campus_walk
    from runtime.mapmatch.hmm import MapMatcher
    from runtime.venue.graph import VenueGraph
    from runtime.venue.checkcache import cached_problems
    from runtime.venue.loader import read_venue
    from runtime.venue.validate import validate_venue

    edges = 0  # (set once the venue is loaded)
    report = send

    def send(name, value):  # the figure, and a linear stage's also per 1 000 edges
        report(name, value)
        if name in PER_EDGE and edges > 0:
            report(f"{name}_per_ke", value * 1000.0 / edges)

    text, _ = _venue_text(size)
    path = Path(folder) / "venue.yaml"
    path.write_text(text, encoding="utf-8")
    send("stage", "load")
    (venue, problems), t = _timed(read_venue, path)
    if venue is None:
        raise RuntimeError(f"the {size} venue does not load: {problems[:3]}")
    edges = len(venue.edges)
    send("edges", edges)
    send("load_s", t)
    send("stage", "validate")
    problems, t = _timed(validate_venue, venue)
    errors = [p for p in problems if p.severity == "error"]
    if errors:
        raise RuntimeError(f"the {size} venue has {len(errors)} errors, first {errors[0]}")
    send("validate_s", t)
    send("stage", "validate, cached")
    os.environ["ARIANNA_CACHE_DIR"] = str(Path(folder) / "cache")  # this run's own cache
    data = path.read_bytes()
    cached_problems(venue, data)  # the first command: validates in full and stores
    cached, t = _timed(cached_problems, venue, data)
    if cached != problems:
        raise RuntimeError(f"the {size} venue's cached validation differs from the full one")
    send("validate_cached_s", t)
    send("stage", "graph build")
    graph, t = _timed(VenueGraph, venue)
    send("graph_s", t)
    send("stage", "route")
    walks, times = [], []
    for seed in range(max(ROUTES, WALKS)):
        route, poses = campus_walk(graph, seed)
        times.append(_timed(graph.route, route.start, route.goal)[1])
        walks.append(poses)
    send("route_s", _percentile(times, 50))
    _point_queries(graph, [p for w in walks for p in w[::5]], send)
    send("stage", "matcher build")
    matcher, t = _timed(MapMatcher, graph)
    send("matcher_s", t)
    send("stage", "update")
    updates, matched = _updates(graph, matcher, walks[:WALKS])
    send("update_p50_us", _percentile(updates, 50))
    send("update_p99_us", _percentile(updates, 99))
    send("matched", matched)
    send("peak_rss_mb", peak_rss_mb())


def _point_queries(graph, poses, send) -> None:
    per = {"nearest_us": [], "candidates_us": []}
    counts = []
    for p in poses:
        t0 = time.thread_time_ns()
        graph.nearest(p.x_m, p.y_m)
        t1 = time.thread_time_ns()
        found = graph.candidates(p.x_m, p.y_m, 3.0)
        t2 = time.thread_time_ns()
        per["nearest_us"].append((t1 - t0) / 1e3)
        per["candidates_us"].append((t2 - t1) / 1e3)
        counts.append(len(found))
    for k, v in per.items():
        send(k, _percentile(v, 50))
    send("cands_mean", sum(counts) / len(counts) if counts else math.nan)


def _updates(graph, matcher, walks) -> tuple[list[float], list[str]]:
    """Per-update times [us] over the walks (a fresh matcher state for each) and the edges matched."""
    from runtime.mapmatch.hmm import MapMatcher

    times, matched = [], []
    for k, poses in enumerate(walks):
        if k:  # a new walker (the distances, built once per venue, shared)
            matcher = MapMatcher(graph, distances=matcher.distances)
        for pose in poses:
            t0 = time.thread_time_ns()
            m = matcher.update(pose, tape_visible=True)
            times.append((time.thread_time_ns() - t0) / 1e3)
            matched.append(m.edge_id if m is not None else "")
    return times, matched


def _child(size: str, memory_mb: float, results) -> None:
    import resource

    from runtime.evaluation.bench_machine import limit_threads_here

    limit_threads_here()
    if memory_mb > 0:  # address space: an all-pairs table on a big venue fails with MemoryError, not the machine
        cap = int(memory_mb * 1024 * 1024)
        resource.setrlimit(resource.RLIMIT_AS, (cap, cap))
    try:
        with tempfile.TemporaryDirectory(prefix="arianna-bench-venue-") as folder:
            measure_one(size, folder, lambda name, value: results.put((name, value)))
        results.put(("done", None))
    except BaseException as exc:  # the parent reports it
        results.put(("error", f"{type(exc).__name__}: {exc}"))


def _run_size(size: str, limit_s: float, memory_mb: float, on_progress) -> VenueCost:
    from runtime.evaluation.bench_machine import single_thread_env

    ctx = mp.get_context("spawn")
    results = ctx.Queue()
    saved = {k: os.environ.get(k) for k in single_thread_env()}
    os.environ.update(single_thread_env())
    try:
        proc = ctx.Process(target=_child, args=(size, memory_mb, results), daemon=True)
        proc.start()
    finally:
        for k, v in saved.items():
            os.environ.pop(k, None) if v is None else os.environ.__setitem__(k, v)
    cost, stage, deadline = VenueCost(size), "start", time.monotonic() + limit_s
    try:
        while True:
            try:
                name, value = results.get(timeout=min(max(deadline - time.monotonic(), 0.01), 2.0))
            except queue.Empty:
                if time.monotonic() >= deadline:
                    cost.stopped = f"{stage} (time limit {limit_s:.0f} s)"
                    break
                if not proc.is_alive() and results.empty():
                    cost.error = f"the measuring process died (exit code {proc.exitcode}) in {stage}"
                    break
                continue
            if name == "done":
                break
            if name == "error":
                cost.error = str(value)
                break
            if name == "stage":
                stage = str(value)
                on_progress(f"{size}: {stage}")
            elif name == "edges":
                cost.edges = int(value)
            elif name == "matched":
                cost.matched = list(value)
            else:
                cost.figures[name] = float(value)
    finally:
        if proc.is_alive():
            proc.kill()
        proc.join(timeout=10.0)
    return cost


def measure_sizes(sizes: list[str], limit_s: float, on_progress, on_result=None,
                  memory_mb: float = 0.0) -> list[VenueCost]:
    """Every size, one after the other (each in its own process, ``limit_s`` at most, its address
    space capped at ``memory_mb`` when > 0)."""
    out = []
    for size in sizes:
        cost = _run_size(size, limit_s, memory_mb, on_progress)
        if on_result is not None:
            on_result(cost)
        out.append(cost)
    return out


def growth_order(costs: list[VenueCost], name: str) -> float:
    """Slope of log(figure) on log(edges) over the campus sizes that have the figure (NaN with < 2)."""
    pts = [(math.log(c.edges), math.log(c.figures[name])) for c in costs
           if c.size != DEMO and c.edges > 0 and c.figures.get(name, 0.0) > 0.0]
    if len(pts) < 2:
        return math.nan
    mx = sum(x for x, _ in pts) / len(pts)
    my = sum(y for _, y in pts) / len(pts)
    var = sum((x - mx) ** 2 for x, _ in pts)
    return sum((x - mx) * (y - my) for x, y in pts) / var if var > 0 else math.nan
