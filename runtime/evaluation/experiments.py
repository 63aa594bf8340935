"""The paper's section VII in simulation: one seeded walk, tracked in every mode, scored against truth.

A walk simulates a scenario (``runtime.sim.scenarios.SCENARIOS``: "s-path", "q-path", "outdoor")
once and feeds the same merged sensor stream, item by item, to one tracking pipeline per mode:

* ``pdr``: the paper's PDR-only baseline (no vision at all);
* ``quantized``: the paper's CNN comparison (Fig. 10): vision reduced to a left/right-of-tape signal;
* ``fused``: the full tracker (tape heading and lateral offset, optical flow, markers).

Every mode's poses also go through its own online map matcher, so the map-matched along-track
error (as the navigator reports it, :mod:`runtime.nav.accuracy`) is given beside the raw tracker
errors. Truth is the simulator's own; the start pose is
known in every mode (as in the paper), so the comparison is fair.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field


from runtime.evaluation.faults import Fault, apply_fault
from runtime.fusion.accuracy import score_track
from runtime.fusion.pipeline import TrackingPipeline
from runtime.mapmatch.hmm import MapMatcher
from runtime.nav.accuracy import nav_accuracy
from runtime.nav.navigator import NavRecord
from runtime.values import FrameSample, Pose
from runtime.venue.graph import VenueGraph
from runtime.venue.loader import find_venue, load_venue

__all__ = ["MODES", "RunScores", "WalkResult", "run_walk"]

MODES = ("pdr", "quantized", "fused")


@dataclass(frozen=True)
class RunScores:
    """Scores of one walk tracked in one mode.

    Attributes:
        checkpoint_mean_m, checkpoint_max_m: position error at the true step events [m].
        end_error_m: distance between the last pose and the true end point [m];
            end_error_pct: the same as % of the walked distance.
        along_rms_m: RMS along-track error of the map-matched position on the path walked, every
            match counted (``runtime.nav.accuracy``); right_tape_along_rms_m: the same on the
            right tape only (matches on another tape dropped, as before); right_edge_pct: % of
            matches on the tape truly walked.
        sigma1_pct, sigma2_pct: % of poses whose error is within 1 / 2 stated sigmas.
        nees68: 68.3rd percentile of the position NEES e' P^-1 e of the stated covariance (2.30 when
            calibrated; sqrt(nees68 / 2.30) is the factor the sigma is off by).
        gated: measurements refused by the Mahalanobis gate.
        cpu_s: CPU time spent in this mode's pipeline and matcher (simulation excluded) [s].
    """

    scenario: str
    mode: str
    seed: int
    distance_m: float
    duration_s: float
    checkpoint_mean_m: float
    checkpoint_max_m: float
    end_error_m: float
    end_error_pct: float
    along_rms_m: float
    right_edge_pct: float
    n_poses: int
    gated: int
    cpu_s: float
    right_tape_along_rms_m: float = math.nan
    sigma1_pct: float = math.nan
    sigma2_pct: float = math.nan
    nees68: float = math.nan

    def as_dict(self) -> dict:
        """Plain dict for ``--json``."""
        return {k: (round(v, 4) if isinstance(v, float) else v) for k, v in self.__dict__.items()}


@dataclass
class WalkResult:
    """One simulated walk and what each mode made of it."""

    scenario: str
    seed: int
    scores: dict[str, RunScores]
    tracks: dict[str, list[tuple[float, float, float]]] = field(default_factory=dict)  # mode -> (t, x, y)
    truth: list[tuple[float, float, float]] = field(default_factory=list)  # (t, x, y)
    errors: dict[str, str] = field(default_factory=dict)  # mode -> exception text when a mode crashed


class _ModeRun:
    """One mode's pipeline and matcher over the shared stream."""

    def __init__(self, mode: str, venue, graph: VenueGraph, camera, start) -> None:
        self.mode = mode
        self.matcher = MapMatcher(graph)
        self.pipe = TrackingPipeline(venue, graph, camera, mode=mode, tape_reference=self.matcher.tape_reference,
                                     start=start)
        self.poses: list[Pose] = []
        self.records: list[NavRecord] = []
        self.cpu_s = 0.0
        self.error = ""

    def feed(self, item) -> None:
        if self.error or (self.mode == "pdr" and isinstance(item, FrameSample)):
            return  # the baseline never looks at the camera: skip the cost too
        t0 = time.process_time()
        try:
            pose = self.pipe.process(item)
            if pose is not None:
                vis = self.pipe.last_vision
                visible = bool(vis is not None and getattr(vis, "tape", None) is not None and vis.tape.visible)
                match = self.matcher.update(pose, tape_visible=visible)
                self.poses.append(pose)
                self.records.append(NavRecord(pose, match, visible))
        except Exception as exc:  # a crash is an outcome the fault table must show, not hide
            self.error = f"{type(exc).__name__}: {exc}"
        self.cpu_s += time.process_time() - t0


def run_walk(
    scenario: str,
    seed: int,
    modes: Iterable[str] = MODES,
    *,
    fault: Fault | None = None,
    config_overrides: dict | None = None,
    keep_tracks: bool = False,
    on_item: Callable[[float], None] | None = None,
) -> WalkResult:
    """Simulate ``scenario`` with ``seed`` once and track it in every mode of ``modes``.

    Args:
        fault: optional fault: injected into the stream, the venue the runtime is given, the
            simulator's set-up (``Fault.sim``) and the camera model the runtime is given
            (``Fault.camera``), as the fault table does.
        config_overrides: SimConfig fields to replace (e.g. ``duration_s`` for a soak).
        keep_tracks: keep (t, x, y) of every pose and of the truth for plots.
        on_item: called with the time of every stream item (progress).
    """
    from runtime.sim import simulate
    from runtime.sim.scenarios import get_scenario

    sc = get_scenario(scenario)
    venue = load_venue(find_venue(sc.venue_id))
    config = sc.settings().with_(**(config_overrides or {}))
    if fault is not None and fault.sim is not None:
        config = fault.sim(config)  # the physical set-up changes (e.g. a landscape render)
    sim = simulate(venue, list(sc.waypoints), config, seed)
    runtime_venue = fault.venue(venue) if fault is not None and fault.venue is not None else venue
    camera = fault.camera(sim.meta.camera) if fault is not None and fault.camera is not None else sim.meta.camera
    graph = VenueGraph(runtime_venue)
    first = sim.truth[0]
    runs = [_ModeRun(m, runtime_venue, graph, camera, (first.x_m, first.y_m, first.heading_rad))
            for m in modes]
    stream: Iterable = sim.stream()
    if fault is not None:
        stream = apply_fault(fault, stream, seed)
    for item in stream:
        for r in runs:
            r.feed(item)
        if on_item is not None:
            on_item(item.t_s)
    truth = list(sim.truth)
    step_times = [s.t_s for s in sim.truth_steps]
    result = WalkResult(scenario, seed, {})
    for r in runs:
        if r.error:
            result.errors[r.mode] = r.error
        result.scores[r.mode] = _score(scenario, seed, r, graph, sim, truth, step_times)
        if keep_tracks:
            result.tracks[r.mode] = [(p.t_s, p.x_m, p.y_m) for p in r.poses]
    if keep_tracks:
        result.truth = [(s.t_s, s.x_m, s.y_m) for s in truth]
    return result


def _score(scenario: str, seed: int, r: _ModeRun, graph: VenueGraph, sim, truth, step_times) -> RunScores:
    nan = math.nan
    ts = score_track(r.poses, truth, step_times) if r.poses else None
    nav = nav_accuracy(graph, truth, r.records)
    return RunScores(
        scenario=scenario,
        mode=r.mode,
        seed=seed,
        distance_m=float(sim.distance_m),
        duration_s=float(truth[-1].t_s - truth[0].t_s) if truth else 0.0,
        checkpoint_mean_m=float(ts.checkpoint_mean_m) if ts else nan,
        checkpoint_max_m=float(ts.checkpoint_max_m) if ts else nan,
        end_error_m=float(ts.end_error_m) if ts else nan,
        end_error_pct=float(ts.end_error_pct) if ts else nan,
        along_rms_m=nav.walked_along_rms_m,
        right_edge_pct=nav.right_edge_pct,
        n_poses=len(r.poses),
        gated=r.pipe.stats.total_gated,
        cpu_s=r.cpu_s,
        right_tape_along_rms_m=nav.along_rms_m,
        sigma1_pct=nav.sigma1_pct,
        sigma2_pct=nav.sigma2_pct,
        nees68=nav.nees68,
    )

