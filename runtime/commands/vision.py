"""``arianna vision PATH``: the vision stage on an image, a video or a recording.

One result per frame (tape angle, offset, band width and confidence; junctions; optical-flow
speed; markers decoded, fixes and unknown ids) and a summary. With ``--eval`` (a recording or a
simulated walk with truth, and its venue) it prints the scores against truth per scheme instead::

    arianna vision REC --venue roma-tre-lab --eval
    arianna vision photo.jpg --aruco-dict DICT_6X6_250 --json
"""

from __future__ import annotations

import argparse
import json
import math

from runtime.commands.camera_args import add_camera_arguments, camera_file, camera_for
from runtime.errors import UsageError
from runtime.imagesize import DEFAULT_MAX_PIXELS
from runtime.values import FrameSample
from runtime.venue.model import Venue
from runtime.vision.evaluate import TARGETS, VisionScores, evaluate_vision
from runtime.vision.markers import aruco_dictionary
from runtime.vision.pipeline import VisionPipeline, VisionResult
from runtime.vision.rates import EVERY_FRAME
from runtime.vision.sources import open_frames
from runtime.vision.tape import SCHEMES

__all__ = ["add_arguments", "result_to_dict", "run"]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``arianna vision``."""
    parser.add_argument("path", nargs="?", help="an image, a video, or a recording folder")
    parser.add_argument("--venue", help="venue folder, venue.yaml or bundled venue id (tape colours, landmarks)")
    parser.add_argument("--colors", help="tape colours left,right when no venue is given (default blue,yellow); "
                        "one name (black) or the same twice for single-colour tape")
    parser.add_argument("--band-width", type=float, metavar="M",
                        help="width of one tape band [m] (single-colour tape: the tape's width); default the venue's or 0.05")
    parser.add_argument("--aruco-dict", action="append", default=[], metavar="NAME",
                        help="also decode this ArUco dictionary (repeatable): an OpenCV name (DICT_6X6_250), an "
                             "AprilTag family (DICT_APRILTAG_36h11 or tag36h11) or an OpenCV dictionary file (.yml)")
    add_camera_arguments(parser)
    parser.add_argument("--scheme", choices=SCHEMES, default="mixed", help="tape scheme (default %(default)s)")
    parser.add_argument("--max-frames", type=int, default=None, help="stop after this many frames")
    parser.add_argument("--max-pixels", type=int, default=DEFAULT_MAX_PIXELS, metavar="N",
                        help="refuse images and frames with more pixels than this, read from the file header "
                             "before decoding (default %(default)s)")
    parser.add_argument("--eval", action="store_true",
                        help="score against truth (truth_frames.csv or truth.csv) for every scheme; needs --venue")
    parser.add_argument("--eval-labels", metavar="LABELS",
                        help="score the vision stage on hand-labelled frames (a labels YAML such as "
                             "tests/data/real-tape-labels/labels.yaml): tape precision and recall, heading in the "
                             "image, junction precision and recall, branches")
    parser.add_argument("--json", action="store_true", help="one JSON object per frame, then a summary line")


def _venue(args: argparse.Namespace, fallback_id: str) -> Venue | None:
    from runtime.venue.loader import find_venue, load_venue

    if args.venue:
        return load_venue(find_venue(args.venue))
    if fallback_id:
        try:
            return load_venue(find_venue(fallback_id))
        except UsageError:
            return None
    return None


def _colors(args: argparse.Namespace) -> tuple[str, str] | None:
    if not args.colors:
        return None
    parts = [c.strip() for c in args.colors.split(",")]
    if len(parts) == 1 and parts[0]:
        parts = parts * 2  # single-colour tape
    if len(parts) != 2 or not all(parts):
        raise UsageError(f"--colors wants two names, left,right; got {args.colors!r}", hint="e.g. --colors blue,yellow")
    from runtime.venue.model import TAPE_COLORS

    unknown = [c for c in parts if c not in TAPE_COLORS]
    if unknown:
        raise UsageError(f"--colors: unknown tape colour {unknown[0]!r}", hint=f"use two of {', '.join(TAPE_COLORS)}")
    # the same colour twice (or one name) is single-colour tape (issue 18): one band, no colour order, and the
    # stage says so on every frame ("order?", order_resolved false) instead of guessing a direction
    return parts[0], parts[1]


def _num(x: float, nd: int = 4) -> float | None:
    return None if x is None or not math.isfinite(x) else round(float(x), nd)


def result_to_dict(r: VisionResult, index: int) -> dict:
    """A frame's result as plain JSON-able values (angles in degrees)."""
    t = r.tape
    out: dict = {"t_s": _num(r.t_s, 4), "frame": index, "tape": {"visible": t.visible}}
    if t.visible:
        out["tape"].update(angle_deg=_num(math.degrees(t.angle_rad), 2), offset_m=_num(t.offset_m),
                           band_width_m=_num(t.band_width_m), confidence=_num(t.confidence, 3),
                           order_resolved=t.order_resolved, scheme=t.scheme)
    if r.junction is not None:
        j = r.junction
        out["junction"] = {"branches_deg": [_num(math.degrees(a), 1) for a in j.angles_rad],
                           "fwd_m": _num(j.fwd_m, 3), "right_m": _num(j.right_m, 3), "confidence": _num(j.confidence, 3)}
    if r.flow is not None:
        f = r.flow
        out["flow"] = {"valid": f.valid, "speed_mps": _num(f.speed_mps, 3), "fwd_m": _num(f.fwd_m),
                       "right_m": _num(f.right_m), "rotation_deg": _num(math.degrees(f.rotation_rad), 2),
                       "tracks": f.n_tracks}
    out["markers"] = [{"kind": d.kind, "dictionary": d.dictionary, "id": d.marker_id, "payload": d.payload}
                      for d in r.detections]
    out["fixes"] = [{"landmark": x.landmark_id, "x_m": _num(x.x_m, 3), "y_m": _num(x.y_m, 3),
                     "heading_deg": _num(math.degrees(x.heading_rad), 1), "distance_m": _num(x.distance_m, 3),
                     "sigma_m": _num(math.sqrt(x.cov[0]), 3)} for x in r.fixes]
    out["unknown"] = [{"kind": d.kind, "dictionary": d.dictionary, "id": d.marker_id, "payload": d.payload}
                      for d in r.unknown]
    return out


def _line(d: dict) -> str:
    t = d["tape"]
    parts = [f"t={d['t_s']:8.3f}s"]
    if t["visible"]:
        flag = "" if t["order_resolved"] else " (order?)"
        parts.append(f"tape {t['angle_deg']:+7.2f} deg offset {t['offset_m']:+.3f} m width {t['band_width_m']:.3f} m "
                     f"conf {t['confidence']:.2f}{flag}")
    else:
        parts.append("no tape")
    if "junction" in d:
        parts.append("junction " + "/".join(f"{a:+.0f}" for a in d["junction"]["branches_deg"]) + " deg")
    f = d.get("flow")
    if f is not None:
        parts.append(f"speed {f['speed_mps']:.2f} m/s" if f["valid"] else "speed dropped")
    for m in d["markers"]:
        parts.append(f"{m['kind']} {m['dictionary'] + ' #' + str(m['id']) if m['kind'] == 'aruco' else repr(m['payload'])}")
    for x in d["fixes"]:
        parts.append(f"fix {x['landmark']} ({x['x_m']:.2f}, {x['y_m']:.2f}) {x['heading_deg']:.0f} deg +-{x['sigma_m']:.2f} m")
    if d["unknown"]:
        parts.append(f"{len(d['unknown'])} unknown")
    return " | ".join(parts)


def _run_frames(args: argparse.Namespace) -> int:
    src = open_frames(args.path, camera_file(args), max_pixels=args.max_pixels)
    camera = camera_for(args, src.camera)
    venue = _venue(args, src.venue_id)
    for name in args.aruco_dict:
        aruco_dictionary(name)  # a UsageError (exit 2) before any frame when unknown or unreadable
    if args.band_width is not None and not 0.005 <= args.band_width <= 0.5:
        raise UsageError(f"--band-width must be between 0.005 and 0.5 m, got {args.band_width}")
    pipe = VisionPipeline(camera, venue, args.scheme, True, tuple(args.aruco_dict), _colors(args),
                          rates=EVERY_FRAME, band_width_m=args.band_width)  # a diagnostic: every stage on every frame
    if src.kind == "image" and pipe.markers is not None:
        pipe.markers.thorough_qr = True  # a still photo: try every QR retry
    n = seen = valid = 0
    speeds: list[float] = []
    decoded: set[str] = set()
    fixes = unknown = 0
    stopped = False
    for k, frame in enumerate(src.frames):
        if args.max_frames is not None and k >= args.max_frames:
            stopped = True
            break
        r = pipe.process(FrameSample(frame.t_s, frame.index, frame.image))
        d = result_to_dict(r, frame.index)
        print(json.dumps(d) if args.json else _line(d), flush=False)
        n += 1
        seen += r.tape.visible
        if r.flow is not None and r.flow.valid:
            valid += 1
            speeds.append(r.flow.speed_mps)
        decoded |= {f"{m['kind']}:{m['dictionary']}:{m['id']}:{m['payload']}" for m in d["markers"]}
        fixes += len(r.fixes)
        unknown += len(r.unknown)
    summary = {"summary": True, "path": str(src.path), "kind": src.kind, "venue": venue.id if venue else None,
               "scheme": args.scheme, "frames": n, "tape_frames": seen,
               "tape_rate": _num(seen / n, 4) if n else None, "flow_valid": valid,
               "mean_speed_mps": _num(sum(speeds) / len(speeds), 3) if speeds else None,
               "markers_decoded": len(decoded), "fixes": fixes, "unknown": unknown}
    lost, problems = src.dropped(n, stopped)
    summary.update(dropped_frames=lost, problems=problems)
    if args.json:
        print(json.dumps(summary))
    else:
        for problem in problems:
            print(f"note: {problem}")
        print(f"{n} frame(s) from {src.kind} {src.path}: tape in {seen} ({100.0 * seen / max(n, 1):.1f} %), "
              f"valid flow {valid}, mean speed {summary['mean_speed_mps']} m/s, {len(decoded)} distinct marker(s), "
              f"{fixes} fix(es), {unknown} unknown" + (f", {lost} frame(s) dropped" if lost else ""))
    return 0


def _print_scores(scores: VisionScores, as_json: bool) -> None:
    for s in scores.schemes:
        row = {"scheme": s.scheme, "attitude": s.attitude, "frames": s.frames, "in_view": s.in_view,
               "detection_rate": _num(s.detection_rate), "straight_frames": s.straight,
               "heading_mean_deg": _num(s.heading_mean_deg, 3), "heading_std_deg": _num(s.heading_std_deg, 3),
               "heading_p95_deg": _num(s.heading_p95_deg, 3), "offset_rms_m": _num(s.offset_rms_m, 4),
               "offset_mean_m": _num(s.offset_mean_m, 4), "gross_errors": s.gross_errors,
               "low_confidence": s.low_confidence, "false_detections": s.false_detections,
               "corner_frames": s.corner_frames, "junction_detected": s.junction_detected,
               "junction_pos_rms_m": _num(s.junction_pos_rms_m, 4), "junction_false": s.junction_false,
               "misses": {k: _num(v, 4) for k, v in s.misses().items()}}
        if as_json:
            print(json.dumps(row))
        else:
            miss = ", ".join(f"{k} by {v:.3g}" for k, v in s.misses().items()) or "all targets met"
            print(f"{s.scheme:9s} {s.attitude:7s} detected {s.detected}/{s.in_view} ({100 * s.detection_rate:.1f} %)  "
                  f"heading {s.heading_mean_deg:+.2f} +- {s.heading_std_deg:.2f} deg (p95 {s.heading_p95_deg:.2f}) "
                  f"on {s.straight} straight  offset rms {100 * s.offset_rms_m:.2f} cm  gross {s.gross_errors}  "
                  f"low-conf {s.low_confidence}  false {s.false_detections}  -> {miss}")
            if s.attitude == "nominal" and s.corner_frames:
                print(f"{'':9s} corners in view {s.corner_frames}: junction seen in {s.junction_detected} "
                      f"(crossing rms {100 * s.junction_pos_rms_m:.1f} cm), {s.junction_false} without a corner in view")
    f = scores.flow
    if f is not None:
        row = {"flow": True, "measured": f.measured, "valid": f.valid, "scored": f.scored,
               "speed_mean_err_mps": _num(f.speed_mean_err_mps), "speed_rms_err_mps": _num(f.speed_rms_err_mps),
               "mean_true_speed_mps": _num(f.mean_true_speed_mps), "still_mean_speed_mps": _num(f.still_mean_speed_mps)}
        if as_json:
            print(json.dumps(row))
        else:
            print(f"flow      valid {f.valid}/{f.measured}; walking outside turns ({f.scored} pairs, true "
                  f"{f.mean_true_speed_mps:.2f} m/s): speed error {f.speed_mean_err_mps:+.3f} m/s mean, "
                  f"{f.speed_rms_err_mps:.3f} m/s rms per frame; standing still reads {f.still_mean_speed_mps:.3f} m/s")


def _print_markers(scores: VisionScores, as_json: bool) -> None:
    m = scores.markers
    if m is None:
        return
    row = {"markers": True, "frames_with_marker": m.frames_with_marker, "fixes": m.fixes, "unknown": m.unknown,
           "pos_median_m": _num(m.pos_median_m), "pos_p95_m": _num(m.pos_p95_m),
           "heading_median_deg": _num(m.heading_median_deg, 3), "within_2sigma": _num(m.within_2sigma, 3)}
    if as_json:
        print(json.dumps(row))
    elif m.fixes:
        print(f"markers   {m.fixes} fixes in {m.frames_with_marker} frames: position error median "
              f"{100 * m.pos_median_m:.1f} cm, p95 {100 * m.pos_p95_m:.1f} cm; heading median "
              f"{m.heading_median_deg:.2f} deg; {100 * m.within_2sigma:.0f} % inside 2 sigma; {m.unknown} unknown")
    else:
        print(f"markers   no fixes ({m.frames_with_marker} frames with a marker, {m.unknown} unknown)")


def _run_eval(args: argparse.Namespace) -> int:
    if not args.venue:
        raise UsageError("--eval needs --venue (the venue walked in the recording)")
    venue = _venue(args, "")
    cam_file = camera_file(args)
    camera = None
    if cam_file is not None or args.camera_height is not None or args.camera_pitch is not None:
        from runtime.recording import open_recording

        meta_cam = open_recording(args.path).meta.camera
        camera = camera_for(args, meta_cam if cam_file is None else cam_file.for_frames(meta_cam.width, meta_cam.height))
    scores = evaluate_vision(args.path, venue, SCHEMES, max_frames=args.max_frames, camera=camera)
    _print_scores(scores, args.json)
    _print_markers(scores, args.json)
    chosen = scores.scheme(args.scheme)
    ok = not chosen.misses()
    summary = {"summary": True, "path": scores.source, "venue": venue.id, "frames": scores.frames,
               "scheme": args.scheme, "targets": TARGETS, "targets_met": ok}
    print(json.dumps(summary) if args.json else
          f"{scores.frames} frames; {args.scheme} scheme (nominal attitude) {'meets' if ok else 'misses'} the targets")
    return 0 if ok else 1


def _run_labels(args: argparse.Namespace) -> int:
    """``--eval-labels``: per-set scores and the totals; 0 when the issue-18 targets are met, else 1."""
    from runtime.vision.labels import LABEL_TARGETS, evaluate_labels, label_misses

    scores = evaluate_labels(args.eval_labels)
    by_set: dict[str, list] = {}
    for f in scores.frames:
        by_set.setdefault(f.set, []).append(f)
    from runtime.vision.labels import LabelScores

    rows = [(name, LabelScores(frames).totals()) for name, frames in by_set.items()] + [("all", scores.totals())]
    misses = label_misses(scores)
    if args.json:
        for f in scores.frames:
            print(json.dumps({"set": f.set, "frame": f.name, "tape": f.tape, "seen": f.seen, "junction": f.junction,
                              "junction_seen": f.junction_seen, "heading_err_deg": _num(f.heading_err_deg, 2),
                              "heading_sign": f.sign or None, "on_tape": f.on_tape,
                              "floor_err_deg": _num(f.floor_err_deg, 2), "branches": f.branches, "branches_found": f.branches_found}))
        for name, t in rows:
            print(json.dumps({"summary": name == "all", "set": name, **{k: _num(v, 4) if isinstance(v, float) else v
                                                                           for k, v in t.items()}}))
        print(json.dumps({"targets": LABEL_TARGETS, "misses": misses, "calibrations": scores.notes}))
    else:
        for note in scores.notes:
            print(f"calibrated: {note}")
        for name, t in rows:
            print(f"{name:22s} frames {t['frames']:4d} (tape in {t['tape_frames']})  tape precision "
                  f"{_pct(t['tape_precision'])} recall {_pct(t['tape_recall'])} (false {t['false_tape']})  heading in "
                  f"image median {_deg(t['heading_err_median_deg'])} max {_deg(t['heading_err_max_deg'])} on "
                  f"{t['heading_scored']}  heading sign right {t['sign_right']} wrong {t['sign_wrong']} unresolved "
                  f"{t['sign_unresolved']}  line on a tape {t['line_on_tape']}/{t['line_scored']}  junction precision "
                  f"{_pct(t['junction_precision'])} recall {_pct(t['junction_recall'])} (false {t['junction_false']})  "
                  f"branches within {10:.0f} deg {t['branches_found']}/{t['branches']}")
        print("targets " + ("met" if not misses else "missed: " + "; ".join(misses)))
    return 0 if not misses else 1


def _pct(x: float) -> str:
    return "  n/a" if not math.isfinite(x) else f"{100 * x:5.1f} %"


def _deg(x: float) -> str:
    return "n/a" if not math.isfinite(x) else f"{x:.1f} deg"


def run(args: argparse.Namespace) -> int:
    """Run ``arianna vision``."""
    if args.max_frames is not None and args.max_frames <= 0:
        raise UsageError("--max-frames must be positive")
    if args.max_pixels <= 0:
        raise UsageError("--max-pixels must be positive", hint=f"the default is {DEFAULT_MAX_PIXELS}")
    if args.eval_labels:
        return _run_labels(args)
    if not args.path:
        raise UsageError("give an image, a video or a recording folder (or --eval-labels LABELS)")
    return _run_eval(args) if args.eval else _run_frames(args)
