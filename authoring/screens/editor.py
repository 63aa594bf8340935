"""The editor screen: map, inspector, live validation panel and every editing action.

Each action opens a form from :mod:`authoring.screens.element_forms` (or applies directly) on the
:class:`~authoring.model.session.EditSession`; after every change the map, inspector, problems
and status line are redrawn from the session, so the screen holds no venue state of its own
except the selection.
"""

from __future__ import annotations

import math

from rich.text import Text
from textual.app import ComposeResult
from textual.binding import Binding
from textual.containers import Horizontal, Vertical, VerticalScroll
from textual.screen import Screen
from textual.widgets import Header, HelpPanel, Static

from authoring.errors import DiskConflictError, disk_error
from authoring.model import edits
from authoring.model.geometry import bearing_between, snap_to_tapes
from authoring.model.session import EditSession
from authoring.screens import element_forms as forms
from authoring.screens.dialogs import ChoiceScreen, FormScreen
from authoring.widgets.footer import KeyFooter
from authoring.widgets.inspector import Inspector
from authoring.widgets.map_canvas import MapCanvas
from authoring.widgets.validation import ValidationPanel, element_of
from runtime.errors import AriannaError

__all__ = ["EditorScreen", "BEND_MAX_M"]

BEND_MAX_M = 3.0  # [m] a bend farther than this from its tape is refused (a slip of the cursor, not a survey)


class EditorScreen(Screen):
    """Map on the left; inspector and problems on the right; status line; footer with every key."""

    BINDINGS = [
        Binding("n", "add_node", "node"),
        Binding("b", "add_bearing", "survey", tooltip="add a node by compass bearing and distance from the selected node"),
        Binding("e", "add_edge", "tape"),
        Binding("s", "split", "split"),
        Binding("a", "bend", "bend"),
        Binding("l", "add_landmark", "marker"),
        Binding("p", "add_poi", "POI"),
        Binding("enter", "edit", "edit"),
        Binding("m", "messages", "msgs"),
        Binding("c", "swap_colors", "colors"),
        Binding("delete,x", "delete", "del", key_display="x"),
        Binding("u,ctrl+z", "undo", "undo", key_display="u"),
        Binding("r,ctrl+y", "redo", "redo", key_display="r"),
        Binding("ctrl+s", "save", "save"),
        Binding("v", "route", "route"),
        Binding("t", "trace", "trace", tooltip="lay a tape from the selected node to the cursor (a new node, a node there, or a junction on a tape there)"),
        Binding("k", "markers", "sheets", show=False),  # the footer's 24 keys fill 3 rows at 80 columns: trace took its place
        Binding("U", "underlay", "plan", key_display="U", show=False, tooltip="place a floor plan (image or GeoJSON) under the map"),
        Binding("o", "toggle_underlay", "plan on/off", show=False),
        Binding("i", "venue", "venue"),
        Binding("d", "measure", "measure", tooltip="distance and bearing from a point: d at the first point, then move the cursor"),
        Binding("R", "rename", "rename", key_display="R"),
        Binding("slash", "find", "find", key_display="/", tooltip="jump to an element by name or id (the command palette, also ctrl+p)"),
        Binding("right_square_bracket", "cycle(1)", "next", key_display="]", show=False),
        Binding("left_square_bracket", "cycle(-1)", "prev", key_display="[", show=False),  # 24 keys: 3 rows at 80 columns
        Binding("question_mark", "toggle_keys", "keys", key_display="?"),
        Binding("escape", "hide_keys", "close keys", show=False),
        Binding("q", "quit_editor", "quit"),
        Binding("g", "next_level", "level", show=False, tooltip="a venue with levels: show the next level (the others dimmed)"),
        Binding("C", "add_connector", "connector", key_display="C", show=False,
                tooltip="a venue with levels: add a lift, stairs, escalator or ramp (the selected node filled in), "
                        "or edit the selected one (space twice on its end selects it)"),
    ]

    def __init__(self, session: EditSession) -> None:
        super().__init__()
        self.session = session
        self.selection: tuple[str, str] | None = None
        self.previous_node: str | None = None
        self.cursor_m = (0.0, 0.0)
        self.measure_from: tuple[float, float] | None = None  # the measure tool's first point
        self._inspected: tuple[str | None, str | None] | None = None  # what the inspector shows (scrolled to its top when it changes)

    def compose(self) -> ComposeResult:
        yield Header()
        with Horizontal(id="main"):
            yield MapCanvas(self.session.venue, id="map", underlays=self._load_underlays())
            with Vertical(id="side"):
                with VerticalScroll(id="inspector-box"):  # a long inspector (a lift's texts, 80x24) scrolls: tab, arrows
                    yield Inspector(id="inspector")
                yield ValidationPanel(id="problems")
        yield Static("", id="status")
        yield KeyFooter(compact=True, show_command_palette=False)

    def on_mount(self) -> None:
        self.query_one(MapCanvas).focus()
        self.redraw()
        self._underlay_notes()

    # -- underlays ---------------------------------------------------------------------------------
    def _load_underlays(self) -> list:
        from authoring.model.underlay import load_underlays

        venue = self.session.venue
        self._underlays_of = (venue.underlays, venue.geo)
        self._loaded = load_underlays(venue, self.session.folder)
        return self._loaded

    def _underlay_notes(self) -> None:
        """Say why an underlay is not drawn (what a plan's reader assumed is said when it is placed, by U or import-geojson)."""
        for item in self._loaded:
            if item.error:
                self.notify(f"plan {item.underlay.file} is not drawn: {item.error}", severity="warning", title="plan", markup=False, timeout=12)

    def _refresh_underlays(self) -> None:
        venue = self.session.venue
        if getattr(self, "_underlays_of", None) != (venue.underlays, venue.geo):
            self.query_one(MapCanvas).set_underlays(self._load_underlays())
            self._underlay_notes()

    def plan_units(self) -> list:
        """The named units of every GeoJSON plan drawn (POI candidates)."""
        return [u for item in getattr(self, "_loaded", []) if item.plan is not None for u in item.plan.units]

    # -- drawing ---------------------------------------------------------------------------------
    @property
    def selected_id(self) -> str | None:
        return self.selection[1] if self.selection else None

    def redraw(self) -> None:
        """Redraw everything from the session (after any edit, undo or selection change)."""
        venue = self.session.venue
        if self.selection and not self._exists(*self.selection):
            self.selection = None
        self._refresh_underlays()
        canvas = self.query_one(MapCanvas)
        canvas.movable = bool(self.selection) and self.selection[0] in ("node", "landmark", "poi")
        canvas.show(venue, self.selected_id)
        self.session.level = canvas.level or ""  # what is added now goes on the level shown
        kind, eid = self.selection or (None, None)
        problems = self.session.problems()
        inspector = self.query_one(Inspector)
        shown = (kind, eid)
        inspector.show(venue, kind, eid, problems)
        if self._inspected != shown:  # another element: its description from the top
            self._inspected = shown
            self.query_one("#inspector-box", VerticalScroll).scroll_home(animate=False)
        self.query_one(ValidationPanel).show(venue, problems)
        self.query_one("#side").set_class(not problems, "-valid")  # nothing to list: the inspector may take the room
        self.app.sub_title = f"{self.session.folder.name}/{self.session.path.name}" + (" [unsaved]" if self.session.dirty else "") + (" (new)" if self.session.is_new else "") + (" [READ-ONLY]" if self.session.read_only else "")
        self._status()

    def _status(self) -> None:
        x, y = self.cursor_m
        view = self.query_one(MapCanvas).view
        sel = f"{self.selection[0]} {self.selection[1]}" if self.selection else "nothing"
        dirty = "unsaved changes" if self.session.dirty else "saved"
        if self.session.read_only:
            dirty += " | READ-ONLY: cannot save here"
        canvas = self.query_one(MapCanvas)
        move = f" (shift+arrows move {canvas.move_step_m:g} m)" if canvas.movable else ""
        # what matters most first: at 80 columns the end of the line is cut
        parts = [f"selected: {sel}{move}", dirty, f"cursor x={x:.2f} y={y:.2f} m", f"1 cell = {2 * view.m_per_dot:.3g} m"]
        if canvas.level is not None and self.session.venue.levels:
            try:
                lv = self.session.venue.level(canvas.level)
                parts.insert(0, f"level {lv.id} {lv.name} (g: next)")
            except KeyError:
                pass
        if self.measure_from is not None:
            distance, bearing = self.measured()
            parts.insert(0, f"measure: {distance:.2f} m at compass {bearing:.0f} deg")
        self.query_one("#status", Static).update(Text(" | ".join(parts)))

    def measured(self) -> tuple[float, float]:
        """(distance [m], compass bearing [deg]) from the measure tool's first point to the cursor."""
        (x0, y0), (x1, y1) = self.measure_from or self.cursor_m, self.cursor_m
        bearing, _ = bearing_between(self.session.venue, x0, y0, x1, y1)
        return math.hypot(x1 - x0, y1 - y0), bearing % 360.0

    def _exists(self, kind: str, element_id: str) -> bool:
        try:
            edits.element(self.session.venue, kind, element_id)
        except AriannaError:
            return False
        return True

    def select(self, kind: str | None, element_id: str | None, *, center: bool = False) -> None:
        """Select an element (None clears); a node selection remembers the previous node for tapes."""
        if kind == "node" and self.selection and self.selection[0] == "node" and self.selection[1] != element_id:
            self.previous_node = self.selection[1]
        self.selection = (kind, element_id) if kind and element_id else None
        if center and self.selection:
            item = edits.element(self.session.venue, kind, element_id)
            if kind == "connector":
                item = self._connector_end_shown(item)
            else:
                self._show_level_of(kind, element_id)
            if hasattr(item, "x_m"):
                self.query_one(MapCanvas).center_on(item.x_m, item.y_m)
        self.redraw()

    def _show_level_of(self, kind: str, element_id: str) -> None:
        """Show the level an element is on (found by name, picked from the problems panel)."""
        from runtime.venue.levels import edge_level

        v, canvas = self.session.venue, self.query_one(MapCanvas)
        if not v.levels:
            return
        try:
            level = edge_level(v, element_id) if kind == "edge" else edits.element(v, kind, element_id).level
        except (AriannaError, AttributeError):
            return
        if level in {lv.id for lv in v.levels}:
            canvas.level = level

    def _connector_end_shown(self, connector):
        """The node of a connector on the level shown (switching to its first end's level when none is), or None."""
        canvas = self.query_one(MapCanvas)
        ends = [n for n in self.session.venue.nodes if n.id in connector.nodes]
        if not ends:
            return None
        here = next((n for n in ends if n.level == canvas.level), None)
        if here is None and ends[0].level in {lv.id for lv in self.session.venue.levels}:
            canvas.level, here = ends[0].level, ends[0]
        return here

    # -- messages ------------------------------------------------------------------------------
    def on_map_canvas_cursor_moved(self, message: MapCanvas.CursorMoved) -> None:
        self.cursor_m = (message.x_m, message.y_m)
        self._status()

    def on_map_canvas_move_requested(self, message: MapCanvas.MoveRequested) -> None:
        if not self.selection or self.selection[0] not in ("node", "landmark", "poi"):
            return
        kind, eid = self.selection
        item = edits.element(self.session.venue, kind, eid)
        x, y = message.to if message.to is not None else (item.x_m + message.dx_m, item.y_m + message.dy_m)
        self._run(f"move {kind} {eid}", edits.move_element, kind, eid, x, y)
        item = edits.element(self.session.venue, kind, eid)
        self.query_one(MapCanvas).center_on(item.x_m, item.y_m)

    def on_map_canvas_picked(self, message: MapCanvas.Picked) -> None:
        kind, eid = message.kind, message.element_id
        if kind == "node" and eid:
            at = edits.connectors_at(self.session.venue, eid)
            if at:  # space again on a connector's end selects the connector (then its next one, then the node)
                order = [("node", eid)] + [("connector", k.id) for k in at]
                if self.selection in order:
                    kind, eid = order[(order.index(self.selection) + 1) % len(order)]
                if kind == "node" and self.selection != ("node", eid):
                    self.notify(f"node {eid} is an end of {at[0].kind} {at[0].id}: space again selects the {at[0].kind}", markup=False, timeout=4)
        self.select(kind, eid)

    def on_validation_panel_problem_picked(self, message: ValidationPanel.ProblemPicked) -> None:
        if message.element_id is None:
            self.notify(message.problem.message, title="venue-wide problem", markup=False)
            return
        for kind in edits.KINDS:
            if self._exists(kind, message.element_id):
                self.select(kind, message.element_id, center=True)
                self.query_one(MapCanvas).focus()  # so enter edits it right away
                return

    # -- forms -------------------------------------------------------------------------------
    def open_form(self, form: forms.Form) -> None:
        """Show a form; on OK its edit is applied and the element it returns is selected."""
        title, fields, note, apply = form
        made: list[str | None] = []

        def submit(values: dict) -> None:
            made.append(apply(self.session, values))

        def done(ok: bool | None) -> None:
            if ok and made:
                new_id = made[-1]
                kind = next((k for k in edits.KINDS if new_id and self._exists(k, new_id)), None)
                self.select(kind, new_id, center=True) if kind else self.redraw()
                if kind == "connector":
                    said = forms.connector_problems(self.session, new_id)
                    if said:
                        self.notify("\n".join(said[:3]) + (f"\n(+{len(said) - 3} more in the problems panel)" if len(said) > 3 else ""),
                                    title=f"{new_id}: {len(said)} problem(s)", severity="warning", markup=False, timeout=10)

        screen = FormScreen(title, fields, submit, note, check=forms.stale_translations)

        def done_and_said(ok: bool | None) -> None:
            done(ok)
            if ok and made and screen.notice:  # said in the form; said again once it is closed
                self.notify(screen.notice, title="other languages", severity="warning", markup=False, timeout=10)

        self.app.push_screen(screen, done_and_said)

    def _need(self, kind: str) -> str | None:
        if self.selection and self.selection[0] == kind:
            return self.selection[1]
        self.notify(f"select a {kind} first (move the cursor onto it and press space)", severity="warning", markup=False)
        return None

    def _run(self, label: str, edit, *args, **kwargs) -> object:
        try:
            return self.session.apply(label, edit, *args, **kwargs)
        except AriannaError as exc:
            self.notify(str(exc), severity="error", title=label, markup=False)
            return None
        finally:
            self.redraw()

    # -- actions -------------------------------------------------------------------------------
    def action_next_level(self) -> None:
        """Show the next level of a venue with levels (the others dimmed); new elements go on it."""
        canvas = self.query_one(MapCanvas)
        level = canvas.cycle_level()
        if level is None:
            self.notify("this venue has one floor (add `levels:` to venue.yaml for more)", markup=False)
            return
        if self.selection and not self._on_shown_level(*self.selection):
            self.selection = None
        lv = self.session.venue.level(level)
        self.notify(f"level {lv.id}: {lv.name}", markup=False)
        self.redraw()

    def _on_shown_level(self, kind: str, element_id: str) -> bool:
        from runtime.venue.levels import edge_level

        v, level = self.session.venue, self.query_one(MapCanvas).level
        if kind == "connector":
            try:
                return any(n.level == level for n in v.nodes if n.id in v.connector(element_id).nodes)
            except KeyError:
                return False
        try:
            found = {"node": lambda: v.node(element_id).level, "edge": lambda: edge_level(v, element_id),
                     "landmark": lambda: v.landmark(element_id).level, "poi": lambda: v.poi(element_id).level}[kind]()
        except KeyError:
            return False
        return found == level

    def action_add_connector(self) -> None:
        """``C``: edit the selected connector; on a connector's end, edit it or add another; else add one."""
        venue = self.session.venue
        if not venue.levels:
            self.notify("connectors join levels: this venue has one floor (add `levels:` to venue.yaml)", markup=False)
            return
        if self.selection and self.selection[0] == "connector":
            self.open_form(forms.connector_form(venue, connector_id=self.selection[1]))
            return
        node = self.selection[1] if self.selection and self.selection[0] == "node" else ""
        at = edits.connectors_at(venue, node) if node else []
        if not at:
            self.open_form(forms.connector_form(venue, node))
            return
        options = [(str(k + 1), f"Edit {c.kind} {c.id}") for k, c in enumerate(at[:8])] + [("a", "Add another"), ("escape", "Cancel")]

        def answer(choice: str | None) -> None:
            if choice == "a":
                self.open_form(forms.connector_form(self.session.venue, node))
            elif choice and choice.isdigit():
                self.select("connector", at[int(choice) - 1].id)
                self.open_form(forms.connector_form(self.session.venue, connector_id=at[int(choice) - 1].id))

        names = ", ".join(f"{c.kind} {c.id}" for c in at)
        self.app.push_screen(ChoiceScreen(f"[b]Node {node} is an end of {names}.[/b]\nEdit it, or add another connector here?", options), answer)

    def action_add_node(self) -> None:
        self.open_form(forms.node_form(*self.cursor_m))

    def action_add_bearing(self) -> None:
        node = self.selection[1] if self.selection and self.selection[0] == "node" else (self.session.venue.nodes[-1].id if self.session.venue.nodes else "")
        if not node:
            self.notify("add a first node by coordinates (n), then measure from it", severity="warning", markup=False)
            return
        self.open_form(forms.bearing_form(node))

    def action_add_edge(self) -> None:
        current = self.selected_id if self.selection and self.selection[0] == "node" else ""
        self.open_form(forms.edge_form(self.session.venue, self.previous_node or "", current or ""))

    def action_split(self) -> None:
        edge_id = self._need("edge")
        if edge_id:
            node = self._run("split tape", edits.split_edge, edge_id, *self.cursor_m)
            if node:
                self.select("node", node)

    def action_bend(self) -> None:
        edge_id = self._need("edge")
        if not edge_id:
            return
        snap = snap_to_tapes(self.session.venue, *self.cursor_m, edge_id)
        if snap is not None and snap.distance_m > BEND_MAX_M:
            self.notify(f"the cursor is {snap.distance_m:.1f} m from tape {edge_id}; a bend goes where the tape really turns, within {BEND_MAX_M:g} m of it: move the cursor there", severity="warning", title="bend tape", markup=False)
            return
        self._run("bend tape", edits.add_edge_point, edge_id, *self.cursor_m)

    def action_add_landmark(self) -> None:
        self.open_form(forms.landmark_form(self.session.venue, *self.cursor_m))

    def action_add_poi(self) -> None:
        from authoring.plan import unit_at

        unit = next((u for item in self._loaded if item.plan is not None for u in [unit_at(item.plan, *self.cursor_m)] if u), None)
        if unit is not None:
            self.add_poi_for_unit(unit)
        else:
            self.open_form(forms.poi_form(*self.cursor_m))

    def add_poi_for_unit(self, unit) -> None:
        """The POI form for a plan's unit: its name, placed at its door (the point of its outline nearest the tapes)."""
        from authoring.model.geometry import edge_line

        tapes = [line for e in self.session.venue.edges if (line := edge_line(self.session.venue, e)) is not None]
        x, y = unit.door(tapes)
        self.query_one(MapCanvas).center_on(x, y)
        self.open_form(forms.poi_form(x, y, name=unit.name, category=unit.category if len(unit.category) <= 40 else "",
                                      note=f"From the plan's unit {unit.name!r}: placed at its door, the point of its outline nearest the tape."))

    def action_trace(self) -> None:
        """``t``: a tape from the selected node to the cursor; the node reached is selected, so ``t`` again goes on."""
        canvas = self.query_one(MapCanvas)
        cell_m = 2 * canvas.view.m_per_dot
        start = self.selected_id if self.selection and self.selection[0] == "node" else None
        label = f"trace tape from {start}" if start else "start a trace"
        node = self._run(label, edits.trace_to, start, *self.cursor_m, node_snap_m=1.5 * cell_m, tape_snap_m=cell_m)
        if node:
            tapes = [e.id for e in self.session.venue.edges if node in (e.from_node, e.to_node)]
            self.select("node", node)
            said = f"tape {tapes[-1]} to node {node}" if start and tapes else f"trace starts at node {node}"
            self.notify(f"{said}: move the cursor on and press t again (space on empty floor ends the trace)", markup=False, timeout=4)

    def action_underlay(self) -> None:
        """``U``: place a floor plan under the map (or change or remove one)."""
        venue = self.session.venue
        if not venue.underlays:
            self.open_form(forms.underlay_form(self, None))
            return
        options = [(str(k + 1), f"Change {u.file}") for k, u in enumerate(venue.underlays[:8])] + [("a", "Add another plan"), ("escape", "Cancel")]

        def answer(choice: str | None) -> None:
            if choice == "a":
                self.open_form(forms.underlay_form(self, None))
            elif choice and choice.isdigit():
                self.open_form(forms.underlay_form(self, int(choice) - 1))

        self.app.push_screen(ChoiceScreen("[b]Plans under the map[/b]\nChange one, or add another?", options), answer)

    def action_toggle_underlay(self) -> None:
        canvas = self.query_one(MapCanvas)
        if not self.session.venue.underlays:
            self.notify("no plan under the map: U places one (a PNG/JPEG image, a PDF or a GeoJSON plan)", markup=False)
            return
        canvas.underlay_visible = not canvas.underlay_visible
        canvas.refresh()
        self.notify("plan shown" if canvas.underlay_visible else "plan hidden (o shows it again)", markup=False)

    def image_pixel_at_cursor(self) -> tuple[float, float] | None:
        """The pixel of the first image underlay under the cursor (to prefill a reference point)."""
        from authoring.model.underlay import venue_to_pixel

        item = next((i for i in self._loaded if i.rgba is not None), None)
        return venue_to_pixel(item.underlay, *self.cursor_m) if item is not None else None

    def action_edit(self) -> None:
        if self.selection:
            self.open_form(forms.edit_form(self.session.venue, *self.selection))
        else:
            self.notify("nothing selected: space picks what is under the cursor", severity="warning", markup=False)

    def action_messages(self) -> None:
        edge_id = self._need("edge")
        if edge_id:
            self.open_form(forms.messages_form(self.session.venue, edge_id))

    def action_swap_colors(self) -> None:
        edge_id = self._need("edge")
        if edge_id:
            self._run("swap colors", edits.swap_colors, edge_id)

    def action_delete(self) -> None:
        if not self.selection:
            return
        kind, eid = self.selection
        tapes = [e.id for e in self.session.venue.edges if eid in (e.from_node, e.to_node)] if kind == "node" else []
        at = edits.connectors_at(self.session.venue, eid) if kind == "node" else []
        if not tapes and not at:
            self._delete(kind, eid, [])
            return

        def answer(choice: str | None) -> None:
            if choice == "y":
                self._delete(kind, eid, tapes)

        lost = edits.connectors_lost(self.session.venue, eid)
        also = [f"{c.kind} {c.id} " + ("is deleted too" if c.id in lost else "loses this stop") for c in at]
        what = f"Node {eid} has {len(tapes)} tape(s)" + (f": {', '.join(tapes)}" if tapes else "") + "."
        question = Text.assemble((what, "bold"), (f"\nIt is an end of a connector: {'; '.join(also)}." if also else ""),
                                 "\nDeleting the node deletes its tapes too (u undoes). Delete?")
        self.app.push_screen(ChoiceScreen(question, [("y", "Delete node and tapes"), ("escape", "Cancel")]), answer)

    def _delete(self, kind: str, eid: str, tapes: list[str]) -> None:
        self._run(f"delete {kind} {eid}", edits.delete, kind, eid)
        also = f" and its tapes {', '.join(tapes)}" if tapes else ""
        self.notify(f"deleted {kind} {eid}{also} (u undoes)", markup=False)

    def action_undo(self) -> None:
        label = self.session.undo()
        self.notify(f"undid: {label}" if label else "nothing to undo", markup=False)
        self.redraw()

    def action_redo(self) -> None:
        label = self.session.redo()
        self.notify(f"redid: {label}" if label else "nothing to redo", markup=False)
        self.redraw()

    def action_cycle(self, step: int) -> None:
        venue = self.session.venue
        order = [(k, i.id) for k in edits.KINDS for i in getattr(venue, edits.KINDS[k][0])]
        if not order:
            return
        k = order.index(self.selection) + step if self.selection in order else (0 if step > 0 else -1)
        self.select(*order[k % len(order)], center=True)

    def action_measure(self) -> None:
        """``d``: the first point of a measure (the status line then shows distance and bearing to the cursor); ``d`` again ends it."""
        if self.measure_from is None:
            self.measure_from = self.cursor_m
            self.notify("measuring from here: move the cursor; d again to stop", markup=False)
        else:
            distance, bearing = self.measured()
            self.notify(f"{distance:.2f} m at compass {bearing:.0f} deg", title="measure", markup=False)
            self.measure_from = None
        self._status()

    def action_rename(self) -> None:
        if not self.selection:
            self.notify("select the element to rename first", severity="warning", markup=False)
            return
        self.open_form(forms.rename_form(*self.selection))

    def action_find(self) -> None:
        self.app.action_command_palette()

    def action_venue(self) -> None:
        self.open_form(forms.venue_form(self.session.venue))

    def action_markers(self) -> None:
        from authoring.markers import write_marker_sheets

        try:
            paths = write_marker_sheets(self.session.venue, self.session.folder / "markers.pdf")
        except AriannaError as exc:
            self.notify(str(exc), severity="error", title="marker sheets", markup=False)
            return
        except OSError as exc:  # disk full, read-only folder: the TUI says so and keeps running
            self.notify(str(disk_error(exc, "the marker sheets", self.session.folder / "markers.pdf")),
                        severity="error", title="marker sheets", markup=False)
            return
        self.notify(f"wrote {paths[0]}: print at 100 %", title="marker sheets", markup=False)

    def action_route(self) -> None:
        from authoring.screens.route import RouteScreen

        self.app.push_screen(RouteScreen(self.session.venue))

    def action_toggle_keys(self) -> None:
        """``?`` opens the keys panel and closes it again (so does ``escape``)."""
        if self.query(HelpPanel):
            self.app.action_hide_help_panel()
        else:
            self.app.action_show_help_panel()

    def action_hide_keys(self) -> None:
        if self.query(HelpPanel):
            self.app.action_hide_help_panel()

    # -- save and quit --------------------------------------------------------------------------
    def action_save(self, then_quit: bool = False, checked: bool = False) -> None:
        """Save; a venue with errors is saved only after the user chose to (the runtime would refuse it)."""
        errors = [p for p in self.session.problems() if p.severity == "error"]
        if errors and not checked:
            self._ask_save_with_errors(errors, then_quit)
            return
        try:
            path = self.session.save()
        except DiskConflictError:
            self._conflict(then_quit)
            return
        except AriannaError as exc:
            self.notify(str(exc), severity="error", title="not saved", markup=False)
            return
        backup = self.session.last_backup
        kept = f"; the previous version is in {backup.relative_to(self.session.folder)}" if backup else ""
        if errors:
            self.notify(f"saved {path} WITH {len(errors)} error(s): arianna will not load it until they are fixed{kept}", severity="warning", markup=False)
        else:
            self.notify(f"saved {path}{kept}", markup=False)
        self.redraw()
        if then_quit:
            self.app.exit()

    def _ask_save_with_errors(self, errors: list, then_quit: bool) -> None:
        def answer(choice: str | None) -> None:
            if choice == "s":
                self.action_save(then_quit, checked=True)
            elif choice == "f":
                self.on_validation_panel_problem_picked(ValidationPanel.ProblemPicked(errors[0], element_of(self.session.venue, errors[0])))

        first = errors[0]
        where = f" ({first.element})" if first.element and first.element != "(file)" else ""
        question = Text.assemble(
            (f"The venue has {len(errors)} error(s).", "bold"),
            f"\nFirst{where}: {first.message}\nThe runtime refuses a venue with errors until they are fixed. Save anyway, or go to the first error?",
        )
        self.app.push_screen(ChoiceScreen(question, [("f", "Go to the error"), ("s", "Save anyway"), ("escape", "Cancel")]), answer)

    def _conflict(self, then_quit: bool) -> None:
        def answer(choice: str | None) -> None:
            if choice == "r":
                try:
                    self.session.reload()
                except AriannaError as exc:
                    self.notify(str(exc), severity="error", title="cannot reload", markup=False)
                    return
                self.notify("reloaded the file from disk; u brings your version back", markup=False)
            elif choice == "k":
                try:
                    copy = self.session.keep_mine()
                except AriannaError as exc:
                    self.notify(str(exc), severity="error", title="not saved", markup=False)
                    return
                self.notify(f"saved yours; theirs is kept as {copy.name if copy else 'nothing (file was gone)'}", markup=False)
                if then_quit:
                    self.app.exit()
            self.redraw()

        question = "[b]venue.yaml changed on disk since you opened it.[/b]\nReload theirs (your edits stay undoable), or keep yours and save theirs as a copy?"
        self.app.push_screen(ChoiceScreen(question, [("r", "Reload theirs"), ("k", "Keep mine, copy theirs"), ("escape", "Cancel")]), answer)

    def action_quit_editor(self) -> None:
        if not self.session.dirty:
            self.session.discard_autosave()
            self.app.exit()
            return

        def answer(choice: str | None) -> None:
            if choice == "s":
                self.action_save(then_quit=True)
            elif choice == "d":
                self.session.discard_autosave()
                self.app.exit()

        question = "[b]There are unsaved changes.[/b] Save them before quitting?"
        self.app.push_screen(ChoiceScreen(question, [("s", "Save and quit"), ("d", "Quit, discard changes"), ("escape", "Cancel")]), answer)
