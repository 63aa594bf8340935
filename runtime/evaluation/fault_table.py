"""``arianna eval --faults``: the navigator under every injected fault, one row per fault (issue 9).

One seeded walk in demo-museum (``FULL_ROUTE``: entrance to the painting gallery, ~63 m, four turns,
past the QR entrance marker and the hall, east and crossing ArUco markers; ``--quick``:
``QUICK_ROUTE``, entrance to the toilets, ~33 m, two turns) is simulated once per fault with the
same seed, the fault of :mod:`runtime.evaluation.faults` is applied to the stream (or to the venue
the runtime is given; a fault may also change the simulated set-up, e.g. the camera of a phone in
landscape, and the camera model the runtime is given) and the fused
:class:`~runtime.nav.navigator.Navigator` runs on it.

Outcome per fault, against the simulator's truth:

* crashed: the exception text (a crash is a finding, never hidden);
* arrived, and the truth's distance to the goal at the arrival event [m];
* end error |last pose - truth| [m]; max along-track error of the map match on the right tape [m];
* turn prompts before their turn / prompted turns of the true route (:func:`runtime.nav.accuracy.turn_checks`);
* wrong instructions: a turn prompt at a node not on the true route, or for the wrong direction
  there (left/right/straight by :func:`runtime.guidance.wording.turn_class`), and every
  ``wrong_way`` warning (the simulated walker never walks the wrong way);
* uncertain: "Position uncertain, walk on to the next marker" events;
* recovered: the error of the last pose is under ``RECOVERED_M`` (the input is clean again by then).

Clock faults shift the stream's clock; every pose and event time is mapped back to the truth's
clock (t_true = t - jump for what came after the jump) before it is scored.
"""

from __future__ import annotations

import math
import sys
import time
from dataclasses import dataclass, field, replace

from runtime.evaluation.faults import STREAM_FAULTS, VENUE_FAULTS, Fault, apply_fault

__all__ = ["FULL_ROUTE", "QUICK_ROUTE", "FaultOutcome", "ALL_FAULTS", "run_fault", "run_fault_table",
           "format_fault_table", "wrong_instructions", "ClockMapper"]

FULL_ROUTE = ("entrance", "gallery")
QUICK_ROUTE = ("entrance", "toilets")
SEED = 3
RECOVERED_M = 1.5  # [m] end error under this counts as recovered (the guidance's uncertainty bound)
ALL_FAULTS: tuple[Fault, ...] = STREAM_FAULTS + VENUE_FAULTS


@dataclass
class FaultOutcome:
    """One row of the fault table ([m] distances; NaN when not measurable)."""

    fault: str
    description: str
    crashed: str = ""
    arrived: bool = False
    arrival_to_goal_m: float = math.nan
    end_error_m: float = math.nan
    along_max_m: float = math.nan
    turns_in_time: int = 0
    turns_total: int = 0
    wrong: int = 0
    uncertain: int = 0
    reroutes: int = 0
    recovered: bool = False
    notes: list[str] = field(default_factory=list)
    wall_s: float = 0.0

    @property
    def survived(self) -> bool:
        """Kept running, arrived, no wrong instruction, every turn prompted in time, recovered."""
        return (not self.crashed and self.arrived and self.wrong == 0 and self.recovered
                and self.turns_in_time == self.turns_total)

    def as_dict(self) -> dict:
        """Plain figures for ``--json``."""
        out = {}
        for k, v in self.__dict__.items():
            out[k] = (None if not math.isfinite(v) else round(v, 3)) if isinstance(v, float) else v
        out["survived"] = self.survived
        return {"kind": "fault", **out}


class ClockMapper:
    """Maps stream times back to the truth's clock for a clock-jump fault (identity otherwise).

    ``clock`` = (at_s, jump_s): every item at or after ``at_s`` was shifted by ``jump_s``. After a
    forward jump the shifted items are those at or after ``at_s``; after a backward jump, every item
    from the first one that goes back in time on.
    """

    def __init__(self, clock: tuple[float, float] | None) -> None:
        self.clock = clock
        self.jumped = False
        self._max_t_s = -math.inf
        self._true: dict[float, float] = {}

    def item(self, t_s: float) -> None:
        """See the next stream item's time (in stream order)."""
        if self.clock is not None and not self.jumped:
            at_s, jump_s = self.clock
            if (jump_s > 0 and t_s >= at_s) or (jump_s < 0 and t_s < self._max_t_s + jump_s / 2):
                self.jumped = True
        self._max_t_s = max(self._max_t_s, t_s)

    def true_t(self, t_s: float) -> float:
        """The truth's time of a stream time seen now; remembered for :meth:`lookup`."""
        out = t_s - self.clock[1] if self.jumped and self.clock is not None else t_s
        self._true[t_s] = out
        return out

    def lookup(self, t_s: float) -> float:
        """The truth's time of a stream time seen before (a NaN stays NaN)."""
        return self._true.get(t_s, t_s)


def _direction(angle_rad: float) -> str:
    from runtime.guidance.wording import turn_class

    if turn_class(angle_rad) == "straight":
        return "straight"
    return "left" if angle_rad > 0 else "right"


def wrong_instructions(true_route, events) -> list[str]:
    """Turn prompts at a node off ``true_route`` or for the wrong direction, and wrong-way warnings."""
    turns = {t.node_id: t for t in true_route.turns}
    bad = []
    for ev in events:
        if ev.kind == "wrong_way":
            bad.append(f"t={ev.t_s:.1f} s wrong-way warning: {ev.text}")
        if ev.kind != "turn":
            continue
        node = ev.extra.get("node_id", "")
        if node not in turns:
            bad.append(f"t={ev.t_s:.1f} s at {node}, not on the route: {ev.text}")
        elif _direction(float(ev.extra.get("angle_rad", 0.0))) != _direction(turns[node].angle_rad):
            bad.append(f"t={ev.t_s:.1f} s wrong direction at {node} (route: {_direction(turns[node].angle_rad)}): "
                       f"{ev.text}")
    return bad


def _retimed(nav, clock: ClockMapper):
    """Track records, turn passes and arrival of ``nav`` on the truth's clock."""
    records = [replace(r, pose=replace(r.pose, t_s=clock.lookup(r.pose.t_s))) for r in nav.track]
    passes = [replace(p, t_s=clock.lookup(p.t_s), far_t_s=clock.lookup(p.far_t_s), near_t_s=clock.lookup(p.near_t_s))
              for p in nav.engine.turn_passes]
    arrival = next((e for e in nav.engine.events if e.kind == "arrival"), None)
    if arrival is not None:
        arrival = replace(arrival, t_s=clock.lookup(arrival.t_s))
    return records, passes, arrival


def _feed(nav, stream, clock: ClockMapper) -> str:
    """Run the navigator over the stream; the exception text if it crashed."""
    try:
        for item in stream:
            clock.item(item.t_s)
            n = len(nav.track)
            nav.feed(item)
            for rec in nav.track[n:]:  # events carry the time of the pose they were emitted at
                clock.true_t(rec.pose.t_s)
    except Exception as exc:  # the table reports crashes; it must not stop at the first one
        return f"{type(exc).__name__}: {exc}"
    return ""


def run_fault(fault: Fault, route: tuple[str, str] = FULL_ROUTE, seed: int = SEED,
              overrides: dict | None = None) -> FaultOutcome:
    """Simulate the walk, inject ``fault``, navigate and score it (see the module docstring)."""
    from runtime.nav.navigator import Navigator
    from runtime.sim import simulate
    from runtime.sim.scenarios import SCENARIOS
    from runtime.venue.graph import VenueGraph
    from runtime.venue.loader import find_venue, load_venue

    t0 = time.perf_counter()
    out = FaultOutcome(fault.name, fault.description)
    venue = load_venue(find_venue("demo-museum"))
    graph = VenueGraph(venue)
    config = SCENARIOS["demo"].config.with_(**(overrides or {}))
    sim = simulate(venue, list(route), fault.sim(config) if fault.sim is not None else config, seed, graph=graph)
    camera = fault.camera(sim.camera) if fault.camera is not None else sim.camera
    rt_venue = fault.venue(venue) if fault.venue is not None else venue
    rt_graph = VenueGraph(rt_venue) if rt_venue is not venue else graph
    first = sim.truth[0]
    nav = Navigator.create(rt_venue, rt_graph, route[1], camera, mode="fused",
                           start=(first.x_m, first.y_m, first.heading_rad), keep_track=None)  # _feed reads nav.track[n:]
    clock = ClockMapper(fault.clock)
    out.crashed = _feed(nav, apply_fault(fault, sim.stream(), seed), clock)
    _score(out, nav, graph, sim, route[0], clock)
    out.wall_s = time.perf_counter() - t0
    return out


def _turns_in_time(nodes: list[str], checks) -> int:
    """Turns of the true route whose first pass was prompted before the walker got there.

    The engine records a pass each time its along-route distance crosses a turn, so a pose that
    jitters back and forth over a node passes it twice: only the first counts; a turn never
    passed (the walk did not get there, or no prompt was given) is not in time.
    """
    first: dict[str, bool] = {}
    for c in checks:
        first.setdefault(c.node_id, c.ok)
    return sum(1 for n in nodes if first.get(n, False))


def _score(out: FaultOutcome, nav, graph, sim, start: str, clock: ClockMapper) -> None:
    from runtime.guidance.turns import prompted_turns
    from runtime.nav.accuracy import nav_accuracy, turn_checks

    truth = list(sim.truth)
    true_route = graph.route(start, graph.resolve(nav.engine.destination.id))
    records, passes, arrival = _retimed(nav, clock)
    engine = nav.engine
    out.arrived = engine.arrived
    nodes = [t.turn.node_id for t in prompted_turns(graph.venue, true_route, engine.config)]
    out.turns_total = len(nodes)
    out.turns_in_time = _turns_in_time(nodes, turn_checks(graph, truth, passes))
    bad = wrong_instructions(true_route, engine.events)
    out.wrong, out.notes = len(bad), bad
    out.uncertain = sum(1 for e in engine.events if e.kind == "uncertain")
    out.reroutes = engine.reroutes
    if records:
        acc = nav_accuracy(graph, truth, records, passes, arrival, engine.goal)
        out.end_error_m, out.along_max_m = acc.end_m, acc.along_max_m
        out.arrival_to_goal_m = acc.arrival_to_goal_m
        out.recovered = acc.end_m < RECOVERED_M


_COLUMNS = ("fault", "crash", "arrived (to goal m)", "end m", "along max m", "turns ok/all", "wrong", "uncertain",
            "reroutes", "recovered")


def _cells(o: FaultOutcome) -> tuple[str, ...]:
    f = lambda v: "-" if not math.isfinite(v) else f"{v:.2f}"  # noqa: E731
    arrived = f"yes ({f(o.arrival_to_goal_m)})" if o.arrived else "NO"
    return (o.fault, "CRASH" if o.crashed else "no", arrived, f(o.end_error_m), f(o.along_max_m),
            f"{o.turns_in_time}/{o.turns_total}", str(o.wrong), str(o.uncertain), str(o.reroutes),
            "yes" if o.recovered else "NO")


def format_fault_table(outcomes: list[FaultOutcome]) -> str:
    """The table as aligned text, then the crash texts and wrong instructions, then the verdict."""
    rows = [_COLUMNS] + [_cells(o) for o in outcomes]
    widths = [max(len(r[i]) for r in rows) for i in range(len(_COLUMNS))]
    lines = ["  ".join(c.ljust(w) for c, w in zip(r, widths)).rstrip() for r in rows]
    lines.insert(1, "  ".join("-" * w for w in widths))
    for o in outcomes:
        if o.crashed:
            lines.append(f"CRASH {o.fault}: {o.crashed}")
        for note in o.notes:
            lines.append(f"WRONG {o.fault}: {note}")
    failed = [o.fault for o in outcomes if not o.survived]
    lines.append("survived every fault" if not failed else "not survived: " + ", ".join(failed))
    return "\n".join(lines)


def _job(job: tuple[str, tuple[str, str], int]) -> FaultOutcome:
    name, route, seed = job
    fault = next(f for f in ALL_FAULTS if f.name == name)
    try:
        return run_fault(fault, route, seed)
    except Exception as exc:  # set-up failed (e.g. the fault broke the venue): still a row
        return FaultOutcome(fault.name, fault.description, crashed=f"{type(exc).__name__}: {exc}")


def _run_all(jobs: list, n_jobs: int) -> list[FaultOutcome]:
    """Every job, ``n_jobs`` processes at a time; one progress line per fault on stderr as it ends."""
    def done(o: FaultOutcome) -> FaultOutcome:
        state = "CRASH" if o.crashed else ("survived" if o.survived else "NOT survived")
        print(f"  fault {o.fault}: {state} ({o.wall_s:.0f} s)", file=sys.stderr, flush=True)
        return o

    if n_jobs <= 1 or len(jobs) <= 1:
        return [done(_job(j)) for j in jobs]
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor

    with ProcessPoolExecutor(max_workers=min(n_jobs, len(jobs)), mp_context=mp.get_context("fork")) as ex:
        return [done(o) for o in ex.map(_job, jobs)]


def run_fault_table(args) -> int:
    """``arianna eval --faults [--quick] [--json] [--jobs N]``: 0 when every fault is survived, else 1."""
    import json

    route = QUICK_ROUTE if getattr(args, "quick", False) else FULL_ROUTE
    t0 = time.perf_counter()
    if not args.json:
        print(f"ARIANNA fault table: demo-museum, {route[0]} -> {route[1]}, seed {SEED}, fused navigator, "
              f"{len(ALL_FAULTS)} faults", flush=True)
    outcomes = _run_all([(f.name, route, SEED) for f in ALL_FAULTS], max(1, int(args.jobs)))
    failed = [o.fault for o in outcomes if not o.survived]
    if args.json:
        for o in outcomes:
            print(json.dumps(o.as_dict()))
        print(json.dumps({"kind": "verdict", "ok": not failed, "not_survived": failed,
                          "route": list(route), "seed": SEED, "elapsed_s": round(time.perf_counter() - t0, 1)}))
    else:
        print(format_fault_table(outcomes))
        print(f"elapsed {time.perf_counter() - t0:.1f} s")
    sys.stdout.flush()
    return 1 if failed else 0
