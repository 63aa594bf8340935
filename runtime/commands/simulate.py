"""``arianna simulate``: write a synthetic recording (camera + IMU + truth) of a walk through a venue.

Examples::

    arianna simulate venues/demo-museum --from entrance --to cafe --out /tmp/rec
    arianna simulate --scenario q-path --out /tmp/q --seed 3
    arianna simulate demo-museum --from entrance --to toilets --duration-s 600 --out /tmp/long --force

Frames go into ``frames.avi`` (MJPG at the simulated JPEG quality, so they are compressed once, as a
phone video is) unless ``--frames png`` asks for lossless ``frames/NNNNNN.png`` files (about twice
the CPU: PNG encoding of noisy frames costs ~1.5 ms each). The summary ends with
``simulated S s in N s`` (wall-clock time including writing).
"""

from __future__ import annotations

import argparse
import json
import time

from runtime.errors import UsageError
from runtime.sim.config import SimConfig
from runtime.sim.output import write_recording
from runtime.sim.scenarios import SCENARIOS, WALKERS, get_scenario, walker_profile
from runtime.sim.simulate import simulate
from runtime.venue.levelroute import PROFILE_HELP, PROFILES, LevelRouter, check_profile, one_plane
from runtime.venue.loader import find_venue, load_venue

__all__ = ["add_arguments", "run"]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``arianna simulate``."""
    parser.add_argument("venue", nargs="?", help="venue folder, its venue.yaml, or a bundled venue id (optional with --scenario)")
    parser.add_argument("--from", dest="start", help="start: node id, POI id or name, or landmark id")
    parser.add_argument("--to", dest="goal", help="destination (same kinds of names)")
    parser.add_argument("--via", action="append", default=[], help="a place to pass on the way (repeatable)")
    parser.add_argument("--out", required=True, help="recording folder to write")
    parser.add_argument("--force", action="store_true", help="replace --out if it exists")
    parser.add_argument("--seed", type=int, default=0, help="random seed (same seed, same walk; default 0)")
    parser.add_argument("--clean", action="store_true", help="turn every noise source off")
    parser.add_argument("--scenario", choices=sorted(SCENARIOS), help="a preset walk (paper experiments, demo)")
    parser.add_argument("--walker", choices=sorted(WALKERS), help="walker profile (step length, cadence, phone height and pitch)")
    parser.add_argument("--phone-height-m", type=float, help="phone height above the floor [m] (0.9-1.3 typical)")
    parser.add_argument("--pitch-deg", type=float, help="phone pitch, top edge up [deg] (0-40 typical)")
    parser.add_argument("--laps", type=int, help="walk the route this many times (loops) or passes (back and forth)")
    parser.add_argument("--width", type=int, help="frame width [px] (default 192)")
    parser.add_argument("--height", type=int, help="frame height [px] (default 144)")
    parser.add_argument("--duration-s", type=float, help="walk on (looping or back and forth) until this time [s]")
    parser.add_argument("--stops", action="store_true", help="stop at points of interest along the route")
    parser.add_argument("--needs", default="shortest", metavar="P",
                        help=f"a venue with levels: the route profile, one of {', '.join(PROFILES)} ({PROFILE_HELP})")
    parser.add_argument("--no-barometer", action="store_true", help="a walk across levels: no pressure.csv")
    parser.add_argument("--hide-marker", action="append", metavar="ID",
                        help="a walk across levels: leave this marker off the floor (repeatable)")
    parser.add_argument("--frames", choices=("avi", "png"), default="avi",
                        help="frames.avi (MJPG, compressed once like a phone video; default, 2x faster) "
                             "or lossless frames/NNNNNN.png files")
    parser.add_argument("--json", action="store_true", help="one JSON object per line, the last a summary")


def _settings(args: argparse.Namespace) -> tuple[str, list[str], SimConfig, str]:
    """(venue reference, waypoints, config, scenario name) from the command line."""
    cfg, venue_ref, waypoints, name = SimConfig(), args.venue, [], ""
    if args.scenario:
        sc = get_scenario(args.scenario)
        cfg, name, waypoints = sc.settings(), args.scenario, list(sc.waypoints)
        venue_ref = venue_ref or sc.venue_id
    if args.start or args.goal or args.via:
        if not (args.start and args.goal):
            raise UsageError("give both --from and --to", hint="e.g. --from entrance --to cafe")
        waypoints = [args.start, *args.via, args.goal]
    if not venue_ref:
        raise UsageError("no venue given", hint="name a venue (e.g. venues/demo-museum) or a --scenario")
    if not waypoints:
        raise UsageError("no route given", hint="give --from A --to B, or a --scenario")
    changes: dict[str, object] = walker_profile(args.walker) if args.walker else {}
    if args.phone_height_m is not None:
        changes["phone_height_m"] = args.phone_height_m
    if args.pitch_deg is not None:
        changes["pitch_deg"] = args.pitch_deg
    if args.laps is not None:
        changes["laps"] = args.laps
    if args.width is not None or args.height is not None:
        w = args.width or (args.height * 4 // 3 if args.height else 192)
        changes.update(width=w, height=args.height or w * 3 // 4)
    if args.duration_s is not None:
        changes["duration_s"] = args.duration_s
    if args.stops:
        changes["stop_at_pois"] = True
    cfg = cfg.with_(**changes) if changes else cfg
    return venue_ref, waypoints, cfg.clean() if args.clean else cfg, name


def run(args: argparse.Namespace) -> int:
    """Simulate, write, print the summary; 0 on success."""
    t0 = time.perf_counter()
    venue_ref, waypoints, cfg, name = _settings(args)
    venue = load_venue(find_venue(venue_ref))
    if args.scenario and venue.id != get_scenario(args.scenario).venue_id and not (args.start and args.goal):
        raise UsageError(f"scenario {args.scenario!r} walks venue {get_scenario(args.scenario).venue_id!r}, not {venue.id!r}",
                         hint="leave out VENUE, or give --from/--to for this venue")
    if venue.levels and len(waypoints) == 2 and LevelRouter(venue).level_of(waypoints[0]) != LevelRouter(venue).level_of(waypoints[1]):
        return _run_levels(args, venue, waypoints, cfg)
    check_profile(args.needs)
    venue = one_plane(venue, waypoints, "arianna simulate")  # a venue with levels: the level walked
    sim = simulate(venue, waypoints, cfg, args.seed, scenario=name)
    summary = write_recording(sim, args.out, overwrite=args.force, video=args.frames == "avi")
    elapsed = time.perf_counter() - t0
    cam = sim.camera
    route = {
        "kind": "route", "venue": venue.id, "waypoints": waypoints, "nodes": list(sim.route.nodes),
        "route_length_m": round(sim.route.length_m, 3), "laps": cfg.laps, "stops": [p for _, _, p in sim.plan.stops],
    }
    result = {
        "kind": "summary", "out": summary.path, "seed": args.seed, "scenario": name, "clean": bool(args.clean),
        "duration_s": round(summary.duration_s, 3), "distance_m": round(summary.distance_m, 3),
        "imu_samples": summary.n_imu, "imu_rate_hz": cfg.imu_rate_hz, "frames": summary.n_frames,
        "dropped_frames": summary.n_dropped, "frame_rate_hz": cfg.frame_rate_hz, "width": cam.width, "height": cam.height,
        "frame_format": args.frames,
        "truth_rows": summary.n_truth, "steps": summary.n_steps, "elapsed_s": round(elapsed, 3),
    }
    if args.json:
        print(json.dumps(route))
        print(json.dumps(result))
        return 0
    print(f"route in {venue.id}: {' -> '.join(sim.route.nodes) or ' -> '.join(waypoints)} "
          f"({sim.route.length_m:.1f} m{f', {cfg.laps} laps' if cfg.laps > 1 else ''})")
    print(f"wrote {summary.path}: {summary.n_imu} IMU samples at {cfg.imu_rate_hz:g} Hz, {summary.n_frames} frames "
          f"{cam.width}x{cam.height} at {cfg.frame_rate_hz:g} Hz as {args.frames} ({summary.n_dropped} dropped), "
          f"truth.csv {summary.n_truth} rows, {summary.n_steps} steps")
    print(f"walked {summary.distance_m:.1f} m in {summary.duration_s:.1f} s (seed {args.seed}{', clean' if args.clean else ''})")
    print(f"simulated {summary.duration_s:.0f} s in {elapsed:.1f} s")
    return 0


def _run_levels(args: argparse.Namespace, venue, waypoints: list[str], cfg) -> int:
    """A walk across levels (:func:`runtime.sim.levels.simulate_levels`)."""
    from runtime.sim.levels import simulate_levels

    check_profile(args.needs)
    walk = simulate_levels(venue, waypoints[0], waypoints[1], args.out, cfg, args.seed, profile=args.needs,
                           barometer=not args.no_barometer, hide_markers=tuple(args.hide_marker or ()),
                           overwrite=args.force)
    result = {"kind": "summary", "out": walk.path, "seed": args.seed, "duration_s": round(walk.duration_s, 3),
              "connectors": list(walk.connectors), "levels": [[round(t, 3), lv] for t, lv in walk.levels],
              "frames": walk.n_frames, "barometer": walk.barometer}
    if args.json:
        print(json.dumps(result))
        return 0
    print(f"wrote {walk.path}: {walk.duration_s:.1f} s across levels by {', '.join(walk.connectors)}, "
          f"{walk.n_frames} frames, barometer {'on' if walk.barometer else 'off'}")
    print("  levels: " + "; ".join(f"{t:.1f} s {lv}" for t, lv in walk.levels))
    return 0
