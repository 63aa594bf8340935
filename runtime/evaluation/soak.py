"""Soak: one long simulated walk through demo-museum, navigated end to end, watched for growth.

The walker loops entrance -> cafe -> gallery -> toilets -> entrance (about 167 m a lap, stopping
at points of interest) for ``duration_s`` (default one hour). The fused navigator guides it towards
one destination after the other: on every arrival a new guidance engine is started towards the
next destination from wherever the walker is (the tracker and the map matcher keep running), so
every lap has four fresh routes plus the engine's own re-routes when the walker turns round.

Figures (all against the simulator's truth; position error e(t) = |p(t) - truth(t)| of every pose):

* max error over the walk and the error of the last pose before each marker passage (a passage is
  the first marker fix of a landmark after ``PASSAGE_GAP_S`` without one): with markers every few
  tens of metres, the error between markers must stay under ``BETWEEN_MARKERS_BOUND_M``;
* growth: mean and max error in the first and the last ``WINDOW_S`` of the walk (a third of the
  walk when it is shorter than three windows);
* memory: the process's resident set size sampled every simulated minute; first, last and the
  least-squares slope [MB/h] over the samples after ``WARMUP_S`` (imports, caches and the first
  allocations of numpy/OpenCV settle in the first minutes).

The navigator's own history (``Navigator.track``: one record per pose, kept for plots) is trimmed
to its last ``KEEP_TRACK`` records every minute, as a phone app would not keep it; everything the
tracker, matcher and engine keep internally is left alone, so their growth shows in the RSS.
"""

from __future__ import annotations

import math
import os
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

__all__ = ["SOAK_WAYPOINTS", "SoakResult", "run_soak", "format_soak", "rss_mb"]

SOAK_WAYPOINTS = ("entrance", "cafe", "gallery", "toilets", "entrance")
SOAK_DESTINATIONS = ("cafe", "gallery", "toilets", "exit")  # POIs at the waypoints, in walking order
WINDOW_S = 600.0  # [s] first and last window compared for error growth
SAMPLE_EVERY_S = 60.0  # [s of walk] between RSS samples
WARMUP_S = 300.0  # [s of walk] RSS samples before this are left out of the slope
PASSAGE_GAP_S = 5.0  # [s] marker fixes of one landmark closer than this are one passage
KEEP_TRACK = 200  # [records] of Navigator.track kept between trims
BETWEEN_MARKERS_BOUND_M = 2.0  # [m] error allowed just before a marker fix
GROWTH_BOUND_M = 0.5  # [m] last-window mean error may exceed the first-window one by this much
MEMORY_SLOPE_BOUND_MB_H = 20.0  # [MB/h] resident memory growth allowed after the warm-up


def rss_mb() -> float:
    """Resident set size of this process [MB] (Linux /proc; peak RSS elsewhere)."""
    try:
        with open("/proc/self/statm", encoding="ascii") as f:
            pages = int(f.read().split()[1])
        return pages * os.sysconf("SC_PAGE_SIZE") / 1e6
    except (OSError, ValueError, IndexError):
        import resource

        return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1e3


@dataclass
class SoakResult:
    """What one soak walk measured (errors [m], times [s], memory [MB])."""

    duration_s: float
    distance_m: float
    seed: int
    poses: int = 0
    max_error_m: float = 0.0
    pre_fix: list[tuple[float, str, float]] = field(default_factory=list)  # (t_s, landmark, error before)
    first_window: tuple[float, float] = (math.nan, math.nan)  # (mean, max) error
    last_window: tuple[float, float] = (math.nan, math.nan)
    rss: list[tuple[float, float]] = field(default_factory=list)  # (t_s, MB)
    arrivals: int = 0
    reroutes: int = 0
    uncertain: int = 0
    events: int = 0
    error: str = ""  # text of the first exception out of the navigator
    crashes: int = 0  # items whose processing raised (the walk goes on with the next item)
    walked_s: float = 0.0  # [s] of the walk navigated (< duration_s when stopped early by SIGTERM/SIGINT)
    window_s: float = WINDOW_S  # [s] length of the first and last windows
    wall_s: float = 0.0

    @property
    def rss_slope_mb_h(self) -> float:
        """Least-squares slope of RSS after the warm-up [MB/h]; NaN with fewer than 3 samples."""
        pts = [(t, m) for t, m in self.rss if t >= WARMUP_S]
        if len(pts) < 3:
            return math.nan
        t, m = np.array(pts).T
        return float(np.polyfit(t / 3600.0, m, 1)[0])

    @property
    def max_pre_fix_m(self) -> float:
        """Largest error just before a marker fix (NaN when no marker was fixed)."""
        return max((e for _, _, e in self.pre_fix), default=math.nan)

    def verdict(self) -> list[str]:
        """The bounds missed (empty when the soak passed)."""
        bad = []
        if self.error:
            bad.append(f"crashed {self.crashes} time(s), first: {self.error}")
        if not self.max_pre_fix_m <= BETWEEN_MARKERS_BOUND_M:
            bad.append(f"error before a marker fix {self.max_pre_fix_m:.2f} m > {BETWEEN_MARKERS_BOUND_M} m")
        if not self.last_window[0] <= self.first_window[0] + GROWTH_BOUND_M:
            bad.append(f"error grew: last {self.window_s / 60:.1f} min mean {self.last_window[0]:.2f} m vs "
                       f"first {self.first_window[0]:.2f} m")
        slope = self.rss_slope_mb_h
        if math.isfinite(slope) and slope > MEMORY_SLOPE_BOUND_MB_H:
            bad.append(f"memory grew {slope:.1f} MB/h > {MEMORY_SLOPE_BOUND_MB_H} MB/h")
        return bad

    def as_dict(self) -> dict:
        """Plain figures for ``--json``."""
        r = lambda v: None if not math.isfinite(v) else round(v, 3)  # noqa: E731
        return {
            "kind": "soak", "duration_s": r(self.duration_s), "distance_m": r(self.distance_m), "seed": self.seed,
            "walked_s": r(self.walked_s), "window_s": r(self.window_s), "poses": self.poses,
            "max_error_m": r(self.max_error_m), "max_pre_fix_m": r(self.max_pre_fix_m),
            "marker_passages": len(self.pre_fix), "first_window": [r(v) for v in self.first_window],
            "last_window": [r(v) for v in self.last_window], "rss_first_mb": r(self.rss[0][1]) if self.rss else None,
            "rss_last_mb": r(self.rss[-1][1]) if self.rss else None, "rss_slope_mb_h": r(self.rss_slope_mb_h),
            "arrivals": self.arrivals, "reroutes": self.reroutes, "uncertain": self.uncertain,
            "events": self.events, "crashes": self.crashes, "error": self.error, "wall_s": r(self.wall_s), "failed": self.verdict(),
        }


class _Watch:
    """Online bookkeeping of one soak: error per pose, marker passages, windows, RSS samples."""

    def __init__(self, result: SoakResult, truth) -> None:
        self.res = result
        self.ts = np.array([s.t_s for s in truth])
        self.xs = np.array([s.x_m for s in truth])
        self.ys = np.array([s.y_m for s in truth])
        self.errors: list[tuple[float, float]] = []  # (t_s, error) of every pose
        self.last_error_m = math.nan
        self._fix_t: dict[str, float] = {}
        self._next_sample_s = 0.0

    def pose(self, pose) -> None:
        tx = float(np.interp(pose.t_s, self.ts, self.xs))
        ty = float(np.interp(pose.t_s, self.ts, self.ys))
        err = math.hypot(pose.x_m - tx, pose.y_m - ty)
        self.errors.append((pose.t_s, err))
        self.res.max_error_m = max(self.res.max_error_m, err)
        self.res.poses += 1
        self.last_error_m = err

    def fixes(self, t_s: float, landmark_ids, error_before_m: float) -> None:
        for lm in landmark_ids:
            if t_s - self._fix_t.get(lm, -math.inf) > PASSAGE_GAP_S and math.isfinite(error_before_m):
                self.res.pre_fix.append((t_s, lm, error_before_m))
            self._fix_t[lm] = t_s

    def sample_due(self, t_s: float) -> bool:
        if t_s < self._next_sample_s:
            return False
        self._next_sample_s += SAMPLE_EVERY_S
        self.res.rss.append((t_s, rss_mb()))
        return True

    def minute_line(self, t_s: float) -> str:
        """Progress text: the last minute's max error, passages and RSS so far."""
        recent = [e for t, e in self.errors if t > t_s - SAMPLE_EVERY_S]
        worst = max(recent, default=math.nan)
        mean = sum(recent) / len(recent) if recent else math.nan
        return (f"t={t_s / 60:4.0f} min  error last min mean {mean:5.2f} max {worst:5.2f} m  overall max "
                f"{self.res.max_error_m:5.2f} m  marker passages {len(self.res.pre_fix)} (max error before a fix "
                f"{self.res.max_pre_fix_m:5.2f} m)  arrivals {self.res.arrivals}  RSS {self.res.rss[-1][1]:6.1f} MB")

    def crash(self, t_s: float, exc: Exception) -> None:
        """An exception out of the navigator at ``t_s``: the first one's text is kept, all are counted."""
        self.res.crashes += 1
        if not self.res.error:
            self.res.error = f"t={t_s:.2f} s {type(exc).__name__}: {exc}"

    def walked_m(self, t_s: float) -> float:
        """Length of the true path up to ``t_s`` [m]."""
        n = int(np.searchsorted(self.ts, t_s, side="right"))
        return float(np.sum(np.hypot(np.diff(self.xs[:n]), np.diff(self.ys[:n])))) if n > 1 else 0.0

    def windows(self, duration_s: float) -> None:
        if not self.errors:
            return
        t, e = np.array(self.errors).T
        w = self.res.window_s = min(WINDOW_S, duration_s / 3.0)
        for name, sel in (("first_window", t <= w), ("last_window", t >= duration_s - w)):
            if sel.any():
                setattr(self.res, name, (float(np.mean(e[sel])), float(np.max(e[sel]))))


def _next_engine(nav, graph, k: int):
    from runtime.guidance.engine import GuidanceEngine

    return GuidanceEngine(graph, SOAK_DESTINATIONS[k % len(SOAK_DESTINATIONS)], nav.engine.config)


def _drive(nav, graph, sim, watch: _Watch, progress: Callable[[float, str], None] | None,
           stop: Callable[[], bool]) -> None:
    """Feed the stream until its end or ``stop()``; switch destination on arrival; sample and trim every minute."""
    from runtime.values import FrameSample

    k = 0
    for item in sim.stream():
        watch.res.walked_s = item.t_s
        if isinstance(item, FrameSample) and stop():
            break
        before = len(nav.track)
        error_before_m = watch.last_error_m
        try:
            nav.feed(item)
        except Exception as exc:  # a finding: counted and reported, then the walk goes on (as an app would)
            watch.crash(item.t_s, exc)
        if len(nav.track) > before:
            watch.pose(nav.track[-1].pose)
        if isinstance(item, FrameSample):
            vision = getattr(nav.pipeline, "last_vision", None)
            fixes = getattr(vision, "fixes", ()) or ()
            if fixes:
                watch.fixes(item.t_s, [f.landmark_id for f in fixes], error_before_m)
        if nav.engine.arrived:
            _count(watch.res, nav.engine)
            k += 1
            nav.engine = _next_engine(nav, graph, k)
        if watch.sample_due(item.t_s):
            del nav.track[:-KEEP_TRACK]
            if progress is not None:
                progress(item.t_s, watch.minute_line(item.t_s))
    _count(watch.res, nav.engine)


def _count(res: SoakResult, engine) -> None:
    res.arrivals += int(engine.arrived)
    res.reroutes += engine.reroutes
    res.events += len(engine.events)
    res.uncertain += sum(1 for e in engine.events if e.kind == "uncertain")


def run_soak(duration_s: float = 3600.0, seed: int = 1,
             progress: Callable[[float, str], None] | None = None,
             stop: Callable[[], bool] = lambda: False) -> SoakResult:
    """Simulate and navigate the soak walk (see the module docstring); crashes are recorded, not raised.

    ``stop`` is polled at every camera frame: when it returns True the walk ends there and the
    figures cover what was walked (``walked_s``).
    """
    from runtime.nav.navigator import Navigator
    from runtime.sim import SimConfig, simulate
    from runtime.venue.graph import VenueGraph
    from runtime.venue.loader import find_venue, load_venue

    t0 = time.perf_counter()
    venue = load_venue(find_venue("demo-museum"))
    graph = VenueGraph(venue)
    cfg = SimConfig(stop_at_pois=True, duration_s=duration_s)
    sim = simulate(venue, list(SOAK_WAYPOINTS), cfg, seed, graph=graph)
    res = SoakResult(float(sim.duration_s), float(sim.distance_m), seed)
    first = sim.truth[0]
    nav = Navigator.create(venue, graph, SOAK_DESTINATIONS[0], sim.camera, mode="fused",
                           start=(first.x_m, first.y_m, first.heading_rad))
    watch = _Watch(res, sim.truth)
    try:
        _drive(nav, graph, sim, watch, progress, stop)
    except Exception as exc:  # a crash is a finding: report it with the figures so far
        res.error = f"{type(exc).__name__}: {exc}"
    watch.windows(res.walked_s)
    res.distance_m = watch.walked_m(res.walked_s)
    res.wall_s = time.perf_counter() - t0
    return res


def format_soak(res: SoakResult) -> str:
    """The soak figures as text lines."""
    lines = [
        f"soak: demo-museum, {res.walked_s / 60:.1f} of {res.duration_s / 60:.0f} min"
        f"{' (stopped early)' if res.walked_s < res.duration_s - 1.0 else ''}, {res.distance_m:.0f} m walked, seed {res.seed}, "
        f"{res.poses} poses, {res.wall_s:.0f} s wall",
        f"  arrivals {res.arrivals}, re-routes {res.reroutes}, 'uncertain' {res.uncertain}, events {res.events}",
        f"  max error {res.max_error_m:.2f} m; before marker fixes: max {res.max_pre_fix_m:.2f} m over "
        f"{len(res.pre_fix)} passages",
        f"  first {res.window_s / 60:.1f} min: mean {res.first_window[0]:.2f} m, max {res.first_window[1]:.2f} m; "
        f"last {res.window_s / 60:.1f} min: mean {res.last_window[0]:.2f} m, max {res.last_window[1]:.2f} m",
    ]
    if res.rss:
        lines.append(f"  RSS first {res.rss[0][1]:.1f} MB, last {res.rss[-1][1]:.1f} MB, "
                     f"slope after {WARMUP_S / 60:.0f} min {res.rss_slope_mb_h:.1f} MB/h ({len(res.rss)} samples)")
    if res.pre_fix:
        lines.append("  error before each marker fix [t s landmark m]: " + ", ".join(
            f"{t:.0f} {lm} {e:.2f}" for t, lm, e in res.pre_fix))
    if res.error:
        lines.append(f"  CRASH ({res.crashes} item(s) raised; the walk went on): {res.error}")
    bad = res.verdict()
    lines.append("PASS: bounded between markers, no error or memory growth" if not bad else "FAIL: " + "; ".join(bad))
    return "\n".join(lines)


def run_soak_command(args) -> int:
    """``arianna eval --soak [MINUTES] [--json]`` (seed 1): 0 when every bound holds, else 1."""
    import json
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

    import signal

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
