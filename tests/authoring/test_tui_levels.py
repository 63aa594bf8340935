"""The editor with a venue of several levels (issue 22): g shows the next level (the others dimmed,
nothing of theirs picked), what is added goes on the level shown, the route preview crosses
levels with the person's needs."""

from __future__ import annotations

import shutil
from pathlib import Path

from textual.widgets import Static

from authoring.screens.editor import EditorScreen
from authoring.screens.route import RouteScreen
from authoring.widgets.map_canvas import MapCanvas
from authoring.widgets.map_render import OTHER_LEVEL_STYLE, render_map
from authoring_tui_helpers import drive, fill, keys

VENUES_DIR = Path(__file__).resolve().parents[2] / "venues"


def test_switch_level_add_a_node_there_and_preview_a_route_by_lift(tmp_path):
    folder = tmp_path / "civic-library"
    shutil.copytree(VENUES_DIR / "civic-library", folder)

    async def script(app, pilot):
        canvas = app.screen.query_one(MapCanvas)
        assert canvas.level == "0" and "level 0 Ground floor" in str(app.screen.query_one("#status", Static).render())
        # the lift's door upstairs is right above the one downstairs: only the shown level's is picked
        col, row = canvas.view.venue_to_cell(5.0, 5.0)
        await pilot.click(MapCanvas, offset=(col + 1, row + 1))
        await pilot.pause()
        assert app.screen.selection == ("node", "lift_0")
        await keys(pilot, "g")
        assert canvas.level == "1" and app.screen.selection is None
        await pilot.click(MapCanvas, offset=(col + 1, row + 1))
        await pilot.pause()
        assert app.screen.selection == ("node", "lift_1")
        drawn = render_map(canvas.venue, canvas.view, level="1")
        assert any(OTHER_LEVEL_STYLE in str(span.style) for span in drawn.spans)  # the ground floor, dimmed
        await keys(pilot, "n")
        await fill(app, pilot, x=-8.0, y=14.0, name="Study corner")
        new = next(n for n in app.screen.session.venue.nodes if n.name == "Study corner")
        assert new.level == "1"
        await keys(pilot, "v")
        screen = app.screen
        assert isinstance(screen, RouteScreen)
        screen.start, screen.goal, screen.profile = "entrance", "map_room", "lift-only"
        screen.action_compute()
        await pilot.pause()
        texts = screen.instruction_texts()
        assert any("Press the button for level 1, First floor." in t for t in texts)
        assert texts[-1].startswith("You have arrived at Map room")
        # the map shows the route's part on one level at a time: l shows the next
        route_map = screen.query_one(MapCanvas)
        assert route_map.level == "0" and route_map.route_coords == list(screen.preview.coords_on("0"))
        assert route_map.route_coords[-1] == (5.0, 5.0)  # to the lift's door downstairs
        await keys(pilot, "l")
        assert route_map.level == "1" and route_map.route_coords[0] == (5.0, 5.0)
        assert route_map.route_coords == list(screen.preview.coords_on("1")) != list(screen.preview.coords_on("0"))
        assert "map: level 1" in str(screen.query_one("#route-summary", Static).render())
        await keys(pilot, "escape")
        assert isinstance(app.screen, EditorScreen)

    drive(folder, script)


def test_add_a_ramp_between_levels_from_the_editor_and_save_it(tmp_path):
    from runtime.venue.loader import check_venue

    folder = tmp_path / "civic-library"
    shutil.copytree(VENUES_DIR / "civic-library", folder)

    async def script(app, pilot):
        await keys(pilot, "C")
        await fill(app, pilot, kind="ramp", at_0="toilets_end", at_1="maps_end", handrail="both")
        ramp = next(k for k in app.screen.session.venue.connectors if k.kind == "ramp")
        assert ramp.nodes == ("toilets_end", "maps_end") and ramp.handrail == "both"
        await keys(pilot, "C")
        await fill(app, pilot, kind="stairs", at_0="toilets_end", at_1="")  # one node: said in the form, nothing added
        from authoring.screens.dialogs import FormScreen

        assert isinstance(app.screen, FormScreen)  # the form stays open with the reason
        assert any("two nodes" in str(w.render()) for w in app.screen.query(Static))
        await keys(pilot, "escape")
        assert sum(k.kind == "stairs" for k in app.screen.session.venue.connectors) == 1
        await keys(pilot, "ctrl+s")

    drive(folder, script)
    venue, problems = check_venue(folder)
    assert [k.id for k in venue.connectors] == ["lift", "stairs", "escalator", "ramp1"]
    assert not [p for p in problems if p.severity == "error"]
