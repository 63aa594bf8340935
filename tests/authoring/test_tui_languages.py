"""The TUI edits a spoken text in each of the venue's languages and previews a route in each (issue 20)."""

from __future__ import annotations

import shutil
from pathlib import Path

from authoring.screens.dialogs import FormScreen
from authoring.screens.route import RouteScreen
from runtime.venue.i18n import localize
from runtime.venue.loader import load_venue
from authoring_tui_helpers import drive, fill, keys

VENUES_DIR = Path(__file__).resolve().parents[2] / "venues"


def test_a_poi_is_edited_in_each_language_and_saved_in_place(tmp_path):
    folder = tmp_path / "museum"
    shutil.copytree(VENUES_DIR / "demo-museum", folder)
    before = (folder / "venue.yaml").read_text(encoding="utf-8")

    async def script(app, pilot):
        app.screen.select("poi", "cafe")
        await keys(pilot, "enter")
        form = app.screen
        assert isinstance(form, FormScreen)
        assert form.query_one("#f-name__it").value == "Caffè"  # the Italian beside the English
        assert "Il caffè del museo" in form.query_one("#f-description__it").text
        await fill(app, pilot, name__it="Caffetteria", description__it="La caffetteria del museo.")
        cafe = app.session.venue.poi("cafe")
        assert cafe.name == "Cafe" and localize(app.session.venue, "it").poi("cafe").name == "Caffetteria"
        await keys(pilot, "ctrl+s")

    drive(folder, script)
    after = (folder / "venue.yaml").read_text(encoding="utf-8")
    venue = load_venue(folder)
    it = localize(venue, "it").poi("cafe")
    assert (venue.poi("cafe").name, it.name, it.description) == ("Cafe", "Caffetteria", "La caffetteria del museo.")
    changed = [a for a, b in zip(before.splitlines(), after.splitlines()) if a != b]
    assert len(before.splitlines()) == len(after.splitlines()) and len(changed) == 2, changed  # its two lines only


def test_the_route_preview_speaks_the_chosen_language(tmp_path):
    folder = tmp_path / "museum"
    shutil.copytree(VENUES_DIR / "demo-museum", folder)

    async def script(app, pilot):
        await keys(pilot, "v")
        screen = app.screen
        assert isinstance(screen, RouteScreen)
        screen.start, screen.goal = "exit", "cafe"
        screen.query_one("#lang").value = "it"
        await pilot.pause()
        assert screen.lang == "it"
        texts = screen.instruction_texts()
        assert texts[0].startswith("Segui il nastro") and texts[-1].startswith("Sei a destinazione: Caffè")
        screen.query_one("#lang").value = "en"
        await pilot.pause()
        assert screen.instruction_texts()[-1].startswith("You have arrived at Cafe")

    drive(folder, script)
