"""``arianna author VENUE_DIR``: the authoring TUI (creates the venue if the folder is empty or missing)."""

from __future__ import annotations

import argparse


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("venue", help="venue folder (or its venue.yaml); an empty or missing folder starts a new venue")


def run(args: argparse.Namespace) -> int:
    from authoring.app import build_app

    app = build_app(args.venue)
    app.run()
    return 0
