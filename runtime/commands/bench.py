"""``arianna bench``: what the runtime costs, on one thread (issue 8).

Prints, with the machine it ran on:

* the paper's Table 1, measured: Gaussian smoothing, Canny, Hough, HSV thresholding, moments, the
  three tape schemes, optical flow, ArUco and QR decoding, EKF predict and update, map matching;
  per call, median and best pass, at 192x144 and 640x480 (:mod:`runtime.evaluation.bench_stages`);
* the runtime's CPU by stage on a short walk, and the mixed tape scheme against the geometric
  scheme on every frame of it;
* the real-time factor and peak memory of the whole navigator on a ten-minute and a one-hour walk
  (``--quick``: one and six minutes), each in a fresh process, the walk recorded first by a
  simulator process and then replayed (:mod:`runtime.evaluation.bench_realtime`); the short walk,
  on which the real-time target is judged, three times (the median replay counts).

Exits 1 when a target is missed: real-time factor >= 100, mixed <= 25 % of geometric, the long
walk's peak memory within 10 % of the short one's, no exception out of ``Navigator.feed`` (the
bench counts such items, prints the first ones and walks on), the colour scheme as run <= 0.15 ms
per frame at 192x144 (issue 18) and the real-time factor >= 200 (issue 23). Each measurement is printed as it
finishes; Ctrl-C stops the walks and prints what they measured so far. Progress goes to stderr.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time

from runtime.errors import UsageError

__all__ = ["add_arguments", "run"]

FULL = {"walks_s": (600.0, 3600.0), "breakdown_s": 120.0, "passes": 7, "replays": 3}
QUICK = {"walks_s": (60.0, 360.0), "breakdown_s": 40.0, "passes": 3, "replays": 3}


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Options of ``arianna bench``."""
    p.add_argument("--quick", action="store_true", help="1- and 6-minute walks instead of 10 and 60, fewer passes")
    p.add_argument("--seed", type=int, default=7, help="seed of the simulated walks (default 7)")
    p.add_argument("--jobs", type=int, default=2, metavar="N",
                   help="measurements run at once, one process each (CPU time and peak memory are per process; "
                        "default 2)")
    p.add_argument("--json", action="store_true", help="JSON lines instead of tables")
    p.add_argument("--qr", metavar="DIR", help="only compare the QR decoders on a folder of photos with NAME.txt "
                   "payloads (e.g. ../shared/data/qr-photos): photos read, wrong, exceptions, median ms")
    p.add_argument("--venue-size", metavar="SIZES", nargs="?", const="demo,1000,10000,50000", default=None,
                   help="instead of the walks: what venue size costs (load, validate, route, graph build, map "
                        "matcher, per-update matching, memory) on synthetic campuses of these numbers of edges, "
                        "comma-separated ('demo' is the bundled museum; default demo,1000,10000,50000)")
    p.add_argument("--serve", metavar="N[,N...]", nargs="?", const="1,10,25,50", default=None,
                   help="instead of the walks: the live server under N phone sessions at once at real time "
                        "(frames dropped, latency p50/p95/p99, CPU and memory per session; default 1,10,25,50)")
    p.add_argument("--serve-processes", type=int, metavar="N",
                   help="with --serve: the server's --processes (default: its own default, one per CPU)")
    p.add_argument("--sessions", metavar="N", nargs="?", const="1,4,16", default=None,
                   help="instead of the walks: navigator CPU per session-second on the demo walk and how many "
                        "sessions fit on one core, N navigators in one process and in N processes "
                        "(comma-separated; default 1,4,16)")
    p.add_argument("--venue-timeout", type=float, default=600.0, metavar="S",
                   help="with --venue-size: stop a size after this many seconds (default 600)")
    p.add_argument("--venue-memory", type=float, default=8000.0, metavar="MB",
                   help="with --venue-size: cap each size's address space at this many MB, 0 for none (default "
                        "8000; a process past it fails with MemoryError instead of exhausting the machine)")


class _Progress:
    """Progress lines on stderr with the elapsed wall time."""

    def __init__(self, labels: list[str]) -> None:
        self.t0 = time.perf_counter()
        self.labels = labels

    def __call__(self, index: int, message: str) -> None:
        print(f"[bench {time.perf_counter() - self.t0:6.0f} s] {self.labels[index]}: {message}", file=sys.stderr,
              flush=True)


def _measure(args: argparse.Namespace, plan: dict, on_result) -> tuple:
    """(short walk, long walk, Table-1 rows, breakdown); any of them None when stopped before it finished.

    The short walk, which the real-time target is judged on, is replayed ``plan["replays"]`` times
    (its median replay counts, :func:`~runtime.evaluation.bench_realtime.measure_walk`); the long
    one, there for memory, once.
    """
    import functools

    from runtime.evaluation.bench_breakdown import measure_breakdown
    from runtime.evaluation.bench_machine import run_isolated_all
    from runtime.evaluation.bench_realtime import WalkSpec, measure_walk
    from runtime.evaluation.bench_stages import table1

    short_s, long_s = plan["walks_s"]
    jobs = [
        (measure_walk, (WalkSpec(long_s, seed=args.seed),)),  # the longest first: it sets the elapsed time
        (table1, (plan["passes"],)),
        (measure_breakdown, (WalkSpec(plan["breakdown_s"], seed=args.seed),)),
        (functools.partial(measure_walk, replays=plan["replays"]), (WalkSpec(short_s, seed=args.seed),)),
    ]
    labels = [f"{long_s / 60:.0f}-min walk", "table 1", "breakdown", f"{short_s / 60:.0f}-min walk"]
    long_walk, rows, breakdown, short_walk = run_isolated_all(jobs, _Progress(labels), max_parallel=args.jobs,
                                                              on_result=on_result)
    return short_walk, long_walk, rows, breakdown


def _text_section(value) -> list[str]:
    """The report lines of one finished measurement."""
    from runtime.evaluation.bench_breakdown import Breakdown
    from runtime.evaluation.bench_realtime import WalkCost
    from runtime.evaluation.bench_report import breakdown_table, stage_table, walk_table

    if isinstance(value, WalkCost):
        kinds = ", ".join(f"{k} {n}" for k, n in value.events.items())
        sim_cpu = f"{value.sim_cpu_s:.0f} s" if value.complete else "n/a"
        stopped = "" if value.complete else f" (stopped after {value.duration_s / 60:.1f} of {value.planned_s / 60:.0f} min)"
        replays = value.replay_rtfs
        replayed = ("replayed" if len(replays) < 2 else
                    f"replayed {len(replays)} times: CPU of the median replay (real-time factors "
                    + ", ".join(f"{r:.1f}x" for r in replays) + "), memory of the first")
        title = (f"Whole runtime, {value.planned_s / 60:.0f}-min walk{stopped} (IMU 100 Hz, camera 20 Hz, vision, "
                 f"EKF, map matching, guidance; recorded by the simulator first, then {replayed})")
        note = (f"  {value.poses} poses, events: {kinds or 'none'}; simulator CPU {sim_cpu} (recording, not counted), "
                f"wall {value.wall_s:.0f} s ({value.replay_wall_s:.0f} s replaying{' once' if len(replays) > 1 else ''})")
        return [title, walk_table([value]), note, *_error_lines(value), ""]
    if isinstance(value, Breakdown):
        return ["Runtime CPU by stage (navigator on a simulated walk of the demo museum, every stage on)",
                breakdown_table(value), *_error_lines(value), ""]
    return ["Table 1, measured (per call: median / best pass)", stage_table(value), ""]


def _error_lines(value) -> list[str]:
    if not value.errors:
        return []
    return [f"  RUNTIME ERRORS: Navigator.feed raised on {value.errors} items, skipped; first:"] + [
        f"    {e}" for e in value.first_errors]


def _json_section(value) -> list[str]:
    """The JSON lines of one finished measurement."""
    from runtime.evaluation.bench_breakdown import Breakdown
    from runtime.evaluation.bench_realtime import WalkCost

    if isinstance(value, WalkCost):
        return [json.dumps({"kind": "walk", **value.as_dict()})]
    if isinstance(value, Breakdown):
        lines = [json.dumps({"kind": "breakdown", "stage": s.stage, "cpu_s": round(s.cpu_s, 4), "calls": s.calls,
                             "share_pct": round(s.share_pct, 2)}) for s in value.shares]
        lines.append(json.dumps({"kind": "tape_schemes", "frames": value.frames, "mixed_us": round(1e6 * value.mixed_s, 1),
                                 "geometric_us": round(1e6 * value.geometric_s, 1),
                                 "junction_us": round(1e6 * value.junction_s, 1), "duration_s": value.duration_s,
                                 "timers_s": round(value.timers_s, 4), "timed_calls": value.timed_calls,
                                 "stages_s": round(value.stages_s, 4),
                                 "untimed_cpu_s": round(value.untimed_cpu_s, 4) if math.isfinite(value.untimed_cpu_s) else None,
                                 "errors": value.errors, "first_errors": list(value.first_errors)}))
        return lines
    return [json.dumps({"kind": "stage", **r.as_dict()}) for r in value]


def _run_qr(args: argparse.Namespace) -> int:
    """``--qr DIR``: the QR decoders side by side; 0 when the runtime's reads every photo, never wrongly."""
    from pathlib import Path

    from runtime.evaluation.bench_machine import machine_info, machine_line
    from runtime.vision.qr_bench import bench_qr

    info = machine_info()
    rows = bench_qr(Path(args.qr))
    if args.json:
        print(json.dumps({"kind": "machine", **info}))
        for r in rows:
            print(json.dumps({"kind": "qr", "decoder": r.decoder, "photos": r.photos, "read": r.read, "wrong": r.wrong,
                              "errors": r.errors, "median_ms": round(r.median_ms, 3)}))
    else:
        print(f"QR decoders on {args.qr} (one thread; median over the photos of the best of 3 decodes)")
        print(machine_line(info))
        for r in rows:
            print(f"  {r.decoder:34s} read {r.read}/{r.photos} ({100 * r.read / r.photos:5.1f} %)  wrong {r.wrong}  "
                  f"exceptions {r.errors}  {r.median_ms:7.2f} ms per photo")
    ours = rows[1]
    return 0 if ours.read == ours.photos and not ours.wrong and not ours.errors else 1


def _sizes(text: str) -> list[str]:
    sizes = [s.strip() for s in text.split(",") if s.strip()]
    bad = [s for s in sizes if s != "demo" and not (s.isdigit() and 1 <= int(s) <= 200_000)]
    if not sizes or bad:
        raise UsageError(f"--venue-size {text!r}: each size is 'demo' or a number of edges from 1 to 200000",
                         hint="e.g. --venue-size demo,1000,10000,50000")
    return sizes


def _run_venue_sizes(args: argparse.Namespace) -> int:
    """``--venue-size``: the venue-size figures, a table and the judged targets; 0 when all are met."""
    from runtime.evaluation.bench_machine import machine_info, machine_line
    from runtime.evaluation.bench_venue import measure_sizes
    from runtime.evaluation.bench_venue_report import venue_table, venue_targets

    sizes = _sizes(args.venue_size)
    if not args.venue_timeout > 0:
        raise UsageError("--venue-timeout must be more than 0 seconds")
    t0 = time.perf_counter()
    info = machine_info()
    if args.json:
        print(json.dumps({"kind": "machine", **info}), flush=True)
    else:
        print("ARIANNA bench --venue-size: what venue size costs (CPU time of one thread; each size in a fresh process)")
        print(machine_line(info), flush=True)

    def progress(message: str) -> None:
        print(f"[bench {time.perf_counter() - t0:6.0f} s] {message}", file=sys.stderr, flush=True)

    def on_result(cost) -> None:
        if args.json:
            print(json.dumps({"kind": "venue", "size": cost.size, "edges": cost.edges, "stopped": cost.stopped,
                              "error": cost.error, **{k: round(v, 6) for k, v in cost.figures.items()}}), flush=True)

    costs = measure_sizes(sizes, args.venue_timeout, progress, on_result, memory_mb=args.venue_memory)
    ts = venue_targets(costs)
    if args.json:
        for t in ts:
            print(json.dumps(t.as_dict()))
        print(json.dumps({"kind": "summary", "ok": all(t.ok for t in ts), "elapsed_s": round(time.perf_counter() - t0, 1)}))
    else:
        print(venue_table(costs))
        for t in ts:
            print(f"  {'ok  ' if t.ok else 'MISS'} {t.name}: {t.value:.4g} (limit {t.limit:.4g})")
        print(f"elapsed {time.perf_counter() - t0:.0f} s")
    sys.stdout.flush()
    return 0 if all(t.ok for t in ts) and not any(c.error or c.stopped for c in costs) else 1


def _run_serve(args: argparse.Namespace) -> int:
    """``--serve``: N sessions at real time against ``arianna serve``; 0 when 25 fit (p95 < 100 ms, none dropped)."""
    from runtime.evaluation.bench_machine import machine_info, machine_line
    from runtime.evaluation.bench_serve import TARGET_N, measure_serve, serve_table

    try:
        ns = [int(x) for x in args.serve.split(",") if x.strip()]
    except ValueError:
        ns = []
    if not ns or any(not 1 <= n <= 500 for n in ns):
        raise UsageError(f"--serve {args.serve!r}: numbers of sessions from 1 to 500, comma-separated",
                         hint="e.g. --serve 1,10,25,50")
    t0 = time.perf_counter()
    info = machine_info()
    load = os.getloadavg()
    if args.json:
        print(json.dumps({"kind": "machine", **info, "loadavg": load}), flush=True)
    else:
        print("ARIANNA bench --serve: phone sessions at once at real time against arianna serve on loopback")
        print(machine_line(info))
        print(f"load average before: {load[0]:.1f} {load[1]:.1f} {load[2]:.1f} (other work on the machine counts)",
              flush=True)

    def on_result(res: dict) -> None:
        print(f"[bench {time.perf_counter() - t0:6.0f} s] {res['sessions']} sessions done", file=sys.stderr, flush=True)
        if args.json:
            print(json.dumps(res), flush=True)

    results = measure_serve(ns, seed=args.seed, processes=args.serve_processes, on_result=on_result)
    lines = serve_table(results)
    ok = all(r["frames_dropped_behind"] == 0 and r["latency_ms"]["p95"] < 100.0 and not r["failed"]
             for r in results if r["sessions"] <= TARGET_N)
    if args.json:
        print(json.dumps({"kind": "summary", "ok": ok, "elapsed_s": round(time.perf_counter() - t0, 1),
                          "loadavg_after": os.getloadavg()}))
    else:
        print("\n".join(lines))
        load = os.getloadavg()
        print(f"load average after: {load[0]:.1f} {load[1]:.1f} {load[2]:.1f}; elapsed {time.perf_counter() - t0:.0f} s")
    return 0 if ok else 1


def _run_sessions(args: argparse.Namespace) -> int:
    """``--sessions``: CPU per session-second and sessions per core; 0 when every N ran with identical events."""
    from runtime.evaluation.bench_machine import machine_info, machine_line
    from runtime.evaluation.bench_sessions import measure_sessions

    text = args.sessions
    counts = [int(s) for s in text.split(",") if s.strip().isdigit() and 1 <= int(s) <= 256]
    if not counts or len(counts) != len([s for s in text.split(",") if s.strip()]):
        raise UsageError(f"--sessions {text!r}: give numbers of sessions from 1 to 256, comma-separated",
                         hint="e.g. --sessions 1,4,16")
    t0 = time.perf_counter()
    duration_s = 60.0 if args.quick else 200.0
    costs = measure_sessions(counts, duration_s, args.seed, progress=lambda m: print(
        f"[bench {time.perf_counter() - t0:6.0f} s] {m}", file=sys.stderr, flush=True))
    if args.json:
        print(json.dumps({"kind": "machine", **machine_info()}))
        for c in costs:
            print(json.dumps({"kind": "sessions", "n": c.sessions, "walk_s": c.walk_s,
                              "one_process_cpu_per_session_s": round(c.one_process_cpu_per_s, 6),
                              "n_processes_cpu_per_session_s": round(c.n_processes_cpu_per_s, 6),
                              "per_core_one_process": round(c.per_core_one_process, 1),
                              "per_core_n_processes": round(c.per_core_n_processes, 1),
                              "events_identical": c.events_identical, "peak_rss_mb": round(c.rss_mb, 1)}))
    else:
        print(f"ARIANNA bench --sessions: navigators on the {duration_s:.0f} s demo walk (CPU time)")
        print(machine_line(machine_info()))
        print("  N   one process: CPU/session-s  sessions/core   N processes: CPU/session-s  sessions/core  "
              "events identical  peak RSS")
        for c in costs:
            print(f"{c.sessions:3d}   {1e3 * c.one_process_cpu_per_s:18.2f} ms  {c.per_core_one_process:13.1f}   "
                  f"{1e3 * c.n_processes_cpu_per_s:20.2f} ms  {c.per_core_n_processes:13.1f}  "
                  f"{'yes' if c.events_identical else 'NO':>16}  {c.rss_mb:6.0f} MB")
        print(f"elapsed {time.perf_counter() - t0:.0f} s")
    return 0 if all(c.events_identical for c in costs) else 1


def run(args: argparse.Namespace) -> int:
    """Measure, print each result as it comes, judge; 0 when every target is met, 1 otherwise."""
    from runtime.evaluation.bench_machine import machine_info, machine_line
    from runtime.evaluation.bench_report import target_lines, targets
    from runtime.evaluation.bench_stages import color_runtime_s, mixed_ratio

    if args.jobs < 1:
        raise UsageError("--jobs must be at least 1")
    if args.qr:
        return _run_qr(args)
    if args.venue_size is not None:
        return _run_venue_sizes(args)
    if args.sessions is not None:
        return _run_sessions(args)
    if args.serve is not None:
        return _run_serve(args)
    t0 = time.perf_counter()
    info = machine_info()
    plan = QUICK if args.quick else FULL
    if args.json:
        print(json.dumps({"kind": "machine", **info}), flush=True)
    else:
        print("ARIANNA bench: what the runtime costs on one thread (CPU time)")
        print(machine_line(info))
        print(flush=True)
    section = _json_section if args.json else _text_section

    def on_result(_index: int, value) -> None:
        if value is not None:
            print("\n".join(section(value)), flush=True)

    short_walk, long_walk, rows, breakdown = _measure(args, plan, on_result)
    ts = targets(short_walk, long_walk, breakdown, mixed_ratio(rows) if rows else float("nan"),
                 color_runtime_s(rows) if rows else float("nan"))
    elapsed_s = time.perf_counter() - t0
    if args.json:
        for t in ts:
            print(json.dumps(t.as_dict()))
        print(json.dumps({"kind": "summary", "ok": all(t.ok for t in ts), "failed": [t.name for t in ts if not t.ok],
                          "elapsed_s": round(elapsed_s, 1)}))
    else:
        for line in target_lines(ts):
            print(line)
        print(f"elapsed {elapsed_s:.0f} s")
    sys.stdout.flush()
    return 0 if all(t.ok for t in ts) else 1
