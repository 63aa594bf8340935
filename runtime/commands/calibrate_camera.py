"""``arianna calibrate-camera PHOTOS_OR_VIDEO... --device NAME | --out FILE``: a phone camera's intrinsics.

Photograph the ChArUco sheet that ``arianna markers --charuco --out sheet.pdf`` prints (print at
100 %, check the 10 cm bar, lay it flat) 10-20 times, from different angles and distances and with
the sheet in different parts of the frame, at the resolution and orientation the phone streams in
(or film it moving over the sheet: every ``--every``-th video frame is used).
:func:`runtime.vision.charuco.calibrate_camera` fits the camera matrix and the lens distortion; the
result is the OpenCV calibration file that every ``--camera FILE`` option reads. Intrinsics are
kept per device model: ``--device "Pixel 7"`` writes ``$ARIANNA_CAMERAS/pixel-7.yml`` (default folder
``~/.config/arianna/cameras``), and ``--camera "Pixel 7"`` then finds it. ``--board`` takes another
target: ``charuco:COLSxROWS:SQUARE_MM:MARKER_MM[:DICT]`` or ``chessboard:COLSxROWS:SQUARE_MM``
(squares, not inner corners). Exit 2 when the board is found in too few frames.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from runtime.camera_file import device_camera_path
from runtime.errors import UsageError
from runtime.vision.charuco import SHEET, BoardSpec

__all__ = ["add_arguments", "run", "parse_board"]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``arianna calibrate-camera``."""
    parser.add_argument("sources", metavar="PATH", nargs="+", help="photos or videos of the calibration sheet")
    parser.add_argument("--device", metavar="NAME", help="the phone model: the result is kept for it (see --camera NAME)")
    parser.add_argument("--out", metavar="FILE", help="write the calibration here instead (OpenCV YAML)")
    parser.add_argument("--board", metavar="SPEC", help=f"the target (default: the printed sheet, {SHEET.describe()})")
    parser.add_argument("--every", type=int, default=10, metavar="N", help="videos: use every N-th frame (default 10)")
    parser.add_argument("--height-m", type=float, help="also record how high the phone is held [m]")
    parser.add_argument("--pitch-deg", type=float, help="also record how the phone is tilted [deg]")
    parser.add_argument("--json", action="store_true", help="one JSON object")


def parse_board(text: str | None) -> BoardSpec:
    """``--board``: ``charuco:5x7:30:22[:DICT_5X5_100]`` or ``chessboard:9x6:25`` (mm); None: the sheet."""
    if not text:
        return SHEET
    hint = "e.g. --board charuco:5x7:30:22:DICT_5X5_100 or --board chessboard:9x6:25 (squares across x down, mm)"
    parts = text.split(":")
    try:
        kind = parts[0].lower()
        cols, rows = (int(v) for v in parts[1].lower().split("x"))
        square = float(parts[2]) / 1000.0
        if kind == "charuco":
            marker = float(parts[3]) / 1000.0
            dictionary = parts[4] if len(parts) > 4 else SHEET.dictionary
            import cv2

            if not hasattr(cv2.aruco, dictionary):
                raise UsageError(f"--board: unknown ArUco dictionary {dictionary!r}", hint=hint)
            spec = BoardSpec(cols, rows, square, marker, dictionary)
            if not 0 < marker < square:
                raise ValueError
        elif kind == "chessboard" and len(parts) == 3:
            spec = BoardSpec(cols, rows, square)
        else:
            raise ValueError
    except (ValueError, IndexError):
        raise UsageError(f"--board {text!r} is not a board", hint=hint) from None
    if cols < 3 or rows < 3 or square <= 0:
        raise UsageError(f"--board {text!r}: at least 3 x 3 squares of a positive size", hint=hint)
    return spec


def _frames(sources: list[str], every: int):
    from runtime.vision.sources import IMAGE_SUFFIXES, VIDEO_SUFFIXES

    import cv2

    for src in sources:
        p = Path(src)
        if not p.is_file():
            raise UsageError(f"no such file: {p}", hint="give photos or videos of the calibration sheet")
        if p.suffix.lower() in IMAGE_SUFFIXES:
            img = cv2.imread(str(p), cv2.IMREAD_COLOR)
            if img is None:
                raise UsageError("cannot read the image", where=str(p))
            yield img
        elif p.suffix.lower() in VIDEO_SUFFIXES:
            cap = cv2.VideoCapture(str(p))
            if not cap.isOpened():
                raise UsageError("cannot open the video", where=str(p))
            k = 0
            try:
                while True:
                    ok, img = cap.read()
                    if not ok:
                        break
                    if k % every == 0:
                        yield img
                    k += 1
            finally:
                cap.release()
        else:
            raise UsageError(f"{p.name}: not a photo or a video", hint=f"photos: {' '.join(IMAGE_SUFFIXES)}")


def run(args: argparse.Namespace) -> int:
    """Run ``arianna calibrate-camera``."""
    from runtime.vision.charuco import calibrate_camera, write_calibration

    if not args.device and not args.out:
        raise UsageError("say where the calibration goes: --device NAME (kept for that phone model) or --out FILE")
    if args.every < 1:
        raise UsageError("--every must be at least 1")
    # the hold is checked before any photo is read (a NaN height made every metric value NaN later)
    if args.height_m is not None and not 0.05 <= args.height_m <= 3.0:
        raise UsageError(f"--height-m must be between 0.05 and 3 m, got {args.height_m}")
    if args.pitch_deg is not None and not -10.0 <= args.pitch_deg <= 80.0:
        raise UsageError(f"--pitch-deg must be between -10 and 80 deg, got {args.pitch_deg}")
    spec = parse_board(args.board)
    cal = calibrate_camera(_frames(args.sources, args.every), spec)
    out = Path(args.out) if args.out else device_camera_path(args.device)
    out.parent.mkdir(parents=True, exist_ok=True)
    write_calibration(out, cal, args.device or "", spec, args.height_m, args.pitch_deg)
    k = cal.camera_matrix
    row = {"file": str(out), "device": args.device, "width": cal.width, "height": cal.height,
           "fx": round(float(k[0, 0]), 2), "fy": round(float(k[1, 1]), 2), "cx": round(float(k[0, 2]), 2),
           "cy": round(float(k[1, 2]), 2), "dist": [round(float(c), 5) for c in cal.dist],
           "rms_px": round(cal.rms_px, 3), "diagonal_fov_deg": round(cal.diagonal_fov_deg, 1),
           "frames_used": cal.frames_used, "frames_skipped": cal.frames_skipped}
    if args.json:
        print(json.dumps(row))
        return 0
    print(f"{cal.width}x{cal.height}: fx {row['fx']} fy {row['fy']} px, principal point ({row['cx']}, {row['cy']}), "
          f"{row['diagonal_fov_deg']} deg diagonal; distortion {row['dist']}")
    quality = "good" if cal.rms_px < 1.0 else "poor: retake sharper photos from more angles"
    print(f"reprojection error {cal.rms_px:.2f} px RMS ({quality}); board found in {cal.frames_used} of "
          f"{cal.frames_used + cal.frames_skipped} frames")
    print(f"written to {out}" + (f" (--camera \"{args.device}\" finds it)" if args.device else ""))
    return 0
