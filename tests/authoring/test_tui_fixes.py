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


def test_the_keys_panel_closes_with_its_key_or_escape_and_leaves_the_cursor(tmp_path):
    from textual.widgets import HelpPanel

    from authoring.widgets.map_canvas import MapCanvas

    async def script(app, pilot):
        canvas = app.screen.query_one(MapCanvas)
        canvas.center_on(5.3, 28.0)
        await pilot.pause()
        before, cell = canvas.view.cursor_m, 4 * canvas.view.m_per_dot  # a cell is 2 x 4 dots
        await keys(pilot, "question_mark")
        assert app.screen.query(HelpPanel)
        after = canvas.view.cursor_m
        assert abs(after[0] - before[0]) < cell and abs(after[1] - before[1]) < cell
        await keys(pilot, "question_mark")
        assert not app.screen.query(HelpPanel)
        await keys(pilot, "question_mark", "escape")
        assert not app.screen.query(HelpPanel)
        after = canvas.view.cursor_m
        assert abs(after[0] - before[0]) < cell and abs(after[1] - before[1]) < cell

    drive(_museum(tmp_path), script)


def test_the_destination_box_says_its_state_space_toggles_and_enter_submits(tmp_path):
    from authoring.screens.dialogs import YesNo

    async def script(app, pilot):
        await keys(pilot, "p")
        await fill_only(app, name="Bench", description="a bench by the door", x="0", y="5")
        box = app.screen.query_one("#f-destination", YesNo)
        box.focus()
        await pilot.pause()
        assert box.value is True and "yes" in str(box.label)
        await keys(pilot, "space")
        assert box.value is False and str(box.label).startswith("no")
        await keys(pilot, "enter")
        assert isinstance(app.screen, EditorScreen)
        poi = next(p for p in app.session.venue.pois if p.name == "Bench")
        assert poi.destination is False

    drive(_museum(tmp_path), script)


async def fill_only(app, **values: object) -> None:
    """Type values into the open form without submitting it."""
    for name, value in values.items():
        app.screen.query_one(f"#f-{name}").value = str(value)


def test_at_80x24_the_poi_and_landmark_forms_fit_and_tab_reaches_every_field(tmp_path):
    import asyncio

    from textual.widgets import Button

    from authoring.app import build_app
    from authoring.widgets.footer import KeyFooter

    app = build_app(_museum(tmp_path))

    async def main():
        async with app.run_test(size=(80, 24)) as pilot:
            await pilot.pause()
            footer = app.screen.query_one(KeyFooter)
            labels = [str(k.description) for k in footer.query("FooterKey")]
            assert all(k.size.width >= len(f"{k.key_display} {k.description}") for k in footer.query("FooterKey")), labels
            for key in ("p", "l"):
                await keys(pilot, key)
                form = app.screen
                assert isinstance(form, FormScreen)
                ok = form.query_one("#ok", Button)
                assert 0 <= ok.region.y and ok.region.bottom <= 24 and ok.region.height == 1
                scroller = form.query_one("#form-fields")
                seen = set()
                for _ in range(len(form.fields) + 2):
                    await keys(pilot, "tab")
                    focused = app.focused
                    if focused is not None and focused.id and focused.id.startswith("f-"):
                        seen.add(focused.id)
                        assert scroller.region.contains_region(focused.region), focused.id
                assert seen == {f"f-{f.name}" for f in form.fields}
                await keys(pilot, "escape")

    asyncio.run(main())


def test_a_small_edit_saved_from_the_editor_is_a_small_diff_and_git_sees_only_venue_yaml(tmp_path):
    import shutil as sh
    import subprocess

    if sh.which("git") is None:
        import pytest

        pytest.skip("git is not installed")
    folder = _museum(tmp_path)

    def git(*args: str) -> str:
        return subprocess.run(["git", "-C", str(folder), *args], check=True, capture_output=True, text=True).stdout

    git("init", "-q")
    git("-c", "user.name=t", "-c", "user.email=t@t", "add", "venue.yaml")
    git("-c", "user.name=t", "-c", "user.email=t@t", "commit", "-qm", "venue")

    async def script(app, pilot):
        screen: EditorScreen = app.screen
        screen.select("poi", "cafe", center=True)
        await keys(pilot, "enter")
        await fill(app, pilot, name="Museum cafe", description="The cafe, with a terrace.")
        await keys(pilot, "p")
        await fill(app, pilot, name="Lockers", description="Lockers for bags.", x="-15", y="5")
        screen.select("poi", "shop", center=True)
        await keys(pilot, "x", "ctrl+s")
        assert not app.session.dirty

    drive(folder, script)
    assert git("status", "--porcelain").splitlines() == [" M venue.yaml"]
    added, removed = (int(k) for k in git("diff", "--numstat").split()[:2])
    lines = git("show", "HEAD:venue.yaml").splitlines()
    at = lines.index("  - id: shop")
    shop_lines = next(i for i in range(at + 1, len(lines)) if lines[i].startswith("  - ")) - at  # the deleted POI's block
    assert removed <= 2 + shop_lines and added <= 2 + 8, git("diff")
    assert "environment: indoor" not in git("diff") and "destination: false" not in git("diff")


def _notes(app) -> list[str]:
    return [n.message for n in app._notifications]


def test_smaller_things_an_installer_met(tmp_path, monkeypatch):
    """Issue 21 bug 12: sound-less preview, first save, inspector values, QR payload, deleting a junction, far bends."""
    from authoring.screens.dialogs import ChoiceScreen
    from authoring.screens.route import RouteScreen
    from authoring.widgets.inspector import Inspector
    from authoring.widgets.map_canvas import MapCanvas
    from runtime.guidance import speech
    from runtime.guidance.speech import SpeechError

    def no_device(path):
        raise SpeechError("aplay could not play the file: no sound card", hint="check that a sound device is available, or use --audio-dir without --speak")

    monkeypatch.setattr(speech, "play", no_device)
    monkeypatch.setattr(speech, "synthesize", lambda text, path, **kw: path)

    async def museum(app, pilot):
        screen: EditorScreen = app.screen
        screen.select("landmark", "qr_entrance")
        shown = str(screen.query_one(Inspector).render())
        assert "marker_id" not in shown and "dictionary" not in shown and "arianna:demo-museum:entrance-south" in shown
        screen.select("edge", "hall_west")
        shown = str(screen.query_one(Inspector).render())
        assert "colors: blue left, yellow right (the venue's)" in shown and "('" not in shown
        screen.select("node", "hall")  # a junction with three tapes
        await keys(pilot, "x")
        assert isinstance(app.screen, ChoiceScreen) and "3 tape(s)" in str(app.screen.query_one("#choice-question").render())
        await keys(pilot, "escape")
        assert len(app.session.venue.edges) == len(app.session.saved.edges)
        await keys(pilot, "x", "y")
        assert "hall" not in {n.id for n in app.session.venue.nodes}
        assert any("and its tapes" in m for m in _notes(app))
        await keys(pilot, "u")
        screen.select("edge", "hall_west")
        app.screen.query_one(MapCanvas).center_on(-7.0, 19.0)  # 9 m north of the tape
        await keys(pilot, "a")
        assert app.session.venue.edge("hall_west").points == () and any(" m from tape hall_west; a bend goes" in m for m in _notes(app))
        await keys(pilot, "l")
        await fill(app, pilot, x="-8", y="10", kind="qr")
        new = app.session.venue.landmarks[-1]
        assert new.payload == f"arianna:demo-museum:{new.id}"
        await keys(pilot, "v")
        assert isinstance(app.screen, RouteScreen)
        app.screen.action_play()
        await pilot.pause(0.5)
        spoken = [m for m in _notes(app) if "cannot play it on this computer" in m]
        assert spoken and "--" not in spoken[-1] and "It would say: " in spoken[-1]

    drive(_museum(tmp_path), museum)

    async def new_venue(app, pilot):
        await keys(pilot, "n")
        await fill(app, pilot, x="0", y="0")
        await keys(pilot, "b")
        await fill(app, pilot, bearing="90", distance="5")
        await keys(pilot, "ctrl+s")
        saved = [m for m in _notes(app) if m.startswith("saved")]
        assert saved and ".bak" not in saved[-1] and "previous version" not in saved[-1]

    drive(tmp_path / "fresh", new_venue)


def test_a_marker_next_to_a_node_is_drawn_beside_it():
    from authoring.widgets.map_render import GLYPHS, MapView, fit_view, render_map

    venue = load_venue(VENUES_DIR / "demo-museum")
    view = fit_view(venue, MapView(width=76, height=34))
    rows = render_map(venue, view, show_cursor=False).plain.splitlines()
    for lm in venue.landmarks:
        col, row = view.venue_to_cell(lm.x_m, lm.y_m)
        near = {rows[r][c] for r in range(row - 1, row + 2) for c in range(col - 1, col + 2) if 0 <= r < len(rows) and 0 <= c < len(rows[r])}
        assert GLYPHS[lm.kind] in near, lm.id


def test_move_with_shift_arrows_and_drag_tapes_follow(tmp_path):
    from authoring.widgets.map_canvas import MapCanvas

    async def script(app, pilot):
        screen: EditorScreen = app.screen
        canvas = screen.query_one(MapCanvas)
        screen.select("node", "court_end", center=True)
        await pilot.pause()
        step = canvas.move_step_m
        assert f"shift+arrows move {step:g} m" in str(screen.query_one("#status").render())
        await keys(pilot, "shift+right", "shift+right", "shift+up")
        node = app.session.venue.node("court_end")
        assert (node.x_m, node.y_m) == (3.0 + 2 * step, 18.0 + step)
        from authoring.model.geometry import edge_coords

        tape = next(e for e in app.session.venue.edges if "court_end" in (e.from_node, e.to_node))
        assert (node.x_m, node.y_m) in edge_coords(app.session.venue, tape)  # the tape follows its node
        await keys(pilot, "u", "u", "u")
        assert app.session.venue.node("court_end").x_m == 3.0
        screen.select("landmark", "m_cross", center=True)
        await keys(pilot, "shift+left")
        assert app.session.venue.landmark("m_cross").x_m == round(3.0 - canvas.move_step_m, 3)
        screen.select("node", "cafe_end", center=True)
        await pilot.pause()
        col, row = canvas.view.venue_to_cell(26.0, 10.0)
        await pilot.mouse_down(MapCanvas, offset=(col + 1, row + 1))
        await pilot.mouse_up(MapCanvas, offset=(col + 1, row - 1))  # two rows up = north
        await pilot.pause()
        moved = app.session.venue.node("cafe_end")
        assert moved.x_m == pytest.approx(26.0, abs=2 * canvas.view.m_per_dot) and moved.y_m > 10.0 + canvas.view.m_per_dot

    import pytest

    drive(_museum(tmp_path), script)


def test_find_by_name_rename_with_references_and_measure(tmp_path):
    from authoring.screens.find import element_titles
    from authoring.widgets.map_canvas import MapCanvas

    async def script(app, pilot):
        screen: EditorScreen = app.screen
        await keys(pilot, "slash")
        for ch in "court_end":
            await pilot.press("underscore" if ch == "_" else ch)
        await pilot.pause(0.5)
        await keys(pilot, "down", "enter")  # down: highlight the best hit
        await pilot.pause(0.2)
        assert app.screen is screen and screen.selection == ("node", "court_end")
        await keys(pilot, "R")
        await fill(app, pilot, new_id="sculpture_court")
        venue = app.session.venue
        assert "court_end" not in {n.id for n in venue.nodes} and any(e.to_node == "sculpture_court" for e in venue.edges)
        assert screen.selection == ("node", "sculpture_court")
        await keys(pilot, "R")
        await fill(app, pilot, new_id="hall")  # taken
        assert "already used" in str(app.screen.query_one("#form-error").render())
        await keys(pilot, "escape")
        canvas = screen.query_one(MapCanvas)
        canvas.center_on(0.0, 0.0)
        await keys(pilot, "d")
        canvas.center_on(0.0, 10.0)
        await pilot.pause()
        distance, bearing = screen.measured()
        assert distance == pytest.approx(10.0, abs=2 * canvas.view.m_per_dot * 2) and bearing == pytest.approx(0.0, abs=8) or bearing > 352
        assert "measure: " in str(screen.query_one("#status").render())
        await keys(pilot, "d")
        assert screen.measure_from is None

    import pytest

    assert ("node", "court_end", "node court_end: Sculpture court") in element_titles(load_venue(VENUES_DIR / "demo-museum"))
    drive(_museum(tmp_path), script)


def test_the_description_field_has_several_lines(tmp_path):
    from textual.widgets import TextArea

    async def script(app, pilot):
        await keys(pilot, "p")
        box = app.screen.query_one("#f-description", TextArea)
        assert box.size.height >= 3
        box.focus()
        await pilot.pause()
        for ch in "Lockers":
            await pilot.press(ch)
        await keys(pilot, "enter")  # a new line in the description, not the end of the form
        for ch in "for bags":
            await pilot.press("space" if ch == " " else ch)
        assert isinstance(app.screen, FormScreen)
        app.screen.query_one("#f-name").value = "Lockers"
        await keys(pilot, "ctrl+o")
        assert isinstance(app.screen, EditorScreen)
        assert app.session.venue.pois[-1].description == "Lockers for bags"

    drive(_museum(tmp_path), script)
