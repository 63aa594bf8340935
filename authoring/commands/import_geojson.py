"""``arianna import-geojson FILE --out VENUE_DIR``: start a venue from GeoJSON (QGIS, geojson.io)."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from authoring.errors import GeoJsonError


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("file", help="GeoJSON FeatureCollection: LineStrings = tapes, Points with a 'kind' = landmarks/POIs")
    parser.add_argument("--out", required=True, metavar="VENUE_DIR", help="venue folder to create (must not hold a venue.yaml unless --force)")
    parser.add_argument("--id", default=None, help="venue id (default: the folder name)")
    parser.add_argument("--name", default="", help="venue name")
    parser.add_argument("--tolerance", type=float, default=None, help="snapping tolerance for junctions [m] (default 0.25)")
    parser.add_argument("--force", action="store_true", help="replace an existing venue.yaml (the old one is kept as venue.yaml.bak)")
    parser.add_argument("--json", action="store_true", help="print the problems and a summary as JSON lines")


def run(args: argparse.Namespace) -> int:
    from authoring.geojson import read_geojson
    from authoring.geojson_import import SNAP_TOLERANCE_M, geojson_to_venue
    from authoring.model.session import new_venue_id
    from runtime.venue.validate import validate_venue
    from runtime.venue.writer import save_venue

    out = Path(args.out)
    if (out / "venue.yaml").exists() and not args.force:
        raise GeoJsonError(f"{out / 'venue.yaml'} already exists", hint="choose a new folder, or pass --force to replace it")
    tolerance = SNAP_TOLERANCE_M if args.tolerance is None else args.tolerance
    if not 0 < tolerance <= 10:
        raise GeoJsonError(f"tolerance {tolerance} m is outside (0, 10]")
    data = read_geojson(args.file)
    venue = geojson_to_venue(data, args.id or new_venue_id(out), args.name, tolerance_m=tolerance, source=str(args.file))
    _check_loads(venue, out)
    path = save_venue(venue, out)
    problems = validate_venue(venue)
    errors = sum(p.severity == "error" for p in problems)
    for p in problems:
        print(json.dumps({"severity": p.severity, "element": p.element, "message": p.message, "code": p.code}) if args.json else str(p))
    summary = {"summary": True, "venue": venue.id, "file": str(path), "nodes": len(venue.nodes), "tapes": len(venue.edges),
               "landmarks": len(venue.landmarks), "pois": len(venue.pois), "errors": errors, "warnings": len(problems) - errors}
    if args.json:
        print(json.dumps(summary))
    else:
        print(f"wrote {path}: {summary['nodes']} nodes, {summary['tapes']} tapes, {summary['landmarks']} landmarks, {summary['pois']} POIs; "
              f"{errors} errors, {summary['warnings']} warnings (open it with `arianna author {out}`)")
    return 1 if errors else 0


def _check_loads(venue, out: Path) -> None:
    """Refuse to write a venue that the runtime's loader would not read back (a rule only the loader checks)."""
    from runtime.venue.loader import parse_venue
    from runtime.venue.writer import venue_to_yaml

    loaded, problems, _ = parse_venue(venue_to_yaml(venue), str(out / "venue.yaml"))
    if loaded is None:
        errors = [p for p in problems if p.severity == "error"] or problems
        shown = "; ".join(f"[{p.element}] {p.message}" for p in errors[:5])
        raise GeoJsonError(f"the imported venue would not load: {shown}", where=str(out / "venue.yaml"),
                           hint="fix the GeoJSON (nothing was written)")
