"""Pilot tests of the bugs an installer and a venue manager hit in ``arianna author`` (issue 21)."""

from __future__ import annotations

import shutil
from pathlib import Path

from authoring.screens.dialogs import FormScreen
from authoring.screens.editor import EditorScreen
from runtime.venue.loader import load_venue
from authoring_tui_helpers import drive, fill, keys

VENUES_DIR = Path(__file__).resolve().parents[2] / "venues"  # the bundled venues


def _museum(tmp_path: Path) -> Path:
    folder = tmp_path / "demo-museum"
    shutil.copytree(VENUES_DIR / "demo-museum", folder)
    return folder


def test_editing_a_node_renames_rekinds_and_moves_it(tmp_path):
    folder = _museum(tmp_path)

    async def script(app, pilot):
        await keys(pilot, "right_square_bracket")
        screen: EditorScreen = app.screen
        kind, node_id = screen.selection
        assert kind == "node"
        await keys(pilot, "enter")
        assert isinstance(app.screen, FormScreen)
        await fill(app, pilot, x_m="0.2", y_m="-0.1", kind="end", name="Front door")
        assert isinstance(app.screen, EditorScreen)
        node = app.session.venue.node(node_id)
        assert (node.x_m, node.y_m, node.kind, node.name) == (0.2, -0.1, "end", "Front door")
        await keys(pilot, "ctrl+s")

    drive(folder, script)
    node = load_venue(folder).node("entrance")
    assert (node.x_m, node.y_m, node.name) == (0.2, -0.1, "Front door")


def test_splitting_a_tape_keeps_every_poi_on_its_half(tmp_path):
    from authoring.widgets.map_canvas import MapCanvas
    from runtime.venue.validate import validate_venue

    folder = _museum(tmp_path)

    async def script(app, pilot):
        app.screen.query_one(MapCanvas).center_on(19.82, 9.33)  # on tape east_cafe, as in the report
        await keys(pilot, "space")
        assert app.screen.selection == ("edge", "east_cafe")
        await keys(pilot, "s")
        venue = app.session.venue
        assert len(venue.edges) == len(load_venue(VENUES_DIR / "demo-museum").edges) + 1
        assert not [str(p) for p in validate_venue(venue) if p.severity == "error"]
        for p in venue.pois:
            assert p.offset_m is None or p.offset_m == round(p.offset_m, 3)
        await keys(pilot, "ctrl+s")
        assert not app.session.dirty

    drive(folder, script)
    load_venue(folder)  # the runtime loads the saved venue (no error)


def test_out_of_range_numbers_are_refused_in_the_form_in_its_own_words(tmp_path):
    folder = _museum(tmp_path)

    async def script(app, pilot):
        await keys(pilot, "right_square_bracket", "enter")  # edit node "entrance"
        for typed, said in (("1e9", "x [m] must be between -100000 and 100000, got 1e+09"), ("nan", "x [m] must be a number")):
            await fill(app, pilot, x_m=typed)
            assert isinstance(app.screen, FormScreen)
            shown = str(app.screen.query_one("#form-error").render())
            assert said in shown and "x_m" not in shown
        await keys(pilot, "escape")
        await keys(pilot, "p")
        await fill(app, pilot, name="Bench", radius="-5", x="0", y="5")
        assert isinstance(app.screen, FormScreen)
        assert "announce radius [m] must be between 0.1 and 100, got -5" in str(app.screen.query_one("#form-error").render())
        await keys(pilot, "escape")
        assert app.session.venue == app.session.saved

    drive(folder, script)


def test_saving_a_venue_with_errors_warns_and_asks(tmp_path):
    from authoring.screens.dialogs import ChoiceScreen
    from authoring.model import edits

    folder = _museum(tmp_path)
    before = (folder / "venue.yaml").read_text(encoding="utf-8")

    async def script(app, pilot):
        app.session.apply("duplicate marker", edits.update, "landmark", "m_west", marker_id=0)  # m_hall has 0
        app.screen.redraw()
        await keys(pilot, "ctrl+s")
        assert isinstance(app.screen, ChoiceScreen)
        assert "1 error(s)" in str(app.screen.query_one("#choice-question").render())
        await keys(pilot, "escape")
        assert app.session.dirty and (folder / "venue.yaml").read_text(encoding="utf-8") == before
        await keys(pilot, "ctrl+s", "f")  # go to the error: its element is selected
        assert isinstance(app.screen, EditorScreen) and app.screen.selection[0] == "landmark"
        await keys(pilot, "ctrl+s", "s")  # save anyway
        assert not app.session.dirty

    drive(folder, script)
    assert (folder / "venue.yaml").read_text(encoding="utf-8") != before
