"""``arianna author VENUE``: the authoring TUI (creates the venue if the folder is empty or missing).

VENUE is a folder, its ``venue.yaml``, or the id of a bundled venue (as for ``arianna validate``):
a plain name that is not a folder here but names a venue under ``venues/`` opens that venue, so
``arianna author demo-museum`` never silently starts an empty one.
"""

from __future__ import annotations

import argparse
from pathlib import Path


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("venue", help="venue folder (or its venue.yaml), or a bundled venue id; an empty or missing folder starts a new venue")


def venue_folder(ref: str) -> Path:
    """The folder to edit: ``ref`` itself when it exists or is a path, else the bundled venue of that id, else ``ref`` (new)."""
    from runtime.errors import UsageError
    from runtime.venue.loader import find_venue

    path = Path(ref)
    if path.exists() or len(path.parts) != 1:
        return path
    try:
        return find_venue(ref).parent
    except UsageError:
        return path  # a new venue in ./ref


def run(args: argparse.Namespace) -> int:
    from authoring.app import build_app

    app = build_app(venue_folder(args.venue))
    app.run()
    return app.return_code or 0  # 1 when the app stopped on an error: the shell must see it
