"""``arianna navigate VENUE --recording REC --to POI``: run the runtime on a recording, print guidance.

Every event is printed as it happens (``--json``: one object per line
``{t_s, kind, text, haptic, residual_m, edge, offset_m, pose, ...}``); the last line is a summary.
With ground truth in the recording the summary has the along-track and cross-track errors, the end
error (m and % of the distance walked) and whether every turn prompt came before its turn; the exit
code is then 1 when a turn prompt came late or the walk never arrived.

The start pose is known, as in the paper: ``--start PLACE`` (node, POI or landmark; heading along
the route from there), else the recording's first truth sample, else the first place of the
recording's route. ``--audio-dir DIR`` writes one WAV per spoken event (earcon + espeak-ng),
``--speak`` plays them; without espeak-ng the events are text and one note says speech is off.
Guidance timing follows the venue's optional ``guidance.yaml`` (see runtime.guidance.config).
A live walk recorded by ``arianna serve --record`` may hold the walker's destination changes
(``controls.csv``): each is replayed where it happened in the stream, so the events are the live
walk's; ``--to`` is the first destination. A recording whose ``meta.yaml`` names another venue is refused (exit 2) unless ``--force``: its
walk would be matched onto the wrong tapes and end in "Position uncertain" and "did not arrive".
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import sys
import time
from pathlib import Path

from runtime.commands.camera_args import add_camera_arguments, camera_file, camera_for
from runtime.errors import UsageError
from runtime.imagesize import DEFAULT_MAX_PIXELS
from runtime.guidance.config import venue_guidance_config
from runtime.nav.accuracy import nav_accuracy
from runtime.guidance.i18n import spoken_language, voice as speech_voice
from runtime.nav.report import AudioOut, accuracy_lines, event_dict, event_line
from runtime.nav.session import StartPose, start_from_place, start_from_truth
from runtime.venue.graph import VenueGraph
from runtime.venue.levelroute import PROFILE_HELP, PROFILES, LevelRouter, check_profile, one_plane
from runtime.venue.loader import find_venue, load_venue

__all__ = ["add_arguments", "run"]

MIN_WRITE_BACK_STEPS = 20  # a walk this short teaches too little about beta to write it back


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``arianna navigate``."""
    parser.add_argument("venue", metavar="VENUE", help="venue folder, its venue.yaml, or a bundled venue id")
    parser.add_argument("--recording", required=True, metavar="REC", help="recording folder")
    parser.add_argument("--to", dest="destination", required=True, metavar="POI", help="destination POI id or name")
    parser.add_argument("--start", metavar="PLACE", help="known start place (default: truth, else the recording's route)")
    parser.add_argument("--pdr-only", action="store_true", help="track with the IMU only (the paper's baseline)")
    parser.add_argument("--audio-dir", metavar="DIR", help="write one WAV per spoken event into DIR")
    parser.add_argument("--speak", action="store_true", help="play the spoken events (needs espeak-ng and a player)")
    parser.add_argument("--lang", metavar="LANG",
                        help="language spoken: en or it (default: the one a live recording was heard in, else the "
                             "venue's `language`)")
    parser.add_argument("--voice", help="espeak-ng voice (default: the language's, e.g. it for --lang it)")
    parser.add_argument("--max-pixels", type=int, default=DEFAULT_MAX_PIXELS, metavar="N",
                        help="drop frames with more pixels than this, read from the header before decoding "
                             "(default %(default)s)")
    parser.add_argument("--profile", metavar="FILE",
                        help="step-length profile: start from its beta, write back the beta learnt (see calibrate-steps)")
    parser.add_argument("--height-m", type=float,
                        help="the walker's height [m]: start from the height default of beta when there is no profile")
    parser.add_argument("--json", action="store_true", help="one JSON object per event, then a summary")
    parser.add_argument("--timing", action="store_true",
                        help="print to stderr where the command's wall time went: interpreter start and imports, "
                             "venue and recording set-up, the navigator loop, scoring against truth")
    parser.add_argument("--force", action="store_true",
                        help="navigate a recording whose meta.yaml names another venue")
    parser.add_argument("--needs", default=None, metavar="P",
                        help=f"a venue with levels: the route profile, one of {', '.join(PROFILES)} ({PROFILE_HELP}); "
                             "default: the one a walk recorded by `arianna serve` was guided with, else shortest")
    add_camera_arguments(parser)


def _start(args: argparse.Namespace, graph: VenueGraph, rec, truth) -> StartPose:
    if args.start:
        return start_from_place(graph, args.start, args.destination)
    if rec.has_truth:
        return start_from_truth(truth)
    if rec.meta.route:
        return start_from_place(graph, rec.meta.route[0], args.destination)
    raise UsageError("the start pose is unknown: the recording has no truth.csv and no route in meta.yaml",
                     where=str(args.recording), hint="give the start place with --start PLACE")


def run(args: argparse.Namespace) -> int:
    """Navigate the recording; returns the exit code."""
    from runtime.nav.navigator import TRACK_KEEP_RECORDS, Navigator
    from runtime.recording import open_recording

    clock = _Clock()
    venue_yaml = find_venue(args.venue)
    venue = load_venue(venue_yaml)
    if args.needs is not None:
        check_profile(args.needs)
    if venue.levels:  # the level walked: the destination's (and the start's, when named)
        from runtime.recording import open_recording as _open

        meta = _open(args.recording).meta
        live = meta.extra.get("live") if isinstance(meta.extra, dict) else None
        recorded = live.get("profile") if isinstance(live, dict) else None  # a live walk of `arianna serve`
        if args.needs is None and isinstance(recorded, str) and recorded in PROFILES:
            args.needs = recorded
        args.needs = args.needs or "shortest"
        named = args.start or (meta.route or [None])[0]
        router = LevelRouter(venue)
        # a live walk across levels replays as it was guided (its start may be unknown, its destination changed)
        if isinstance(recorded, str) or (named and router.level_of(named) != router.level_of(args.destination)):
            return _run_levels(args, venue, venue_yaml, named)
        venue = one_plane(venue, [p for p in (named, args.destination) if p], "arianna navigate")
    graph = VenueGraph(venue)
    if args.max_pixels <= 0:
        raise UsageError("--max-pixels must be positive", hint=f"the default is {DEFAULT_MAX_PIXELS}")
    rec = open_recording(args.recording, max_pixels=args.max_pixels)
    if rec.meta.venue_id and rec.meta.venue_id != venue.id and not args.force:
        raise UsageError(f"the recording was made in venue {rec.meta.venue_id!r}, not in {venue.id!r}",
                         where=str(args.recording),
                         hint=f"navigate it in its own venue ({rec.meta.venue_id}), or pass --force to try anyway")
    controls = rec.controls()  # a live walk's destination changes (arianna serve --record), replayed where they happened
    truth = rec.truth() if rec.has_truth else []  # read once: the start and the scoring
    start = _start(args, graph, rec, truth)
    cam_file = camera_file(args)
    camera = rec.meta.camera if cam_file is None else cam_file.for_frames(rec.meta.camera.width, rec.meta.camera.height)
    profile = _profile(args)
    live = rec.meta.extra.get("live") if isinstance(rec.meta.extra, dict) else None
    recorded = live.get("language") if isinstance(live, dict) and isinstance(live.get("language"), str) else None
    # a walk recorded by `arianna serve` replays in the language the visitor heard
    lang = spoken_language(venue, args.lang or recorded, warn=lambda m: print(f"arianna: note: {m}", file=sys.stderr))
    nav = Navigator.create(venue, graph, args.destination, camera_for(args, camera), language=lang,
                           mode="pdr" if args.pdr_only else "fused", start=start,
                           guidance=venue_guidance_config(venue_yaml), tracker_config=_tracker_config(profile),
                           keep_track=None if rec.has_truth else TRACK_KEEP_RECORDS)  # truth: score the whole walk
    voice = args.voice or speech_voice(lang)
    audio = AudioOut(args.audio_dir, play=args.speak, voice=voice) if (args.audio_dir or args.speak) else None
    if audio is not None and audio.note:
        print(f"arianna: {audio.note}", file=sys.stderr)
    clock.lap("set-up")
    try:
        items = rec.imu() if args.pdr_only else rec.stream()  # PDR-only never looks at the frames
        for ev in nav.run(items, controls):
            wav = audio.say(ev) if audio is not None else None
            print(json.dumps(event_dict(ev, wav), ensure_ascii=False) if args.json else event_line(ev), flush=True)
    finally:
        if audio is not None:
            audio.close()
    clock.lap("navigator loop")
    if args.profile and not args.pdr_only:
        _write_back(args, nav, profile)
    code = _summary(args, graph, rec, nav, audio, truth)
    clock.lap("scoring and summary")
    if args.timing:
        print(clock.line(), file=sys.stderr)
    return code


class _Clock:
    """Wall and CPU time by phase of the command, and since the interpreter started (Linux: /proc)."""

    def __init__(self) -> None:
        self.t0, self.c0 = time.perf_counter(), time.process_time()
        self.before_s = _since_process_start_s()  # interpreter start-up and imports, before run()
        self.laps: list[tuple[str, float, float]] = []
        self._last = (self.t0, self.c0)

    def lap(self, name: str) -> None:
        now = (time.perf_counter(), time.process_time())
        self.laps.append((name, now[0] - self._last[0], now[1] - self._last[1]))
        self._last = now

    def line(self) -> str:
        """One line: each phase's wall (CPU) time, the whole command's, and its ratio to the loop."""
        before = f"{self.before_s:.2f} s" if math.isfinite(self.before_s) else "n/a"
        parts = [f"start-up and imports {before} ({self.c0:.2f} s CPU)"]
        parts += [f"{name} {wall:.2f} s ({cpu:.2f} s CPU)" for name, wall, cpu in self.laps]
        wall = (self.before_s if math.isfinite(self.before_s) else 0.0) + self._last[0] - self.t0
        cpu = self._last[1]
        loop = {name: (w, c) for name, w, c in self.laps}.get("navigator loop", (math.nan, math.nan))
        ratio = f"; {wall / loop[0]:.2f}x the loop's wall time, {cpu / loop[1]:.2f}x its CPU" if loop[1] > 0 else ""
        return f"timing: {', '.join(parts)}; whole command {wall:.2f} s ({cpu:.2f} s CPU){ratio}"


def _since_process_start_s() -> float:
    """Seconds since this process started (clock-tick resolution), NaN where /proc is missing."""
    try:
        with open("/proc/self/stat", encoding="ascii") as f:
            start_ticks = int(f.read().rsplit(")", 1)[1].split()[19])
        with open("/proc/uptime", encoding="ascii") as f:
            uptime_s = float(f.read().split()[0])
        return max(uptime_s - start_ticks / os.sysconf("SC_CLK_TCK"), 0.0)
    except (OSError, ValueError, IndexError):
        return math.nan


def _profile(args: argparse.Namespace):
    """The step profile to start from: ``--profile`` (if it exists), else ``--height-m``, else None
    (the tracker's own default: behaviour unchanged without either)."""
    from runtime.pdr.profile import height_profile, load_profile

    if args.profile and Path(args.profile).is_file():
        return load_profile(args.profile)
    if args.profile in PROFILES:  # `--profile lift-only` meant the route's needs: never a new step file of that name
        raise UsageError(f"--profile {args.profile!r} names a route profile, but navigate's --profile is the "
                         "step-length profile file", hint=f"give the person's needs as --needs {args.profile}")
    if args.profile or args.height_m is not None:
        return height_profile(args.height_m)
    return None


def _tracker_config(profile):
    if profile is None:
        return None
    from runtime.fusion.config import TrackerConfig

    return dataclasses.replace(TrackerConfig(), beta0_m=profile.beta_m, sigma_beta0_m=profile.sigma_beta_m)


def _write_back(args: argparse.Namespace, nav, profile) -> None:
    """The fused tracker's beta at the end of the walk goes back to the profile (when it learnt)."""
    from runtime.fusion.models import IB
    from runtime.pdr.profile import MIN_SIGMA_M, StepProfile, save_profile

    tracker = getattr(nav.pipeline, "tracker", None)
    if tracker is None or tracker.steps < MIN_WRITE_BACK_STEPS:
        print(f"arianna: profile {args.profile} not updated: fewer than {MIN_WRITE_BACK_STEPS} steps", file=sys.stderr)
        return
    beta = float(tracker.ekf.x[IB])
    sigma = max(math.sqrt(float(tracker.ekf.P[IB, IB])), MIN_SIGMA_M)
    if not (sigma < profile.sigma_beta_m and 0.1 <= beta <= 1.5):
        print(f"arianna: profile {args.profile} not updated: the walk taught nothing about beta", file=sys.stderr)
        return
    # the posterior already holds the profile's information: it replaces it (no double counting)
    new = StepProfile(beta, sigma, profile.height_m, f"navigate {Path(args.recording).name}", profile.walks + 1)
    save_profile(args.profile, new)
    print(f"arianna: profile {args.profile}: beta {profile.beta_m:.4f} -> {beta:.4f} +- {sigma:.4f} m", file=sys.stderr)


def _summary(args, graph, rec, nav, audio, truth) -> int:
    engine = nav.engine
    arrival = next((e for e in engine.events if e.kind == "arrival"), None)
    summary = {"summary": True, "venue": graph.venue.id, "destination": engine.destination.id,
               "mode": "pdr" if args.pdr_only else "fused", "arrived": arrival is not None,
               "events": len(nav.events), "destination_changes": nav.destination_changes, "reroutes": engine.reroutes,
               "poses": len(nav.track) + nav.track_dropped,
               "frames": nav.frames, "audio_files": len(audio.written) if audio else 0,
               "dropped_imu_rows": rec.imu_drops.total,
               "dropped_frames": 0 if args.pdr_only else rec.frame_drops.total, "problems": rec.problems}
    code = 0
    acc = None
    if rec.has_truth and nav.track:
        acc = nav_accuracy(graph, truth, nav.track, engine.turn_passes, arrival, engine.goal)
        summary["accuracy"] = acc.to_dict()
        code = 0 if (arrival is not None and acc.all_turns_in_time) else 1
    if args.json:
        print(json.dumps(summary, ensure_ascii=False))
        return code
    for problem in summary["problems"]:
        print(f"note: {problem}")
    state = "arrived" if arrival is not None else "did not arrive"
    changes = (f", {nav.destination_changes} destination change{'' if nav.destination_changes == 1 else 's'} "
               "replayed (controls.csv)") if nav.destination_changes else ""
    print(f"{state} at {engine.destination.name}; {len(nav.events)} events, {engine.reroutes} re-routes{changes}")
    if acc is not None:
        for line in accuracy_lines(summary["mode"], acc):
            print(line)
    else:
        print("no ground truth in the recording: no accuracy figures")
    return code


def _run_levels(args: argparse.Namespace, venue, venue_yaml, start: str | None) -> int:
    """A walk across levels (:class:`runtime.nav.floors.LevelNavigator`): the events, then where the
    level was confirmed and whether the walk arrived. Truth scoring is per level only in the tests.
    A live walk's controls (``controls.csv``: a ``profile`` then the ``destination`` it goes with)
    are applied where they happened, as :meth:`runtime.nav.navigator.Navigator.run` does."""
    import heapq

    from runtime.nav.floors import LevelNavigator
    from runtime.recording import open_recording
    from runtime.recording.pressure import read_pressure

    rec = open_recording(args.recording, max_pixels=args.max_pixels)
    if rec.meta.venue_id and rec.meta.venue_id != venue.id and not args.force:
        raise UsageError(f"the recording was made in venue {rec.meta.venue_id!r}, not in {venue.id!r}",
                         where=str(args.recording),
                         hint=f"navigate it in its own venue ({rec.meta.venue_id}), or pass --force to try anyway")
    cam_file = camera_file(args)
    camera = rec.meta.camera if cam_file is None else cam_file.for_frames(rec.meta.camera.width, rec.meta.camera.height)
    live = rec.meta.extra.get("live") if isinstance(rec.meta.extra, dict) else None
    recorded = live.get("language") if isinstance(live, dict) and isinstance(live.get("language"), str) else None
    # a walk recorded by `arianna serve` replays in the language the visitor heard
    lang = spoken_language(venue, args.lang or recorded, warn=lambda m: print(f"arianna: note: {m}", file=sys.stderr))
    nav = LevelNavigator(venue, start, args.destination, camera_for(args, camera), profile=args.needs,
                         mode="pdr" if args.pdr_only else "fused", guidance=venue_guidance_config(venue_yaml),
                         tracker_config=_tracker_config(_profile(args)), language=lang)
    pressure = read_pressure(rec)
    items = rec.imu() if args.pdr_only else rec.stream()
    if pressure is not None:
        items = heapq.merge(items, pressure.samples, key=lambda s: s.t_s)
    audio = (AudioOut(args.audio_dir, play=args.speak, voice=args.voice or speech_voice(lang))
             if (args.audio_dir or args.speak) else None)
    if audio is not None and audio.note:
        print(f"arianna: {audio.note}", file=sys.stderr)
    from runtime.values import FrameSample

    pending = [c for c in rec.controls() if c.action in ("destination", "profile")][::-1]
    changes, profile_next = 0, None
    try:
        for item in items:
            key = (item.t_s, 1 if isinstance(item, FrameSample) else 0)
            while pending and pending[-1].key < key:
                c = pending.pop()
                if c.action == "profile":
                    profile_next = c.value
                else:
                    nav.change_destination(c.value, profile_next)
                    profile_next, changes = None, changes + 1
            for ev in nav.feed(item):
                wav = audio.say(ev) if audio is not None else None
                print(json.dumps(event_dict(ev, wav), ensure_ascii=False) if args.json else event_line(ev), flush=True)
    finally:
        if audio is not None:
            audio.close()
    summary = {"summary": True, "venue": venue.id, "destination": args.destination, "needs": args.needs,
               "connectors": [leg.connector.id for leg in nav.route.connectors] if nav.route is not None else [],
               "levels_confirmed": [{"t_s": round(t, 2), "level": lv, "by": how} for t, lv, how in nav.confirmations],
               "barometer": pressure is not None, "arrived": nav.arrived, "events": len(nav.events),
               "destination_changes": changes}
    if args.json:
        print(json.dumps(summary, ensure_ascii=False))
    else:
        conf = ", ".join(f"level {lv} by {how} at {t:.1f} s" for t, lv, how in nav.confirmations) or "none"
        print(f"{'arrived' if nav.arrived else 'did not arrive'} at {args.destination}; {len(nav.events)} events; "
              f"connectors: {', '.join(summary['connectors']) or 'none'}; levels confirmed: {conf}"
              f"{'' if pressure is not None else ' (no barometer in the recording)'}")
    return 0 if nav.arrived else 1
