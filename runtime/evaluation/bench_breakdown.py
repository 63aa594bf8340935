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
    """Wrap-timers with exclusive accounting (a timer's own time minus its nested timers')."""

    def __init__(self, clock: Callable[[], float] = time.process_time) -> None:
        self.clock = clock
        self.cpu_s: dict[str, float] = defaultdict(float)
        self.calls: dict[str, int] = defaultdict(int)
        self._stack: list[float] = []
        self._apart = 0  # > 0 inside apart(): the timers there count nothing

    def wrap(self, stage: str, fn: Callable) -> Callable:
        """``fn`` timed under ``stage`` (not inside :meth:`apart`)."""

        def timed(*args, **kwargs):
            if self._apart:
                return fn(*args, **kwargs)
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
            self._stack[-1] += dt
        return dt

    def shares(self) -> list[StageShare]:
        """Every stage, most expensive first, with its share of the total."""
        total = sum(self.cpu_s.values()) or 1.0
        rows = [StageShare(s, c, self.calls[s], 100.0 * c / total) for s, c in self.cpu_s.items()]
        return sorted(rows, key=lambda r: -r.cpu_s)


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
    """

    shares: list[StageShare]
    duration_s: float
    frames: int
    mixed_s: float
    geometric_s: float
    errors: int = 0
    first_errors: tuple[str, ...] = ()
    junction_s: float = 0.0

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
    vision = VisionPipeline(sim.camera, venue, "mixed", markers=True)  # as the tracker builds it; made here to be timed
    nav = Navigator.create(venue, graph, spec.destination, sim.camera, mode="fused", start=start, vision=vision)
    clock = StageClock()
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
    mixed_s = sum(clock.cpu_s.get(stage, 0.0) for stage in tape_stages())  # the detector and its parts
    return Breakdown(clock.shares(), sim.duration_s, int(shadow["frames"]), mixed_s / n, shadow["geometric_s"] / n,
                     len(errors), tuple(errors[:3]), clock.cpu_s.get(JUNCTION_STAGE, 0.0) / n)
