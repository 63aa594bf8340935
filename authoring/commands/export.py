"""``arianna export VENUE --geojson FILE`` (the venue as GeoJSON, WGS84 when geo-referenced) or
``--imdf FILE.zip`` (an IMDF 1.0.0 archive: levels, units, openings, amenities; see authoring.imdf)."""

from __future__ import annotations

import argparse
import json


def _imdf_epilog() -> str:
    from authoring.imdf import AMENITY_CATEGORIES, NOT_MAPPED

    table = ", ".join(f"{k} -> {v}" for k, v in AMENITY_CATEGORIES.items())
    lines = ["IMDF (--imdf): needs the venue's geo reference (WGS84), --category, and the postal address",
             "(--address, --locality, --country). Feature ids are UUIDs (uuid5 of the venue id and the element",
             "id): the same every export. Levels, one walkway unit per level, openings at every connector end,",
             "amenities from POIs (and at lift doors and escalator ends), relationships for connectors, tapes",
             "as Detail lines. POI category (else a word of its name) -> IMDF amenity category: " + table +
             "; any other -> unspecified.",
             "Not carried by IMDF:"]
    import textwrap

    lines = [textwrap.fill(" ".join(lines[:-1]), 98), lines[-1]]
    lines += [textwrap.fill(item, 98, initial_indent="  - ", subsequent_indent="    ") for item in NOT_MAPPED]
    return "\n".join(lines)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from authoring.imdf import VENUE_CATEGORIES

    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    parser.epilog = _imdf_epilog()
    parser.add_argument("venue", help="venue folder, its venue.yaml, or a bundled venue id")
    out = parser.add_mutually_exclusive_group(required=True)
    out.add_argument("--geojson", metavar="FILE", help="GeoJSON file to write")
    out.add_argument("--imdf", metavar="FILE.zip", help="IMDF archive to write (Apple's Indoor Mapping Data Format 1.0.0)")
    parser.add_argument("--level", metavar="L", help="GeoJSON of a venue with levels: export only this level's features")
    imdf = parser.add_argument_group("IMDF (the venue file does not hold these)")
    imdf.add_argument("--category", metavar="C", help="IMDF venue category: " + ", ".join(VENUE_CATEGORIES))
    imdf.add_argument("--address", metavar="STREET", help="postal address without unit, e.g. '1 Library Square'")
    imdf.add_argument("--locality", metavar="CITY", help="city or town")
    imdf.add_argument("--country", metavar="CC", help="ISO 3166-1 alpha-2 country code, e.g. IT")
    imdf.add_argument("--province", metavar="CC-P", default="", help="ISO 3166-2 code, e.g. IT-RM (optional)")
    imdf.add_argument("--postal-code", metavar="CODE", default="", help="postal code (optional)")
    parser.add_argument("--json", action="store_true", help="print a JSON summary line")


def run(args: argparse.Namespace) -> int:
    from runtime.errors import UsageError
    from runtime.venue.loader import find_venue, load_venue

    venue = load_venue(find_venue(args.venue))
    if args.imdf is not None:
        return _imdf(args, venue)
    if any(getattr(args, k) for k in ("category", "address", "locality", "country", "province", "postal_code")):
        raise UsageError("--category and the address options are for --imdf", hint="drop them, or export with --imdf FILE.zip")
    from authoring.geojson import venue_to_geojson, write_geojson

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


def _imdf(args: argparse.Namespace, venue) -> int:
    from runtime import __version__
    from authoring.imdf import ImdfAddress, venue_to_imdf, write_imdf
    from runtime.errors import UsageError

    if args.level is not None:
        raise UsageError("--level is for --geojson; an IMDF archive holds every level", hint="drop --level")
    if args.category is None:
        from authoring.imdf import VENUE_CATEGORIES

        raise UsageError("an IMDF venue needs its category", hint="--category one of: " + ", ".join(VENUE_CATEGORIES))
    address = ImdfAddress(args.address or "", args.locality or "", args.country or "", args.province, args.postal_code)
    files = venue_to_imdf(venue, category=args.category, address=address, generated_by=f"arianna {__version__}")
    path = write_imdf(files, args.imdf)
    counts = {name.removesuffix(".geojson"): len(data["features"]) for name, data in files.items() if name.endswith(".geojson")}
    if args.json:
        print(json.dumps({"summary": True, "venue": venue.id, "file": str(path), "format": "IMDF 1.0.0", "features": counts}))
    else:
        print(f"wrote {path}: IMDF 1.0.0, " + ", ".join(f"{v} {k}" for k, v in counts.items()))
        left = (["markers"] if venue.landmarks else []) + ["spoken texts"]
        if venue.connectors:
            left.append("stairs' steps and handrails, a lift's wait (extension properties only)")
        left.append("rooms and walls (none in the venue)")
        print(f"not in IMDF: {', '.join(left)}: see arianna export --help")  # (what this venue has that IMDF lacks)
    return 0
