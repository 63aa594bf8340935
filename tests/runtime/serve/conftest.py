"""A short simulated walk (hall -> toilets in the demo museum, ~27 s, a left turn) and its
reference events from the navigator exactly as ``arianna navigate --start hall`` runs it."""

from __future__ import annotations

from pathlib import Path

import pytest

from runtime.cli import main as cli_main

VENUE, START, DEST = "demo-museum", "hall", "toilets"


@pytest.fixture(scope="session")
def walk_rec(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("serve") / "walk"
    assert cli_main(["simulate", VENUE, "--from", START, "--to", DEST, "--out", str(out), "--seed", "3"]) == 0
    return out


@pytest.fixture(scope="session")
def reference_events(walk_rec) -> list[tuple[float, str, str]]:
    """(t_s, kind, text) of every event of ``arianna navigate`` on the walk (same code path as its run())."""
    from runtime.guidance.config import venue_guidance_config
    from runtime.nav.navigator import Navigator
    from runtime.nav.session import start_from_place
    from runtime.recording import open_recording
    from runtime.venue.graph import VenueGraph
    from runtime.venue.loader import find_venue, load_venue

    path = find_venue(VENUE)
    venue = load_venue(path)
    graph = VenueGraph(venue)
    rec = open_recording(walk_rec)
    nav = Navigator.create(venue, graph, DEST, rec.meta.camera, start=start_from_place(graph, START, DEST),
                           guidance=venue_guidance_config(path))
    events = [(e.t_s, e.kind, e.text) for e in nav.run(rec.stream())]
    assert any(k == "arrival" for _, k, _ in events) and sum(k == "turn" for _, k, _ in events) >= 1
    return events
