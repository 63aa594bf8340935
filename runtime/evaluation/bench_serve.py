"""``arianna bench --serve N[,N...]``: N phone sessions at once, at real time, against ``arianna serve``.

One walk is simulated (the demo museum, entrance -> cafe, ~42 s) and turned into the messages a
phone sends (IMU batches every 50 ms, one JPEG frame of quality 80 per camera frame, encoded once
and shared by every simulated phone). For each N a fresh server process (``arianna serve
--insecure-http`` on loopback) is started and warmed up with one short session; then N sessions
replay the walk at real time, their starts spread over the first second (seeded). Measured:

* frames sent, processed and dropped (behind, rate, late, undecodable) from each session's ``bye``;
* latency from a frame's arrival at the server to its events handed to the socket (the server
  measures it: ``hello.stats``), p50 / p95 / p99 over every frame of every session;
* the CPU time of the server process and its navigator processes over the run (``/proc/PID/stat``),
  as % of one core per session,
  and where it goes: JPEG decoding, the navigator (with the worker's per-item bookkeeping),
  writing the recording (thread CPU time summed from the sessions' ``bye.cpu_s``), the rest being
  the event loop (WebSocket, JSON, validation, merging) and the trips to the navigator processes;
* what the CPU alone would allow: the machine's cores divided by the server CPU per session of
  the smallest N that dropped at most 1 % of its frames (the other programs on the machine not counted; the load
  generator is not part of a venue's server: the phones are);
* the server's resident memory at its peak minus before the sessions, per session;
* sessions that arrived, and sessions whose event sequence (kind, text) equals the one of
  ``arianna navigate`` on the same walk as the phones send it (the JPEG frames).

The load generator shares the machine: its own CPU is printed too.
"""

from __future__ import annotations

import asyncio
import os
import random
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["measure_serve", "serve_table", "VENUE", "START", "DEST"]

VENUE, START, DEST = "demo-museum", "entrance", "cafe"
TARGET_N, TARGET_P95_MS = 25, 100.0
_TICK = os.sysconf("SC_CLK_TCK")


def _tree(pid: int) -> list[int]:
    """``pid`` and its descendants (the server's navigator processes)."""
    parents: dict[int, list[int]] = {}
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                with open(f"/proc/{entry}/stat", encoding="ascii", errors="replace") as f:
                    ppid = int(f.read().rsplit(")", 1)[1].split()[1])
            except (OSError, ValueError, IndexError):
                continue
            parents.setdefault(ppid, []).append(int(entry))
    out, todo = [], [pid]
    while todo:
        p = todo.pop()
        out.append(p)
        todo.extend(parents.get(p, ()))
    return out


def _proc_cpu_s(pid: int) -> float:
    """CPU time [s] of the server process and its children."""
    total = 0.0
    for p in _tree(pid):
        try:
            with open(f"/proc/{p}/stat", encoding="ascii", errors="replace") as f:
                fields = f.read().rsplit(")", 1)[1].split()
        except OSError:
            continue
        total += (int(fields[11]) + int(fields[12])) / _TICK
    return total


def _proc_rss_mb(pid: int) -> float:
    """Resident memory [MB] of the server process and its children."""
    total = 0.0
    for p in _tree(pid):
        try:
            with open(f"/proc/{p}/status", encoding="ascii", errors="replace") as f:
                for line in f:
                    if line.startswith("VmRSS:"):
                        total += int(line.split()[1]) / 1024.0
        except OSError:
            continue
    return total


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _simulate(folder: Path, seed: int) -> Path:
    out = folder / "walk"
    cmd = [sys.executable, "-m", "runtime.cli", "simulate", VENUE, "--from", START, "--to", DEST, "--out", str(out),
           "--seed", str(seed)]
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, env=_env())
    return out


def _env() -> dict[str, str]:
    root = str(Path(__file__).resolve().parents[2])
    return {**os.environ, "PYTHONPATH": root + os.pathsep + os.environ.get("PYTHONPATH", "")}


def _reference(rec: Path, plan=None) -> list[tuple[str, str]]:
    """(kind, text) of navigate's events on the walk (in this process, as navigate builds it), on the
    frames the phones send: the plan's JPEGs decoded, merged with the IMU in time order (what a
    ``--record``ed session stores; JPEG, not the recording's PNG, can move a spoken distance by a metre)."""
    import heapq

    import cv2
    import numpy as np

    from runtime.guidance.config import venue_guidance_config
    from runtime.nav.navigator import Navigator
    from runtime.nav.session import start_from_place
    from runtime.recording import open_recording
    from runtime.serve.protocol import FRAME_HEADER
    from runtime.values import FrameSample
    from runtime.venue.graph import VenueGraph
    from runtime.venue.loader import find_venue, load_venue

    path = find_venue(VENUE)
    venue = load_venue(path)
    graph = VenueGraph(venue)
    r = open_recording(rec)
    nav = Navigator.create(venue, graph, DEST, r.meta.camera, start=start_from_place(graph, START, DEST),
                           guidance=venue_guidance_config(path))
    if plan is None:
        return [(e.kind, e.text) for e in nav.run(r.stream())]

    def frames():
        jpegs = [m for _, m in plan.messages if isinstance(m, bytes)]
        for i, m in enumerate(jpegs):
            t_ms = FRAME_HEADER.unpack_from(m)[1]
            image = cv2.imdecode(np.frombuffer(m[FRAME_HEADER.size:], dtype=np.uint8), cv2.IMREAD_COLOR)
            yield FrameSample(round(t_ms / 1000.0, 6), i, image)

    items = heapq.merge(((s.t_s, 0, s) for s in r.imu()), ((f.t_s, 1, f) for f in frames()), key=lambda x: x[:2])
    return [(e.kind, e.text) for e in nav.run(x[2] for x in items)]


def _start_server(port: int, n: int, processes: int | None) -> subprocess.Popen:
    cmd = [sys.executable, "-m", "runtime.cli", "serve", VENUE, "--insecure-http", "--port", str(port),
           "--max-sessions", str(max(n + 1, 2)), "--quiet"] + (["--processes", str(processes)] if processes is not None else [])
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, env=_env(), text=True)
    line = proc.stdout.readline()
    if not line.startswith("http://"):
        proc.kill()
        raise RuntimeError(f"the server did not start (printed {line!r})")
    return proc


async def _sessions(url: str, plan, n: int, seed: int, pid: int) -> tuple[list, float]:
    from runtime.serve.client import replay

    rng = random.Random(seed)
    peak = [_proc_rss_mb(pid)]

    async def one(delay: float):
        await asyncio.sleep(delay)
        return await replay(url, plan, VENUE, DEST, START, speed=1.0, stats=True, timeout_s=300.0)

    async def watch():
        while True:
            peak.append(_proc_rss_mb(pid))
            await asyncio.sleep(0.5)

    watcher = asyncio.get_running_loop().create_task(watch())
    try:
        results = await asyncio.gather(*(one(rng.uniform(0.0, 1.0)) for _ in range(n)), return_exceptions=True)
    finally:
        watcher.cancel()
    return list(results), max(peak)


def _one(n: int, plan, reference, seed: int, processes: int | None) -> dict[str, Any]:
    from runtime.serve.client import replay

    port = _free_port()
    proc = _start_server(port, n, processes)
    url = f"ws://127.0.0.1:{port}/ws"
    try:
        for _ in range(4):  # warm-up sessions: every navigator process has started and loaded the tracker
            asyncio.run(replay(url, plan, VENUE, DEST, START, speed=None, upto_s=2.0))
        time.sleep(0.5)
        cpu0, rss0, t0 = _proc_cpu_s(proc.pid), _proc_rss_mb(proc.pid), time.monotonic()
        me0 = time.process_time()
        results, peak = asyncio.run(_sessions(url, plan, n, seed, proc.pid))
        wall = time.monotonic() - t0
        cpu = _proc_cpu_s(proc.pid) - cpu0
        me = time.process_time() - me0
    finally:
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(30)
        except subprocess.TimeoutExpired:
            proc.kill()
    return _summarise(n, results, reference, plan, wall, cpu, me, rss0, peak)


def _summarise(n, results, reference, plan, wall, cpu, me, rss0, peak) -> dict[str, Any]:
    ok = [r for r in results if not isinstance(r, BaseException) and r.bye is not None]
    refused = sum(1 for r in results if not isinstance(r, BaseException) and r.bye is None
                  and any(e.get("code") == "server_full" for e in r.errors))
    failed = [repr(r)[:200] for r in results if isinstance(r, BaseException)] + [
        f"no bye, errors {r.errors[:2]}" for r in results if not isinstance(r, BaseException) and r.bye is None
        and not any(e.get("code") == "server_full" for e in r.errors)]
    frames = {k: sum(r.bye["frames"][k] for r in ok) for k in
              ("received", "processed", "dropped_behind", "dropped_rate", "dropped_late", "dropped_bad")}
    lat = np.asarray([v for r in ok for v in r.latencies_ms], dtype=float)
    parts = {k: sum(r.bye.get("cpu_s", {}).get(k, 0.0) for r in ok) for k in ("decode", "navigator", "record")}
    same = sum([(e["kind"], e["text"]) for e in r.events] == reference for r in ok)
    arrived = sum(any(e["kind"] == "arrival" for e in r.events) for r in ok)
    pct = (lambda q: float(np.percentile(lat, q)) if lat.size else float("nan"))
    return {"kind": "serve", "sessions": n, "completed": len(ok), "refused": refused, "failed": failed,
            "walk_s": round(plan.duration_s, 1), "wall_s": round(wall, 1),
            "frames_sent": n * plan.n_frames, **{f"frames_{k}": v for k, v in frames.items()},
            "latency_ms": {"p50": round(pct(50), 1), "p95": round(pct(95), 1), "p99": round(pct(99), 1),
                           "max": round(float(lat.max()), 1) if lat.size else None, "frames": int(lat.size)},
            "server_cpu_pct": round(100.0 * cpu / wall, 1), "cpu_pct_per_session": round(100.0 * cpu / wall / n, 2),
            "cpu_s": {"server": round(cpu, 2), **{k: round(v, 2) for k, v in parts.items()},
                      "loop_and_rest": round(cpu - sum(parts.values()), 2), "load_generator": round(me, 2)},
            "rss_mb": {"before": round(rss0, 1), "peak": round(peak, 1),
                       "per_session": round((peak - rss0) / n, 2)},
            "arrived": arrived, "same_events_as_navigate": same}


def measure_serve(ns: list[int], *, seed: int = 7, processes: int | None = None, on_result=None) -> list[dict]:
    """One result dict per N (see the module docstring)."""
    from runtime.serve.client import plan_replay

    out = []
    with tempfile.TemporaryDirectory(prefix="arianna-bench-serve-") as tmp:
        rec = _simulate(Path(tmp), seed)
        plan = plan_replay(str(rec), image_format="jpg", jpeg_quality=80)
        reference = _reference(rec, plan)
        for n in ns:
            res = _one(n, plan, reference, seed, processes)
            res["reference_events"] = len(reference)
            out.append(res)
            if on_result is not None:
                on_result(res)
    return out


def serve_table(results: list[dict]) -> list[str]:
    """The report lines, and the judgement on the target (25 sessions, p95 < 100 ms, none dropped)."""
    lines = ["sessions | frames sent  processed  dropped (behind/rate/late/bad) | latency ms p50   p95   p99 |"
             " server CPU %  per session | RSS MB per session | arrived  same events"]
    for r in results:
        lat = r["latency_ms"]
        drop = f"{r['frames_dropped_behind']}/{r['frames_dropped_rate']}/{r['frames_dropped_late']}/{r['frames_dropped_bad']}"
        lines.append(f"{r['sessions']:8d} | {r['frames_sent']:11d} {r['frames_processed']:10d}  {drop:>30} |"
                     f" {lat['p50']:14.1f} {lat['p95']:5.1f} {lat['p99']:5.1f} | {r['server_cpu_pct']:12.1f}"
                     f" {r['cpu_pct_per_session']:12.2f} | {r['rss_mb']['per_session']:18.2f} |"
                     f" {r['arrived']:4d}/{r['sessions']:<3d} {r['same_events_as_navigate']:4d}/{r['sessions']}")
        c = r["cpu_s"]
        lines.append(f"         server CPU {c['server']:.1f} s: navigator {c['navigator']:.1f}, JPEG decode "
                     f"{c['decode']:.1f}, recording {c['record']:.1f}, event loop, IPC and the rest "
                     f"{c['loop_and_rest']:.1f}; load generator {c['load_generator']:.1f} s; wall {r['wall_s']} s "
                     f"for a {r['walk_s']} s walk" + (f"; {r['refused']} refused (server busy)" if r.get("refused") else "")
                     + (f"; FAILED {len(r['failed'])}: {r['failed'][:2]}" if r["failed"] else ""))
    fit = [r["sessions"] for r in results if r["frames_dropped_behind"] == 0 and r["latency_ms"]["p95"] < TARGET_P95_MS
           and not r["failed"]]
    lines.append(f"no frame dropped and p95 < {TARGET_P95_MS:.0f} ms up to: {max(fit) if fit else 'none'} sessions "
                 f"(of {', '.join(str(r['sessions']) for r in results)})")
    clean = [r for r in results if r["frames_dropped_behind"] <= 0.01 * r["frames_sent"] and not r["failed"]
             and r["cpu_pct_per_session"] > 0]  # (at most 1 % dropped: the CPU it took is the walk's)
    if clean:
        r = min(clean, key=lambda r: r["sessions"])
        cores = os.cpu_count() or 1
        lines.append(f"by CPU alone: {cores} cores / {r['cpu_pct_per_session']:.2f} % of a core per session "
                     f"(at {r['sessions']}, {r['frames_dropped_behind']} frames dropped) = about "
                     f"{int(cores * 100 / r['cpu_pct_per_session'])} sessions, if nothing else ran on the machine")
    return lines
