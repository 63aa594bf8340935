"""``arianna import-geojson FILE --out VENUE_DIR``: start a venue from GeoJSON (QGIS, geojson.io).

Lines become tapes and points landmarks/POIs (:mod:`authoring.geojson_import`); polygons (rooms,
shops, walls) are the venue's plan: the file is copied to ``VENUE_DIR/plans/`` and listed as an
underlay, drawn under the map in ``arianna author`` to trace the tapes over, its named units
offered as POIs. A file of polygons only (a mall's map) starts a venue with no tape yet.
"""

from __future__ import annotations

import argparse
import json
from dataclasses import replace
from pathlib import Path

from runtime.fsio import atomic_write_bytes
from runtime.venue.model import Underlay

from authoring.errors import GeoJsonError


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("file", help="GeoJSON FeatureCollection: LineStrings = tapes, Points with a 'kind' = landmarks/POIs, "
                        "Polygons = the plan to trace over (copied into the venue's plans/ folder)")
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
    plan, plan_file = _plan(data, venue, Path(args.file))
    if plan is not None:
        venue = replace(venue, underlays=(Underlay(plan_file),))
    _check_loads(venue, out)
    if plan is not None:
        atomic_write_bytes(out / plan_file, Path(args.file).read_bytes())
    path = save_venue(venue, out)
    problems = validate_venue(venue)
    if plan is not None and not venue.edges:  # a plan only: its tapes are traced next, in the editor
        problems = [p for p in problems if p.code != "no-tape"]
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
        if plan is not None:
            note = f"; {plan.note}" if plan.note else ""
            print(f"plan: {len(plan.rings)} outlines, {len(plan.units)} named units, {plan.crs} coordinates{note}; copied to "
                  f"{out / plan_file} and drawn under the map" + ("; no tape yet: trace the tapes over it in `arianna author`" if not venue.edges else ""))
    return 1 if errors else 0


def _plan(data: dict, venue, source: Path):
    """(the plan placed in the venue, its file name under plans/) when the GeoJSON holds polygons, else (None, "")."""
    from authoring.plan import read_plan

    features = data.get("features") if isinstance(data.get("features"), list) else [data]
    if not any(isinstance(f, dict) and isinstance(f.get("geometry"), dict) and f["geometry"].get("type") in ("Polygon", "MultiPolygon")
               for f in features):
        return None, ""
    plan = read_plan(data, venue.geo, source=str(source))
    stem = "".join(c if c.isalnum() or c in "-_." else "_" for c in source.stem)[:100] or "plan"
    return plan, f"plans/{stem}.geojson"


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
