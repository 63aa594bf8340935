"""``arianna demo``: simulate a walk in the bundled demo museum and navigate it end to end.

The simulator walks from ``--from`` (default: the main entrance) to ``--to`` (default: the cafe)
with seed ``--seed`` and the simulator's ``demo`` scenario settings (stops at points of interest);
the walk stays in memory. Two navigators run side by side on the same sensor
stream: the fused tracker (camera + IMU, the one the user hears) and the PDR-only baseline. The
spoken events are printed as they happen under a plain-text progress bar with the residual
distance; at the end, an accuracy summary of both against the simulator's truth and a PNG of the
truth, PDR-only and fused tracks on the venue map (like the paper's Figs. 7-9), saved in ``--out``
(default: a new temporary folder) with ``events.jsonl``. ``--audio`` also writes one WAV per spoken
event there (needs espeak-ng).

Bundled venues sit in ``venues/`` at the repository root, found relative to the ``runtime``
package's parent folder (a source checkout or an editable install); ``--venue`` takes any other.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import tempfile
import time
from pathlib import Path

from runtime.errors import UsageError
from runtime.fsio import atomic_write_text
from runtime.nav.report import AudioOut, accuracy_lines, event_dict, event_line, finite

__all__ = ["add_arguments", "run"]

DEMO_VENUE = "demo-museum"
BAR_WIDTH = 30  # [chars]
BAR_EVERY_S = 0.5  # [s of walk] between progress bar redraws


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``arianna demo``."""
    parser.add_argument("--seed", type=int, default=7, help="seed of the simulated walk (default: 7)")
    parser.add_argument("--out", metavar="DIR", help="folder for the plot and events (default: a new temp folder)")
    parser.add_argument("--to", dest="destination", default="cafe", metavar="POI", help="destination (default: cafe)")
    parser.add_argument("--from", dest="start", default="entrance", metavar="PLACE",
                        help="start place (default: entrance)")
    parser.add_argument("--venue", default=DEMO_VENUE, help=f"venue folder or bundled id (default: {DEMO_VENUE})")
    parser.add_argument("--lang", metavar="LANG",
                        help="language spoken: en or it (default: the venue's `language`); the WAVs use its voice")
    parser.add_argument("--audio", action="store_true", help="also write one WAV per spoken event (espeak-ng)")
    parser.add_argument("--json", action="store_true", help="one JSON object per event, then a summary")


def _venue_path(ref: str) -> Path:
    from runtime.venue.loader import find_venue

    try:
        return find_venue(ref)
    except UsageError as exc:
        raise UsageError(
            f"the bundled venue {ref!r} was not found ({exc.message})",
            hint="run from a source checkout (pip install -e .) so that venues/ sits beside runtime/, "
                 "or pass --venue PATH to a venue folder") from None


class _Bar:
    """A plain-text progress bar on stderr: redrawn in place on a terminal, a line per quarter otherwise."""

    def __init__(self, total_s: float, stream=sys.stderr) -> None:
        self.total_s = max(total_s, 1e-9)
        self.stream = stream
        self.tty = stream.isatty()
        self._next_s = 0.0
        self._quarter = -1

    def draw(self, t_s: float, residual_m: float, force: bool = False) -> None:
        frac = min(max(t_s / self.total_s, 0.0), 1.0)
        if not force and t_s < self._next_s:
            return
        self._next_s = t_s + BAR_EVERY_S
        fill = int(round(frac * BAR_WIDTH))
        left = f"{residual_m:5.1f} m to go" if math.isfinite(residual_m) else "  locating  "
        text = f"[{'#' * fill}{'-' * (BAR_WIDTH - fill)}] {100 * frac:3.0f}%  t={t_s:5.1f} s  {left}"
        if self.tty:
            self.stream.write("\r" + text)
            self.stream.flush()
        elif int(frac * 4) > self._quarter or force:
            self._quarter = int(frac * 4)
            self.stream.write(text + "\n")

    def clear(self) -> None:
        if self.tty:
            self.stream.write("\r" + " " * (BAR_WIDTH + 45) + "\r")


def _navigators(venue, graph, destination: str, camera, start, guidance, language: str | None = None):
    from runtime.nav.navigator import Navigator

    # the demo scores and plots the whole walk: keep every record
    fused = Navigator.create(venue, graph, destination, camera, mode="fused", start=start, guidance=guidance,
                             keep_track=None, language=language)
    pdr = Navigator.create(venue, graph, destination, camera, mode="pdr", start=start, guidance=guidance,
                           keep_track=None, language=language)
    return fused, pdr


def _walk(sim, fused, pdr, args, audio: AudioOut | None) -> list[dict]:
    """Feed the simulated stream to both navigators, printing fused events as they happen."""
    bar = None if args.json else _Bar(sim.duration_s)
    lines: list[dict] = []
    for item in sim.stream():
        events = fused.feed(item)
        pdr.feed(item)
        for ev in events:
            wav = audio.say(ev) if audio is not None else None
            lines.append(event_dict(ev, wav))
            if args.json:
                print(json.dumps(lines[-1], ensure_ascii=False), flush=True)
            elif ev.text:
                bar.clear()
                print(event_line(ev), flush=True)
        if bar is not None:
            bar.draw(item.t_s, fused.engine.residual_m)
    if bar is not None:
        bar.draw(sim.duration_s, fused.engine.residual_m, force=True)
        bar.clear()
    return lines


def _results(graph, sim, fused, pdr, out: Path, title: str, lines: list[dict]):
    """Accuracy of both navigators, the plot and the events file."""
    from runtime.nav.accuracy import nav_accuracy
    from runtime.nav.plot import plot_tracks

    truth = list(sim.truth)
    accs = {}
    for name, nav in (("fused", fused), ("pdr", pdr)):
        arrival = next((e for e in nav.engine.events if e.kind == "arrival"), None)
        accs[name] = nav_accuracy(graph, truth, nav.track, nav.engine.turn_passes, arrival, nav.engine.goal)
    tracks = {"truth": [(s.x_m, s.y_m) for s in truth],
              "pdr": [(r.pose.x_m, r.pose.y_m) for r in pdr.track],
              "fused": [(r.pose.x_m, r.pose.y_m) for r in fused.track],
              "matched": [(r.match.x_m, r.match.y_m) for r in fused.track if r.match is not None]}
    png = plot_tracks(graph, tracks, out / "demo-tracks.png", title=title)
    atomic_write_text(out / "events.jsonl", "".join(json.dumps(d, ensure_ascii=False) + "\n" for d in lines))
    return accs, png


def _print_summary(summary: dict, accs: dict, dest_name: str, audio: AudioOut | None) -> None:
    print(f"{'arrived at' if summary['arrived'] else 'did NOT arrive at'} {dest_name}")
    for name, label in (("fused", "fused (camera + IMU)"), ("pdr", "PDR only")):
        for line in accuracy_lines(label, accs[name]):
            print(line)
    print(f"plot of truth, PDR-only and fused tracks: {summary['plot']}")
    wavs = f"; audio: {len(audio.written)} WAV files in {audio.folder}" if audio is not None and audio.written else ""
    print(f"events: {summary['events_file']}{wavs}")
    print(f"done in {summary['elapsed_s']:.1f} s")


def run(args: argparse.Namespace) -> int:
    """Simulate, navigate, summarise, plot; returns the exit code."""
    t0 = time.perf_counter()
    from runtime.guidance.config import venue_guidance_config
    from runtime.guidance.engine import find_poi
    from runtime.guidance.i18n import spoken_language, voice
    from runtime.nav.session import start_from_place
    from runtime.sim import simulate
    from runtime.sim.scenarios import SCENARIOS
    from runtime.venue.graph import VenueGraph
    from runtime.venue.i18n import localize
    from runtime.venue.loader import load_venue

    venue_yaml = _venue_path(args.venue)
    venue = load_venue(venue_yaml)
    lang = spoken_language(venue, args.lang, warn=lambda m: print(f"arianna: note: {m}", file=sys.stderr))
    graph = VenueGraph(venue)
    dest = find_poi(localize(venue, lang), args.destination)
    if venue.levels:
        # The demo's simulator walks one plane. Across levels it used to fail deep in the router
        # with "no route ... the places are on disconnected tapes", which is false: a connector
        # joins them, and simulate + navigate walk it.
        from runtime.venue.levelroute import LevelRouter
        from runtime.venue.levels import on_level
        router = LevelRouter(venue)
        here, there = router.level_of(args.start), router.level_of(dest.id)
        if here != there:
            raise UsageError(f"arianna demo walks one level, but {args.start!r} is on level {here} and "
                             f"{dest.id!r} on level {there} of {venue.id!r}",
                             hint=f"`arianna simulate {args.venue} --from {args.start} --to {dest.id} --out REC` "
                                  f"then `arianna navigate {args.venue} --recording REC --to {dest.id}` walk it "
                                  "across levels")
        venue = on_level(venue, here)
        graph = VenueGraph(venue)
    start = start_from_place(graph, args.start, dest.id)
    out = Path(args.out) if args.out else Path(tempfile.mkdtemp(prefix="arianna-demo-"))
    sim = simulate(venue, [args.start, dest.id], SCENARIOS["demo"].config, args.seed, graph=graph, scenario="demo")
    fused, pdr = _navigators(venue, graph, dest.id, sim.camera, start, venue_guidance_config(venue_yaml), lang)
    audio = AudioOut(out / "audio", voice=voice(lang)) if args.audio else None
    if not args.json:
        print(f"ARIANNA demo: {venue.name}, {args.start} -> {dest.name}, simulated walk of "
              f"{sim.distance_m:.0f} m in {sim.duration_s:.0f} s (seed {args.seed})")
        if audio is not None and audio.note:
            print(f"note: {audio.note}")
    lines = _walk(sim, fused, pdr, args, audio)
    accs, png = _results(graph, sim, fused, pdr, out, f"{venue.name}: {args.start} to {dest.name} (seed {args.seed})", lines)
    summary = {"summary": True, "venue": venue.id, "from": args.start, "to": dest.id, "seed": args.seed, "lang": lang,
               "arrived": fused.engine.arrived, "distance_m": finite(sim.distance_m), "walk_s": finite(sim.duration_s),
               "fused": accs["fused"].to_dict(), "pdr": accs["pdr"].to_dict(), "plot": str(png),
               "events_file": str(out / "events.jsonl"), "elapsed_s": finite(time.perf_counter() - t0, 2)}
    if args.json:
        print(json.dumps(summary, ensure_ascii=False))
    else:
        _print_summary(summary, accs, dest.name, audio)
    return 0 if fused.engine.arrived else 1
