"""``arianna calibrate VENUE --from PHOTOS_OR_RECORDING``: the venue's tape colours measured on site.

The installer films each tape once under the venue's own light (photos, a video, or a survey walk
recorded by ``arianna serve --record``). :func:`runtime.vision.calibrate_colors.calibrate_colors`
finds the tape in the frames by itself (colour clusters of the floor that the tape detector's band
evidence accepts as tape) and fits each colour's HSV boxes; nobody marks the tape. The command
prints what it found, draws it (``--png``, default ``calibration.png`` beside the venue file: every
frame used with the bands found in magenta), and writes the models into the venue file's
``tape.color_models`` (only that key changes: comments and layout are kept; the file is replaced
atomically, the old one kept as ``venue.yaml.bak``). The vision stage then starts from these
models instead of the named defaults, and the mixed scheme's re-sampling adapts from them.

Colours: the venue's ``tape.left_color`` and ``right_color`` (one colour when they are equal:
single-colour tape), or ``--colors`` (e.g. an edge's own pair). Exit 1 when no colour is found as
tape in enough frames (nothing written), 2 for unusable input.
"""

from __future__ import annotations

import argparse
import json
import math
from dataclasses import replace
from pathlib import Path

import cv2
import numpy as np

from runtime.commands.camera_args import add_camera_arguments, camera_file, camera_for
from runtime.errors import UsageError
from runtime.fsio import atomic_write_bytes, atomic_write_text
from runtime.venue.model import TAPE_COLORS, ColorCalibration, Venue

__all__ = ["add_arguments", "run", "MAX_KEPT_FRAMES"]

MAX_KEPT_FRAMES = 60  # [1] frames kept from all sources (evenly spaced), of which the fit uses up to 12
TILE_WIDTH = 320  # [px] width of one frame in the picture


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``arianna calibrate``."""
    parser.add_argument("venue", metavar="VENUE", help="venue folder, its venue.yaml, or a venue id")
    parser.add_argument("--from", dest="sources", metavar="PATH", nargs="+", required=True,
                        help="photos, videos or recording folders of the venue's tape under its own light")
    parser.add_argument("--colors", metavar="LEFT,RIGHT",
                        help="the colour names to calibrate (default: the venue's tape colours; one name: single-colour tape)")
    parser.add_argument("--png", metavar="FILE", help="picture of the bands found (default: calibration.png beside the venue file)")
    parser.add_argument("--dry-run", action="store_true", help="fit and draw, but do not write the venue")
    parser.add_argument("--json", action="store_true", help="one JSON object")
    add_camera_arguments(parser)


def _colors(args: argparse.Namespace, venue: Venue) -> tuple[str, str]:
    if not args.colors:
        return venue.tape.left_color, venue.tape.right_color
    parts = [p.strip() for p in args.colors.split(",") if p.strip()]
    if not 1 <= len(parts) <= 2 or any(p not in TAPE_COLORS for p in parts):
        raise UsageError(f"--colors {args.colors!r}: give one or two of {', '.join(TAPE_COLORS)}",
                         hint="e.g. --colors blue,yellow, or --colors black for single-colour tape")
    return (parts[0], parts[-1])


def _frames(args: argparse.Namespace) -> tuple[list[np.ndarray], list[str], object]:
    """Frames of every source (evenly thinned to ``MAX_KEPT_FRAMES``), their names and the camera."""
    from runtime.vision.sources import open_frames

    cam_file = camera_file(args)
    frames: list[np.ndarray] = []
    names: list[str] = []
    camera = None
    for path in args.sources:
        src = open_frames(path, cam_file)
        cam = camera_for(args, src.camera)
        if camera is None:
            camera = cam
        elif (cam.width, cam.height) != (camera.width, camera.height):
            raise UsageError(f"{path}: frames of {cam.width}x{cam.height}, the first source's are "
                             f"{camera.width}x{camera.height}", hint="calibrate from one camera's frames at a time")
        stride = max(1, src.announced_frames // MAX_KEPT_FRAMES) if src.kind == "video" else 1
        for k, f in enumerate(src.frames):
            if k % stride == 0 and f.image is not None:
                frames.append(f.image)
                names.append(f"{Path(path).name}#{f.index}" if src.kind != "image" else Path(path).name)
    if not frames:
        raise UsageError("no frames in " + ", ".join(args.sources))
    if len(frames) > MAX_KEPT_FRAMES:
        keep = np.linspace(0, len(frames) - 1, MAX_KEPT_FRAMES).round().astype(int)
        frames, names = [frames[k] for k in keep], [names[k] for k in keep]
    return frames, names, camera


def _picture(result, used: list[np.ndarray]) -> bytes:
    """Every frame used, the bands found over it in magenta, 4 to a row."""
    tiles = []
    for img, band in zip(used, result.band_masks):
        tile = cv2.resize(img, (band.shape[1], band.shape[0]), interpolation=cv2.INTER_AREA)
        over = tile.copy()
        over[band > 0] = (255, 0, 255)
        tile = cv2.addWeighted(tile, 0.45, over, 0.55, 0.0)
        h = round(TILE_WIDTH * tile.shape[0] / tile.shape[1])
        tile = cv2.resize(tile, (TILE_WIDTH, h), interpolation=cv2.INTER_NEAREST)
        text = "tape found" if band.any() else "no tape found"
        cv2.putText(tile, text, (6, 18), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (255, 255, 255), 2, cv2.LINE_AA)
        cv2.putText(tile, text, (6, 18), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (0, 0, 0), 1, cv2.LINE_AA)
        tiles.append(tile)
    while len(tiles) % 4:
        tiles.append(np.zeros_like(tiles[0]))
    rows = [np.hstack(tiles[k:k + 4]) for k in range(0, len(tiles), 4)]
    ok, png = cv2.imencode(".png", np.vstack(rows))
    if not ok:
        raise UsageError("could not encode the picture")
    return png.tobytes()


def _save(path: Path, venue: Venue, models: tuple[ColorCalibration, ...]) -> Venue:
    """The venue with ``models`` replacing its calibrations of the same colours, written in place."""
    from runtime.venue.roundtrip import patch_venue_text
    from runtime.venue.writer import venue_to_yaml

    names = {m.name for m in models}
    kept = tuple(c for c in venue.tape.color_models if c.name not in names)
    new = replace(venue, tape=replace(venue.tape, color_models=kept + models))
    text = path.read_text(encoding="utf-8")
    patched = patch_venue_text(text, venue, new)
    atomic_write_text(path, patched if patched is not None else venue_to_yaml(new), backup=True)
    return new


def run(args: argparse.Namespace) -> int:
    """Run ``arianna calibrate``."""
    from runtime.venue.loader import find_venue, load_venue
    from runtime.vision.calibrate_colors import calibrate_colors

    path = find_venue(args.venue)
    venue = load_venue(path)
    left, right = _colors(args, venue)
    frames, names, camera = _frames(args)
    result = calibrate_colors(frames, camera, left, right, venue.tape.band_width_m)
    png_path = Path(args.png) if args.png else path.parent / "calibration.png"
    wanted = left if left == right else f"{left} and {right}"
    if result is None:
        msg = (f"no {wanted} tape found in {len(frames)} frames: no colour of the floor forms a band "
               f"{venue.tape.band_width_m * 100:.1f} cm wide in enough of them; nothing written")
        if args.json:
            print(json.dumps({"venue": venue.id, "frames": len(frames), "found": False, "message": msg}))
        else:
            print(msg)
            print("check the camera (--camera FILE, --camera-height, --camera-pitch: the band width is measured "
                  "on the floor) and that the tape fills a good part of each frame")
        return 1
    atomic_write_bytes(png_path, _picture(result, list(result.images)))
    source = f"arianna calibrate from {', '.join(Path(s).name for s in args.sources)} ({result.frames} frames)"
    models = tuple(ColorCalibration(n, tuple((iv.h_lo, iv.h_hi, iv.s_lo, iv.s_hi, iv.v_lo, iv.v_hi)
                                             for iv in fit.model.intervals), source)
                   for n, fit in result.fits.items())
    if not args.dry_run:
        _save(path, venue, models)
    report = {n: {"hsv": [list(b) for b in m.hsv], "frames_found": result.fits[n].frames_found,
                  "floor_share": round(result.fits[n].floor_share, 4),
                  "mean_bgr": [round(v) if math.isfinite(v) else None for v in result.fits[n].mean_bgr]}
              for n, m in zip(result.fits, models)}
    if args.json:
        print(json.dumps({"venue": venue.id, "frames": result.frames, "found": True, "colors": report,
                          "png": str(png_path), "written": None if args.dry_run else str(path)}))
        return 0
    for n, r in report.items():
        boxes = " + ".join(f"H {b[0]}-{b[1]} S {b[2]}-{b[3]} V {b[4]}-{b[5]}" for b in r["hsv"])
        print(f"{n}: {boxes}; tape found in {r['frames_found']} of {result.frames} frames; it also takes "
              f"{100 * r['floor_share']:.1f} % of the floor beside the tape")
    print(f"picture: {png_path}")
    print(f"dry run: {path} not changed" if args.dry_run else f"written to {path} (tape.color_models; old file kept as "
          f"{path.name}.bak)")
    return 0

