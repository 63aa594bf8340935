"""The inspector: the selected element's fields, or a short guide when nothing is selected."""

from __future__ import annotations

from dataclasses import fields

from rich.text import Text
from textual.widgets import Static

from authoring.errors import EditError
from authoring.model.geometry import bearing_between, edge_coords
from runtime.venue.model import Venue

__all__ = ["Inspector", "describe"]

GUIDE = (
    "[b]Nothing selected.[/b]\n"
    "Move the cursor with the arrows (or click), [b]space[/b] picks what is under it, "
    "[b]\\[[/b] and [b]][/b] cycle. [b]n[/b] node at cursor, [b]b[/b] node by bearing+distance from the "
    "selected node, [b]e[/b] tape, [b]l[/b] landmark, [b]p[/b] POI, [b]v[/b] route preview."
)

TRACE_GUIDE = (
    "\n[b]Tracing the plan:[/b] [b]t[/b] lays a tape from the selected node to the cursor (nothing "
    "selected: the trace starts there); [b]p[/b] inside a unit of the plan adds its POI; [b]U[/b] places "
    "the plan, [b]o[/b] hides it."
)


def _format(value: object) -> str:
    if isinstance(value, float):
        return f"{value:.3f}".rstrip("0").rstrip(".")
    if isinstance(value, tuple) and value and isinstance(value[0], tuple):
        return "; ".join(f"{x:g},{y:g}" for x, y in value)
    return str(value)


def _hidden(kind: str, item: object) -> set[str]:
    """Fields that mean nothing for this element (a QR code has no ArUco id, an ArUco marker no payload)."""
    hidden = {"id", "i18n"}  # the other languages' texts are shown under their field
    if kind == "landmark":
        hidden |= {"marker_id", "dictionary"} if item.kind == "qr" else {"payload"}
    return hidden


def _translations(holder: object, field: str, label: str) -> list[str]:
    """``name [it]: Caffè`` lines: the field's texts in the venue's other languages."""
    return [f"{label} [{code}]: {text}" for f, code, text in getattr(holder, "i18n", ()) if f == field]


def describe(venue: Venue, kind: str, element_id: str, problems: list | None = None) -> Text:
    """The element's fields as plain text (user text is never read as markup), and for a tape its length and bearing."""
    from authoring.model.edits import element

    item = element(venue, kind, element_id)
    if kind == "connector":
        return describe_connector(venue, item, problems)
    lines = []
    for f in fields(item):
        if f.name in _hidden(kind, item) or (f.name == "level" and not venue.levels):  # one floor: no level
            continue
        value = getattr(item, f.name)
        if f.name == "colors":
            left, right = venue.edge_colors(item)
            lines.append(f"colors: {left} left, {right} right" + (" (the venue's)" if value is None else ""))
            continue
        if f.name == "messages":
            lines.append(f"message forward: {value.forward or '-'}")
            lines += _translations(value, "forward", "message forward")
            lines.append(f"message backward: {value.backward or '-'}")
            lines += _translations(value, "backward", "message backward")
            continue
        lines.append(f"{f.name}: {_format(value) if value not in ('', None, ()) else '-'}")
        lines += _translations(item, f.name, f.name)
    if kind == "node":
        ends = [k for k in venue.connectors if element_id in k.nodes]
        if ends:
            lines.append("end of " + ", ".join(f"{k.kind} {k.id}" for k in ends) + " (space again selects it, C edits it)")
    if kind == "edge":
        coords = edge_coords(venue, item)
        if coords:
            length = sum(((x1 - x0) ** 2 + (y1 - y0) ** 2) ** 0.5 for (x0, y0), (x1, y1) in zip(coords, coords[1:]))
            bearing, _ = bearing_between(venue, *coords[0], *coords[1])
            left, right = venue.edge_colors(item)
            lines.append(f"length: {length:.2f} m, leaves {item.from_node} at compass {bearing:.0f} deg")
            lines.append(f"walking {item.from_node}->{item.to_node}: {left} on the left, {right} on the right")
    return Text.assemble((f"{kind} {element_id}", "bold"), "\n", "\n".join(lines))


def describe_connector(venue: Venue, k, problems: list | None = None) -> Text:
    """A connector: its kind, the levels it joins by which node, its kind's fields, and what the validator says of it."""
    from runtime.venue.levels import connector_ends
    from runtime.venue.validate import validate_venue

    nodes = {n.id: n for n in venue.nodes}
    levels = {lv.id: lv for lv in venue.levels}

    def at(nid: str) -> str:
        n = nodes.get(nid)
        if n is None:
            return f"{nid} (no such node)"
        lv = levels.get(n.level)
        return f"level {n.level} {lv.name if lv else '(unknown level)'}: {nid}" + (f" {n.name}" if n.name else "")

    lines = [f"name: {k.spoken_name}" + ("" if k.name else " (default)"), *_translations(k, "name", "name")]
    if k.kind == "lift":
        lines += ["stops:"] + [f"  {at(n)}" for n in k.nodes]
        lines += [f"way out: {k.door}", f"usual wait: {k.wait_s:g} s", f"call button: {k.call or '-'}",
                  *_translations(k, "call", "call button"), f"floor buttons: {k.buttons or '-'}",
                  *_translations(k, "buttons", "floor buttons")]
    else:
        lines += [f"from {at(k.nodes[0])}", f"to {at(k.nodes[-1])}"] if k.nodes else ["no nodes"]
        ways = "both ways" if len(connector_ends(k)) == 2 else "from -> to only"
        lines.append(f"taken: {ways}")
        if k.kind == "stairs":
            lines.append(f"steps: {k.steps or 'unknown'}")
        lines.append(f"handrail (from -> to): {k.handrail or 'unknown'}")
        if k.length_m:
            lines.append(f"length: {k.length_m:g} m")
    if k.text:
        lines.append(f"also said: {k.text}")
    lines += _translations(k, "text", "also said")
    mine = {k.id, *k.nodes}
    found = [p for p in (validate_venue(venue) if problems is None else problems) if p.element in mine or p.code == "level-unreachable"]
    text = Text.assemble((f"{k.kind} {k.id}", "bold"), "\n", "\n".join(lines))
    text.append("\n")
    if found:
        for p in found:
            text.append(f"\n{'E' if p.severity == 'error' else 'W'} {p.message}", style="red" if p.severity == "error" else "yellow")
    else:
        text.append("\nno problems", style="green")
    return text


LEVELS_GUIDE = (
    "\n[b]Levels:[/b] [b]g[/b] shows the next level; [b]C[/b] adds a lift, stairs, escalator or ramp "
    "(space twice on one's end selects it, [b]C[/b] or [b]enter[/b] edits it)."
)


class Inspector(Static):
    """Shows :func:`describe` of the selection."""

    def show(self, venue: Venue, kind: str | None, element_id: str | None, problems: list | None = None) -> None:
        if kind is None or element_id is None:
            self.update(GUIDE + (TRACE_GUIDE if venue.underlays else "") + (LEVELS_GUIDE if venue.levels else ""))
            return
        try:
            self.update(describe(venue, kind, element_id, problems))
        except EditError:  # the element was deleted under the selection
            self.update(GUIDE)
