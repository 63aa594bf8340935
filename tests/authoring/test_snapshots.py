"""SVG snapshots of the main screens at 120 x 40 (update with --snapshot-update when screens change)."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest
from textual.widgets import Input

from authoring.app import build_app
from authoring.model import edits
from authoring.model.session import open_session

SIZE = (120, 40)  # [cells]
VENUES_DIR = Path(__file__).resolve().parents[2] / "venues"  # the bundled venues


def _site(tmp_path: Path) -> Path:
    folder = tmp_path / "site"
    s = open_session(folder)
    a = s.apply("", edits.add_node, 0, 0)
    b = s.apply("", edits.add_node_from, a, 90, 12)
    s.apply("", edits.add_node_from, b, 0, 8)
    s.apply("", edits.add_node_from, b, 180, 5)
    s.apply("", edits.add_landmark, 3, 0)
    s.apply("", edits.add_landmark, 12, 4, kind="qr")
    s.apply("", edits.add_poi, "Office", 12.5, 6, description="the office door")
    s.apply("", edits.add_poi, "Toilets", 6, -1)  # no spoken description: a warning in the panel
    s.save()
    return folder


async def _no_blink(pilot) -> None:
    for field in pilot.app.screen.query(Input):
        field.cursor_blink = False
    await pilot.pause()


def test_editor_screen(snap_compare, tmp_path):
    async def run_before(pilot):
        await pilot.press("right_square_bracket", "right_square_bracket")  # select n2
        await pilot.pause()

    assert snap_compare(build_app(_site(tmp_path)), terminal_size=SIZE, run_before=run_before)


def test_add_poi_form(snap_compare, tmp_path):
    async def run_before(pilot):
        await pilot.press("p")
        await pilot.pause()
        await _no_blink(pilot)

    assert snap_compare(build_app(_site(tmp_path)), terminal_size=SIZE, run_before=run_before)


def test_quit_with_unsaved_changes_dialog(snap_compare, tmp_path):
    async def run_before(pilot):
        pilot.app.session.apply("move", edits.move_node, "n1", 0, 1)
        await pilot.press("q")
        await pilot.pause()

    assert snap_compare(build_app(_site(tmp_path)), terminal_size=SIZE, run_before=run_before)


def test_route_preview_screen(snap_compare, tmp_path):
    folder = tmp_path / "museum"
    shutil.copytree(VENUES_DIR / "demo-museum", folder)

    async def run_before(pilot):
        await pilot.press("v")
        await pilot.pause()

    assert snap_compare(build_app(folder), terminal_size=SIZE, run_before=run_before)


SMALL = (80, 24)  # [cells] the smallest terminal the editor supports


def _museum(tmp_path: Path) -> Path:
    folder = tmp_path / "museum"
    shutil.copytree(VENUES_DIR / "demo-museum", folder)
    return folder


def _moved(size):
    async def run_before(pilot):
        pilot.app.screen.select("node", "court_end", center=True)
        await pilot.press("shift+right", "shift+up")
        await pilot.pause()

    return run_before


def _measuring(size):
    async def run_before(pilot):
        from authoring.widgets.map_canvas import MapCanvas

        canvas = pilot.app.screen.query_one(MapCanvas)
        canvas.center_on(0.0, 0.0)
        await pilot.press("d")
        canvas.center_on(15.0, 10.0)
        await pilot.pause()

    return run_before


def _finding(size):
    async def run_before(pilot):
        await pilot.press("slash", "c", "a", "f", "e")
        await pilot.pause(0.5)
        await _no_blink(pilot)

    return run_before


def _renaming(size):
    async def run_before(pilot):
        pilot.app.screen.select("poi", "cafe", center=True)
        await pilot.press("R")
        await pilot.pause()
        await _no_blink(pilot)

    return run_before


def _poi_form(size):
    async def run_before(pilot):
        await pilot.press("p")
        await pilot.pause()
        await _no_blink(pilot)

    return run_before


@pytest.mark.parametrize("size", [SIZE, SMALL], ids=["120x40", "80x24"])
@pytest.mark.parametrize("scene", [_moved, _measuring, _finding, _renaming, _poi_form], ids=lambda f: f.__name__.strip("_"))
def test_moving_finding_renaming_measuring(snap_compare, tmp_path, scene, size):
    assert snap_compare(build_app(_museum(tmp_path)), terminal_size=size, run_before=scene(size))


SITE = Path(__file__).resolve().parents[2].parent / "shared" / "data" / "indoor-location-site1"
CORRIDOR = [(144.0, 85.6), (149.5, 77.9), (157.9, 65.7), (163.6, 57.3), (169.7, 54.5), (179.5, 51.8)]


def _traced_mall(tmp_path: Path) -> Path:
    """The mall's map and floor image as plans, its corridor traced, two markers and three POIs (issue 21)."""
    from authoring.model.underlay import add_underlay_file, floor_info_placement, set_underlay
    from runtime.cli import main
    from runtime.venue.model import Underlay

    folder = tmp_path / "mall"
    assert main(["import-geojson", str(SITE / "geojson_map.json"), "--out", str(folder), "--name", "Mall site 1"]) == 0
    s = open_session(folder)
    ppm, corner, _ = floor_info_placement(SITE / "floor_image.png")
    s.apply("", set_underlay, None, Underlay(add_underlay_file(folder, SITE / "floor_image.png"), round(ppm, 6), corner))
    node = None
    for x, y in CORRIDOR:
        node = s.apply("", edits.trace_to, node, x, y, node_snap_m=0.5, tape_snap_m=0.5)
    s.apply("", edits.add_landmark, 150.0, 77.0, text="Corridor to the south-east.")
    s.apply("", edits.add_landmark, 169.0, 55.0, text="Adidas corner.")
    s.apply("", edits.add_poi, "adidas", 166.14, 56.76, description="The adidas shop.")
    s.apply("", edits.add_poi, "UNIQLO", 151.71, 65.07, description="UNIQLO, across the corridor.")
    s.apply("", edits.add_poi, "Muji", 155.75, 70.28, description="Muji, the household shop.")
    s.save()
    return folder


def _plan_whole(size):
    async def run_before(pilot):
        await pilot.pause()

    return run_before


def _plan_corridor(size):
    async def run_before(pilot):
        from authoring.widgets.map_canvas import MapCanvas

        canvas = pilot.app.screen.query_one(MapCanvas)
        canvas.center_on(160.0, 66.0)
        await pilot.press("plus", "plus", "plus")
        pilot.app.screen.select("node", "n3")
        await pilot.pause()

    return run_before


def _plan_form(size):
    async def run_before(pilot):
        await pilot.press("U", "2")
        await pilot.pause()
        await _no_blink(pilot)

    return run_before


@pytest.mark.skipif(not (SITE / "geojson_map.json").is_file(), reason="../shared/data/indoor-location-site1 is not here")
@pytest.mark.parametrize("size", [SIZE, SMALL], ids=["120x40", "80x24"])
@pytest.mark.parametrize("scene", [_plan_whole, _plan_corridor, _plan_form], ids=lambda f: f.__name__.strip("_"))
def test_tracing_a_floor_plan(snap_compare, tmp_path, scene, size):
    assert snap_compare(build_app(_traced_mall(tmp_path)), terminal_size=size, run_before=scene(size))
