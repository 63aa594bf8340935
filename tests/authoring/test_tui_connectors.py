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
from runtime.venue.i18n import localize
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
        # the library is spoken in English and Italian: each text has its Italian field, empty for a new lift
        assert form.query_one("#f-call__it").text == "" and form.query_one("#f-name__it").value == ""
        await fill(app, pilot, door="ahead", wait="40", call="The call button is left of the door.",
                   buttons="Buttons on the right, with braille.", call__it="Il pulsante di chiamata è a sinistra della porta.",
                   buttons__it="Pulsanti a destra, con il braille.")
        assert isinstance(app.screen, EditorScreen)
        lift = app.screen.session.venue.connector("lift1")
        assert (lift.kind, lift.nodes, lift.door, lift.wait_s) == ("lift", ("lift_0", "lift_1"), "ahead", 40.0)
        assert app.screen.selection == ("connector", "lift1")
        text = _inspector(app)
        assert "level 1 First floor: lift_1" in text and "call button [it]: Il pulsante di chiamata è a sinistra" in text
        assert "no problems" in text  # its texts in both languages: no missing translation
        await keys(pilot, "ctrl+s")
        assert not app.screen.session.dirty

    drive(folder, script)
    venue, problems = check_venue(folder)
    assert not [p for p in problems if p.severity == "error"], problems
    lift = venue.connector("lift1")
    assert lift.nodes == ("lift_0", "lift_1") and lift.call == "The call button is left of the door."
    assert localize(venue, "it").connector("lift1").call == "Il pulsante di chiamata è a sinistra della porta."
    assert open_session(folder).venue.connector("lift1") == lift  # reopened in the editor: the same lift


IT_CALL = "Il pulsante di chiamata è a destra della porta, all'altezza della vita."


def test_a_lift_call_text_edited_in_english_and_italian_is_saved_reopened_and_undone(tmp_path):
    """An installer corrects the lift's call text: the form shows its Italian under the English,
    both are changed in one edit, undone and redone together, saved in place and read back."""
    folder = _library(tmp_path)
    before = (folder / "venue.yaml").read_text(encoding="utf-8")
    en, it = "The call button is left of the door, at waist height.", "Il pulsante di chiamata è a sinistra della porta."

    async def script(app, pilot):
        session = app.screen.session
        app.screen.select("connector", "lift")
        await keys(pilot, "enter")
        form = app.screen
        assert isinstance(form, FormScreen)
        assert form.query_one("#f-call__it").text == IT_CALL and form.query_one("#f-name__it").value == "l'ascensore"
        await fill(app, pilot, call=en, call__it=it)
        assert isinstance(app.screen, EditorScreen) and session.autosave_path.exists()
        lift = session.venue.connector("lift")
        assert (lift.call, localize(session.venue, "it").connector("lift").call) == (en, it)
        assert f"call button [it]: {it}" in _inspector(app)
        await keys(pilot, "u")
        lift = session.venue.connector("lift")
        assert (lift.call, localize(session.venue, "it").connector("lift").call) != (en, it)
        assert localize(session.venue, "it").connector("lift").call == IT_CALL and not session.dirty  # both back
        assert f"call button [it]: {IT_CALL}" in _inspector(app)
        await keys(pilot, "r", "ctrl+s")
        assert not session.dirty

    drive(folder, script)
    after = (folder / "venue.yaml").read_text(encoding="utf-8")
    changed = [(a, b) for a, b in zip(before.splitlines(), after.splitlines()) if a != b]
    assert len(before.splitlines()) == len(after.splitlines()) and len(changed) == 2, changed  # the two lines only
    venue, problems = check_venue(folder)
    assert not [p for p in problems if p.element == "lift"], problems
    assert (venue.connector("lift").call, localize(venue, "it").connector("lift").call) == (en, it)
    assert open_session(folder).venue.connector("lift") == venue.connector("lift")


def test_changing_only_the_english_call_text_says_the_italian_was_left_as_it_was(tmp_path):
    """A notice, not a block: the Italian visitor would hear the old instruction, so the form says
    which text was left unchanged in which language (and says it again once closed); OK still applies."""
    import asyncio

    from textual.widgets import TextArea

    from authoring.app import build_app

    folder = _library(tmp_path)

    async def script(app, pilot):
        session = app.screen.session
        app.screen.select("connector", "lift")
        await keys(pilot, "enter")
        form = app.screen
        notice = form.query_one("#form-notice", Static)
        assert not notice.display  # nothing changed yet: nothing said
        call = form.query_one("#f-call", TextArea)
        call.focus()
        await keys(pilot, "N", "o", "w", "space")  # typed in, as the installer does
        said = str(notice.render())
        assert notice.display and "lift: call button: the Italian text [it] was not changed: check it still says the same" in said
        assert "floor buttons" not in said  # its English was not changed either
        await pilot.pause()
        assert form.query_one("#form-buttons").region.bottom <= form.query_one("#form").content_region.bottom  # the fields made room
        form.query_one("#f-call__it", TextArea).load_text("Il pulsante di chiamata è a sinistra della porta.")
        await pilot.pause()
        assert not notice.display  # both changed: nothing to say
        form.query_one("#f-call__it", TextArea).load_text(IT_CALL)
        await pilot.pause()
        assert notice.display
        await keys(pilot, "ctrl+o")
        assert isinstance(app.screen, EditorScreen)  # not a block
        lift = session.venue.connector("lift")
        assert lift.call == "Now The call button is to the right of the door, at waist height."
        assert localize(session.venue, "it").connector("lift").call == IT_CALL
        assert any("Italian text [it] was not changed" in str(n.message) for n in app._notifications)

    async def main():  # at 100x30, where the form's fields scroll and must make room for the notice
        app = build_app(folder)
        async with app.run_test(size=(100, 30)) as pilot:
            await pilot.pause()
            await script(app, pilot)

    asyncio.run(main())


def test_a_missing_translation_is_an_empty_field_not_the_english_text(tmp_path):
    """Prefilled with the English, OK on an unchanged form saved the English as the Italian: the
    validator's missing-translation warning gone and English said to an Italian visitor."""
    from dataclasses import replace

    from authoring.screens.element_forms import connector_form

    session = open_session(_library(tmp_path))
    session.autosave_enabled = False
    lift = session.venue.connector("lift")
    session.apply("no Italian call", lambda v: replace(v, connectors=tuple(
        replace(k, i18n=tuple(t for t in k.i18n if t[0] != "call")) if k.id == "lift" else k for k in v.connectors)))
    _title, fields, _note, apply = connector_form(session.venue, connector_id="lift")
    values = {f.name: f.value for f in fields}
    assert values["call__it"] == "" and values["buttons__it"] == {f: t for f, _c, t in lift.i18n}["buttons"]
    apply(session, values)  # OK on the form as it opened
    assert localize(session.venue, "it").connector("lift").call == lift.call  # the English, said missing its Italian
    assert any(p.code == "missing-translation" and p.element == "lift" for p in session.problems())
    assert ("call", "it") not in {(f, c) for f, c, _t in session.venue.connector("lift").i18n}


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


def test_a_long_inspector_scrolls_to_its_end_and_takes_the_room_with_no_problems(tmp_path):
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
    # with nothing in the problems panel the inspector takes most of the side (18 of its rows); the
    # lift's texts in English and Italian are more than that (24 rows), so it scrolls to "no problems"
    assert shown >= 18 and whole > shown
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
