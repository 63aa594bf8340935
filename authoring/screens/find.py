"""Jump to any element by name or id from Textual's command palette (``/`` or ``ctrl+p``); add a POI for
a named unit (room, shop) of the plan under the map."""

from __future__ import annotations

from functools import partial

from textual.command import DiscoveryHit, Hit, Hits, Provider

from authoring.model import edits

__all__ = ["ElementCommands", "element_titles"]


def element_titles(venue) -> list[tuple[str, str, str]]:
    """(kind, id, what the palette shows) for every element: "POI cafe: Cafe", "node hall: Entrance hall"."""
    out = []
    for kind, (section, _prefix, _type) in edits.KINDS.items():
        for item in getattr(venue, section):
            name = getattr(item, "name", "") or getattr(item, "text", "")
            if kind == "connector":
                name = f"{item.spoken_name} (connector: {', '.join(item.nodes)})"
            label = {"poi": "POI", "edge": "tape"}.get(kind, item.kind if kind == "connector" else kind)
            out.append((kind, item.id, f"{label} {item.id}" + (f": {name}" if name else "")))
    return out


class ElementCommands(Provider):
    """One command per node, tape, landmark and POI: selecting it selects the element and centres the map on it."""

    def _editor(self):
        from authoring.screens.editor import EditorScreen

        return next((s for s in reversed(self.app.screen_stack) if isinstance(s, EditorScreen)), None)

    def _commands(self, editor):
        for kind, eid, title in element_titles(editor.session.venue):
            yield title, partial(editor.select, kind, eid, center=True), f"go to {kind} {eid}"
        for unit in editor.plan_units():  # the plan's named rooms and shops: POI candidates
            x, y = unit.centre
            yield f"add POI {unit.name} (plan unit at {x:.0f}, {y:.0f})", partial(editor.add_poi_for_unit, unit), "a POI at its door, named after it"

    async def discover(self) -> Hits:
        editor = self._editor()
        if editor is None:
            return
        for title, run, help_text in self._commands(editor):
            yield DiscoveryHit(title, run, help=help_text)

    async def search(self, query: str) -> Hits:
        editor = self._editor()
        if editor is None:
            return
        matcher = self.matcher(query)
        for title, run, help_text in self._commands(editor):
            score = matcher.match(title)
            if score > 0:
                yield Hit(score, matcher.highlight(title), run, text=title, help=help_text)
