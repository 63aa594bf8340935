"""Draw a venue to scale in terminal cells (pure: venue + view -> rich Text lines, no Textual).

Tapes are drawn with braille dots: a cell holds 2 x 4 dots and a terminal cell is about twice as
tall as wide, so a dot is square, ``m_per_dot`` metres a side. With the view centred at
``(cx, cy)`` on a ``W x H`` cell canvas, a venue point maps to dot coordinates

    u = (x - cx) / m_per_dot + W,      v = (cy - y) / m_per_dot + 2 H,

and lies in cell ``(u // 2, v // 4)``; a cell's centre maps back with the inverse. A tape is
sampled every half dot; cells alternate between its left and right color every few dots so both
bands show. Nodes (``●``), ArUco (``▣``) and QR (``▦``) landmarks, destination POIs (``★``) and
other POIs (``☆``) are glyphs drawn over the tapes; the selection is shown reversed, a previewed
route in bold on a dark background, the cursor as ``┼``. Node ids and POI names are written
beside their glyphs where the cells are free. The last row holds a scale bar.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

from rich.text import Text

from typing import TYPE_CHECKING

from authoring.model.geometry import edge_coords, venue_bounds
from runtime.venue.model import Venue

if TYPE_CHECKING:
    from authoring.widgets.underlay_render import Backdrop

OUTLINE_STYLE = "#5c7080"  # a plan's outlines (GeoJSON underlay): a muted blue-grey, darker than every tape colour
UNIT_LABEL_STYLE = "italic #7d8f9c"  # a plan unit's name
OTHER_LEVEL_STYLE = "grey30"  # the tapes of the levels not shown

__all__ = ["MapView", "TAPE_STYLES", "GLYPHS", "CONNECTOR_GLYPHS", "connector_ends_of", "fit_view", "render_map", "scale_bar"]

#: tape color name -> terminal color
TAPE_STYLES = {
    "blue": "dodger_blue1", "yellow": "yellow", "red": "red", "green": "green3", "white": "white",
    "orange": "dark_orange", "magenta": "magenta", "black": "grey50",
}
GLYPHS = {"node": "●", "aruco": "▣", "qr": "▦", "poi": "☆", "destination": "★", "cursor": "┼"}
#: a node that is a connector's end (a lift's door, the foot or top of stairs) is drawn as its connector
CONNECTOR_GLYPHS = {"lift": "⇅", "stairs": "≡", "escalator": "⇗", "ramp": "◢"}
CONNECTOR_STYLE = "bold bright_magenta"
_BITS = ((0x01, 0x08), (0x02, 0x10), (0x04, 0x20), (0x40, 0x80))  # [row][col] braille dot bits
BAND_DOTS = 3  # [dots] length of one color band along a drawn tape
LABEL_CHARS = 12  # [cells] longest POI name label drawn
ZOOM_STEP = 1.5  # [-] factor per zoom in/out
MIN_M_PER_DOT, MAX_M_PER_DOT = 0.005, 50.0  # [m] zoom limits


@dataclass(frozen=True, slots=True)
class MapView:
    """What part of the venue is shown: centre [m], scale [m per braille dot], size [cells], cursor [cell]."""

    center_x_m: float = 0.0
    center_y_m: float = 0.0
    m_per_dot: float = 0.1
    width: int = 80
    height: int = 24
    cursor_col: int = 40
    cursor_row: int = 12

    def cell_to_venue(self, col: float, row: float) -> tuple[float, float]:
        """The venue point at the centre of a cell [m]."""
        u, v = 2 * col + 1, 4 * row + 2
        return self.center_x_m + (u - self.width) * self.m_per_dot, self.center_y_m - (v - 2 * self.height) * self.m_per_dot

    def venue_to_dot(self, x_m: float, y_m: float) -> tuple[float, float]:
        """Braille-dot coordinates (u right, v down) of a venue point."""
        return (x_m - self.center_x_m) / self.m_per_dot + self.width, (self.center_y_m - y_m) / self.m_per_dot + 2 * self.height

    def venue_to_cell(self, x_m: float, y_m: float) -> tuple[int, int]:
        u, v = self.venue_to_dot(x_m, y_m)
        return math.floor(u / 2), math.floor(v / 4)

    @property
    def cursor_m(self) -> tuple[float, float]:
        """The cursor's venue coordinates [m]."""
        return self.cell_to_venue(self.cursor_col, self.cursor_row)

    def zoomed(self, factor: float) -> MapView:
        """Zoom by ``factor`` (>1 shows more) keeping the cursor's venue point under the cursor."""
        cx, cy = self.cursor_m
        mpd = min(max(self.m_per_dot * factor, MIN_M_PER_DOT), MAX_M_PER_DOT)
        k = mpd / self.m_per_dot
        return replace(self, center_x_m=cx - (cx - self.center_x_m) * k, center_y_m=cy - (cy - self.center_y_m) * k, m_per_dot=mpd)

    def panned(self, cols: int, rows: int) -> MapView:
        """Move the view by whole cells (cursor stays at the same cell)."""
        return replace(self, center_x_m=self.center_x_m + 2 * cols * self.m_per_dot, center_y_m=self.center_y_m - 4 * rows * self.m_per_dot)

    def resized(self, width: int, height: int) -> MapView:
        return replace(self, width=max(width, 4), height=max(height, 3), cursor_col=min(self.cursor_col, max(width, 4) - 1), cursor_row=min(self.cursor_row, max(height, 3) - 2))

    def with_cursor_at(self, x_m: float, y_m: float) -> MapView:
        col, row = self.venue_to_cell(x_m, y_m)
        return replace(self, cursor_col=min(max(col, 0), self.width - 1), cursor_row=min(max(row, 0), self.height - 2))


def fit_view(venue: Venue, view: MapView, margin_cells: int = 3, extra: tuple[float, float, float, float] | None = None) -> MapView:
    """The view that shows the whole venue and ``extra`` bounds (its underlays); a 20 m square around the origin when empty."""
    bounds = venue_bounds(venue)
    if extra is not None:
        bounds = extra if bounds is None else (min(bounds[0], extra[0]), min(bounds[1], extra[1]), max(bounds[2], extra[2]), max(bounds[3], extra[3]))
    bounds = bounds or (-10.0, -10.0, 10.0, 10.0)
    x0, y0, x1, y1 = bounds
    w_dots = max(2 * (view.width - 2 * margin_cells), 2)
    h_dots = max(4 * (view.height - 1 - 2 * margin_cells), 4)
    mpd = max((x1 - x0) / w_dots, (y1 - y0) / h_dots, MIN_M_PER_DOT)
    mpd = min(mpd if mpd > 0 else 0.1, MAX_M_PER_DOT)
    cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
    fitted = replace(view, center_x_m=cx, center_y_m=cy, m_per_dot=mpd, cursor_col=view.width // 2, cursor_row=(view.height - 1) // 2)
    # shift so the cursor cell's centre is exactly the bounds' centre (round numbers in forms)
    ux, uy = fitted.cursor_m
    return replace(fitted, center_x_m=2 * cx - ux, center_y_m=2 * cy - uy)


def _nice_length(max_m: float) -> float:
    """The largest 1, 2 or 5 x 10^k metres not above ``max_m``."""
    if max_m <= 0:
        return 0.0
    k = 10 ** math.floor(math.log10(max_m))
    return max(f * k for f in (1, 2, 5) if f * k <= max_m)


def scale_bar(view: MapView, max_cells: int = 20) -> tuple[int, str]:
    """(cells, label) of a scale bar of a round length that fits in ``max_cells`` cells."""
    m_per_cell = 2 * view.m_per_dot
    length_m = _nice_length(max_cells * m_per_cell)
    cells = max(int(round(length_m / m_per_cell)), 1)
    label = f"{length_m:g} m" if length_m >= 1 else f"{length_m * 100:g} cm"
    return cells, label


def _draw_tapes(venue: Venue, view: MapView, dots: dict, colors: dict, marks: dict, selection: str | None) -> None:
    step_m = view.m_per_dot / 2
    for edge in venue.edges:
        coords = edge_coords(venue, edge)
        if coords is None:
            continue
        left, right = venue.edge_colors(edge)
        for (x0, y0), (x1, y1) in zip(coords, coords[1:]):
            n = max(int(math.hypot(x1 - x0, y1 - y0) / step_m), 1)
            for k in range(n + 1):
                u, v = view.venue_to_dot(x0 + (x1 - x0) * k / n, y0 + (y1 - y0) * k / n)
                col, row = math.floor(u / 2), math.floor(v / 4)
                if not (0 <= col < view.width and 0 <= row < view.height - 1):
                    continue
                dots[(col, row)] = dots.get((col, row), 0) | _BITS[int(v) % 4][int(u) % 2]
                band = (k // (2 * BAND_DOTS)) % 2
                colors[(col, row)] = TAPE_STYLES.get(left if band == 0 else right, "white")
                if edge.id == selection:
                    marks[(col, row)] = "reverse"


def _glyphs(venue: Venue, ends: dict[str, tuple[str, str]] | None = None) -> list[tuple[str, float, float, str, str]]:
    """(id, x, y, glyph, style) of everything drawn as a glyph, lowest priority first; ``ends``:
    node id -> (connector id, kind) of the connectors' ends, drawn as their connector."""
    ends = ends or {}
    out = [(p.id, p.x_m, p.y_m, GLYPHS["destination" if p.destination else "poi"], "bold bright_green") for p in venue.pois]
    out += [(lm.id, lm.x_m, lm.y_m, GLYPHS[lm.kind] if lm.kind in GLYPHS else "?", "bold bright_cyan") for lm in venue.landmarks]
    out += [(n.id, n.x_m, n.y_m, CONNECTOR_GLYPHS.get(ends[n.id][1], "?"), CONNECTOR_STYLE) if n.id in ends else
            (n.id, n.x_m, n.y_m, GLYPHS["node"], "bold white") for n in venue.nodes]
    return out


def connector_ends_of(venue: Venue) -> dict[str, tuple[str, str]]:
    """node id -> (connector id, connector kind) for every node a connector starts or stops at (the first connector)."""
    out: dict[str, tuple[str, str]] = {}
    for k in venue.connectors:
        for n in k.nodes:
            out.setdefault(n, (k.id, k.kind))
    return out


def _place_glyphs(venue: Venue, view: MapView, selection: str | None, ends: dict[str, tuple[str, str]] | None = None) -> dict[tuple[int, int], tuple[str, str]]:
    """Cell -> (glyph, style). A node wins its cell; a marker or POI in a node's cell is drawn in the
    neighbouring cell on its side of the node (so a marker 0.7 m from a junction is not hidden)."""
    glyphs: dict[tuple[int, int], tuple[str, str]] = {}
    node_cells = {view.venue_to_cell(n.x_m, n.y_m): n for n in venue.nodes}
    ends = ends or {}
    for item_id, x, y, glyph, style in _glyphs(venue, ends):
        cell = view.venue_to_cell(x, y)
        node = node_cells.get(cell)
        if node is not None and node.id != item_id:
            dx, dy = x - node.x_m, y - node.y_m
            step = (1 if dx >= 0 else -1, 0) if abs(dx) >= abs(dy) else (0, -1 if dy > 0 else 1)
            cell = (cell[0] + step[0], cell[1] + step[1])
        chosen = item_id == selection or (item_id in ends and ends[item_id][0] == selection)
        glyphs[cell] = (glyph, style + (" reverse" if chosen else ""))
    return glyphs


def _labels(venue: Venue, view: MapView, occupied: set[tuple[int, int]]) -> dict[tuple[int, int], tuple[str, str]]:
    """Node ids and POI names beside their glyphs, only in cells nothing else is drawn in."""
    out: dict[tuple[int, int], tuple[str, str]] = {}
    items = [(n.x_m, n.y_m, n.id, "grey70") for n in venue.nodes] + [(p.x_m, p.y_m, p.name[:LABEL_CHARS], "green") for p in venue.pois]
    for x, y, label, style in items:
        col, row = view.venue_to_cell(x, y)
        for dc, dr in ((1, 0), (1, -1), (1, 1), (-len(label), 0)):
            cells = [(col + dc + k, row + dr) for k in range(len(label))]
            if all(0 <= c < view.width and 0 <= r < view.height - 1 and (c, r) not in occupied and (c, r) not in out for c, r in cells):
                out.update({cell: (ch, style) for cell, ch in zip(cells, label)})
                break
    return out


def _route_cells(view: MapView, route_coords: list[tuple[float, float]] | None) -> set[tuple[int, int]]:
    cells: set[tuple[int, int]] = set()
    if not route_coords:
        return cells
    step_m = view.m_per_dot
    for (x0, y0), (x1, y1) in zip(route_coords, route_coords[1:]):
        n = max(int(math.hypot(x1 - x0, y1 - y0) / step_m), 1)
        for k in range(n + 1):
            cells.add(view.venue_to_cell(x0 + (x1 - x0) * k / n, y0 + (y1 - y0) * k / n))
    return cells


def render_map(venue: Venue, view: MapView, selection: str | None = None, route_coords: list[tuple[float, float]] | None = None, show_cursor: bool = True, show_labels: bool = True, backdrop: Backdrop | None = None, level: str | None = None) -> Text:
    """The map as ``view.height`` lines of ``view.width`` cells (the last one the scale bar).

    ``backdrop``: dimmed underlays (:mod:`authoring.widgets.underlay_render`) drawn under everything.
    ``level``: a venue with levels shows that level; the other levels' tapes are drawn dimmed
    (``OTHER_LEVEL_STYLE``), without their nodes, markers and POIs. A connector's ends are drawn as
    its glyph (:data:`CONNECTOR_GLYPHS`), reversed when the connector is the ``selection``."""
    dots: dict[tuple[int, int], int] = {}
    ends = connector_ends_of(venue)
    colors: dict[tuple[int, int], str] = {}
    marks: dict[tuple[int, int], str] = {}
    if venue.levels and level is not None:
        from runtime.venue.levels import on_level

        shown = on_level(venue, level)
        ids = {e.id for e in shown.edges}
        _draw_tapes(replace(venue, edges=tuple(e for e in venue.edges if e.id not in ids)), view, dots, colors, marks, None)
        colors = dict.fromkeys(colors, OTHER_LEVEL_STYLE)
        venue = shown
    _draw_tapes(venue, view, dots, colors, marks, selection)
    route = _route_cells(view, route_coords)
    glyphs = _place_glyphs(venue, view, selection, ends)
    labels = _labels(venue, view, set(dots) | set(glyphs)) if show_labels else {}
    plan_dots = backdrop.dots if backdrop is not None else {}
    plan_labels = backdrop.labels if backdrop is not None and show_labels else {}
    text = Text(no_wrap=True, overflow="crop")
    run: list[str] = []  # consecutive cells of one style are appended as one span (fewer segments to paint)
    run_style: str | None = None

    def put(glyph: str, style: str | None) -> None:
        nonlocal run_style
        if style != run_style and run:
            text.append("".join(run), style=run_style)
            run.clear()
        run_style = style
        run.append(glyph)

    for row in range(view.height - 1):
        for col in range(view.width):
            cell = (col, row)
            at_cursor = show_cursor and cell == (view.cursor_col, view.cursor_row)
            if at_cursor and cell not in glyphs:
                put(GLYPHS["cursor"], "bold bright_red")
                continue
            under = None  # the underlay's colour behind what is drawn here
            if cell in glyphs:
                glyph, style = glyphs[cell]
            elif cell in labels:
                glyph, style = labels[cell]
            elif cell in dots:
                glyph, style = chr(0x2800 + dots[cell]), colors[cell] + (" " + marks[cell] if cell in marks else "")
            elif cell in plan_labels:
                glyph, style = plan_labels[cell], UNIT_LABEL_STYLE
            elif cell in plan_dots:
                glyph, style = chr(0x2800 + plan_dots[cell]), OUTLINE_STYLE
            elif backdrop is not None and (halves := backdrop.colors(col, row)) is not None:
                glyph, style = ("▀", f"{halves[0]} on {halves[1]}") if halves[0] != halves[1] else (" ", f"on {halves[1]}")
            else:
                glyph, style = " ", ""
            if backdrop is not None and glyph not in ("▀", " "):
                under = backdrop.mean(col, row)
            if cell in route:
                style = (style + " bold on grey23").strip()
            if at_cursor:
                style = (style + " on red").strip()
            if under is not None and cell not in route and not at_cursor:
                style = (style + f" on {under}").strip()
            put(glyph, style or None)
        put("\n", None)
    if run:
        text.append("".join(run), style=run_style)
    cells, label = scale_bar(view, max_cells=max(min(20, view.width // 3), 1))
    bar = "├" + "─" * max(cells - 2, 0) + "┤" if cells >= 2 else "│"
    text.append(f"{bar} {label}"[: view.width], style="bold")
    return text
