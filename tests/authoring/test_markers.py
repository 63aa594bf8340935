"""Marker sheets: every marker is detected by OpenCV with its id/payload at its true printed size."""

from __future__ import annotations

import re
from pathlib import Path

import cv2
import numpy as np
import pytest
from PIL import Image

from authoring.errors import MarkerSheetError
from authoring.markers import PAPERS, write_marker_sheets
from runtime.cli import main
from runtime.venue.model import Landmark, Venue

DPI = 200  # [dots/inch] enough for detection, fast to render

LANDMARKS = (
    Landmark("door", "aruco", 1.0, 2.0, 90.0, 0.12, "DICT_4X4_50", 3, "", "main door"),
    Landmark("lift", "qr", 3.0, 4.0, 0.0, 0.06, "", -1, "site/lift", "lift"),
    Landmark("desk", "aruco", 5.0, 2.0, 45.0, 0.05, "DICT_4X4_50", 7, "", "desk"),
)


def _side_px(corners: np.ndarray) -> float:
    c = corners.reshape(4, 2)
    return float(np.mean([np.linalg.norm(c[i] - c[(i + 1) % 4]) for i in range(4)]))


def test_png_markers_are_detected_with_their_ids_and_true_size(tmp_path):
    paths = write_marker_sheets(Venue("site", "Site", landmarks=LANDMARKS), tmp_path / "sheet.png", dpi=DPI)
    found: dict[str, float] = {}
    detector = cv2.aruco.ArucoDetector(cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_4X4_50))
    for path in paths:
        image = Image.open(path)
        assert image.info["dpi"] == pytest.approx((DPI, DPI), abs=0.01)
        gray = np.array(image.convert("L"))
        corners, ids, _ = detector.detectMarkers(gray)
        for c, i in zip(corners, [] if ids is None else ids.ravel()):
            found[f"aruco:{i}"] = _side_px(c)
        text, points, _ = cv2.QRCodeDetector().detectAndDecode(gray)
        if text:
            found[f"qr:{text}"] = _side_px(points)
    expected = {"aruco:3": 0.12, "qr:site/lift": 0.06, "aruco:7": 0.05}
    assert set(found) == set(expected)
    for key, size_m in expected.items():
        assert found[key] == pytest.approx(size_m / 0.0254 * DPI, rel=0.02), key


def test_pdf_pages_have_the_exact_paper_size(tmp_path):
    out = write_marker_sheets(Venue("site", "Site", landmarks=LANDMARKS[:1]), tmp_path / "m.pdf")[0]
    boxes = re.findall(rb"/MediaBox \[ *0 0 ([\d.]+) ([\d.]+) *\]", out.read_bytes())
    w_pt, h_pt = (v / 25.4 * 72 for v in PAPERS["a4"])  # [pt] 72 points per inch
    assert len(boxes) == 1
    assert (float(boxes[0][0]), float(boxes[0][1])) == pytest.approx((w_pt, h_pt), abs=0.01)


def test_pdf_markers_are_placed_at_true_size():
    """The image transform in the PDF content stream: width and height in points = size_m / 0.0254 * 72."""
    import tempfile
    import zlib

    sizes_m = {"door": 0.12, "desk": 0.05}
    with tempfile.TemporaryDirectory() as tmp:
        out = write_marker_sheets(Venue("site", "Site", landmarks=(LANDMARKS[0], LANDMARKS[2])), f"{tmp}/m.pdf")[0]
        data = out.read_bytes()
    placed = []
    for stream in re.findall(rb"stream\r?\n(.*?)\r?\nendstream", data, re.S):
        try:
            text = zlib.decompress(stream)
        except zlib.error:
            continue
        matrices = re.findall(rb"cm\s+([\d.]+)\s+0\s+0\s+-([\d.]+)\s+0\s+[\d.]+\s+cm\s+/I\w*\d+\s+Do", text)
        placed += [float(w) for w, h in matrices if w == h]
    assert sorted(placed) == pytest.approx(sorted(v / 0.0254 * 72 for v in sizes_m.values()), abs=1e-3)


def test_errors_name_the_problem(tmp_path):
    with pytest.raises(MarkerSheetError, match="no landmarks"):
        write_marker_sheets(Venue("site", "Site"), tmp_path / "m.pdf")
    with pytest.raises(MarkerSheetError, match="FILE.pdf or FILE.png"):
        write_marker_sheets(Venue("site", "Site", landmarks=LANDMARKS), tmp_path / "m.svg")
    bad = Landmark("odd", "aruco", 0, 0, 90, 0.1, "DICT_NOPE", 1)
    with pytest.raises(MarkerSheetError, match="unknown ArUco dictionary"):
        write_marker_sheets(Venue("site", "Site", landmarks=(bad,)), tmp_path / "m.pdf")


def test_cli_writes_sheets_of_a_bundled_venue(tmp_path, capsys):
    VENUES_DIR = Path(__file__).resolve().parents[2] / "venues"

    assert main(["markers", str(VENUES_DIR / "demo-museum"), "--out", str(tmp_path / "m.pdf"), "--json"]) == 0
    last = capsys.readouterr().out.strip().splitlines()[-1]
    assert '"summary": true' in last and (tmp_path / "m.pdf").stat().st_size > 1000
    assert main(["markers", str(tmp_path / "missing"), "--out", str(tmp_path / "x.pdf")]) == 2


def test_small_markers_share_a_page():
    from authoring.markers import layout_cards

    small = [Landmark(f"m{k}", "aruco", 0, 0, 90, 0.05, "DICT_4X4_50", k) for k in range(6)]
    assert {c.page for c in layout_cards(small, "a4")} == {0}
    medium = [Landmark(f"m{k}", "aruco", 0, 0, 90, 0.08, "DICT_4X4_50", k) for k in range(5)]
    assert [c.page for c in layout_cards(medium, "a4")] == [0, 0, 0, 0, 1]


def test_a_qr_larger_than_a4_is_printed_in_a4_tiles_that_butt_into_the_true_size_code(tmp_path):
    """Issue 21 bug 11: one 20 cm QR used to force every sheet to A3 and --paper a4 was refused."""
    import zxingcpp

    from authoring.markers import MARGIN_MM, layout_cards

    big = Landmark("qr_entrance", "qr", 0, 0.5, 90, 0.20, "", -1, "arianna:demo-museum:entrance-south", "Demo Museum, main entrance.")
    venue = Venue("site", "Site", landmarks=(*LANDMARKS, big))
    cards = layout_cards(venue.landmarks, "a4")
    tiles = [c for c in cards if c.tile]
    assert len(tiles) >= 2 and {c.landmark.id for c in tiles} == {"qr_entrance"}
    assert {c.page for c in cards if not c.tile}.isdisjoint({c.page for c in tiles})  # small markers on their own A4 page
    paths = write_marker_sheets(venue, tmp_path / "m.png", dpi=DPI, paper="a4")
    px = DPI / 25.4
    pieces: dict[tuple[int, int], np.ndarray] = {}
    for card in tiles:
        page = np.asarray(Image.open(paths[card.page]).convert("L"))
        assert abs(page.shape[1] - PAPERS["a4"][0] / 25.4 * DPI) <= 1  # every page is A4
        cx, cy, cw, ch = card.crop_mm
        x0, y0 = round(MARGIN_MM * px), round(MARGIN_MM * px)
        pieces[(round(cy / ch), round(cx / cw))] = page[y0 : y0 + round(ch * px), x0 : x0 + round(cw * px)]
    rows = max(r for r, _ in pieces) + 1
    cols = max(c for _, c in pieces) + 1
    stitched = np.vstack([np.hstack([pieces[(r, c)] for c in range(cols)]) for r in range(rows)])
    found = zxingcpp.read_barcodes(stitched)
    assert [f.text for f in found] == ["arianna:demo-museum:entrance-south"]
    side_mm = np.mean([abs(found[0].position.top_right.x - found[0].position.top_left.x), abs(found[0].position.bottom_left.y - found[0].position.top_left.y)]) / px
    assert side_mm == pytest.approx(200, rel=0.02)  # the code is at true size across the tiles


def test_long_captions_wrap_instead_of_being_cut():
    from authoring.markers import caption_lines

    title = "qr_entrance - Demo Museum, main entrance. The tape starts here and goes north to the hall."
    lines = caption_lines(title, 80.0)
    assert len(lines) > 1 and " ".join(lines) == title
