"""Real-time factor and memory of the whole runtime on a long simulated walk.

One walk = the demo museum's walk (entrance -> cafe, stopping at points of interest, then back and
forth until ``duration_s``) with every stage on: IMU 100 Hz, camera 20 Hz, vision (mixed tape
scheme, optical flow, ArUco + QR markers), PDR + EKF, HMM map matching and guidance, all through
:class:`runtime.nav.navigator.Navigator`, as ``arianna navigate`` runs it.

Isolation: :func:`measure_walk` runs in a fresh one-thread process (``bench_machine``); it starts
the simulator in a *second* process that streams the items through a pipe, so the walk's process
holds only the runtime (its peak RSS is the runtime's, not the simulator's ~30 MB/h of arrays),
and only the loop feeding ``Navigator.feed`` is timed with ``time.process_time`` (CPU seconds, once
per chunk; see :func:`_feed_all`). The two processes take turns (lockstep): the simulator makes the
next ``CHUNK_S`` of walk only when the runtime asks for it, after feeding the last one, and the
runtime waits (no CPU) while it does. Run side by side,
the simulator's rendering on the other vCPU -- on a 2-vCPU machine often the sibling hyperthread of
the same core -- slowed the runtime's own CPU time by ~10-15% (the same 60 s walk, runtime alone:
70x; beside a busy process: 62x), so the factor measured the neighbour as much as the runtime; a
phone's camera and IMU drivers do not render anything on the navigator's core. Each simulator
turn also evicts the runtime's working set from the caches; with 1 s chunks that cold start costs
the runtime a share of its CPU (the 60 s walk, interleaved runs: 1 s chunks 63-71x, 5 s 73-87x,
10 s 81-87x, all items in memory in one process 76-92x), but the chunk in flight is part of the
runtime's RSS, and with 10 s chunks (~17 MB of frames, twice while one is received) its transient
peaks moved the peak-RSS comparison of the 10- and 60-minute walks to +8% of its 10% bound. So
the chunks stay at 1 s (~1.7 MB), and the real-time factor printed here is, if anything, low::

    real-time factor = walk duration [s] / CPU seconds spent in Navigator.feed

``Navigator.track`` (one record per pose, kept for plots and the accuracy summary) keeps its last
``KEEP_TRACK`` records (the navigator's own bound, ``keep_track``), as a phone app would not keep a
plot history; everything the tracker, matcher and engine keep is left alone, so their growth shows.
RSS is sampled every ``SAMPLE_EVERY_S`` of walk; the growth rate is the least-squares slope of the samples taken
after ``WARMUP_S`` (imports, OpenCV detectors and numpy pools settle in the first minutes).

Where the time goes is measured apart, on a shorter walk (:mod:`runtime.evaluation.bench_breakdown`).
"""

from __future__ import annotations

import math
import time
from collections import Counter
from collections.abc import Callable
from dataclasses import asdict, dataclass

import numpy as np

from runtime.evaluation.bench_machine import peak_rss_mb, rss_mb, rss_slope_mb_per_h
from runtime.values import FrameSample

__all__ = ["KEEP_TRACK", "InMemoryCost", "WalkCost", "WalkSpec", "fix_mmap_threshold", "measure_in_memory",
           "measure_walk", "send_in_chunks", "serve_simulation", "unpack"]

KEEP_TRACK = 1200  # [records] Navigator.track kept (one minute of poses at 20 Hz)
SAMPLE_EVERY_S = 60.0  # [s of walk] between RSS samples and progress messages
WARMUP_S = 120.0  # [s of walk] RSS samples before this are left out of the growth slope
M_MMAP_THRESHOLD = -3  # glibc's mallopt parameter number
MMAP_THRESHOLD_BYTES = 1 << 20  # [B] allocations this big or bigger get their own mapping (a chunk's frames: ~1.7 MB)
CHUNK_S = 1.0  # [s of walk] items sent through the pipe at once (20 frames of 192 x 144: ~1.7 MB)


@dataclass(frozen=True)
class WalkSpec:
    """Which walk to measure: demo-museum scenario settings, walked for ``duration_s``.

    The walker goes back and forth along ``waypoints``; the navigator guides it to ``destination``
    and, on every arrival, to the next of ``then`` (a new guidance engine, as an app would start
    for the next destination; the tracker and matcher keep running), so guidance stays busy.
    """

    duration_s: float
    seed: int = 7
    venue_id: str = "demo-museum"
    waypoints: tuple[str, ...] = ("entrance", "cafe")
    destination: str = "cafe"
    then: tuple[str, ...] = ("exit", "cafe")  # destinations after each arrival, in turn (empty: none)


@dataclass(frozen=True)
class WalkCost:
    """CPU and memory of the runtime over one walk.

    Attributes:
        duration_s: walk measured [s]: ``planned_s`` unless stopped early (``complete`` False, Ctrl-C);
        distance_m: the whole planned walk's [m]; imu_samples, frames: items fed.
        cpu_s: CPU seconds inside ``Navigator.feed`` [s]; rtf: duration_s / cpu_s;
        us_per_imu, us_per_frame: ``cpu_s`` split by item kind [us per item].
        setup_cpu_s: building the navigator (venue graph, matcher, engine) [s].
        rss_start_mb: RSS when the first item arrives; peak_rss_mb: ``ru_maxrss`` at the end;
        rss_end_mb: RSS at the end; growth_mb_per_h: slope of the RSS samples after warm-up.
        rss_samples: (walk time [s], RSS [MB]) every ``SAMPLE_EVERY_S``.
        events: guidance events by kind; poses: poses the navigator produced.
        sim_cpu_s: the simulator process's own CPU (not part of cpu_s; NaN when stopped) [s];
        wall_s: elapsed [s]; errors: items on which ``Navigator.feed`` raised (the walk goes on with
        the next item), first_errors: the first three, with the item's time and the exception.
    """

    duration_s: float
    planned_s: float
    complete: bool
    distance_m: float
    imu_samples: int
    frames: int
    cpu_s: float
    rtf: float
    us_per_imu: float
    us_per_frame: float
    setup_cpu_s: float
    rss_start_mb: float
    peak_rss_mb: float
    rss_end_mb: float
    growth_mb_per_h: float
    rss_samples: tuple[tuple[float, float], ...]
    events: dict[str, int]
    poses: int
    sim_cpu_s: float
    wall_s: float
    errors: int = 0
    first_errors: tuple[str, ...] = ()

    def as_dict(self) -> dict:
        """JSON-ready (floats rounded)."""
        d = asdict(self)
        d["rss_samples"] = [[round(t, 1), round(m, 1)] for t, m in self.rss_samples]
        return {k: (round(v, 4) if isinstance(v, float) else v) for k, v in d.items()}


# --------------------------------------------------------------------------- simulator side


def _simulation(spec: WalkSpec):
    from runtime.sim import simulate
    from runtime.sim.scenarios import SCENARIOS
    from runtime.venue.graph import VenueGraph
    from runtime.venue.loader import find_venue, load_venue

    venue = load_venue(find_venue(spec.venue_id))
    graph = VenueGraph(venue)
    cfg = SCENARIOS["demo"].config.with_(duration_s=float(spec.duration_s))
    return venue, graph, simulate(venue, list(spec.waypoints), cfg, spec.seed, graph=graph, scenario="demo")


def send_in_chunks(conn, items, chunk_s: float = CHUNK_S, lockstep: bool = False) -> None:
    """Send a time-ordered stream through a pipe as ``("items", [...])`` messages of ``chunk_s`` of walk each.

    With ``lockstep`` every chunk is made only after the other end asked for it with ``("next",)``
    (and the end waits for the request after the last chunk), so the two processes take turns, and
    the frames' pixels travel in one buffer per chunk (:func:`_pack`; read with :func:`unpack`).
    """
    if lockstep:
        _await_request(conn)
    chunk, until = [], chunk_s
    for item in items:
        if item.t_s >= until:
            conn.send(_pack(chunk) if lockstep else ("items", chunk))
            if lockstep:
                _await_request(conn)
            chunk, until = [], until + chunk_s
        chunk.append(item)
    conn.send(_pack(chunk) if lockstep else ("items", chunk))
    if lockstep:
        _await_request(conn)


def _pack(chunk: list) -> tuple[str, list, bytearray]:
    """``("items", items, blob)``: the chunk with its frames' pixels in one buffer.

    Each FrameSample becomes ``(t_s, index, shape, offset)`` into ``blob``; :func:`unpack` makes
    the frames again as views of it. One buffer per chunk, not one allocation per frame: the
    measuring process gets it back from the allocator whole when the chunk is let go (see
    :func:`measure_walk`), so the RSS samples show the runtime, not the heap left by a chunk of frames.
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


def _await_request(conn) -> None:
    """Block until the measuring process asks for the next chunk (EOFError when it went away)."""
    msg = conn.recv()
    if msg != ("next",):
        raise RuntimeError(f"simulator: expected a ('next',) request on the pipe, got {msg!r}")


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


def _produce(spec: WalkSpec, conn) -> None:
    """Simulator process: meta first, then the stream in chunks of ``CHUNK_S`` (each on request), then its own CPU."""
    from runtime.evaluation.bench_machine import limit_threads_here

    limit_threads_here()

    def body() -> None:
        _, _, sim = _simulation(spec)
        conn.send(("meta", sim.camera, sim.duration_s, sim.distance_m))
        send_in_chunks(conn, sim.stream(), lockstep=True)
        conn.send(("end", time.process_time()))

    serve_simulation(conn, body)


def fix_mmap_threshold(threshold_bytes: int = MMAP_THRESHOLD_BYTES) -> bool:
    """Make glibc serve every allocation of ``threshold_bytes`` or more by its own mapping (True if done).

    By default glibc raises that threshold to the size of each mapped block freed, so after the
    first chunk the next chunk's buffer comes from the heap, which keeps its high-water mark: the
    RSS samples then swing with the chunk in flight (10 s chunks: +-30 MB, "+224 MB/h" on a 6-min walk). A fixed
    threshold gives each chunk's buffer back when it is let go. The runtime's own allocations at
    192 x 144 are far smaller and unaffected. Elsewhere than glibc: nothing is done.
    """
    try:
        import ctypes

        libc = ctypes.CDLL("libc.so.6")
        return bool(libc.mallopt(M_MMAP_THRESHOLD, int(threshold_bytes)))
    except (OSError, AttributeError):
        return False


def _receive(conn):
    msg = conn.recv()
    if msg[0] == "error":
        raise RuntimeError(f"simulator: {msg[1]}")
    return msg


# --------------------------------------------------------------------------- runtime side


def _navigator(venue, graph, spec: WalkSpec, camera):
    from runtime.nav.navigator import Navigator
    from runtime.nav.session import start_from_place

    start = start_from_place(graph, spec.waypoints[0], spec.destination)
    return Navigator.create(venue, graph, spec.destination, camera, mode="fused", start=start, keep_track=KEEP_TRACK)


def _slope_mb_per_h(samples: list[tuple[float, float]]) -> float:
    """RSS growth after ``WARMUP_S`` [MB/h] (NaN with fewer than two samples)."""
    return rss_slope_mb_per_h(samples, WARMUP_S)


def measure_walk(spec: WalkSpec, progress: Callable[[str], None] | None = None) -> WalkCost:
    """CPU and memory of the navigator over one simulated walk (run it in a fresh process).

    The simulator runs in its own process (started here) and streams the items; only
    ``Navigator.feed`` is timed. Ctrl-C stops the walk and returns what was measured so far.
    """
    import multiprocessing as mp

    from runtime.venue.graph import VenueGraph
    from runtime.venue.loader import find_venue, load_venue

    fix_mmap_threshold()
    wall0 = time.perf_counter()
    ctx = mp.get_context("spawn")
    conn, child_conn = ctx.Pipe(duplex=True)  # items one way, ("next",) requests the other
    producer = ctx.Process(target=_produce, args=(spec, child_conn), daemon=True)
    producer.start()
    child_conn.close()
    try:
        c0 = time.process_time()
        venue = load_venue(find_venue(spec.venue_id))
        graph = VenueGraph(venue)
        _, camera, duration_s, distance_m = _receive(conn)
        nav = _navigator(venue, graph, spec, camera)
        setup_cpu_s = time.process_time() - c0
        cost = _feed_all(conn, nav, duration_s, progress, spec.then)
        return WalkCost(planned_s=duration_s, distance_m=distance_m, setup_cpu_s=setup_cpu_s,
                        wall_s=time.perf_counter() - wall0, **cost)
    finally:
        conn.close()
        producer.join(timeout=10.0)
        if producer.is_alive():
            producer.kill()


@dataclass(frozen=True)
class InMemoryCost:
    """The runtime alone on a walk simulated first and held in memory (no simulator process beside it).

    Attributes:
        duration_s: the walk [s]; cpu_s: CPU seconds in ``Navigator.feed``, one per run [s];
        rtf: ``duration_s / min(cpu_s)``, the best run's real-time factor.
    """

    duration_s: float
    cpu_s: tuple[float, ...]
    rtf: float

    def as_dict(self) -> dict:
        """JSON-ready (floats rounded)."""
        return {"duration_s": self.duration_s, "cpu_s": [round(c, 4) for c in self.cpu_s], "rtf": round(self.rtf, 2)}


def measure_in_memory(spec: WalkSpec, runs: int = 3, progress: Callable[[str], None] | None = None) -> InMemoryCost:
    """The runtime's CPU on ``spec``'s walk fed from memory, ``runs`` times (run it in a fresh process).

    The walk is simulated first (untimed) and every item kept, so nothing else runs between the
    items: the runtime's own cost, against which the streamed walks' factor shows what feeding it
    from a simulator process costs it on this machine. A new navigator for each run, as
    :func:`measure_walk` builds it; each run is timed as a whole with ``time.process_time``.
    """
    from runtime.evaluation.bench_machine import limit_threads_here

    limit_threads_here()
    venue, graph, sim = _simulation(spec)
    items = list(sim.stream())
    cpu: list[float] = []
    for k in range(runs):
        nav = _navigator(venue, graph, spec, sim.camera)
        c0 = time.process_time()
        for item in items:
            nav.feed(item)
        cpu.append(time.process_time() - c0)
        if progress is not None:
            progress(f"run {k + 1} of {runs}: {sim.duration_s / cpu[-1]:.1f}x")
    return InMemoryCost(sim.duration_s, tuple(cpu), sim.duration_s / min(cpu))


def _next_engine(nav, destinations: tuple[str, ...], k: int):
    from runtime.guidance.engine import GuidanceEngine

    return GuidanceEngine(nav.engine.graph, destinations[k % len(destinations)], nav.engine.config)


def _feed_all(conn, nav, duration_s: float, progress: Callable[[str], None] | None,
              then: tuple[str, ...] = ()) -> dict:
    """Feed every item from the simulator pipe to ``nav``, timing only the feeding; the WalkCost fields.

    Each chunk is asked for with ``("next",)`` once the previous one is fed (see ``send_in_chunks``).
    The CPU time is taken once per chunk around its feeding loop (``time.process_time`` costs ~1.3 us
    a call here, a tenth of an IMU sample's work, so it is not called per item); the split into
    IMU samples and frames shares that CPU out by the wall time of each item (``perf_counter``,
    ~0.2 us a call; in this one-thread process wall time is CPU time plus the host's preemptions).

    On every arrival event the navigator gets a new guidance engine towards the next of ``then``
    (built inside the timed span: starting a route is the runtime's work).
    """
    clock, wall = time.process_time, time.perf_counter
    arrivals = 0
    cpu_s = 0.0
    wall_s = {True: 0.0, False: 0.0}  # is a frame -> wall time in feed [s]
    count = {True: 0, False: 0}
    kinds: Counter[str] = Counter()
    rss_start = rss_mb()
    samples: list[tuple[float, float]] = []
    next_sample = SAMPLE_EVERY_S
    walked_s, sim_cpu_s, complete = 0.0, math.nan, False
    errors: list[str] = []
    try:
        conn.send(("next",))
        while (msg := _receive(conn))[0] != "end":
            chunk, msg = unpack(msg), None
            c0 = clock()
            for item in chunk:
                w0 = wall()
                try:
                    events = nav.feed(item)
                    if then and events and any(e.kind == "arrival" for e in events):
                        nav.engine = _next_engine(nav, then, arrivals)
                        arrivals += 1
                except Exception as exc:  # a runtime crash is a finding: count it, say where, walk on
                    events = ()
                    errors.append(f"t={item.t_s:.2f} s {type(item).__name__}: {type(exc).__name__}: {exc}")
                is_frame = isinstance(item, FrameSample)
                wall_s[is_frame] += wall() - w0
                count[is_frame] += 1
                if events:
                    kinds.update(e.kind for e in events)
            cpu_s += clock() - c0
            if chunk:
                walked_s = chunk[-1].t_s
            chunk = item = None  # let the fed chunk go (its last frame holds the whole buffer) before the next arrives
            if walked_s >= next_sample:
                samples.append((next_sample, rss_mb()))
                if progress is not None:
                    progress(f"{next_sample / 60:.0f}/{duration_s / 60:.0f} min of walk, runtime CPU {cpu_s:.0f} s "
                             f"(real-time factor {next_sample / max(cpu_s, 1e-9):.1f}x), RSS {samples[-1][1]:.0f} MB")
                next_sample += SAMPLE_EVERY_S
            conn.send(("next",))
        sim_cpu_s, complete, walked_s = float(msg[1]), True, duration_s
    except KeyboardInterrupt:  # stopped by the user: what was walked so far is still a measurement
        pass
    total = cpu_s
    in_feed_s = wall_s[True] + wall_s[False]
    cpu = {k: total * wall_s[k] / in_feed_s if in_feed_s > 0 else 0.0 for k in (True, False)}
    return {"duration_s": walked_s, "complete": complete, "imu_samples": count[False], "frames": count[True],
            "cpu_s": total, "rtf": walked_s / total if total > 0 else math.nan,
            "us_per_imu": 1e6 * cpu[False] / max(count[False], 1),
            "us_per_frame": 1e6 * cpu[True] / max(count[True], 1),
            "rss_start_mb": rss_start, "peak_rss_mb": peak_rss_mb(), "rss_end_mb": rss_mb(),
            "growth_mb_per_h": _slope_mb_per_h(samples), "rss_samples": tuple(samples),
            "events": dict(sorted(kinds.items())), "poses": len(nav.track) + nav.track_dropped, "sim_cpu_s": sim_cpu_s,
            "errors": len(errors), "first_errors": tuple(errors[:3])}
