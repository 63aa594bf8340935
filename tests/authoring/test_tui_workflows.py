"""Pilot-driven workflows of ``arianna author``: create, edit, validate, undo, save, guard, recover, preview."""

from __future__ import annotations

import shutil
from pathlib import Path

from authoring.model import edits
from authoring.model.session import open_session
from authoring.screens.dialogs import ChoiceScreen, FormScreen
from authoring.screens.editor import EditorScreen
from authoring.screens.route import RouteScreen
from authoring.widgets.validation import ValidationPanel
from runtime.venue.loader import load_venue
from authoring_tui_helpers import drive, fill, keys

VENUES_DIR = Path(__file__).resolve().parents[2] / "venues"  # the bundled venues


async def _make_site(app, pilot) -> None:
    """n1 at (0,0) by coordinates; n2 10 m east and n3 6 m north by bearing; n4 by coordinates, taped to n3."""
    await keys(pilot, "n")
    assert isinstance(app.screen, FormScreen)
    await fill(app, pilot, x="0", y="0")
    await keys(pilot, "b")
    await keys(pilot, "tab", "9", "0", "tab", "1", "0", "enter")  # typed as an installer would
    await keys(pilot, "b")
    await fill(app, pilot, bearing="0", distance="6")
    await keys(pilot, "n")
    await fill(app, pilot, x="0", y="6")
    await keys(pilot, "e")  # previous node n3 -> selected node n4 prefilled
    await fill(app, pilot)


def _saved_site(folder: Path, landmarks: int = 0) -> Path:
    """The same four-node site as :func:`_make_site`, built without the TUI and saved."""
    s = open_session(folder)
    a = s.apply("", edits.add_node, 0, 0)
    b = s.apply("", edits.add_node_from, a, 90, 10)
    c = s.apply("", edits.add_node_from, b, 0, 6)
    s.apply("", edits.add_node_from, c, 270, 10)
    for k in range(landmarks):
        s.apply("", edits.add_landmark, 3 + 4 * k, 0)
    s.save()
    return folder


def test_create_a_venue_from_nothing_and_load_it_with_the_runtime(tmp_path):
    folder = tmp_path / "site"

    async def script(app, pilot):
        await _make_site(app, pilot)
        venue = app.session.venue
        assert [(n.id, n.x_m, n.y_m) for n in venue.nodes] == [("n1", 0, 0), ("n2", 10, 0), ("n3", 10, 6), ("n4", 0, 6)]
        assert [(e.from_node, e.to_node) for e in venue.edges] == [("n1", "n2"), ("n2", "n3"), ("n3", "n4")]
        await keys(pilot, "l")
        await fill(app, pilot, x="4", y="0.3", text="main door")
        await keys(pilot, "p")
        await fill(app, pilot, name="Office", description="the office door", x="10.4", y="3")
        await keys(pilot, "ctrl+s")
        assert not app.session.dirty

    app = drive(folder, script)
    loaded = load_venue(folder)
    assert loaded == app.session.venue
    lm, poi = loaded.landmarks[0], loaded.pois[0]
    assert (lm.x_m, lm.y_m, lm.marker_id, lm.orientation_deg, lm.text) == (4, 0, 0, 0, "main door")
    assert (poi.name, poi.edge, poi.side, poi.destination) == ("Office", "e2", "right", True)
    assert not (folder / ".autosave").exists()


def test_a_validation_error_appears_selects_its_element_and_is_fixed(tmp_path):
    async def script(app, pilot):
        await keys(pilot, "l")
        await fill(app, pilot, x="7", y="0")
        assert app.session.venue.landmark("lm2").marker_id == 1  # the next free id
        await keys(pilot, "enter")  # edit the selected landmark lm2
        await fill(app, pilot, marker_id="0")
        panel = app.screen.query_one(ValidationPanel)
        errors = [p for p in panel.problems if p.severity == "error"]
        assert [p.code for p in errors] == ["duplicate-marker"]
        screen: EditorScreen = app.screen
        screen.select(None, None)
        panel.focus()
        await keys(pilot, "home", "enter")
        assert screen.selection is not None and screen.selection[0] == "landmark"
        await keys(pilot, "enter")
        await fill(app, pilot, marker_id="5")
        assert not [p for p in panel.problems if p.severity == "error"]
        assert "none" in str(panel.border_title) or "0 errors" in str(panel.border_title)

    drive(_saved_site(tmp_path / "site", landmarks=1), script)


def test_undo_and_redo_every_edit_from_the_keyboard(tmp_path):
    async def script(app, pilot):
        await keys(pilot, "n")
        await fill(app, pilot, x="0", y="-4")
        await keys(pilot, "e")
        await fill(app, pilot, **{"from": "n5", "to": "n1"})
        venue = app.session.venue
        assert (len(venue.nodes), len(venue.edges)) == (5, 4)
        await keys(pilot, "u")
        assert len(app.session.venue.edges) == 3
        await keys(pilot, "u")
        assert len(app.session.venue.nodes) == 4
        await keys(pilot, "r", "r")
        assert app.session.venue == venue
        await keys(pilot, "left_square_bracket")  # from nothing selected: the last element, tape e4
        assert app.screen.selection == ("edge", "e4")
        await keys(pilot, "x")
        assert [e.id for e in app.session.venue.edges] == ["e1", "e2", "e3"]
        await keys(pilot, *["left_square_bracket"] * 4)  # e3, e2, e1, then node n5
        assert app.screen.selection == ("node", "n5")
        await keys(pilot, "x")
        assert len(app.session.venue.nodes) == 4
        await keys(pilot, "ctrl+z", "ctrl+z")
        assert app.session.venue == venue

    drive(_saved_site(tmp_path / "site"), script)


def test_saving_over_a_file_changed_on_disk_asks_and_keeps_both(tmp_path):
    folder = tmp_path / "site"

    async def script(app, pilot):
        other = open_session(folder)
        other.apply("theirs", edits.add_node, 99, 99)
        other.save()
        await keys(pilot, "n")
        await fill(app, pilot, x="-3", y="0")
        await keys(pilot, "ctrl+s")
        assert isinstance(app.screen, ChoiceScreen)
        await keys(pilot, "k")
        assert not app.session.dirty

    drive(_saved_site(folder), script)
    copies = list((folder / ".arianna").glob("venue.theirs-*.yaml"))
    assert len(copies) == 1 and any(n.x_m == 99 for n in load_venue(copies[0]).nodes)
    assert any(n.x_m == -3 for n in load_venue(folder).nodes)


def test_reload_after_a_change_on_disk_keeps_mine_undoable(tmp_path):
    folder = tmp_path / "site"

    async def script(app, pilot):
        other = open_session(folder)
        other.apply("theirs", edits.add_node, 99, 99)
        other.save()
        await keys(pilot, "n")
        await fill(app, pilot, x="-3", y="0")
        await keys(pilot, "ctrl+s", "r")
        assert any(n.x_m == 99 for n in app.session.venue.nodes)
        assert not any(n.x_m == -3 for n in app.session.venue.nodes)
        await keys(pilot, "u")
        assert any(n.x_m == -3 for n in app.session.venue.nodes)

    drive(_saved_site(folder), script)


def test_quitting_with_unsaved_changes_asks(tmp_path):
    async def script(app, pilot):
        await keys(pilot, "n")
        await fill(app, pilot)
        await keys(pilot, "q")
        assert isinstance(app.screen, ChoiceScreen)
        await keys(pilot, "escape")
        assert isinstance(app.screen, EditorScreen) and app.is_running
        await keys(pilot, "q", "d")
        assert not app.is_running

    app = drive(tmp_path / "site", script)
    assert not (tmp_path / "site" / "venue.yaml").exists() and not app.session.autosave_path.exists()


def test_autosave_is_offered_for_restore_after_a_crash(tmp_path):
    folder = tmp_path / "site"
    crashed = open_session(folder)
    crashed.apply("node", edits.add_node, 1, 2)
    crashed.apply("node", edits.add_node_from, "n1", 0, 5)
    assert crashed.autosave_path.exists()
    del crashed  # the editor was killed here: the kernel drops its autosave lock

    async def script(app, pilot):
        assert isinstance(app.screen, ChoiceScreen)
        await keys(pilot, "y")
        assert isinstance(app.screen, EditorScreen)
        assert [(n.x_m, n.y_m) for n in app.session.venue.nodes] == [(1, 2), (1, 7)]
        assert app.session.dirty

    drive(folder, script)


def test_route_preview_shows_the_navigators_instructions(tmp_path):
    from runtime.guidance.wording import route_instructions
    from runtime.venue.graph import VenueGraph

    folder = tmp_path / "museum"
    shutil.copytree(VENUES_DIR / "demo-museum", folder)
    venue = load_venue(folder)
    start, goal = venue.destinations[0].id, venue.destinations[-1].id
    graph = VenueGraph(venue)
    expected = [i.text for i in route_instructions(graph, graph.route(start, goal), venue, goal_ref=goal)]

    async def script(app, pilot):
        await keys(pilot, "v")
        screen = app.screen
        assert isinstance(screen, RouteScreen)
        screen.start, screen.goal = start, goal
        screen.action_compute()
        await pilot.pause()
        assert screen.instruction_texts() == expected and expected
        assert screen.preview.coords[0] != screen.preview.coords[-1]
        await keys(pilot, "escape")
        assert isinstance(app.screen, EditorScreen)

    drive(folder, script)


def test_click_split_messages_and_marker_sheets_from_the_editor(tmp_path):
    from authoring.widgets.map_canvas import MapCanvas

    folder = _saved_site(tmp_path / "site", landmarks=1)

    async def script(app, pilot):
        canvas = app.screen.query_one(MapCanvas)
        col, row = canvas.view.venue_to_cell(10, 3)  # on tape e2, between n2 and n3
        await pilot.click(MapCanvas, offset=(col + 1, row + 1))  # +1: the border
        await pilot.pause()
        assert app.screen.selection == ("edge", "e2")
        canvas.center_on(11, 1.5)
        await keys(pilot, "a")  # bend e2 through the cursor
        assert app.session.venue.edge("e2").points and len(app.session.venue.edges) == 3
        await keys(pilot, "u")
        canvas.center_on(10, 3)
        await keys(pilot, "s")  # split e2 at the clicked point
        node = app.screen.selection[1]
        assert app.session.venue.node(node).kind == "junction" and len(app.session.venue.edges) == 4
        await keys(pilot, "right_square_bracket")  # the element after the new (last) node: tape e1
        assert app.screen.selection == ("edge", "e1")
        edge = "e1"
        await keys(pilot, "m")
        await fill(app, pilot, forward="towards the office", backward="towards the entrance")
        assert app.session.venue.edge(edge).messages.forward == "towards the office"
        await keys(pilot, "k")
        assert (folder / "markers.pdf").stat().st_size > 1000

    drive(folder, script)


def test_names_with_brackets_are_shown_literally_not_as_markup(tmp_path):
    from authoring.widgets.inspector import Inspector

    async def script(app, pilot):
        await keys(pilot, "p")
        await fill(app, pilot, name="Room [/b] [A]", description="a [red]odd[/] name", x="5", y="0")
        shown = str(app.screen.query_one(Inspector).render())
        assert "Room [/b] [A]" in shown and "a [red]odd[/] name" in shown
        await keys(pilot, "n")
        await fill(app, pilot, x="[oops", y="0")
        assert isinstance(app.screen, FormScreen)  # the error is shown in the form, the app lives
        await keys(pilot, "escape")

    drive(_saved_site(tmp_path / "site"), script)


def test_route_preview_of_an_empty_venue_says_what_to_do(tmp_path):
    async def script(app, pilot):
        await keys(pilot, "v")
        assert isinstance(app.screen, RouteScreen) and not app.screen.instruction_texts()
        assert "add POIs or nodes" in str(app.screen.query_one("#route-summary").render())
        await keys(pilot, "p", "escape")
        assert isinstance(app.screen, EditorScreen)

    drive(tmp_path / "empty", script)
