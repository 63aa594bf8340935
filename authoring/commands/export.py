"""``arianna export VENUE --geojson FILE``: the venue as GeoJSON (WGS84 when geo-referenced)."""

from __future__ import annotations

import argparse
import json


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("venue", help="venue folder, its venue.yaml, or a bundled venue id")
    parser.add_argument("--geojson", required=True, metavar="FILE", help="GeoJSON file to write")
    parser.add_argument("--level", metavar="L", help="a venue with levels: export only this level's features")
    parser.add_argument("--json", action="store_true", help="print a JSON summary line")


def run(args: argparse.Namespace) -> int:
    from authoring.geojson import venue_to_geojson, write_geojson
    from runtime.venue.loader import find_venue, load_venue

    from runtime.errors import UsageError

    venue = load_venue(find_venue(args.venue))
    if args.level is not None and args.level not in {lv.id for lv in venue.levels}:
        raise UsageError(f"venue {venue.id!r} has no level {args.level!r}",
                         hint="levels: " + (", ".join(f"{lv.id} ({lv.name})" for lv in venue.levels) or "none (one floor)"))
    path = write_geojson(venue, args.geojson, args.level)
    data = venue_to_geojson(venue, args.level)
    counts: dict[str, int] = {}
    for f in data["features"]:
        counts[f["properties"]["kind"]] = counts.get(f["properties"]["kind"], 0) + 1
    summary = {"summary": True, "venue": venue.id, "file": str(path), "frame": data["arianna"]["frame"], "features": len(data["features"]), "by_kind": counts}
    if args.json:
        print(json.dumps(summary))
    else:
        kinds = ", ".join(f"{v} {k}" for k, v in counts.items())
        print(f"wrote {path}: {summary['features']} features ({kinds}) in {summary['frame']} coordinates")
    return 0
