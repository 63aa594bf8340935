"""Soak: one long simulated walk through demo-museum, navigated end to end, watched for growth.

The walker loops entrance -> cafe -> gallery -> toilets -> entrance (170 m of tape a lap, stopping
at points of interest) for ``duration_s`` (default one hour). The fused navigator guides it towards
one destination after the other: on every arrival a new guidance engine is started towards the
next destination from wherever the walker is (the tracker and the map matcher keep running), so
every lap has four fresh routes plus the engine's own re-routes when the walker turns round.

The simulator runs in a child process (:mod:`runtime.evaluation.soak_sim`), so this process holds
the runtime (navigator, tracker, matcher, engine) and the soak's bounded bookkeeping
(:mod:`runtime.evaluation.soak_watch`) and nothing of the simulator's growing arrays and canvas.
The navigator keeps its default bounded track (``Navigator.track``), as an app would.

Figures and bounds (errors against the simulator's truth):

* error just before each marker passage <= ``BETWEEN_MARKERS_BOUND_M``. Why 2 m: along the 170 m
  loop the ArUco markers are 1.4 to 36 m of tape apart; the longest gaps are m_cross -> west wing
  -> m_west (36.0 m) and m_east -> east wing -> m_cross (30.0 m). The entrance QR is not decoded
  at the simulated 192 x 144 px, so m_hall -> entrance -> m_hall (18.6 m, with the two POI stops
  each way and the turn on the spot at the entrance) is one gap too. The soak prints the longest
  true path between two passages (``max_gap_m``). The PDR drift model predicts, over 36 m
  (~51 steps of 0.7 m): the walker's own Weinberg-beta error (simulator: 3 % sigma per walk)
  1.1 m, the per-step range error (6 % per step) 0.3 m, so ~1.1 m at one sigma and ~2.2 m at two;
  the paper's PDR-only walks drift ~4 % (3.1 m of 76 m outdoors, 1.4 m over 36 m) and ``arianna
  eval``'s PDR rows 1.6-6.6 %. The fused tracker's own bound is 1 % of the distance (0.36 m over
  36 m). So 2 m is what dead reckoning alone would about reach between the two farthest markers:
  a fused error beyond it means the fusion lost the track, not slow drift;
* error growth: the mean error in the last ``WINDOW_S`` may exceed the first window's by at most
  ``GROWTH_BOUND_M`` (a third of the walk when it is shorter than three windows);
* memory: this process's resident set size sampled every simulated minute, least-squares slope
  [MB/h] over the samples after ``WARMUP_S`` <= ``MEMORY_SLOPE_BOUND_MB_H``. The warm-up is
  10 min because the bounded histories fill first: ``Navigator.track`` reaches its bound after
  5.8 min (3500 records at 10 Hz, ~4 MB: a pose's covariance alone is 25 floats), the first
  lap (3.6 min) visits every place once, allocator pools settle. Why 2 MB/h: the runtime's
  steady state is ~170 MB; an app navigating 8 hours a day would grow by at most 16 MB (~10 %)
  before it is restarted, while a per-pose leak of even one small record (10 Hz, ~100 B) is
  3.6 MB/h, so the bound catches the kind of leak that was found (per-pose lists). The
  simulator process's peak RSS is reported apart, for information.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from runtime.evaluation.bench_machine import rss_mb, rss_slope_mb_per_h
from runtime.evaluation.soak_watch import SoakWatch, WatchFigures

__all__ = ["SOAK_DESTINATIONS", "SOAK_WAYPOINTS", "SoakResult", "format_soak", "rss_mb", "run_soak"]

SOAK_WAYPOINTS = ("entrance", "cafe", "gallery", "toilets", "entrance")
SOAK_DESTINATIONS = ("cafe", "gallery", "toilets", "exit")  # POIs at the waypoints, in walking order
SAMPLE_EVERY_S = 60.0  # [s of walk] between RSS samples
WARMUP_S = 600.0  # [s of walk] RSS samples before this are left out of the slope (see the module docstring)
BETWEEN_MARKERS_BOUND_M = 2.0  # [m] error allowed just before a marker fix (see the module docstring)
GROWTH_BOUND_M = 0.5  # [m] last-window mean error may exceed the first-window one by this much
MEMORY_SLOPE_BOUND_MB_H = 2.0  # [MB/h] runtime memory growth allowed after the warm-up (see above)
WORST_SHOWN = 5  # [-] worst passages printed with what led to them


@dataclass
class SoakResult:
    """What one soak walk measured (errors [m], times [s], memory [MB])."""

    duration_s: float
    distance_m: float
    seed: int
    watch: WatchFigures = field(default_factory=WatchFigures)
    rss: list[tuple[float, float]] = field(default_factory=list)  # (t_s, MB) of the navigating process
    sim_peak_rss_mb: float = math.nan  # the simulator process's peak (NaN when stopped early)
    arrivals: int = 0
    reroutes: int = 0
    uncertain: int = 0
    events: int = 0
    track_kept: int = 0  # records in Navigator.track at the end
    error: str = ""  # text of the first exception out of the navigator
    crashes: int = 0  # items whose processing raised (the walk goes on with the next item)
    walked_s: float = 0.0  # [s] of the walk navigated (< duration_s when stopped early by SIGTERM/SIGINT)
    wall_s: float = 0.0

    @property
    def rss_slope_mb_h(self) -> float:
        """Least-squares slope of RSS after the warm-up [MB/h]; NaN with fewer than 3 samples."""
        return rss_slope_mb_per_h(self.rss, WARMUP_S, min_points=3)

    @property
    def max_pre_fix_m(self) -> float:
        """Largest error just before a marker fix (NaN when no marker was fixed)."""
        return max((p.error_m for p in self.watch.passages), default=math.nan)

    def worst_passages(self, n: int = WORST_SHOWN):
        """The ``n`` passages with the largest error before their fix, worst first."""
        return sorted(self.watch.passages, key=lambda p: -p.error_m)[:n]

    def verdict(self) -> list[str]:
        """The bounds missed (empty when the soak passed)."""
        w, bad = self.watch, []
        if self.error:
            bad.append(f"crashed {self.crashes} time(s), first: {self.error}")
        if not self.max_pre_fix_m <= BETWEEN_MARKERS_BOUND_M:
            bad.append(f"error before a marker fix {self.max_pre_fix_m:.2f} m > {BETWEEN_MARKERS_BOUND_M} m")
        if not w.last_window[0] <= w.first_window[0] + GROWTH_BOUND_M:
            bad.append(f"error grew: last {w.window_s / 60:.1f} min mean {w.last_window[0]:.2f} m vs "
                       f"first {w.first_window[0]:.2f} m")
        slope = self.rss_slope_mb_h
        if math.isfinite(slope) and slope > MEMORY_SLOPE_BOUND_MB_H:
            bad.append(f"runtime memory grew {slope:.1f} MB/h > {MEMORY_SLOPE_BOUND_MB_H} MB/h")
        return bad

    def as_dict(self) -> dict:
        """Plain figures for ``--json``."""
        r = lambda v: None if not math.isfinite(v) else round(v, 3)
        w = self.watch
        return {
            "kind": "soak", "duration_s": r(self.duration_s), "distance_m": r(self.distance_m), "seed": self.seed,
            "walked_s": r(self.walked_s), "window_s": r(w.window_s), "poses": w.poses,
            "max_error_m": r(w.max_error_m), "max_pre_fix_m": r(self.max_pre_fix_m),
            "marker_passages": len(w.passages), "max_gap_m": r(w.max_gap_m),
            "worst_passages": [p.line() for p in self.worst_passages()],
            "first_window": [r(v) for v in w.first_window], "last_window": [r(v) for v in w.last_window],
            "rss_first_mb": r(self.rss[0][1]) if self.rss else None,
            "rss_last_mb": r(self.rss[-1][1]) if self.rss else None, "rss_slope_mb_h": r(self.rss_slope_mb_h),
            "sim_peak_rss_mb": r(self.sim_peak_rss_mb), "track_kept": self.track_kept,
            "arrivals": self.arrivals, "reroutes": self.reroutes, "uncertain": self.uncertain,
            "events": self.events, "crashes": self.crashes, "error": self.error, "wall_s": r(self.wall_s),
            "failed": self.verdict(),
        }


class _Run:
    """One soak walk's loop state: the navigator, the watch, the RSS samples and the engines' counts."""

    def __init__(self, nav, graph, res: SoakResult, watch: SoakWatch) -> None:
        self.nav, self.graph, self.res, self.watch = nav, graph, res, watch
        self._next_sample_s = 0.0
        self._engines = 0

    def item(self, item, is_frame: bool) -> None:
        """Feed one item; score the pose it produced, its marker fixes and events; switch on arrival."""
        nav, watch = self.nav, self.watch
        used = len(nav.track) + nav.track_dropped
        before = watch.last  # the error a marker fix in this item would correct
        events = ()
        try:
            events = nav.feed(item)
        except Exception as exc:  # a finding: counted and reported, then the walk goes on (as an app would)
            self.res.crashes += 1
            if not self.res.error:
                self.res.error = f"t={item.t_s:.2f} s {type(exc).__name__}: {exc}"
        if len(nav.track) + nav.track_dropped > used:
            watch.pose(nav.track[-1].pose)
        watch.events(events)
        if is_frame:
            fixes = getattr(getattr(nav.pipeline, "last_vision", None), "fixes", ()) or ()
            if fixes:
                watch.fixes(item.t_s, [f.landmark_id for f in fixes], before)
        if nav.engine.arrived:
            self.count_engine()
            self._engines += 1
            nav.engine = _next_engine(nav, self.graph, self._engines)

    def sample_due(self, t_s: float) -> bool:
        """Take an RSS sample when a simulated minute has passed."""
        if t_s < self._next_sample_s:
            return False
        self._next_sample_s += SAMPLE_EVERY_S
        self.res.rss.append((t_s, rss_mb()))
        return True

    def count_engine(self) -> None:
        res, engine = self.res, self.nav.engine
        res.arrivals += int(engine.arrived)
        res.reroutes += engine.reroutes
        res.events += len(engine.events)
        res.uncertain += sum(1 for e in engine.events if e.kind == "uncertain")


def _next_engine(nav, graph, k: int):
    from runtime.guidance.engine import GuidanceEngine

    return GuidanceEngine(graph, SOAK_DESTINATIONS[k % len(SOAK_DESTINATIONS)], nav.engine.config)


def _drive(run: _Run, stream, progress: Callable[[float, str], None] | None, stop: Callable[[], bool]) -> None:
    """Feed the stream until its end or ``stop()`` (polled at every frame); sample RSS every minute."""
    from runtime.values import FrameSample

    for item in stream:
        is_frame = isinstance(item, FrameSample)
        if is_frame and stop():
            break
        run.res.walked_s = item.t_s
        run.item(item, is_frame)
        if run.sample_due(item.t_s) and progress is not None:
            progress(item.t_s, f"{run.watch.minute_line(item.t_s)}  arrivals {run.res.arrivals}  "
                               f"RSS {run.res.rss[-1][1]:6.1f} MB")
    run.count_engine()


def run_soak(duration_s: float = 3600.0, seed: int = 1,
             progress: Callable[[float, str], None] | None = None,
             stop: Callable[[], bool] = lambda: False) -> SoakResult:
    """Simulate (in a child process) and navigate the soak walk; crashes are recorded, not raised.

    ``stop`` is polled at every camera frame: when it returns True the walk ends there and the
    figures cover what was walked (``walked_s``).
    """
    from runtime.evaluation.soak_sim import SimFeed
    from runtime.nav.navigator import Navigator
    from runtime.venue.graph import VenueGraph
    from runtime.venue.loader import find_venue, load_venue

    t0 = time.perf_counter()
    venue = load_venue(find_venue("demo-museum"))
    graph = VenueGraph(venue)
    with SimFeed(duration_s, seed, SOAK_WAYPOINTS) as feed:
        tr = feed.truth
        res = SoakResult(feed.duration_s, feed.distance_m, seed)
        nav = Navigator.create(venue, graph, SOAK_DESTINATIONS[0], feed.camera, mode="fused",
                               start=(float(tr.x_m[0]), float(tr.y_m[0]), float(tr.yaw_rad[0])))
        watch = SoakWatch(tr)
        run = _Run(nav, graph, res, watch)
        try:
            _drive(run, feed.stream(), progress, stop)
        except Exception as exc:  # a crash (of the simulator too) is a finding: report it with the figures so far
            res.error = res.error or f"{type(exc).__name__}: {exc}"
        res.sim_peak_rss_mb = feed.sim_peak_rss_mb
        n = tr.index(res.walked_s)
        res.distance_m = float(np.sum(np.hypot(np.diff(tr.x_m[:n]), np.diff(tr.y_m[:n])))) if n > 1 else 0.0
    watch.windows(res.walked_s)
    res.watch = watch.fig
    res.track_kept = len(nav.track)
    res.wall_s = time.perf_counter() - t0
    return res


def format_soak(res: SoakResult) -> str:
    """The soak figures as text lines."""
    w = res.watch
    early = " (stopped early)" if res.walked_s < res.duration_s - 1.0 else ""
    lines = [
        (f"soak: demo-museum, {res.walked_s / 60:.1f} of {res.duration_s / 60:.0f} min{early}, "
         f"{res.distance_m:.0f} m walked, seed {res.seed}, {w.poses} poses, {res.wall_s:.0f} s wall"),
        f"  arrivals {res.arrivals}, re-routes {res.reroutes}, 'uncertain' {res.uncertain}, events {res.events}",
        (f"  max error {w.max_error_m:.2f} m (t={w.max_error_t_s:.0f} s); before marker fixes: max "
         f"{res.max_pre_fix_m:.2f} m over {len(w.passages)} passages (bound {BETWEEN_MARKERS_BOUND_M} m; longest "
         f"true path between two passages {w.max_gap_m:.1f} m)"),
        (f"  first {w.window_s / 60:.1f} min: mean {w.first_window[0]:.2f} m, max {w.first_window[1]:.2f} m; "
         f"last {w.window_s / 60:.1f} min: mean {w.last_window[0]:.2f} m, max {w.last_window[1]:.2f} m"),
    ]
    if res.rss:
        lines.append(f"  runtime process RSS first {res.rss[0][1]:.1f} MB, last {res.rss[-1][1]:.1f} MB, slope after "
                     f"{WARMUP_S / 60:.0f} min {res.rss_slope_mb_h:.2f} MB/h (bound {MEMORY_SLOPE_BOUND_MB_H} MB/h, "
                     f"{len(res.rss)} samples); Navigator.track holds {res.track_kept} records; "
                     f"simulator process (apart) peak RSS {res.sim_peak_rss_mb:.0f} MB")
    if w.passages:
        lines.append(f"  worst {min(WORST_SHOWN, len(w.passages))} passages (error of the last pose before the fix):")
        lines.extend(f"    {p.line()}" for p in res.worst_passages())
        lines.append("  error before each marker fix [t s landmark m]: " + ", ".join(
            f"{p.t_s:.0f} {p.landmark} {p.error_m:.2f}" for p in w.passages))
    if res.error:
        lines.append(f"  CRASH ({res.crashes} item(s) raised; the walk went on): {res.error}")
    bad = res.verdict()
    lines.append("PASS: bounded between markers, no error or memory growth" if not bad else "FAIL: " + "; ".join(bad))
    return "\n".join(lines)


def run_soak_command(args) -> int:
    """``arianna eval --soak [MINUTES] [--json]`` (seed 1): 0 when every bound holds, else 1."""
    import json
    import signal
    import sys

    from runtime.errors import UsageError

    minutes = float(args.soak)
    if not (math.isfinite(minutes) and 1.0 <= minutes <= 24 * 60):
        raise UsageError(f"--soak takes minutes between 1 and 1440, not {args.soak}")
    seed = 1

    def progress(t_s: float, line: str) -> None:
        print(f"  soak {line}", file=sys.stderr, flush=True)

    stopping: list[int] = []

    def ask_stop(signum, frame) -> None:  # SIGTERM / Ctrl-C: stop at the next frame and report
        stopping.append(signum)

    old = {s: signal.signal(s, ask_stop) for s in (signal.SIGTERM, signal.SIGINT)}
    try:
        res = run_soak(60.0 * minutes, seed, progress, stop=lambda: bool(stopping))
    finally:
        for s, h in old.items():
            signal.signal(s, h)
    if args.json:
        print(json.dumps(res.as_dict()))
    else:
        print(format_soak(res))
    sys.stdout.flush()
    return 1 if res.verdict() else 0
