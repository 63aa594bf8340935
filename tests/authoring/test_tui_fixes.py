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
