"""Placing and editing connectors in the editor (issue 22): a lift between two levels made, saved,
reopened and validated; the stairs' step count edited, undone and redone; what is wrong with a
connector said in its form, the inspector and the problems panel; a connector's end deleted."""

from __future__ import annotations

import shutil
from pathlib import Path

from textual.widgets import Static

from authoring.model.session import open_session
from authoring.screens.dialogs import ChoiceScreen, FormScreen
from authoring.screens.editor import EditorScreen
from authoring.widgets.map_canvas import MapCanvas
from authoring.widgets.map_render import CONNECTOR_GLYPHS, render_map
from authoring.widgets.validation import ValidationPanel
from authoring_tui_helpers import drive, fill, keys
from runtime.venue.loader import check_venue

VENUES_DIR = Path(__file__).resolve().parents[2] / "venues"


def _library(tmp_path: Path) -> Path:
    folder = tmp_path / "civic-library"
    shutil.copytree(VENUES_DIR / "civic-library", folder)
    return folder


async def _pick(app, pilot, x: float, y: float) -> None:
    canvas = app.screen.query_one(MapCanvas)
    col, row = canvas.view.venue_to_cell(x, y)
    await pilot.click(MapCanvas, offset=(col + 1, row + 1))
    await pilot.pause()


def _inspector(app) -> str:
    return str(app.screen.query_one("#inspector", Static).render())


def test_make_a_lift_between_two_levels_save_reopen_and_validate(tmp_path):
    folder = _library(tmp_path)

    async def script(app, pilot):
        canvas = app.screen.query_one(MapCanvas)
        drawn = render_map(canvas.venue, canvas.view, level="0")
        assert CONNECTOR_GLYPHS["lift"] in drawn.plain and CONNECTOR_GLYPHS["stairs"] in drawn.plain
        await _pick(app, pilot, 5.0, 5.0)  # the lift's door downstairs: the node first
        assert app.screen.selection == ("node", "lift_0")
        assert "end of lift lift" in _inspector(app)
        await _pick(app, pilot, 5.0, 5.0)  # again: the lift itself
        assert app.screen.selection == ("connector", "lift")
        await keys(pilot, "x")  # delete it (the library still has its stairs and escalator)
        assert not any(k.kind == "lift" for k in app.screen.session.venue.connectors)
        await _pick(app, pilot, 5.0, 5.0)
        assert app.screen.selection == ("node", "lift_0")
        await keys(pilot, "C")
        form = app.screen
        assert isinstance(form, FormScreen)
        # the door upstairs is right above this one: filled in
        assert form.query_one("#f-at_0").value == "lift_0" and form.query_one("#f-at_1").value == "lift_1"
        await fill(app, pilot, door="ahead", wait="40", call="The call button is left of the door.",
                   buttons="Buttons on the right, with braille.")
        assert isinstance(app.screen, EditorScreen)
        lift = app.screen.session.venue.connector("lift1")
        assert (lift.kind, lift.nodes, lift.door, lift.wait_s) == ("lift", ("lift_0", "lift_1"), "ahead", 40.0)
        assert app.screen.selection == ("connector", "lift1")
        text = _inspector(app)
        # the library is spoken in English and Italian: the new lift's English-only texts are said
        # to lack their Italian (the form edits the default language only), nothing else
        assert "level 1 First floor: lift_1" in text
        said = [line for line in text.splitlines() if line.startswith(("W ", "E "))]
        assert len(said) == 2 and all("has no 'it' text" in line for line in said), said
        assert any(line.startswith("W `call`") for line in said) and any(line.startswith("W `buttons`") for line in said)
        await keys(pilot, "ctrl+s")
        assert not app.screen.session.dirty

    drive(folder, script)
    venue, problems = check_venue(folder)
    assert not [p for p in problems if p.severity == "error"], problems
    lift = venue.connector("lift1")
    assert lift.nodes == ("lift_0", "lift_1") and lift.call == "The call button is left of the door."
    assert open_session(folder).venue.connector("lift1") == lift  # reopened in the editor: the same lift


def test_edit_the_stairs_step_count_undo_redo_and_save_only_that_line(tmp_path):
    folder = _library(tmp_path)
    before = (folder / "venue.yaml").read_text()

    async def script(app, pilot):
        await _pick(app, pilot, -5.0, 5.0)
        await _pick(app, pilot, -5.0, 5.0)
        assert app.screen.selection == ("connector", "stairs")
        await keys(pilot, "enter")
        assert isinstance(app.screen, FormScreen)
        assert app.screen.query_one("#f-steps").value == "18" and app.screen.query_one("#f-direction").value == "up"
        await fill(app, pilot, steps="20")
        session = app.screen.session
        assert session.venue.connector("stairs").steps == 20 and session.dirty
        assert session.autosave_path.exists()  # the edit is on disk before any save
        await keys(pilot, "u")
        assert session.venue.connector("stairs").steps == 18 and not session.dirty
        await keys(pilot, "r")
        assert session.venue.connector("stairs").steps == 20
        await keys(pilot, "ctrl+s")

    drive(folder, script)
    after = (folder / "venue.yaml").read_text()
    changed = [(a, b) for a, b in zip(before.splitlines(), after.splitlines()) if a != b]
    assert changed == [("    steps: 18", "    steps: 20")]  # the author's file, patched in place
    venue, problems = check_venue(folder)
    assert venue.connector("stairs").steps == 20 and not [p for p in problems if p.severity == "error"]


def test_a_connector_wrong_for_its_levels_is_said_in_its_form(tmp_path):
    folder = _library(tmp_path)

    async def script(app, pilot):
        session = app.screen.session
        await keys(pilot, "C")
        await fill(app, pilot, kind="stairs", at_0="toilets_end", at_1="lift_0")  # lift_0 is downstairs
        assert isinstance(app.screen, FormScreen)
        said = str(app.screen.query_one("#form-error", Static).render())
        assert "node 'lift_0' is on level 0, not level 1" in said
        await fill(app, pilot, at_1="maps_end", steps="x")
        assert "steps must be a whole number" in str(app.screen.query_one("#form-error", Static).render())
        await fill(app, pilot, steps="16", direction="down")
        assert isinstance(app.screen, EditorScreen)
        new = session.venue.connector("stairs1")
        assert new.nodes == ("maps_end", "toilets_end") and new.steps == 16  # down: from the upper level
        assert new.handrail == ""  # left unknown: the validator asks for it
        assert "'stairs1' do not say where the handrail is" in _inspector(app)
        # the problems panel names it; picking the problem selects the connector
        panel = app.screen.query_one(ValidationPanel)
        problem = next(p for p in panel.problems if p.element == "stairs1")
        app.screen.select(None, None)
        app.screen.on_validation_panel_problem_picked(ValidationPanel.ProblemPicked(problem, "stairs1"))
        await pilot.pause()
        assert app.screen.selection == ("connector", "stairs1")

    drive(folder, script)


def test_levels_left_unreachable_are_said_and_deleting_a_connector_end_asks_first(tmp_path):
    folder = _library(tmp_path)

    async def script(app, pilot):
        session = app.screen.session
        for kid in ("lift", "stairs", "escalator"):
            app.screen.select("connector", kid)
            await keys(pilot, "x")
        panel = app.screen.query_one(ValidationPanel)
        assert any(p.code == "level-unreachable" for p in panel.problems)
        assert not session.venue.connectors
        await keys(pilot, *["u"] * 3)
        assert [k.id for k in session.venue.connectors] == ["lift", "stairs", "escalator"]
        app.screen.select("node", "lift_0")
        await keys(pilot, "x")
        assert isinstance(app.screen, ChoiceScreen)
        assert "lift lift is deleted too" in str(app.screen.query_one("#choice-question", Static).render())
        await keys(pilot, "y")
        assert "lift" not in {k.id for k in session.venue.connectors}
        await keys(pilot, "u")
        assert session.venue.connector("lift").nodes == ("lift_0", "lift_1")

    drive(folder, script)


def test_a_selected_connector_is_drawn_reversed_at_its_end_on_the_level_shown():
    from authoring.widgets.map_render import MapView, fit_view
    from runtime.venue.loader import load_venue

    venue = load_venue(VENUES_DIR / "civic-library")
    view = fit_view(venue, MapView(width=60, height=20))
    col, row = view.venue_to_cell(-5.0, 5.0)  # stairs_0, the foot of the stairs

    def cell(text, level):
        lines = text.plain.split("\n")
        line = lines[row]
        start = sum(len(x) + 1 for x in lines[:row]) + col
        styles = [str(sp.style) for sp in text.spans if sp.start <= start < sp.end]
        return line[col], styles

    glyph, styles = cell(render_map(venue, view, selection="stairs", level="0", show_labels=False), "0")
    assert glyph == CONNECTOR_GLYPHS["stairs"] and any("reverse" in st for st in styles)
    glyph, styles = cell(render_map(venue, view, selection=None, level="0", show_labels=False), "0")
    assert glyph == CONNECTOR_GLYPHS["stairs"] and not any("reverse" in st for st in styles)


def test_renaming_or_deleting_a_node_carries_its_connectors_along():
    from authoring.errors import EditError
    from authoring.model import edits
    from runtime.venue.loader import load_venue

    venue = load_venue(VENUES_DIR / "civic-library")
    assert edits.rename(venue, "node", "lift_0", "lift_door_0").connector("lift").nodes == ("lift_door_0", "lift_1")
    assert [k.id for k in edits.rename(venue, "connector", "stairs", "main_stairs").connectors] == ["lift", "main_stairs", "escalator"]
    assert [k.id for k in edits.delete(venue, "node", "stairs_0").connectors] == ["lift", "escalator"]
    assert edits.connectors_lost(venue, "lift_1") == {"lift"}  # a lift of two stops goes with either
    try:
        edits.edit_connector(venue, "stairs", "stairs", ["stairs_0", "lobby"])
    except EditError as exc:
        assert "both on level 0" in str(exc)
    else:
        raise AssertionError("two ends on one level were accepted")


def test_a_long_inspector_scrolls_at_80x24_and_fits_at_100x30_with_no_problems(tmp_path):
    """The lift's inspector (stops, texts, then what the validator says of it) was cut at the
    side panel's half: the validator's "no problems" never showed, nor the floor-button text at
    80x24. Now it scrolls (tab to it, arrows / End), and takes more room when the problems panel
    has nothing to list."""
    import asyncio

    from textual.containers import VerticalScroll

    from authoring.app import build_app

    folder = _library(tmp_path)

    async def at(size):
        app = build_app(folder)
        async with app.run_test(size=size) as pilot:
            await pilot.pause()
            screen = app.screen
            screen.selection = ("connector", "lift")
            screen.redraw()
            await pilot.pause()
            box = screen.query_one("#inspector-box", VerticalScroll)
            assert "no problems" in _inspector(app)
            whole = box.virtual_size.height
            shown = box.scrollable_content_region.height
            if whole > shown:  # too long for the panel: it scrolls to its end by keyboard
                await keys(pilot, "tab")
                assert app.focused is box
                await keys(pilot, "end")
                assert box.scroll_y == box.max_scroll_y > 0
            return whole, shown

    whole, shown = asyncio.run(at((100, 30)))
    assert whole <= shown  # all of it, "no problems" included, with nothing in the problems panel
    whole, shown = asyncio.run(at((80, 24)))
    assert whole > shown


def test_the_connector_form_help_texts_are_not_cut_at_100_columns(tmp_path):
    """At 100x30 each help line beside a field shows whole ("lift: its door (empty: no stop" lost its
    last character, "the stairs ..." its dots)."""
    import asyncio

    from rich.cells import cell_len
    from textual.widgets import Label

    from authoring.app import build_app

    folder = _library(tmp_path)

    async def run():
        app = build_app(folder)
        async with app.run_test(size=(100, 30)) as pilot:
            await pilot.pause()
            await _pick(app, pilot, 0.0, 5.0)  # the lobby: not a connector's end, so C adds one
            await keys(pilot, "C")
            form = app.screen
            assert isinstance(form, FormScreen)
            right = form.query_one("#form-fields").scrollable_content_region.right  # what the fields' box shows
            cut = []
            for label in form.query(".field-help").results(Label):
                text = str(label.render())
                if label.content_region.x + cell_len(text) > right:
                    cut.append(text)
            return cut

    assert asyncio.run(run()) == []


def test_in_a_text_box_enter_is_a_new_line_and_ctrl_o_is_ok_as_the_form_says(tmp_path):
    from textual.widgets import TextArea

    folder = _library(tmp_path)

    async def script(app, pilot):
        await _pick(app, pilot, 5.0, 5.0)
        await _pick(app, pilot, 5.0, 5.0)  # the lift itself
        await keys(pilot, "x")
        await _pick(app, pilot, 5.0, 5.0)  # its door downstairs: C makes a lift, the door upstairs prefilled
        await keys(pilot, "C")
        form = app.screen
        assert isinstance(form, FormScreen)
        assert "enter is a new line: ctrl+o is OK" in str(form.query_one("#form-note", Static).render())
        call = form.query_one("#f-call", TextArea)
        call.focus()
        await pilot.pause()
        for key in ("L", "e", "f", "t", "enter", "."):
            await pilot.press(key)
        await pilot.pause()
        assert app.screen is form and call.text == "Left\n."  # enter stayed in the box
        await keys(pilot, "ctrl+o")
        assert app.screen is not form
        lift = next(k for k in app.screen.session.venue.connectors if k.kind == "lift")
        assert lift.nodes == ("lift_0", "lift_1") and lift.call == "Left ."  # one spoken text

    drive(folder, script)
