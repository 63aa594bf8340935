"""The map drawn to scale: glyphs where the elements are, tape colors, selection, scale bar, cursor maths."""

from __future__ import annotations

import pytest

from authoring.model import edits
from authoring.widgets.map_render import GLYPHS, MapView, fit_view, render_map, scale_bar
from runtime.venue.model import Venue


def _venue() -> Venue:
    v = Venue("t", "T")
    v, a = edits.add_node(v, 0, 0)
    v, b = edits.add_node_from(v, a, 90, 10)
    v, _ = edits.add_landmark(v, 4, 0)
    v, _ = edits.add_landmark(v, 6, 0, kind="qr")
    v, _ = edits.add_poi(v, "Cafe", 8, 1)
    return v


def _cell(text, view: MapView, x: float, y: float) -> str:
    col, row = view.venue_to_cell(x, y)
    return text.plain.split("\n")[row][col]


def test_cell_and_venue_coordinates_invert():
    view = MapView(center_x_m=3, center_y_m=-2, m_per_dot=0.25, width=60, height=20, cursor_col=10, cursor_row=5)
    x, y = view.cursor_m
    assert view.venue_to_cell(x, y) == (10, 5)
    assert view.zoomed(2).cursor_m == pytest.approx((x, y))


def test_elements_are_drawn_at_their_cells_with_distinct_glyphs():
    v = _venue()
    view = fit_view(v, MapView(width=80, height=24))
    text = render_map(v, view, show_cursor=False)
    lines = text.plain.split("\n")
    assert len(lines) == 24 and all(len(line) == 80 for line in lines[:-1])
    assert _cell(text, view, 0, 0) == GLYPHS["node"] and _cell(text, view, 10, 0) == GLYPHS["node"]
    assert _cell(text, view, 4, 0) == GLYPHS["aruco"] and _cell(text, view, 6, 0) == GLYPHS["qr"]
    assert _cell(text, view, 8, 0) == GLYPHS["destination"]
    assert 0x2800 < ord(_cell(text, view, 2, 0)) <= 0x28FF  # braille tape between them
    styles = {str(span.style) for span in text.spans}
    assert any("dodger_blue1" in s for s in styles) and any("yellow" in s for s in styles)


def test_selection_is_reversed_and_scale_bar_is_round():
    v = _venue()
    view = fit_view(v, MapView(width=80, height=24))
    text = render_map(v, view, selection="n1", show_cursor=False)
    col, row = view.venue_to_cell(0, 0)
    offset = sum(len(line) + 1 for line in text.plain.split("\n")[:row]) + col
    assert any("reverse" in str(s.style) and s.start <= offset < s.end for s in text.spans)
    cells, label = scale_bar(MapView(m_per_dot=0.1), max_cells=20)
    assert (cells, label) == (10, "2 m")  # 20 cells = 4 m: the largest 1-2-5 length below is 2 m
    assert text.plain.split("\n")[-1].endswith(scale_bar(view, 20)[1])


def test_node_ids_and_poi_names_are_written_in_free_cells():
    v = _venue()
    view = fit_view(v, MapView(width=80, height=24))
    lines = render_map(v, view, show_cursor=False).plain.split("\n")
    col, row = view.venue_to_cell(0, 0)
    assert any(lines[r][col + 1 : col + 3] == "n1" for r in (row, row - 1, row + 1))
    assert "Cafe" in "\n".join(lines)
    bare = render_map(v, view, show_cursor=False, show_labels=False).plain
    assert "Cafe" not in bare and "n1" not in bare
