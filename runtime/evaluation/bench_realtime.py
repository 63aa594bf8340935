"""Real-time factor and memory of the whole runtime on a long simulated walk.

One walk = the demo museum's walk (entrance -> cafe, stopping at points of interest, then back and
forth until ``duration_s``) with every stage on: IMU 100 Hz, camera 20 Hz, vision (mixed tape
scheme, optical flow, ArUco + QR markers), PDR + EKF, HMM map matching and guidance, all through
:class:`runtime.nav.navigator.Navigator`, as ``arianna navigate`` runs it.

Isolation: :func:`measure_walk` runs in a fresh one-thread process (``bench_machine``). The walk
is recorded first, by a simulator process of its own, into a scratch file, and then replayed into
the navigator, chunk by chunk (:mod:`runtime.evaluation.bench_feed`, which says why: a simulator
running at the same time, side by side or taking turns, measured itself as much as the runtime).
So the measuring process holds only the runtime and the chunk being fed (its peak RSS is the
runtime's, not the simulator's ~30 MB/h of arrays), and only the loop feeding ``Navigator.feed``
is timed with ``time.process_time`` (CPU seconds, once per chunk; see :func:`_feed_all`)::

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
from collections.abc import Callable, Iterator
from dataclasses import asdict, dataclass

from runtime.evaluation.bench_machine import peak_rss_mb, rss_mb, rss_slope_mb_per_h
from runtime.values import FrameSample

__all__ = ["KEEP_TRACK", "WalkCost", "WalkSpec", "fix_mmap_threshold", "measure_walk", "recorded_bytes",
           "simulate_walk"]

KEEP_TRACK = 1200  # [records] Navigator.track kept (one minute of poses at 20 Hz)
SAMPLE_EVERY_S = 60.0  # [s of walk] between RSS samples and progress messages
WARMUP_S = 120.0  # [s of walk] RSS samples before this are left out of the growth slope
M_MMAP_THRESHOLD = -3  # glibc's mallopt parameter number
MMAP_THRESHOLD_BYTES = 1 << 20  # [B] allocations this big or bigger get their own mapping (a chunk's frames: ~1.7 MB)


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
        sim_cpu_s: the simulator process's own CPU, recording the walk (not part of cpu_s; NaN when
        stopped) [s]; wall_s: elapsed, recording included [s]; replay_wall_s: elapsed while the
        recorded walk was fed [s]; replay_rtfs: the real-time factor of every replay, in order (the
        CPU figures are the median replay's, the memory figures the first's: see :func:`measure_walk`);
        errors: items on which ``Navigator.feed`` raised (the walk goes on with the next item; the
        replay with most), first_errors: the first three, with the item's time and the exception.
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
    replay_wall_s: float = math.nan
    replay_rtfs: tuple[float, ...] = ()

    def as_dict(self) -> dict:
        """JSON-ready (floats rounded)."""
        d = asdict(self)
        d["rss_samples"] = [[round(t, 1), round(m, 1)] for t, m in self.rss_samples]
        d["replay_rtfs"] = [round(r, 2) for r in self.replay_rtfs]
        return {k: (round(v, 4) if isinstance(v, float) else v) for k, v in d.items()}


# --------------------------------------------------------------------------- the walk


def _sim_config(spec: WalkSpec):
    """The simulator settings of ``spec``'s walk: the demo scenario's, for ``duration_s``."""
    from runtime.sim.scenarios import SCENARIOS

    return SCENARIOS["demo"].config.with_(duration_s=float(spec.duration_s))


def _simulation(spec: WalkSpec):
    from runtime.sim import simulate
    from runtime.venue.graph import VenueGraph
    from runtime.venue.loader import find_venue, load_venue

    venue = load_venue(find_venue(spec.venue_id))
    graph = VenueGraph(venue)
    return venue, graph, simulate(venue, list(spec.waypoints), _sim_config(spec), spec.seed, graph=graph,
                                  scenario="demo")


def simulate_walk(spec: WalkSpec):
    """The simulation of ``spec``'s walk (what the simulator process records)."""
    return _simulation(spec)[2]


def recorded_bytes(spec: WalkSpec) -> int:
    """Estimated size of ``spec``'s walk recorded to the scratch file [B] (before simulating it)."""
    from runtime.evaluation.bench_feed import scratch_bytes

    cfg = _sim_config(spec)
    return scratch_bytes(spec.duration_s, cfg.camera_model.width, cfg.camera_model.height, cfg.frame_rate_hz)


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


# --------------------------------------------------------------------------- runtime side


def _navigator(venue, graph, spec: WalkSpec, camera):
    from runtime.nav.navigator import Navigator
    from runtime.nav.session import start_from_place

    start = start_from_place(graph, spec.waypoints[0], spec.destination)
    return Navigator.create(venue, graph, spec.destination, camera, mode="fused", start=start, keep_track=KEEP_TRACK)


def _slope_mb_per_h(samples: list[tuple[float, float]]) -> float:
    """RSS growth after ``WARMUP_S`` [MB/h] (NaN with fewer than two samples)."""
    return rss_slope_mb_per_h(samples, WARMUP_S)


def measure_walk(spec: WalkSpec, progress: Callable[[str], None] | None = None, replays: int = 1) -> WalkCost:
    """CPU and memory of the navigator over one simulated walk (run it in a fresh process).

    The walk is recorded first by a simulator process (:class:`~runtime.evaluation.bench_feed.RecordedWalk`),
    then replayed from its scratch file into the navigator; only ``Navigator.feed`` is timed.
    Ctrl-C during the replay stops the walk and returns what was measured so far.

    ``replays`` > 1 replays the recording that many times, each into a new navigator on a freshly
    loaded venue (nothing a replay warmed is shared but the imported code), and gives the CPU
    figures of the median replay (by CPU time) with every replay's real-time factor in
    ``replay_rtfs``: this machine's speed swings by 20-25 % within minutes, which one replay
    reads as the runtime's. The memory figures stay the first replay's, made in a fresh process
    as the other walks' are (``ru_maxrss`` cannot be reset between replays).
    """
    import functools

    from runtime.evaluation.bench_feed import RecordedWalk

    if replays < 1:
        raise ValueError(f"measure_walk: replays must be at least 1, got {replays}")
    fix_mmap_threshold()
    _import_runtime()
    wall0 = time.perf_counter()
    runs: list[dict] = []
    with RecordedWalk(functools.partial(simulate_walk, spec), progress, recorded_bytes(spec)) as walk:
        for k in range(replays):
            say = progress if k == 0 or progress is None else (lambda m, k=k: progress(f"replay {k + 1}/{replays}: {m}"))
            runs.append(_replay(walk, spec, say))
            if not runs[-1]["complete"]:  # stopped (Ctrl-C): no further replay
                break
    first = runs[0]
    timed = sorted((r for r in runs if r["complete"]), key=lambda r: r["cpu_s"]) or runs
    median = timed[(len(timed) - 1) // 2]
    memory = {k: first[k] for k in _MEMORY_FIELDS}
    worst = max(runs, key=lambda r: r["errors"])  # an exception in any replay is a finding
    errors = {"errors": worst["errors"], "first_errors": worst["first_errors"]}
    return WalkCost(**{**median, **memory, **errors}, planned_s=walk.duration_s, distance_m=walk.distance_m,
                    wall_s=time.perf_counter() - wall0, replay_rtfs=tuple(r["rtf"] for r in runs))


_MEMORY_FIELDS = ("rss_start_mb", "peak_rss_mb", "rss_end_mb", "growth_mb_per_h", "rss_samples")


def _import_runtime() -> None:
    """Import the modules the navigator loads on its first frame, before anything is timed.

    An app has its code loaded before the walk starts; here (``PYTHONDONTWRITEBYTECODE`` is set on
    this machine, so no ``.pyc`` is kept) the vision package's first import compiles its ~22
    modules, ~30 ms inside the first timed frames (5 % of a 1-min walk). Building the vision
    stage's detectors stays timed: that is the runtime's own work on every start.
    """
    import runtime.vision.pipeline  # (the tracker's vision stage)
    import runtime.vision.reach  # noqa: F401  (the marker hint)


def _replay(walk, spec: WalkSpec, progress: Callable[[str], None] | None) -> dict:
    """One replay of the recorded ``walk`` into a new navigator: the WalkCost fields it measures."""
    from runtime.venue.graph import VenueGraph
    from runtime.venue.loader import find_venue, load_venue

    c0 = time.process_time()
    venue = load_venue(find_venue(spec.venue_id))
    graph = VenueGraph(venue)
    nav = _navigator(venue, graph, spec, walk.camera)
    setup_cpu_s = time.process_time() - c0
    replay0 = time.perf_counter()
    cost = _feed_all(walk.messages(), nav, walk.duration_s, progress, spec.then)
    return {**cost, "setup_cpu_s": setup_cpu_s, "replay_wall_s": time.perf_counter() - replay0}


def _next_engine(nav, destinations: tuple[str, ...], k: int):
    from runtime.guidance.engine import GuidanceEngine

    return GuidanceEngine(nav.engine.graph, destinations[k % len(destinations)], nav.engine.config)


def _feed_all(messages: Iterator[tuple], nav, duration_s: float, progress: Callable[[str], None] | None,
              then: tuple[str, ...] = ()) -> dict:
    """Feed every item of the recorded ``messages`` to ``nav``, timing only the feeding; the WalkCost fields.

    ``messages``: ``("items", ...)`` chunks (packed or not, see ``bench_feed.unpack``), then
    ``("end", simulator CPU [s])``. The CPU time is taken once per chunk around its feeding loop
    (``time.process_time`` costs ~1.3 us a call here, a tenth of an IMU sample's work, so it is
    not called per item); the split into IMU samples and frames shares that CPU out by the wall
    time of each item (``perf_counter``, ~0.2 us a call; in this one-thread process wall time is
    CPU time plus the host's preemptions).

    On every arrival event the navigator gets a new guidance engine towards the next of ``then``
    (built inside the timed span: starting a route is the runtime's work).
    """
    from runtime.evaluation.bench_feed import unpack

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
        for msg in messages:
            if msg[0] == "end":
                break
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
            chunk = item = None  # let the fed chunk go (its frames hold the whole buffer) before the next is read
            if walked_s >= next_sample:
                samples.append((next_sample, rss_mb()))
                if progress is not None:
                    progress(f"{next_sample / 60:.0f}/{duration_s / 60:.0f} min of walk, runtime CPU {cpu_s:.0f} s "
                             f"(real-time factor {next_sample / max(cpu_s, 1e-9):.1f}x), RSS {samples[-1][1]:.0f} MB")
                next_sample += SAMPLE_EVERY_S
        else:
            raise RuntimeError("recorded walk: its messages end without an 'end' message")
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
