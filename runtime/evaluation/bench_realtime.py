"""Real-time factor and memory of the whole runtime on a long simulated walk.

One walk = the demo museum's walk (entrance -> cafe, stopping at points of interest, then back and
forth until ``duration_s``) with every stage on: IMU 100 Hz, camera 20 Hz, vision (mixed tape
scheme, optical flow, ArUco + QR markers), PDR + EKF, HMM map matching and guidance, all through
:class:`runtime.nav.navigator.Navigator`, as ``arianna navigate`` runs it.

Isolation: :func:`measure_walk` runs in a fresh one-thread process (``bench_machine``); it starts
the simulator in a *second* process that streams the items through a pipe, so the walk's process
holds only the runtime (its peak RSS is the runtime's, not the simulator's ~30 MB/h of arrays),
and only ``Navigator.feed`` is timed with ``time.process_time`` (CPU seconds)::

    real-time factor = walk duration [s] / CPU seconds spent in Navigator.feed

``Navigator.track`` (one record per pose, kept for plots and the accuracy summary) is trimmed to
its last ``KEEP_TRACK`` records every ``SAMPLE_EVERY_S`` of walk, as a phone app would not keep a
plot history; everything the tracker, matcher and engine keep is left alone, so their growth shows.
RSS is sampled at the same time; the growth rate is the least-squares slope of the samples taken
after ``WARMUP_S`` (imports, OpenCV detectors and numpy pools settle in the first minutes).

Where the time goes (:func:`measure_breakdown`): the same walk, shorter, with a wrap-timer on each
stage's entry point; each timer counts its own time minus the timers nested inside it. A shadow
geometric-scheme tape detector runs on every frame beside the navigator's mixed one (timed apart,
its output unused), which gives the mixed scheme's cost against geometry on every frame on a
continuous walk (colour every frame, geometric re-sampling every second and when the tape is lost).
"""

from __future__ import annotations

import math
import time
from collections import Counter, defaultdict
from collections.abc import Callable
from dataclasses import asdict, dataclass

from runtime.evaluation.bench_machine import peak_rss_mb, rss_mb
from runtime.values import FrameSample

__all__ = ["KEEP_TRACK", "Breakdown", "StageClock", "StageShare", "WalkCost", "WalkSpec", "instrument", "measure_breakdown", "measure_walk"]

KEEP_TRACK = 1200  # [records] Navigator.track kept (one minute of poses at 20 Hz)
SAMPLE_EVERY_S = 60.0  # [s of walk] between RSS samples, track trims and progress messages
WARMUP_S = 120.0  # [s of walk] RSS samples before this are left out of the growth slope
CHUNK_S = 1.0  # [s of walk] items sent through the pipe at once


@dataclass(frozen=True)
class WalkSpec:
    """Which walk to measure: demo-museum scenario settings, walked for ``duration_s``."""

    duration_s: float
    seed: int = 7
    venue_id: str = "demo-museum"
    waypoints: tuple[str, ...] = ("entrance", "cafe")
    destination: str = "cafe"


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


@dataclass(frozen=True)
class StageShare:
    """Exclusive CPU of one stage over the breakdown walk."""

    stage: str
    cpu_s: float
    calls: int
    share_pct: float

    @property
    def us_per_call(self) -> float:
        """Mean CPU per call [us]."""
        return 1e6 * self.cpu_s / self.calls if self.calls else math.nan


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


def _produce(spec: WalkSpec, conn) -> None:
    """Simulator process: meta first, then the stream in chunks of ``CHUNK_S``, then its own CPU."""
    from runtime.evaluation.bench_machine import limit_threads_here

    limit_threads_here()
    try:
        _, _, sim = _simulation(spec)
        conn.send(("meta", sim.camera, sim.duration_s, sim.distance_m))
        chunk, until = [], CHUNK_S
        for item in sim.stream():
            if item.t_s >= until:
                conn.send(("items", chunk))
                chunk, until = [], until + CHUNK_S
            chunk.append(item)
        conn.send(("items", chunk))
        conn.send(("end", time.process_time()))
    except (BrokenPipeError, EOFError, KeyboardInterrupt):
        return  # the walk's process went away or the bench was stopped: nothing to report
    except Exception as exc:  # the walk's process reports it as the walk's error
        try:
            conn.send(("error", f"{type(exc).__name__}: {exc}"))
        except OSError:
            pass
    finally:
        conn.close()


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
    return Navigator.create(venue, graph, spec.destination, camera, mode="fused", start=start)


def _slope_mb_per_h(samples: list[tuple[float, float]]) -> float:
    pts = [(t, m) for t, m in samples if t >= WARMUP_S]
    if len(pts) < 2:
        return math.nan
    n = len(pts)
    mt = sum(t for t, _ in pts) / n
    mm = sum(m for _, m in pts) / n
    var = sum((t - mt) ** 2 for t, _ in pts)
    return 3600.0 * sum((t - mt) * (m - mm) for t, m in pts) / var if var > 0 else math.nan


def measure_walk(spec: WalkSpec, progress: Callable[[str], None] | None = None) -> WalkCost:
    """CPU and memory of the navigator over one simulated walk (run it in a fresh process).

    The simulator runs in its own process (started here) and streams the items; only
    ``Navigator.feed`` is timed. Ctrl-C stops the walk and returns what was measured so far.
    """
    import multiprocessing as mp

    from runtime.venue.graph import VenueGraph
    from runtime.venue.loader import find_venue, load_venue

    wall0 = time.perf_counter()
    ctx = mp.get_context("spawn")
    recv, send = ctx.Pipe(duplex=False)
    producer = ctx.Process(target=_produce, args=(spec, send), daemon=True)
    producer.start()
    send.close()
    try:
        c0 = time.process_time()
        venue = load_venue(find_venue(spec.venue_id))
        graph = VenueGraph(venue)
        _, camera, duration_s, distance_m = _receive(recv)
        nav = _navigator(venue, graph, spec, camera)
        setup_cpu_s = time.process_time() - c0
        cost = _feed_all(recv, nav, duration_s, progress)
        return WalkCost(planned_s=duration_s, distance_m=distance_m, setup_cpu_s=setup_cpu_s,
                        wall_s=time.perf_counter() - wall0, **cost)
    finally:
        recv.close()
        producer.join(timeout=10.0)
        if producer.is_alive():
            producer.kill()


def _feed_all(recv, nav, duration_s: float, progress: Callable[[str], None] | None) -> dict:
    """Feed every item from the simulator pipe to ``nav``, timing only ``feed``; the WalkCost fields."""
    clock = time.process_time
    cpu = {True: 0.0, False: 0.0}  # is a frame -> CPU [s]
    count = {True: 0, False: 0}
    kinds: Counter[str] = Counter()
    poses = 0
    rss_start = rss_mb()
    samples: list[tuple[float, float]] = []
    next_sample = SAMPLE_EVERY_S
    walked_s, sim_cpu_s, complete = 0.0, math.nan, False
    errors: list[str] = []
    try:
        while (msg := _receive(recv))[0] != "end":
            for item in msg[1]:
                is_frame = isinstance(item, FrameSample)
                t0 = clock()
                try:
                    events = nav.feed(item)
                except Exception as exc:  # a runtime crash is a finding: count it, say where, walk on
                    events = ()
                    errors.append(f"t={item.t_s:.2f} s {type(item).__name__}: {type(exc).__name__}: {exc}")
                cpu[is_frame] += clock() - t0
                count[is_frame] += 1
                walked_s = item.t_s
                kinds.update(e.kind for e in events)
            if walked_s >= next_sample:
                poses += max(len(nav.track) - KEEP_TRACK, 0)
                del nav.track[:-KEEP_TRACK]
                samples.append((next_sample, rss_mb()))
                if progress is not None:
                    spent = cpu[True] + cpu[False]
                    progress(f"{next_sample / 60:.0f}/{duration_s / 60:.0f} min of walk, runtime CPU {spent:.0f} s "
                             f"(real-time factor {next_sample / max(spent, 1e-9):.1f}x), RSS {samples[-1][1]:.0f} MB")
                next_sample += SAMPLE_EVERY_S
        sim_cpu_s, complete, walked_s = float(msg[1]), True, duration_s
    except KeyboardInterrupt:  # stopped by the user: what was walked so far is still a measurement
        pass
    total = cpu[True] + cpu[False]
    return {"duration_s": walked_s, "complete": complete, "imu_samples": count[False], "frames": count[True],
            "cpu_s": total, "rtf": walked_s / total if total > 0 else math.nan,
            "us_per_imu": 1e6 * cpu[False] / max(count[False], 1),
            "us_per_frame": 1e6 * cpu[True] / max(count[True], 1),
            "rss_start_mb": rss_start, "peak_rss_mb": peak_rss_mb(), "rss_end_mb": rss_mb(),
            "growth_mb_per_h": _slope_mb_per_h(samples), "rss_samples": tuple(samples),
            "events": dict(sorted(kinds.items())), "poses": poses + len(nav.track), "sim_cpu_s": sim_cpu_s,
            "errors": len(errors), "first_errors": tuple(errors[:3])}


# --------------------------------------------------------------------------- breakdown


class StageClock:
    """Wrap-timers with exclusive accounting (a timer's own time minus its nested timers')."""

    def __init__(self, clock: Callable[[], float] = time.process_time) -> None:
        self.clock = clock
        self.cpu_s: dict[str, float] = defaultdict(float)
        self.calls: dict[str, int] = defaultdict(int)
        self._stack: list[float] = []

    def wrap(self, stage: str, fn: Callable) -> Callable:
        """``fn`` timed under ``stage``."""

        def timed(*args, **kwargs):
            t0 = self.clock()
            self._stack.append(0.0)
            try:
                return fn(*args, **kwargs)
            finally:
                dt = self.clock() - t0
                nested = self._stack.pop()
                self.cpu_s[stage] += dt - nested
                self.calls[stage] += 1
                if self._stack:
                    self._stack[-1] += dt

        return timed

    def apart(self, fn: Callable, *args, **kwargs) -> float:
        """Run ``fn`` outside every stage (its time is taken out of the enclosing timer); its CPU [s]."""
        t0 = self.clock()
        fn(*args, **kwargs)
        dt = self.clock() - t0
        if self._stack:
            self._stack[-1] += dt
        return dt

    def shares(self) -> list[StageShare]:
        """Every stage, most expensive first, with its share of the total."""
        total = sum(self.cpu_s.values()) or 1.0
        rows = [StageShare(s, c, self.calls[s], 100.0 * c / total) for s, c in self.cpu_s.items()]
        return sorted(rows, key=lambda r: -r.cpu_s)


def instrument(nav, clock: StageClock) -> Callable[[], None]:
    """Put a timer on every stage entry point of a navigator built with a ready vision stage.

    The timers sit on the instances, except the QR decoder, a module function of
    :mod:`runtime.vision.markers`; the returned function puts that one back.
    """
    import runtime.vision.markers as markers_mod

    qr_decoder = markers_mod.decode_qr

    pipe, vision = nav.pipeline, nav.pipeline._vision
    nav.feed = clock.wrap("navigator (bookkeeping)", nav.feed)
    pipe.process = clock.wrap("tracking pipeline (association)", pipe.process)
    pipe.tape_reference = clock.wrap("map matcher", pipe.tape_reference)
    tracker = pipe.tracker
    for name in ("on_imu", "on_tape", "on_flow", "on_marker", "on_junction"):
        setattr(tracker, name, clock.wrap("EKF (tracker updates)", getattr(tracker, name)))
    tracker.pdr.update = clock.wrap("PDR (steps, heading)", tracker.pdr.update)
    vision.process = clock.wrap("vision (resize, scale)", vision.process)
    vision.flow.update = clock.wrap("vision: optical flow", vision.flow.update)
    if vision.markers is not None:
        vision.markers.detect = clock.wrap("markers: ArUco + pose", vision.markers.detect)
        markers_mod.decode_qr = clock.wrap("markers: QR", markers_mod.decode_qr)
    nav.matcher.update = clock.wrap("map matcher", nav.matcher.update)
    nav.engine.update = clock.wrap("guidance", nav.engine.update)

    def undo() -> None:
        markers_mod.decode_qr = qr_decoder

    return undo


@dataclass(frozen=True)
class Breakdown:
    """Where the runtime's CPU went over one walk, and the tape detector against geometry on every frame.

    Attributes:
        shares: exclusive CPU per stage, most expensive first; duration_s: walk length [s].
        frames: frames seen; mixed_s, geometric_s: mean CPU per frame of the navigator's mixed tape
            detector and of a shadow geometric-scheme detector on the same frames [s].
        errors, first_errors: items on which the navigator raised, as in :class:`WalkCost`.
    """

    shares: list[StageShare]
    duration_s: float
    frames: int
    mixed_s: float
    geometric_s: float
    errors: int = 0
    first_errors: tuple[str, ...] = ()

    @property
    def mixed_ratio(self) -> float:
        """Mixed scheme over geometric scheme on every frame."""
        return self.mixed_s / self.geometric_s if self.geometric_s > 0 else math.nan


def _shadow_geometric(vision, clock: StageClock) -> dict[str, float]:
    """Also run a geometric-scheme detector on every frame the mixed one sees (timed apart, not fed on)."""
    from runtime.vision.tape import TapeDetector

    det = vision.tape
    shadow = TapeDetector(det.camera, det.left_name, det.right_name, det.band_width_m, "geometric")
    mixed = clock.wrap("vision: tape (mixed)", det.detect)
    cost = {"geometric_s": 0.0, "frames": 0}

    def detect(t_s, image, *args, **kwargs):
        result = mixed(t_s, image, *args, **kwargs)
        cost["geometric_s"] += clock.apart(shadow.detect, t_s, image)
        cost["frames"] += 1
        return result

    det.detect = detect
    return cost


def measure_breakdown(spec: WalkSpec, progress: Callable[[str], None] | None = None) -> Breakdown:
    """Exclusive CPU per stage over one walk, and mixed against geometric tape detection on its frames."""
    from runtime.fusion.pipeline import TrackingPipeline
    from runtime.guidance.engine import GuidanceEngine
    from runtime.mapmatch import MapMatcher
    from runtime.nav.navigator import Navigator
    from runtime.nav.session import start_from_place
    from runtime.vision.pipeline import VisionPipeline

    venue, graph, sim = _simulation(spec)
    start = start_from_place(graph, spec.waypoints[0], spec.destination)
    matcher = MapMatcher(graph)
    vision = VisionPipeline(sim.camera, venue, "mixed", markers=True)  # as TrackingPipeline builds it
    pipe = TrackingPipeline(venue, graph, sim.camera, mode="fused", tape_reference=matcher.tape_reference,
                            start=start, vision=vision)
    nav = Navigator(pipe, matcher, GuidanceEngine(graph, spec.destination))
    clock = StageClock()
    undo = instrument(nav, clock)
    shadow = _shadow_geometric(vision, clock)
    errors: list[str] = []
    try:
        for item in sim.stream():
            try:
                nav.feed(item)
            except Exception as exc:  # counted and reported like the walks' (see _feed_all)
                errors.append(f"t={item.t_s:.2f} s {type(item).__name__}: {type(exc).__name__}: {exc}")
    finally:
        undo()
    if progress is not None:
        progress(f"breakdown walk of {sim.duration_s:.0f} s done")
    n = max(int(shadow["frames"]), 1)
    return Breakdown(clock.shares(), sim.duration_s, int(shadow["frames"]),
                     clock.cpu_s.get("vision: tape (mixed)", 0.0) / n, shadow["geometric_s"] / n,
                     len(errors), tuple(errors[:3]))
