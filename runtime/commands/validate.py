"""``arianna validate VENUE``: every problem of a venue, with file, line, element id and message.

Exit 0 when there is no error (warnings allowed unless ``--strict``), 1 when problems were found,
2 when the venue cannot be read at all (no such file, broken YAML, not a venue document).
"""

from __future__ import annotations

import argparse
import json
from dataclasses import asdict

from runtime.venue.loader import check_venue, find_venue

__all__ = ["add_arguments", "run"]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``arianna validate``."""
    parser.add_argument("venue", metavar="VENUE", help="venue folder, its venue.yaml, or a bundled venue id")
    parser.add_argument("--strict", action="store_true", help="warnings fail too (exit 1)")
    parser.add_argument("--json", action="store_true", help="one JSON object per problem, then a summary")


def run(args: argparse.Namespace) -> int:
    """Validate and print; returns the exit code."""
    path = find_venue(args.venue)
    venue, problems = check_venue(path, cache="refresh")  # in full; the next commands reuse it
    errors = sum(p.severity == "error" for p in problems)
    warnings = len(problems) - errors
    failed = errors > 0 or venue is None or (args.strict and warnings > 0)
    if args.json:
        for p in problems:
            print(json.dumps(asdict(p), ensure_ascii=False))
        print(json.dumps({"summary": True, "venue": venue.id if venue else None, "file": str(path),
                          "errors": errors, "warnings": warnings, "ok": not failed}))
    else:
        for p in problems:
            print(p)
        name = f"venue {venue.id!r}" if venue else str(path)
        verdict = "FAILED" if failed else "ok"
        print(f"{name}: {errors} error(s), {warnings} warning(s): {verdict}")
    if venue is None:
        return 2  # unusable input: nothing could be built
    return 1 if failed else 0
