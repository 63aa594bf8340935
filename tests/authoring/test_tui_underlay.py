"""Tracing a floor plan in ``arianna author`` (issue 21): the mall's map imported as the plan, its floor
image placed under the map, the corridor traced as tape, markers and POIs from the plan's units, and
a save whose diff is only those additions."""

from __future__ import annotations

import difflib
import math
import shutil
from pathlib import Path

import pytest
from shapely.geometry import LineString, Polygon

from authoring.model import edits
from authoring.model.session import open_session
from authoring.model.underlay import from_two_points, pixel_to_venue, venue_to_pixel
from authoring.screens.dialogs import ChoiceScreen, FormScreen
from authoring.widgets.map_canvas import MapCanvas
from runtime.cli import main
from runtime.venue.loader import check_venue
from runtime.venue.model import Underlay
from authoring_tui_helpers import drive, fill, keys

SITE = Path(__file__).resolve().parents[2].parent / "shared" / "data" / "indoor-location-site1"
needs_site = pytest.mark.skipif(not (SITE / "geojson_map.json").is_file(), reason="../shared/data/indoor-location-site1 is not here")
#: the corridor from the Muji corner to the south-east, as one of the site's recorded walks went (waypoints, metres)
CORRIDOR = [(144.0, 85.6), (149.5, 77.9), (157.9, 65.7), (163.6, 57.3), (169.7, 54.5), (179.5, 51.8)]


def _mall(tmp_path: Path) -> Path:
    folder = tmp_path / "mall"
    assert main(["import-geojson", str(SITE / "geojson_map.json"), "--out", str(folder), "--name", "Mall site 1"]) == 0
    return folder


def _corridor_site(tmp_path: Path) -> Path:
    """A saved venue of one 20 m tape from (0, 0) to (20, 0), n1 to n2, in ``tmp_path/site``."""
    folder = tmp_path / "site"
    s = open_session(folder)
    s.apply("", edits.add_node, 0, 0)
    s.apply("", edits.add_node, 20, 0)
    s.apply("", edits.add_edge, "n1", "n2")
    s.save()
    return folder


def test_two_reference_points_give_scale_rotation_and_corner():
    truth = Underlay("plan.png", 12.5, (3.0, 40.0), 30.0)
    p1, p2 = (100.0, 50.0), (700.0, 420.0)
    q1, q2 = pixel_to_venue(truth, *p1), pixel_to_venue(truth, *p2)
    ppm, corner, rotation = from_two_points(p1, q1, p2, q2)
    assert ppm == pytest.approx(12.5) and rotation == pytest.approx(30.0) and corner == pytest.approx((3.0, 40.0))
    assert venue_to_pixel(truth, *q2) == pytest.approx(p2)


def test_trace_lays_tapes_node_to_node_closes_loops_and_branches_off_a_tape():
    folder = Path("unused")
    v = open_session(folder).venue
    v, a = edits.trace_to(v, None, 0, 0, node_snap_m=0.5, tape_snap_m=0.5)
    v, b = edits.trace_to(v, a, 10, 0, node_snap_m=0.5, tape_snap_m=0.5)
    v, c = edits.trace_to(v, b, 10, 8, node_snap_m=0.5, tape_snap_m=0.5)
    v, back = edits.trace_to(v, c, 0.2, 0.3, node_snap_m=0.5, tape_snap_m=0.5)  # onto node a: a loop
    assert back == a and len(v.nodes) == 3 and [v.node(n).kind for n in (a, b, c)] == ["corner", "corner", "corner"]
    v, mid = edits.trace_to(v, None, 5, 0.2, node_snap_m=0.5, tape_snap_m=0.5)  # on tape a-b: a junction starts a branch
    v, tip = edits.trace_to(v, mid, 5, -6, node_snap_m=0.5, tape_snap_m=0.5)
    assert v.node(mid).kind == "junction" and (v.node(mid).x_m, v.node(mid).y_m) == (5.0, 0.0) and v.node(tip).kind == "end"
    assert len(v.edges) == 5
    with pytest.raises(edits.EditError, match="where the tape starts"):
        edits.trace_to(v, tip, 5.1, -6.1, node_snap_m=0.5, tape_snap_m=0.5)


@needs_site
def test_an_installer_traces_the_mall_corridor_over_the_plan_and_the_diff_is_only_the_additions(tmp_path):
    folder = _mall(tmp_path)
    before: dict[str, str] = {}

    async def script(app, pilot):
        editor = app.screen
        canvas = editor.query_one(MapCanvas)
        assert [u.plan is not None and len(u.plan.units) for u in editor._loaded] == [172]
        # place the floor image: copied into plans/, placed by the floor_info.json beside it
        await keys(pilot, "U")
        assert isinstance(app.screen, ChoiceScreen)
        await keys(pilot, "a")
        await fill(app, pilot, file=str(SITE / "floor_image.png"))
        image = app.session.venue.underlays[1]
        assert (image.file, image.top_left) == ("plans/floor_image.png", (0.0, 176.441)) and image.px_per_m == pytest.approx(800 / 239.8175, rel=1e-4)
        assert (folder / "plans" / "floor_image.png").read_bytes() == (SITE / "floor_image.png").read_bytes()
        assert canvas.backdrop() is not None and canvas.backdrop().covered.any()
        await keys(pilot, "ctrl+s", "s")  # no tape yet: saved anyway, after the question
        before["text"] = (folder / "venue.yaml").read_text()
        # trace the corridor: t at each waypoint (the first starts the trace)
        await keys(pilot, "plus", "plus", "plus", "plus")  # 0.7 m a cell (centring on a point then pans, it does not fit the plan)
        cell_m = 2 * canvas.view.m_per_dot
        for x, y in CORRIDOR:
            canvas.center_on(x, y)
            await keys(pilot, "t")
        venue = app.session.venue
        assert [(n.x_m, n.y_m) for n in venue.nodes] == [pytest.approx(p, abs=1.5 * cell_m) for p in CORRIDOR]  # a cell is 2 dots wide, 4 tall
        assert [n.kind for n in venue.nodes] == ["end", "corner", "corner", "corner", "corner", "end"] and len(venue.edges) == 5
        # two markers on the tape, where the corridor turns
        for x, y, said in ((150.0, 77.0, "Corridor to the south-east."), (169.0, 55.0, "Adidas corner.")):
            canvas.center_on(x, y)
            await keys(pilot, "l")
            await fill(app, pilot, text=said)
        # three POIs from the plan's units: p inside a unit, and from the palette
        for name, said in (("adidas", "The adidas shop, on your left going south-east."), ("UNIQLO", "UNIQLO, across the corridor.")):
            unit = next(u for u in editor.plan_units() if u.name == name and Polygon(u.outline).distance(LineString(CORRIDOR)) < 6)
            canvas.center_on(*unit.centre)
            await keys(pilot, "p")
            assert isinstance(app.screen, FormScreen) and app.screen.query_one("#f-name").value == name
            await fill(app, pilot, description=said)
        await keys(pilot, "slash", *"wuyinliang")
        await pilot.pause(0.5)
        await keys(pilot, "enter")
        assert isinstance(app.screen, FormScreen) and app.screen.query_one("#f-name").value == "wuyinliangpin"
        await fill(app, pilot, name="Muji", description="Muji, the household shop.")
        await keys(pilot, "ctrl+s")
        assert not app.session.dirty

    drive(folder, script)
    venue, problems = check_venue(folder)
    assert [str(p) for p in problems if p.severity == "error"] == []
    assert main(["validate", str(folder)]) == 0
    assert [p.name for p in venue.pois] == ["adidas", "UNIQLO", "Muji"] and len(venue.landmarks) == 2
    tape = LineString([(n.x_m, n.y_m) for n in venue.nodes])
    shops = [Polygon(u.outline).buffer(0) for item in [None] for u in __import__("authoring.plan", fromlist=["x"]).read_plan(
        __import__("authoring.geojson", fromlist=["x"]).read_geojson(folder / "plans/geojson_map.geojson"), venue.geo).units]
    assert sum(tape.intersection(s).length for s in shops) < 0.5  # the tape runs in the corridor, not through shops
    for p in venue.pois:
        assert p.edge and math.dist((p.x_m, p.y_m), (0, 0)) > 0
    after = (folder / "venue.yaml").read_text()
    diff = [d for d in difflib.unified_diff(before["text"].splitlines(), after.splitlines(), lineterm="", n=0) if d[:3] not in ("---", "+++", "@@ ")]
    assert not [d for d in diff if d.startswith("-")]  # nothing changed or removed: only additions
    added = [d[1:] for d in diff]
    assert added[0] == "nodes:" and len(added) == 4 + 6 + 5 + 2 + 3  # four section keys, one line per element


@needs_site
def test_a_missing_plan_is_said_and_the_map_still_works(tmp_path):
    folder = _mall(tmp_path)
    (folder / "plans" / "geojson_map.geojson").unlink()

    async def script(app, pilot):
        assert any("is not drawn" in n.message for n in app._notifications)
        assert app.screen.query_one(MapCanvas).backdrop() is None
        await keys(pilot, "o", "t")
        assert len(app.session.venue.nodes) == 1

    drive(folder, script)


def test_a_plan_hidden_with_o_and_an_image_placed_by_two_points(tmp_path):
    import cv2
    import numpy as np

    folder = _corridor_site(tmp_path)
    plan = tmp_path / "scan.png"
    image = np.full((200, 400, 3), 255, np.uint8)
    cv2.rectangle(image, (40, 60), (360, 140), (0, 0, 0), 3)
    cv2.imwrite(str(plan), image)

    async def script(app, pilot):
        await keys(pilot, "U")
        await fill(app, pilot, file=str(plan), ref1_px="40, 140", ref1_m="0, -2", ref2_px="360, 140", ref2_m="20, -2")
        u = app.session.venue.underlays[0]
        assert u.px_per_m == pytest.approx(16.0) and u.rotation_deg == 0.0 and u.top_left == pytest.approx((-2.5, 6.75))
        canvas = app.screen.query_one(MapCanvas)
        assert canvas.backdrop() is not None
        await keys(pilot, "o")
        assert canvas.backdrop() is None
        await keys(pilot, "o", "U", "1")
        await fill(app, pilot, remove=True)
        assert app.session.venue.underlays == ()
        await keys(pilot, "u")
        assert app.session.venue.underlays == (u,)

    drive(folder, script)
    assert (folder / "plans" / "scan.png").is_file()


def test_plans_that_cannot_be_drawn_say_why_and_nothing_is_read_from_outside(tmp_path):
    import os
    import struct
    import zlib

    from authoring.model.underlay import load_underlays
    from runtime.venue.model import Venue

    folder = tmp_path / "v"
    folder.mkdir()
    (folder / "bomb.png").write_bytes(b"\x89PNG\r\n\x1a\n" + struct.pack(">I", 13) + b"IHDR" + struct.pack(">II", 60000, 60000)
                                      + b"\x08\x06\x00\x00\x00" + struct.pack(">I", zlib.crc32(b"IHDR")))
    (folder / "text.png").write_text("not an image")
    os.symlink("/dev/zero", folder / "zero.png")
    os.mkfifo(folder / "fifo.png")
    (folder / "bad.pdf").write_text("%PDF-1.4 not really")
    names = ["bomb.png", "text.png", "zero.png", "fifo.png", "missing.png", "bad.pdf"]
    venue = Venue("v", "V", underlays=tuple(Underlay(n, 10.0) for n in names))
    said = {u.underlay.file: u.error for u in load_underlays(venue, folder)}
    assert "60000 x 60000 pixels" in said["bomb.png"] and "not a PNG or JPEG" in said["text.png"]
    assert "outside the venue folder" in said["zero.png"] and "not a plain file" in said["fifo.png"]
    assert "no such file" in said["missing.png"] and "not a PDF this editor can read" in said["bad.pdf"]


def test_a_plan_that_cannot_be_copied_on_a_full_disk_is_said_in_the_form(tmp_path, monkeypatch):
    import errno

    import cv2
    import numpy as np

    import runtime.fsio

    folder = tmp_path / "site"
    s = open_session(folder)
    s.apply("", edits.add_node, 0, 0)
    s.save()
    plan = tmp_path / "scan.png"
    cv2.imwrite(str(plan), np.full((50, 80, 3), 255, np.uint8))

    def full(path, data, **kwargs):
        raise OSError(errno.ENOSPC, "No space left on device", str(path))

    async def script(app, pilot):
        monkeypatch.setattr(runtime.fsio, "atomic_write_bytes", full)
        await keys(pilot, "U")
        await fill(app, pilot, file=str(plan), ppm="10")
        assert isinstance(app.screen, FormScreen)  # still open, the reason under the fields
        assert "cannot write the copy of the plan" in str(app.screen.query_one("#form-error").render())
        assert app.session.venue.underlays == () and not (folder / "plans").exists()

    drive(folder, script)


def test_a_pdf_plan_drawn_at_1_to_100_is_placed_by_its_points(tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from authoring.model.underlay import load_underlays

    folder = _corridor_site(tmp_path)
    pdf = tmp_path / "plan.pdf"
    fig = plt.figure(figsize=(0.2 / 0.0254, 0.1 / 0.0254))  # a 20 x 10 m floor at 1:100: 20 x 10 cm of paper
    ax = fig.add_axes((0, 0, 1, 1))
    ax.set_axis_off()
    ax.add_patch(plt.Rectangle((0.0, 0.0), 0.5, 1.0, color="black"))  # the west half of the floor is dark
    fig.savefig(pdf)
    plt.close(fig)

    async def script(app, pilot):
        await keys(pilot, "U")
        await fill(app, pilot, file=str(pdf), ppm=f"{72 / 0.0254 / 100:.4f}", top_left="0, 10")
        u = app.session.venue.underlays[0]
        assert u.file == "plans/plan.pdf" and u.px_per_m == pytest.approx(28.3465, abs=1e-3)
        assert app.screen.query_one(MapCanvas).backdrop() is not None
        await keys(pilot, "ctrl+s")

    drive(folder, script)
    loaded = load_underlays(load_venue_of(folder), folder)[0]
    assert loaded.error == "" and loaded.bounds == pytest.approx((0.0, 0.0, 20.0, 10.0), abs=0.05)
    rgba = loaded.rgba
    assert rgba[rgba.shape[0] // 2, rgba.shape[1] // 4, 0] < 0.1 and rgba[rgba.shape[0] // 2, 3 * rgba.shape[1] // 4, 0] > 0.9


def load_venue_of(folder):
    from runtime.venue.loader import load_venue

    return load_venue(folder)
