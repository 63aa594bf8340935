"""``arianna eval --vision``: the vision stage against truth on a seeded walk in every bundled venue."""

from __future__ import annotations

import argparse
import json
import math

__all__ = ["VISION_WALKS", "run_vision_table"]

#: one seeded scenario per bundled venue
VISION_WALKS = {"roma-tre-lab": "s-path", "farm-cultural-park": "outdoor", "demo-museum": "demo"}


def _f(v: float, fmt: str) -> str:
    return "n/a" if v is None or not math.isfinite(v) else format(v, fmt)


def run_vision_table(args: argparse.Namespace, quick: bool = False) -> bool:
    """Print per venue and scheme: detection rate, heading error mean/std, offset RMS, flow speed error.

    Returns True when every target of issue 4 is met by the mixed scheme on nominal attitude.
    """
    from runtime.sim import simulate
    from runtime.sim.scenarios import get_scenario
    from runtime.venue.loader import find_venue, load_venue
    from runtime.vision.evaluate import TARGETS, evaluate_vision

    all_ok = True
    if not args.json:
        print()
        print("vision against truth (straight tape; heading in degrees, offset in metres, speed in m/s)")
        print(f"{'venue':<19} {'scheme':<10} {'attitude':<8} {'frames':>6} {'detect %':>8} {'head mean':>9} "
              f"{'head std':>8} {'offset rms':>10} {'gross':>5} {'false':>5}")
    for venue_id, scenario in VISION_WALKS.items():
        sc = get_scenario(scenario)
        venue = load_venue(find_venue(venue_id))
        sim = simulate(venue, list(sc.waypoints), sc.settings(), seed=1)
        scores = evaluate_vision(sim, venue, max_frames=600 if quick else None)
        for s in scores.schemes:
            attitude = getattr(s, "attitude", "nominal")
            misses = s.misses()
            if s.scheme == "mixed" and attitude == "nominal" and misses:
                all_ok = False
            if args.json:
                print(json.dumps({"kind": "vision", "venue": venue_id, "scheme": s.scheme, "attitude": attitude,
                                  "frames": s.frames, "in_view": s.in_view, "detection_rate": s.detection_rate,
                                  "heading_mean_deg": s.heading_mean_deg, "heading_std_deg": s.heading_std_deg,
                                  "offset_rms_m": s.offset_rms_m, "gross_errors": s.gross_errors,
                                  "false_detections": s.false_detections, "misses": misses}))
            else:
                print(f"{venue_id:<19} {s.scheme:<10} {attitude:<8} {s.frames:>6} {_f(100 * s.detection_rate, '8.1f')} "
                      f"{_f(s.heading_mean_deg, '9.2f')} {_f(s.heading_std_deg, '8.2f')} {_f(s.offset_rms_m, '10.4f')} "
                      f"{s.gross_errors:>5} {s.false_detections:>5}" + ("" if not misses else "   misses: " + ", ".join(
                          f"{k} by {v:.3g}" for k, v in misses.items())))
        fl = scores.flow
        if fl is not None:
            if args.json:
                print(json.dumps({"kind": "flow", "venue": venue_id, "measured": fl.measured, "valid": fl.valid,
                                  "scored": fl.scored, "speed_mean_err_mps": fl.speed_mean_err_mps,
                                  "speed_rms_err_mps": fl.speed_rms_err_mps,
                                  "mean_true_speed_mps": fl.mean_true_speed_mps}))
            else:
                print(f"{venue_id:<19} flow: {fl.valid}/{fl.measured} valid, speed error outside turns mean "
                      f"{_f(fl.speed_mean_err_mps, '.3f')} rms {_f(fl.speed_rms_err_mps, '.3f')} m/s "
                      f"(true {_f(fl.mean_true_speed_mps, '.2f')} m/s)")
    if not args.json:
        print(f"targets (mixed, nominal attitude): |heading mean| <= {TARGETS['heading_mean_deg']} deg, std <= "
              f"{TARGETS['heading_std_deg']} deg, offset RMS <= {TARGETS['offset_rms_m']} m, detection >= "
              f"{100 * TARGETS['detection_rate']:.0f}%: {'met' if all_ok else 'NOT met'}")
    return all_ok
