"""Route preview screen: pick two places, see the route on the map and the spoken instructions; play one."""

from __future__ import annotations

import tempfile
from pathlib import Path

from rich.text import Text
from textual import work
from textual.app import ComposeResult
from textual.binding import Binding
from textual.containers import Horizontal, Vertical
from textual.screen import Screen
from textual.widgets import Footer, Header, OptionList, Select, Static
from textual.widgets.option_list import Option

from authoring.model.route_preview import Preview, place_choices, preview_route
from authoring.widgets.map_canvas import MapCanvas
from runtime.errors import AriannaError
from runtime.venue.model import Venue

__all__ = ["RouteScreen"]


class RouteScreen(Screen):
    """From / to selectors, the route drawn on the map, the instruction list; ``p`` speaks one."""

    BINDINGS = [
        Binding("escape,q", "back", "back to editor"),
        Binding("p", "play", "play instruction"),
        Binding("g", "compute", "route"),
        Binding("l", "next_level", "level", tooltip="a venue with levels: show the route on the next level"),
    ]

    def __init__(self, venue: Venue) -> None:
        super().__init__()
        self.venue = venue
        self.preview: Preview | None = None
        choices = place_choices(venue)
        self.choices = choices
        self.start = choices[0][1] if choices else None
        self.goal = choices[1][1] if len(choices) > 1 else self.start
        self.profile = "shortest"  # a venue with levels: the person's needs between levels
        self.lang = venue.language  # the language the instructions are shown and spoken in

    def compose(self) -> ComposeResult:
        yield Header()
        with Horizontal(id="main"):
            yield MapCanvas(self.venue, id="route-map")
            with Vertical(id="side"):
                options = [(Text(label), ref) for label, ref in self.choices]
                if options:
                    yield Static("[b]from[/b]")
                    yield Select(options, value=self.start, id="from", allow_blank=False)
                    yield Static("[b]to[/b]")
                    yield Select(options, value=self.goal, id="to", allow_blank=False)
                    if self.venue.levels:
                        from runtime.venue.levelroute import PROFILES

                        yield Static("[b]needs[/b]")
                        yield Select([(p, p) for p in PROFILES], value=self.profile, id="needs", allow_blank=False)
                if len(self.venue.spoken_languages) > 1:
                    yield Static("[b]language[/b]")
                    yield Select([(code, code) for code in self.venue.spoken_languages], value=self.lang, id="lang",
                                 allow_blank=False)
                yield Static("", id="route-summary")
                yield OptionList(id="instructions")
        yield Footer()

    def on_mount(self) -> None:
        self.action_compute()
        self.query_one("#instructions", OptionList).focus()

    def on_select_changed(self, event: Select.Changed) -> None:
        if event.value is Select.BLANK:
            return
        if event.select.id == "from":
            self.start = str(event.value)
        elif event.select.id == "needs":
            self.profile = str(event.value)
        elif event.select.id == "lang":
            self.lang = str(event.value)
        else:
            self.goal = str(event.value)
        self.action_compute()

    def action_compute(self) -> None:
        summary = self.query_one("#route-summary", Static)
        listing = self.query_one("#instructions", OptionList)
        listing.clear_options()
        self.preview = None
        if not self.start or not self.goal:
            summary.update("add POIs or nodes to preview a route")
            return
        try:
            self.preview = preview_route(self.venue, self.start, self.goal, self.profile, self.lang)
        except AriannaError as exc:
            summary.update(Text.assemble(("no route: ", "bold red"), str(exc)))
            self.query_one(MapCanvas).show(self.venue, None, None)
            return
        summary.update(Text.assemble((f"{self.start} -> {self.goal}", "bold"), f": {self.preview.length_m:.1f} m, {len(self.preview.instructions)} instructions"))
        for ins in self.preview.instructions:
            listing.add_option(Option(Text(f"{ins.spoken_at_m:6.1f} m  {ins.text}")))
        canvas = self.query_one(MapCanvas)
        if self.preview.legs and canvas.level not in {lv for lv, _pts in self.preview.legs}:
            canvas.level = self.preview.legs[0][0]  # a new route: shown from the level it starts on
        self._draw()

    def _draw(self) -> None:
        """The route on the map; a venue with levels: its part on the level shown (l shows the next)."""
        canvas = self.query_one(MapCanvas)
        if self.preview is None:
            return
        text = Text.assemble((f"{self.start} -> {self.goal}", "bold"), f": {self.preview.length_m:.1f} m, {len(self.preview.instructions)} instructions")
        if self.preview.legs:
            on = list(dict.fromkeys(lv for lv, _pts in self.preview.legs))
            text.append(f"; levels {' -> '.join(on)}; map: level {canvas.level}" + ("" if canvas.level in on else " (not on the route)") + " (l: next)")
        self.query_one("#route-summary", Static).update(text)
        coords = self.preview.coords_on(canvas.level if self.venue.levels else None)
        canvas.show(self.venue, None, list(coords) if coords else None)

    def check_action(self, action: str, parameters: tuple) -> bool | None:
        """``l`` is there (and in the footer) only for a venue with levels."""
        return bool(self.venue.levels) if action == "next_level" else True

    def action_next_level(self) -> None:
        canvas = self.query_one(MapCanvas)
        if canvas.cycle_level() is None:
            self.notify("this venue has one floor", markup=False)
            return
        self._draw()

    def instruction_texts(self) -> list[str]:
        """The instructions as shown (for tests and for the player)."""
        return [ins.text for ins in self.preview.instructions] if self.preview else []

    def action_play(self) -> None:
        listing = self.query_one("#instructions", OptionList)
        texts = self.instruction_texts()
        index = listing.highlighted if listing.highlighted is not None else 0
        if not texts:
            self.notify("no instruction to play", severity="warning", markup=False)
            return
        self._speak(texts[min(index, len(texts) - 1)])

    def on_option_list_option_selected(self, event: OptionList.OptionSelected) -> None:
        event.stop()
        self.action_play()

    @work(thread=True, exclusive=True)
    def _speak(self, text: str) -> None:
        from runtime.guidance import speech
        from runtime.guidance.i18n import voice

        try:
            with tempfile.TemporaryDirectory(prefix="arianna-preview-") as tmp:
                wav = speech.synthesize(text, Path(tmp) / "instruction.wav", voice=voice(self.lang))
                speech.play(wav)
        except AriannaError as exc:  # no espeak-ng, no player, no sound device: say so, show the words
            self.app.call_from_thread(self.notify, f"cannot play it on this computer ({exc.message}). It would say: {text}", severity="warning", title="speech", markup=False)
            return
        self.app.call_from_thread(self.notify, f"spoke: {text}")

    def action_back(self) -> None:
        self.app.pop_screen()
