"""Modal forms and questions: one generic form (fields -> values -> an edit) and a choice dialog.

A form stays open while its edit fails: the error (an :class:`AriannaError`) is shown under the
fields, so a mistyped number is corrected in place and nothing typed is lost.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from rich.text import Text
from textual.app import ComposeResult
from textual.binding import Binding
from textual.containers import Horizontal, Vertical, VerticalScroll
from textual.screen import ModalScreen
from textual.widgets import Button, Checkbox, Input, Label, Select, Static, TextArea

from runtime.errors import AriannaError

__all__ = ["Field", "FormScreen", "ChoiceScreen", "YesNo"]


@dataclass(frozen=True, slots=True)
class Field:
    """One form field: ``kind`` is "text", "long" (several lines, for spoken texts), "select" (``options``) or "bool"; ``help`` is shown beside it."""

    name: str
    label: str
    value: str | bool = ""
    kind: str = "text"
    options: tuple[str, ...] = ()
    help: str = ""


class YesNo(Checkbox, inherit_bindings=False):
    """A check box that says "yes" or "no" beside it; ``space`` toggles it, ``enter`` submits the form."""

    BINDINGS = [Binding("space", "toggle_button", "toggle", show=False)]

    def __init__(self, value: bool, *, id: str | None = None) -> None:
        super().__init__(self._word(value), value=value, compact=True, id=id)

    @staticmethod
    def _word(value: bool) -> str:
        return "yes (space: no)" if value else "no (space: yes)"

    def watch_value(self) -> None:
        super().watch_value()
        self.label = self._word(self.value)


class FormScreen(ModalScreen[bool]):
    """A titled form; ``enter`` in a text field (or ``ctrl+o``, or OK) applies ``on_submit(values)``, ``escape`` cancels."""

    AUTO_FOCUS = "Input, TextArea, Select, Checkbox"

    BINDINGS = [
        Binding("escape", "cancel", "cancel"),
        Binding("ctrl+o", "submit", "OK"),
        Binding("enter", "submit", "OK", show=False),  # reached from a check box or a button-less focus
    ]

    def __init__(self, title: str, fields: list[Field], on_submit: Callable[[dict[str, str | bool]], None], note: str = "",
                 check: Callable[[list[Field], dict[str, str | bool]], str] | None = None) -> None:
        """``check(fields, values)``: a notice on what is typed so far (not a refusal: OK still applies),
        shown under the fields as they change, e.g. a translation left as it was when its text changed."""
        super().__init__()
        self.title_text, self.fields, self.on_submit, self.note, self.check = title, fields, on_submit, note, check
        self.notice = ""

    def compose(self) -> ComposeResult:
        with Vertical(id="form"):
            yield Label(Text(self.title_text, style="bold"), id="form-title")
            if self.note:
                yield Static(Text(self.note), id="form-note")
            with VerticalScroll(id="form-fields", can_focus=False):
                for f in self.fields:
                    with Horizontal(classes="field-row long-row" if f.kind == "long" else "field-row"):
                        yield Label(Text(f.label), classes="field-label")
                        if f.kind == "select":
                            yield Select([(o, o) for o in f.options], value=f.value if f.value in f.options else f.options[0], allow_blank=False, compact=True, id=f"f-{f.name}")
                        elif f.kind == "bool":
                            yield YesNo(bool(f.value), id=f"f-{f.name}")
                        elif f.kind == "long":
                            yield TextArea(str(f.value), soft_wrap=True, show_line_numbers=False, compact=True, id=f"f-{f.name}", classes="long")
                        else:
                            yield Input(value=str(f.value), compact=True, id=f"f-{f.name}")
                    if f.help:
                        yield Label(Text(f.help), classes="field-help")
            notice = Static("", id="form-notice")
            notice.display = False
            yield notice
            yield Static("", id="form-error")
            with Horizontal(id="form-buttons"):
                yield Button("OK (enter)", variant="primary", compact=True, id="ok")
                yield Button("Cancel (esc)", compact=True, id="cancel")

    def on_resize(self) -> None:
        self.call_after_refresh(self._fit_fields)

    def on_mount(self) -> None:
        self.call_after_refresh(self._fit_fields)

    def _fit_fields(self) -> None:
        """Let the fields scroll in what the screen leaves after the title, note, error and buttons (80x24 too)."""
        form = self.query_one("#form")
        fields = self.query_one("#form-fields")
        # the notice by its wrapped text: just shown, it is not laid out yet (its height still 0)
        said = len(Text(self.notice).wrap(self.app.console, max(form.content_region.width, 1))) if self.notice else 0
        others = sum(w.outer_size.height for w in form.children if w is not fields and w.id != "form-notice") + said
        room = self.size.height - others - form.styles.gutter.height - 1
        fields.styles.max_height = max(room, 3)

    def values(self) -> dict[str, str | bool]:
        out: dict[str, str | bool] = {}
        for f in self.fields:
            widget = self.query_one(f"#f-{f.name}")
            if f.kind == "long":
                out[f.name] = " ".join(widget.text.split())  # wrapped for reading, spoken as one text
            else:
                out[f.name] = widget.value if f.kind != "text" else widget.value.strip()
        return out

    def _recheck(self) -> None:
        if self.check is None or not self.is_mounted:
            return
        notice = self.check(self.fields, self.values())
        if notice != self.notice:
            self.notice = notice
            widget = self.query_one("#form-notice", Static)
            widget.update(Text(notice))
            widget.display = bool(notice)
            self.call_after_refresh(self._refit_keeping_focus)

    def _refit_keeping_focus(self) -> None:
        """The fields' box shrinks (or grows) by the notice: the field being typed in stays in view."""
        self._fit_fields()
        if self.focused is not None:
            self.call_after_refresh(self.focused.scroll_visible, animate=False)

    def on_input_changed(self, event: Input.Changed) -> None:
        self._recheck()

    def on_text_area_changed(self, event: TextArea.Changed) -> None:
        self._recheck()

    def action_submit(self) -> None:
        try:
            self.on_submit(self.values())
        except AriannaError as exc:
            self.query_one("#form-error", Static).update(Text(str(exc), style="bold red"))
            return
        self.dismiss(True)

    def action_cancel(self) -> None:
        self.dismiss(False)

    def on_input_submitted(self, event: Input.Submitted) -> None:
        event.stop()
        self.action_submit()

    def on_button_pressed(self, event: Button.Pressed) -> None:
        event.stop()
        self.action_submit() if event.button.id == "ok" else self.action_cancel()


class ChoiceScreen(ModalScreen[str]):
    """A question with a few answers, each with a key; ``escape`` answers "cancel"."""

    BINDINGS = [Binding("escape", "choose('cancel')", "cancel")]

    def __init__(self, question: str, choices: list[tuple[str, str]]) -> None:
        super().__init__()
        self.question, self.choices = question, choices

    def compose(self) -> ComposeResult:
        with Vertical(id="choice"):
            yield Static(self.question, id="choice-question")
            with Horizontal(id="choice-buttons"):
                for key, label in self.choices:
                    yield Button(f"{label} ({key})", compact=True, id=f"c-{key}")

    def on_key(self, event) -> None:
        for key, _label in self.choices:
            if event.key == key:
                event.stop()
                self.dismiss(key)
                return

    def action_choose(self, key: str) -> None:
        self.dismiss(key)

    def on_button_pressed(self, event: Button.Pressed) -> None:
        event.stop()
        self.dismiss(event.button.id.removeprefix("c-"))
