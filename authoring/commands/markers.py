"""``arianna markers VENUE --out FILE.pdf|FILE.png``: printable marker sheets at true size."""

from __future__ import annotations

import argparse
import json

from authoring.markers import DEFAULT_DPI, PAPERS


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("venue", nargs="?", help="venue folder, its venue.yaml, or a bundled venue id")
    parser.add_argument("--charuco", action="store_true",
                        help="the camera-calibration sheet instead (a ChArUco board for arianna calibrate-camera; no venue)")
    parser.add_argument("--out", required=True, help="FILE.pdf (true size, one page per sheet) or FILE.png (FILE-2.png, ... for more sheets)")
    parser.add_argument("--dpi", type=int, default=DEFAULT_DPI, help=f"PNG resolution in dots per inch, written in the file (default {DEFAULT_DPI})")
    parser.add_argument("--paper", default="auto", choices=["auto", *PAPERS], help="page size (default auto: A4); a marker larger than the paper is printed on several sheets (tiles) at true size")
    parser.add_argument("--json", action="store_true", help="one JSON object per landmark, then a summary line")


def run(args: argparse.Namespace) -> int:
    from authoring.markers import choose_paper, layout_cards, write_charuco_sheet, write_marker_sheets
    from runtime.errors import UsageError
    from runtime.venue.loader import find_venue, load_venue

    if args.charuco:
        from runtime.vision.charuco import SHEET

        path = write_charuco_sheet(args.out, dpi=args.dpi, paper=args.paper)
        if args.json:
            print(json.dumps({"summary": True, "charuco": SHEET.describe(), "files": [str(path)]}))
        else:
            print(f"wrote {path}: {SHEET.describe()}; print at 100 % and check the 10 cm bar, then photograph it "
                  "10-20 times and run arianna calibrate-camera")
        return 0
    if not args.venue:
        raise UsageError("give a VENUE (or --charuco for the camera-calibration sheet)")
    venue = load_venue(find_venue(args.venue))
    paths = write_marker_sheets(venue, args.out, dpi=args.dpi, paper=args.paper)
    paper = choose_paper(venue.landmarks) if args.paper == "auto" else args.paper
    cards = layout_cards(venue.landmarks, paper)
    for card in cards:
        lm = card.landmark
        row = {"landmark": lm.id, "kind": lm.kind, "dictionary": lm.dictionary, "marker_id": lm.marker_id, "payload": lm.payload,
               "size_m": lm.size_m, "x_m": lm.x_m, "y_m": lm.y_m, "orientation_deg": lm.orientation_deg, "page": card.page + 1}
        if args.json:
            print(json.dumps(row))
        else:
            what = f"{lm.dictionary} id {lm.marker_id}" if lm.kind == "aruco" else f"QR {lm.payload!r}"
            print(f"{lm.id}: {what}, {lm.size_m * 100:.1f} cm, at ({lm.x_m:.2f}, {lm.y_m:.2f}) m, top edge {lm.orientation_deg:.0f} deg, sheet {card.page + 1}")
    summary = {"summary": True, "venue": venue.id, "landmarks": len(cards), "sheets": len(paths) if str(args.out).lower().endswith(".png") else max(c.page for c in cards) + 1,
               "paper": paper, "files": [str(p) for p in paths], "dpi": args.dpi if str(args.out).lower().endswith(".png") else None}
    if args.json:
        print(json.dumps(summary))
    else:
        print(f"wrote {', '.join(summary['files'])}: {summary['landmarks']} markers on {summary['sheets']} {paper.upper()} sheet(s); print at 100 % and check the 10 cm bar")
    return 0
