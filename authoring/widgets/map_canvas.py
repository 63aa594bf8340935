"""The map widget: draws the venue to scale, moves a cursor, zooms and pans; mouse where it helps.

Rendering is :func:`authoring.widgets.map_render.render_map`; this widget keeps the
:class:`MapView`, reacts to keys and the mouse and posts messages; it never edits the venue.
"""

from __future__ import annotations

import math
from dataclasses import replace

from rich.text import Text
from textual import events
from textual.binding import Binding
from textual.message import Message
from textual.widget import Widget

from authoring.widgets.map_render import ZOOM_STEP, MapView, fit_view, render_map
from runtime.venue.model import Venue

__all__ = ["MapCanvas", "nearest_element", "keep_cursor_resized", "move_step"]

PICK_CELLS = 2.5  # [cells] a click this close to an element selects it
PAN_CELLS = 8  # [cells] per pan key press


def nearest_element(venue: Venue, view: MapView, x_m: float, y_m: float) -> tuple[str, str] | None:
    """(kind, id) of the glyph element or tape nearest a venue point within :data:`PICK_CELLS`."""
    from authoring.model.geometry import snap_to_tapes

    radius_m = PICK_CELLS * 2 * view.m_per_dot
    best: tuple[float, str, str] | None = None
    groups = (("node", venue.nodes, 0.0), ("landmark", venue.landmarks, 0.1), ("poi", venue.pois, 0.1))
    for kind, items, penalty_m in groups:
        for item in items:
            d = math.hypot(item.x_m - x_m, item.y_m - y_m) + penalty_m * radius_m
            if d <= radius_m and (best is None or d < best[0]):
                best = (d, kind, item.id)
    if best is not None:
        return best[1], best[2]
    snap = snap_to_tapes(venue, x_m, y_m)
    if snap is not None and snap.distance_m <= radius_m:
        return "edge", snap.edge_id
    return None


def _first_level(venue: Venue) -> str | None:
    """The level shown first: the lowest at or above the ground (ordinal 0), else the lowest."""
    levels = sorted(venue.levels, key=lambda lv: (lv.ordinal < 0, abs(lv.ordinal)))
    return levels[0].id if levels else None


STEPS_M = (0.01, 0.02, 0.05, 0.1, 0.2, 0.25, 0.5, 1.0, 2.0, 5.0, 10.0)


def move_step(cell_m: float) -> float:
    """The largest round step not above one map cell (so a move is always visible), at least 1 cm."""
    return max([s for s in STEPS_M if s <= cell_m + 1e-9] or [STEPS_M[0]])


def keep_cursor_resized(view: MapView, width: int, height: int) -> MapView:
    """The view at a new size with the top-left corner and the cursor's venue point unchanged.

    A panel opening beside the map (the keys panel) must not move the cursor; when the cursor
    no longer fits, the view is centred on it.
    """
    x, y = view.cursor_m
    w, h = max(width, 4), max(height, 3)
    moved = replace(view, width=w, height=h, center_x_m=view.center_x_m + (w - view.width) * view.m_per_dot,
                    center_y_m=view.center_y_m + 2 * (view.height - h) * view.m_per_dot)
    if 0 <= moved.cursor_col < w and 0 <= moved.cursor_row < h - 1:
        return moved
    return replace(moved, center_x_m=x, center_y_m=y).with_cursor_at(x, y)


class MapCanvas(Widget, can_focus=True):
    """The venue map with a cursor (arrows), zoom (+/-), pan (ctrl+arrows, or shift+arrows with nothing movable selected), fit (f).

    With a node, landmark or POI selected, shift+arrows move it by :attr:`move_step_m` and a mouse
    drag from it moves it to where the button is released (the editor applies the edit)."""

    BINDINGS = [
        Binding("up", "cursor(0, -1)", "cursor", show=False),
        Binding("down", "cursor(0, 1)", "cursor", show=False),
        Binding("left", "cursor(-1, 0)", "cursor", show=False),
        Binding("right", "cursor(1, 0)", "cursor", show=False),
        Binding("shift+up", "shift(0, -1)", "move/pan", show=False),
        Binding("shift+down", "shift(0, 1)", "move/pan", show=False),
        Binding("shift+left", "shift(-1, 0)", "move/pan", show=False),
        Binding("shift+right", "shift(1, 0)", "move/pan", show=False),
        Binding("ctrl+up", "pan(0, -1)", "pan", show=False),
        Binding("ctrl+down", "pan(0, 1)", "pan", show=False),
        Binding("ctrl+left", "pan(-1, 0)", "pan", show=False),
        Binding("ctrl+right", "pan(1, 0)", "pan", show=False),
        Binding("plus,equals_sign", "zoom(0.6667)", "zoom", key_display="+"),
        Binding("minus", "zoom(1.5)", "out", key_display="-", show=False),
        Binding("f", "fit", "fit", show=False),
        Binding("space", "pick", "pick", key_display="spc"),
    ]

    class CursorMoved(Message):
        """The cursor moved; ``x_m, y_m`` are its venue coordinates."""

        def __init__(self, x_m: float, y_m: float) -> None:
            super().__init__()
            self.x_m, self.y_m = x_m, y_m

    class MoveRequested(Message):
        """Move the selection by ``dx_m, dy_m`` (shift+arrows) or to ``to`` (a mouse drag)."""

        def __init__(self, dx_m: float, dy_m: float, to: tuple[float, float] | None = None) -> None:
            super().__init__()
            self.dx_m, self.dy_m, self.to = dx_m, dy_m, to

    class Picked(Message):
        """The user picked what is under the cursor (space or a click): ``kind, element_id`` or None."""

        def __init__(self, kind: str | None, element_id: str | None, x_m: float, y_m: float) -> None:
            super().__init__()
            self.kind, self.element_id, self.x_m, self.y_m = kind, element_id, x_m, y_m

    def __init__(self, venue: Venue, *, id: str | None = None, underlays: list | None = None) -> None:
        super().__init__(id=id)
        self.venue = venue
        self.underlays: list = list(underlays or [])  # LoadedUnderlay values drawn under the map
        self.underlay_visible = True
        self._backdrop: tuple[tuple, object] | None = None  # (view key, Backdrop) of the last frame
        self.view = MapView()
        self.selection: str | None = None
        self.route_coords: list[tuple[float, float]] | None = None
        self.movable = False  # the selection can be moved (a node, landmark or POI): shift+arrows move it
        self._fitted = False
        self._drag: tuple[int, int] | None = None  # the cell a drag of the selection started in
        self.level: str | None = _first_level(venue)  # a venue with levels: the one shown (the others dimmed)

    def show(self, venue: Venue, selection: str | None = None, route_coords: list[tuple[float, float]] | None = None) -> None:
        """Draw a new state (after an edit, a selection or a route)."""
        self.venue, self.selection, self.route_coords = venue, selection, route_coords
        if venue.levels and self.level not in {lv.id for lv in venue.levels}:
            self.level = _first_level(venue)
        self.refresh()

    def set_underlays(self, underlays: list) -> None:
        """Draw these loaded underlays (:func:`authoring.model.underlay.load_underlays`) under the map."""
        self.underlays = list(underlays)
        self._backdrop = None
        self.refresh()

    def underlay_bounds(self) -> tuple[float, float, float, float] | None:
        """What the shown underlays cover [m], for fitting the view."""
        boxes = [u.bounds for u in self.underlays if u.bounds is not None] if self.underlay_visible else []
        if not boxes:
            return None
        return min(b[0] for b in boxes), min(b[1] for b in boxes), max(b[2] for b in boxes), max(b[3] for b in boxes)

    def backdrop(self):
        """The underlays for the current view (cached while the view and the underlays stay)."""
        from authoring.widgets.underlay_render import backdrop

        drawn = [u for u in self.underlays if u.rgba is not None or u.plan is not None]
        if not drawn or not self.underlay_visible:
            return None
        v = self.view
        key = (v.center_x_m, v.center_y_m, v.m_per_dot, v.width, v.height, tuple(id(u) for u in drawn))
        if self._backdrop is None or self._backdrop[0] != key:
            bg = self.styles.background
            base = (bg.r, bg.g, bg.b) if bg.a > 0 else (0, 0, 0)
            self._backdrop = (key, backdrop(drawn, v, base))
        return self._backdrop[1]

    def render(self) -> Text:
        return render_map(self.venue, self.view, self.selection, self.route_coords, show_cursor=True, backdrop=self.backdrop(),
                          level=self.level)

    @property
    def shown_venue(self) -> Venue:
        """What the cursor can pick: the shown level (the venue itself without levels)."""
        from runtime.venue.levels import on_level

        if not self.venue.levels or self.level not in {lv.id for lv in self.venue.levels}:
            return self.venue
        return on_level(self.venue, self.level)

    def cycle_level(self) -> str | None:
        """Show the next level up (after the top one, the lowest); returns its id (None: one floor)."""
        levels = sorted(self.venue.levels, key=lambda lv: lv.ordinal)
        if not levels:
            return None
        ids = [lv.id for lv in levels]
        self.level = ids[(ids.index(self.level) + 1) % len(ids)] if self.level in ids else ids[0]
        self.refresh()
        return self.level

    def on_resize(self, event: events.Resize) -> None:
        if not self._fitted:
            self.view = fit_view(self.venue, self.view.resized(self.content_size.width, self.content_size.height), extra=self.underlay_bounds())
            self._fitted = True
        else:
            self.view = keep_cursor_resized(self.view, self.content_size.width, self.content_size.height)
        self._moved()

    def _moved(self) -> None:
        self.refresh()
        self.post_message(self.CursorMoved(*self.view.cursor_m))

    def action_cursor(self, dcol: int, drow: int) -> None:
        v = self.view
        col, row = v.cursor_col + dcol, v.cursor_row + drow
        if not 0 <= col < v.width or not 0 <= row < v.height - 1:
            self.view = v.panned(dcol * PAN_CELLS, drow * PAN_CELLS)
            col, row = col - dcol * PAN_CELLS, row - drow * PAN_CELLS
        self.view = replace(self.view, cursor_col=col, cursor_row=row)
        self._moved()

    @property
    def move_step_m(self) -> float:
        """What one shift+arrow moves the selection by: the roundest step within one cell [m]."""
        return move_step(2 * self.view.m_per_dot)

    def action_shift(self, dcol: int, drow: int) -> None:
        if not self.movable:
            self.action_pan(dcol, drow)
            return
        step = self.move_step_m
        self.post_message(self.MoveRequested(dcol * step, -drow * step))

    def on_mouse_down(self, event: events.MouseDown) -> None:
        offset = event.get_content_offset(self)
        if offset is None or not self.movable or self.selection is None:
            return
        x, y = self.view.cell_to_venue(offset.x, offset.y)
        hit = nearest_element(self.shown_venue, self.view, x, y)
        self._drag = (offset.x, offset.y) if hit is not None and hit[1] == self.selection else None

    def on_mouse_up(self, event: events.MouseUp) -> None:
        start, self._drag = self._drag, None
        offset = event.get_content_offset(self)
        if start is None or offset is None or (offset.x, offset.y) == start:
            return
        self.post_message(self.MoveRequested(0.0, 0.0, to=self.view.cell_to_venue(offset.x, offset.y)))

    def action_pan(self, dcol: int, drow: int) -> None:
        self.view = self.view.panned(dcol * PAN_CELLS, drow * PAN_CELLS)
        self._moved()

    def action_zoom(self, factor: float) -> None:
        self.view = self.view.zoomed(factor)
        self._moved()

    def action_fit(self) -> None:
        self.view = fit_view(self.venue, self.view, extra=self.underlay_bounds())
        self._moved()

    def action_pick(self) -> None:
        x, y = self.view.cursor_m
        hit = nearest_element(self.shown_venue, self.view, x, y)
        self.post_message(self.Picked(hit[0] if hit else None, hit[1] if hit else None, x, y))

    def center_on(self, x_m: float, y_m: float) -> None:
        """Put the cursor on a venue point; when it is off screen, fit the venue (or pan to it)."""
        col, row = self.view.venue_to_cell(x_m, y_m)
        if not (0 <= col < self.view.width and 0 <= row < self.view.height - 1):
            fitted = fit_view(self.venue, self.view, extra=self.underlay_bounds())
            if fitted.m_per_dot <= self.view.m_per_dot * 4:
                self.view = fitted
            col, row = self.view.venue_to_cell(x_m, y_m)
            if not (0 <= col < self.view.width and 0 <= row < self.view.height - 1):
                self.view = replace(self.view, center_x_m=x_m, center_y_m=y_m)
        self.view = self.view.with_cursor_at(x_m, y_m)
        self._moved()

    def _cursor_to(self, event: events.MouseEvent) -> bool:
        """Move the cursor to the mouse cell (content coordinates, inside the border)."""
        offset = event.get_content_offset(self)
        if offset is None:
            return False
        self.view = replace(self.view, cursor_col=min(offset.x, self.view.width - 1), cursor_row=min(offset.y, self.view.height - 2))
        return True

    def on_click(self, event: events.Click) -> None:
        if self._cursor_to(event):
            self._moved()
            self.action_pick()

    def on_mouse_scroll_up(self, event: events.MouseScrollUp) -> None:
        if self._cursor_to(event):
            self.action_zoom(1 / ZOOM_STEP)

    def on_mouse_scroll_down(self, event: events.MouseScrollDown) -> None:
        if self._cursor_to(event):
            self.action_zoom(ZOOM_STEP)
