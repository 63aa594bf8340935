"""Where the runtime's CPU goes, stage by stage, on a simulated walk; mixed against geometric tape detection.

The navigator is built as :meth:`Navigator.create` builds it (with the vision stage made up
front, so its parts can be timed) and run on the demo museum's walk (``bench_realtime``'s walk,
shorter) in this process, the walk simulated first and held in memory (~1.7 MB per second of walk),
so that no rendering runs between the items and the stages are timed as the navigator runs them
on a recording. A wrap-timer sits on each stage's entry point (tape detector, optical
flow, ArUco locator, QR decoder, PDR, tracker updates, map matcher, guidance, and the glue around
them); each timer counts its own CPU time minus the timers nested inside it, so the shares add
up to the whole of ``Navigator.feed``.

A shadow geometric-scheme tape detector runs on every frame beside the navigator's mixed one
(timed apart, its output unused), which gives the mixed scheme's cost against geometry on every
frame, on a continuous walk: colour every frame, geometric re-sampling every second and while the
tape is lost. The comparison is like for like, path detection against path detection: the mixed
detector's junction search (:func:`runtime.vision.junction.detect_junction`, on the frames whose
colour blobs look branching) is timed as a stage of its own, since the geometric scheme does no
junction search at all; :attr:`Breakdown.junction_s` gives it per frame, and
:attr:`Breakdown.mixed_with_junction_ratio` the ratio with it.

The timers cost CPU themselves (~1.5-2 us per timed call here, against ~10 us of work in a PDR
update): :meth:`StageClock.calibrate` measures that and every stage is given without it. The same
walk is also fed once to a navigator without timers (:attr:`Breakdown.untimed_cpu_s`): the stages'
sum comes out ~5-15 % above it (2026-12-22, 40 s walk, the machine loaded: untimed 0.38-0.45 s,
the stages 0.43-0.45 s without the shadow detector, 0.46-0.48 s with it): a timer costs more in
the walk than in the calibration's tight loop, and the shadow's geometric passes leave the caches
colder for the stages after them.
"""

from __future__ import annotations

import math
import time
from collections import defaultdict
from collections.abc import Callable
from dataclasses import dataclass

from runtime.evaluation.bench_realtime import WalkSpec, _simulation

__all__ = ["JUNCTION_STAGE", "TAPE_PARTS", "TAPE_STAGE", "Breakdown", "StageClock", "StageShare", "instrument",
           "instrument_tape", "measure_breakdown", "tape_stages"]

JUNCTION_STAGE = "vision: junction search"
TAPE_STAGE = "vision: tape (mixed), the rest"  # the mixed detector's own code around the parts below
#: the tape detector's parts, timed as stages of their own (module functions as :mod:`runtime.vision.tape`
#: calls them): what the mixed detector's per-frame cost is made of
TAPE_PARTS = {
    "detect_color_tape": "vision: tape, colour fit (masks, moments, line)",
    "tape_ok": "vision: tape, band evidence (no false tape)",
    "bent_ok": "vision: tape, band evidence (no false tape)",
    "curved_ok": "vision: tape, band evidence (no false tape)",
    "branches_ok": "vision: tape, band evidence (no false tape)",
    "detect_geometric_tape": "vision: tape, geometric pass",
    "resample_models": "vision: tape, colour re-sampling",
    "resample_single": "vision: tape, colour re-sampling",
    "main_blobs": "vision: tape, main blobs (specks dropped)",
}


def tape_stages() -> tuple[str, ...]:
    """The stages the mixed tape detector's CPU is split into (its junction search apart)."""
    return (TAPE_STAGE, *dict.fromkeys(TAPE_PARTS.values()))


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


class StageClock:
    """Wrap-timers with exclusive accounting (a timer's own time minus its nested timers').

    A timer costs CPU of its own (two clock reads, ~1 us each here, and the wrapper's Python):
    on a stage called 100 times per second of walk with ~10 us of work per call that is a third of
    what the stage seems to cost. :meth:`calibrate` measures it (what one timed call books to its
    own stage, and what a timed call nested in another books to the outer one), and
    :meth:`shares` takes it out of every stage, by its calls and its nested calls.
    """

    def __init__(self, clock: Callable[[], float] = time.process_time) -> None:
        self.clock = clock
        self.cpu_s: dict[str, float] = defaultdict(float)
        self.calls: dict[str, int] = defaultdict(int)
        self.nested_calls: dict[str, int] = defaultdict(int)  # timed calls (and apart runs) made inside the stage
        self._stack: list[list] = []  # [nested CPU [s], stage] of every timer running
        self._apart = 0  # > 0 inside apart(): the timers there count nothing
        self.own_s = 0.0  # [s] CPU a timed call books to its own stage by being timed (calibrate)
        self.parent_s = 0.0  # [s] CPU a timed call books to the stage it runs in by being timed (calibrate)

    def wrap(self, stage: str, fn: Callable) -> Callable:
        """``fn`` timed under ``stage`` (not inside :meth:`apart`)."""

        def timed(*args, **kwargs):
            if self._apart:
                return fn(*args, **kwargs)
            t0 = self.clock()
            self._stack.append([0.0, stage])
            try:
                return fn(*args, **kwargs)
            finally:
                dt = self.clock() - t0
                nested = self._stack.pop()[0]
                self.cpu_s[stage] += dt - nested
                self.calls[stage] += 1
                if self._stack:
                    self._stack[-1][0] += dt
                    self.nested_calls[self._stack[-1][1]] += 1

        return timed

    def apart(self, fn: Callable, *args, **kwargs) -> float:
        """Run ``fn`` outside every stage (its time is taken out of the enclosing timer, and timers
        inside it count nothing); its CPU [s]."""
        t0 = self.clock()
        self._apart += 1
        try:
            fn(*args, **kwargs)
        finally:
            self._apart -= 1
        dt = self.clock() - t0
        if self._stack:
            self._stack[-1][0] += dt
            self.nested_calls[self._stack[-1][1]] += 1
        return dt

    def calibrate(self, n: int = 2000, rounds: int = 5) -> None:
        """Measure what timing costs (``own_s``, ``parent_s``): ``n`` timed calls of a function that
        does nothing, inside one timed call, against the same calls untimed; the least of ``rounds``
        (the machine is shared: the least disturbed round)."""
        own, parent = math.inf, math.inf
        for _ in range(rounds):
            probe = StageClock(self.clock)
            inner = probe.wrap("inner", _nothing)
            probe.wrap("outer", _call_n)(inner, n)
            t0 = self.clock()
            _call_n(_nothing, n)
            plain = self.clock() - t0
            own = min(own, probe.cpu_s["inner"] / n)
            parent = min(parent, (probe.cpu_s["outer"] - plain) / n)
        self.own_s, self.parent_s = max(own, 0.0), max(parent, 0.0)

    def timers_s(self, stage: str) -> float:
        """CPU the timers themselves put into ``stage`` [s] (0 before :meth:`calibrate`)."""
        return self.calls.get(stage, 0) * self.own_s + self.nested_calls.get(stage, 0) * self.parent_s

    def stage_s(self, stage: str) -> float:
        """The CPU of ``stage`` without what the timers themselves cost in it [s]."""
        return max(self.cpu_s.get(stage, 0.0) - self.timers_s(stage), 0.0)

    def shares(self) -> list[StageShare]:
        """Every stage, most expensive first, with its share of the total (the timers' own cost taken out)."""
        cpu = {s: self.stage_s(s) for s in self.cpu_s}
        total = sum(cpu.values()) or 1.0
        rows = [StageShare(s, c, self.calls[s], 100.0 * c / total) for s, c in cpu.items()]
        return sorted(rows, key=lambda r: -r.cpu_s)


def _nothing() -> None:
    return None


def _call_n(fn: Callable[[], None], n: int) -> None:
    for _ in range(n):
        fn()


def instrument(nav, clock: StageClock) -> Callable[[], None]:
    """Put a timer on every stage entry point of a navigator built with a ready vision stage.

    The timers sit on the instances, except the QR decoder, the junction search and the tape
    detector's parts (``TAPE_PARTS``), module functions as :mod:`runtime.vision.markers` and
    :mod:`runtime.vision.tape` call them; the returned function puts those back.
    """
    import runtime.vision.markers as markers_mod

    qr_decoder = markers_mod.decode_qr

    pipe, vision = nav.pipeline, nav.pipeline._vision
    nav.feed = clock.wrap("navigator (bookkeeping)", nav.feed)
    for name in ("advance", "pose"):  # the navigator's entry points (it builds only the poses it keeps)
        setattr(pipe, name, clock.wrap("tracking pipeline (association)", getattr(pipe, name)))
    pipe.tape_reference = clock.wrap("map matcher", pipe.tape_reference)
    tracker = pipe.tracker
    for name in ("advance_imu", "advance_to", "apply_tape", "on_flow", "on_marker", "on_junction"):
        setattr(tracker, name, clock.wrap("EKF (tracker updates)", getattr(tracker, name)))
    tracker.pdr.update = clock.wrap("PDR (steps, heading)", tracker.pdr.update)
    vision.process = clock.wrap("vision (resize, scale)", vision.process)
    vision.flow.update = clock.wrap("vision: optical flow", vision.flow.update)
    if vision.markers is not None:
        vision.markers.detect = clock.wrap("markers: ArUco + pose", vision.markers.detect)
        markers_mod.decode_qr = clock.wrap("markers: QR", markers_mod.decode_qr)
    undo_tape = instrument_tape(clock)  # inside the mixed detector's timer
    nav.matcher.update = clock.wrap("map matcher", nav.matcher.update)
    nav.engine.update = clock.wrap("guidance", nav.engine.update)

    def undo() -> None:
        markers_mod.decode_qr = qr_decoder
        undo_tape()

    return undo


def instrument_tape(clock: StageClock) -> Callable[[], None]:
    """Timers on the tape detector's junction search and its parts (``TAPE_PARTS``), the module
    functions as :mod:`runtime.vision.tape` calls them; the returned function puts them back."""
    import runtime.vision.tape as tape_mod

    names = ("detect_junction", *TAPE_PARTS)
    saved = {name: getattr(tape_mod, name) for name in names}
    for name, fn in saved.items():
        setattr(tape_mod, name, clock.wrap(JUNCTION_STAGE if name == "detect_junction" else TAPE_PARTS[name], fn))

    def undo() -> None:
        for name, fn in saved.items():
            setattr(tape_mod, name, fn)

    return undo


@dataclass(frozen=True)
class Breakdown:
    """Where the runtime's CPU went over one walk, and the tape detector against geometry on every frame.

    Attributes:
        shares: exclusive CPU per stage, most expensive first; duration_s: walk length [s].
        frames: frames the tape detector ran on (the vision stage may skip some, see
            ``runtime.vision.rates``); mixed_s, geometric_s: mean CPU per such frame of the
            navigator's mixed tape detector (its junction search apart) and of a shadow
            geometric-scheme detector on it [s]; junction_s: the mixed detector's junction search
            per such frame [s].
        errors, first_errors: items on which the navigator raised, as in :class:`WalkCost`.
        timers_s: the timers' own CPU, taken out of the stages (and of ``mixed_s``) [s];
        timer_own_s, timer_parent_s: what one timed call costs its stage and the stage it runs in
            (:meth:`StageClock.calibrate`) [s]; timed_calls: timed calls in all.
        untimed_cpu_s: CPU of the same walk fed to a navigator without timers [s] (NaN: not run):
            what the stages' sum, the timers' cost taken out, should come near.
    """

    shares: list[StageShare]
    duration_s: float
    frames: int
    mixed_s: float
    geometric_s: float
    errors: int = 0
    first_errors: tuple[str, ...] = ()
    junction_s: float = 0.0
    timers_s: float = 0.0
    timer_own_s: float = 0.0
    timer_parent_s: float = 0.0
    timed_calls: int = 0
    untimed_cpu_s: float = math.nan

    @property
    def stages_s(self) -> float:
        """The stages' CPU summed, the timers' own cost taken out [s]."""
        return sum(s.cpu_s for s in self.shares)

    @property
    def mixed_ratio(self) -> float:
        """Mixed scheme (path detection) over geometric scheme on every frame."""
        return self.mixed_s / self.geometric_s if self.geometric_s > 0 else math.nan

    @property
    def mixed_with_junction_ratio(self) -> float:
        """The same with the mixed detector's junction search counted in."""
        return (self.mixed_s + self.junction_s) / self.geometric_s if self.geometric_s > 0 else math.nan


def _shadow_geometric(vision, clock: StageClock) -> dict[str, float]:
    """Also run a geometric-scheme detector on every frame the mixed one sees (timed apart, not fed on).

    The shadow runs second, on a frame the mixed detector has just read; run first on every other
    frame instead, it cost the same within 0-4 % (60 s walk: 1182 vs 1182 us, 1347 vs 1291 us).
    """
    from runtime.vision.tape import TapeDetector

    det = vision.tape
    shadow = TapeDetector(det.camera, det.left_name, det.right_name, det.band_width_m, "geometric")
    mixed = clock.wrap(TAPE_STAGE, det.detect)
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
    from runtime.nav.navigator import Navigator
    from runtime.nav.session import start_from_place
    from runtime.vision.pipeline import VisionPipeline

    venue, graph, sim = _simulation(spec)
    items = list(sim.stream())  # rendered first: the simulator's work between items would leave each stage cold
    start = start_from_place(graph, spec.waypoints[0], spec.destination)
    untimed_cpu_s = _untimed(venue, graph, spec, sim.camera, start, items)
    vision = VisionPipeline(sim.camera, venue, "mixed", markers=True)  # as the tracker builds it; made here to be timed
    nav = Navigator.create(venue, graph, spec.destination, sim.camera, mode="fused", start=start, vision=vision)
    clock = StageClock()
    clock.calibrate()
    undo = instrument(nav, clock)
    shadow = _shadow_geometric(vision, clock)
    errors: list[str] = []
    try:
        for item in items:
            try:
                nav.feed(item)
            except Exception as exc:  # counted and reported like the walks' (see _feed_all)
                errors.append(f"t={item.t_s:.2f} s {type(item).__name__}: {type(exc).__name__}: {exc}")
    finally:
        undo()
    if progress is not None:
        progress(f"breakdown walk of {sim.duration_s:.0f} s done")
    n = max(int(shadow["frames"]), 1)
    mixed_s = sum(clock.stage_s(stage) for stage in tape_stages())  # the detector and its parts
    timers_s = sum(clock.cpu_s.values()) - sum(clock.stage_s(s) for s in clock.cpu_s)
    return Breakdown(clock.shares(), sim.duration_s, int(shadow["frames"]), mixed_s / n, shadow["geometric_s"] / n,
                     len(errors), tuple(errors[:3]), clock.stage_s(JUNCTION_STAGE) / n, timers_s, clock.own_s,
                     clock.parent_s, sum(clock.calls.values()), untimed_cpu_s)


def _untimed(venue, graph, spec: WalkSpec, camera, start, items: list) -> float:
    """CPU of the walk's items fed to a navigator without timers [s] (exceptions counted by the timed run)."""
    from runtime.nav.navigator import Navigator

    nav = Navigator.create(venue, graph, spec.destination, camera, mode="fused", start=start)
    t0 = time.process_time()
    for item in items:
        try:
            nav.feed(item)
        except Exception:  # noqa: BLE001  (the timed run reports them)
            pass
    return time.process_time() - t0
