"""The live validation panel: every problem the runtime's validator finds; picking one selects its element."""

from __future__ import annotations

import re

from rich.text import Text
from textual.message import Message
from textual.widgets import OptionList
from textual.widgets.option_list import Option

from runtime.errors import Problem
from runtime.venue.model import Venue

__all__ = ["ValidationPanel", "element_of"]


def element_of(venue: Venue, problem: Problem) -> str | None:
    """The id of the venue element a problem is about (its ``element`` may be a key path)."""
    ids = {i.id for i in (*venue.nodes, *venue.edges, *venue.landmarks, *venue.pois, *venue.connectors)}
    if problem.element in ids:
        return problem.element
    for part in problem.element.replace("[", ".").replace("]", "").replace("/", ".").split("."):
        part = re.sub(r"~\d+$", "", part)  # the k-th copy of a repeated id
        if part in ids:
            return part
    return None


class ValidationPanel(OptionList):
    """One line per problem, errors first; ``enter`` or a click selects the element concerned."""

    class ProblemPicked(Message):
        """A problem was chosen; ``element_id`` is what it is about (None for venue-wide problems)."""

        def __init__(self, problem: Problem, element_id: str | None) -> None:
            super().__init__()
            self.problem, self.element_id = problem, element_id

    def __init__(self, *, id: str | None = None) -> None:
        super().__init__(id=id)
        self.problems: list[Problem] = []
        self._venue: Venue | None = None

    def show(self, venue: Venue, problems: list[Problem]) -> None:
        """Replace the list (called after every edit)."""
        self._venue, self.problems = venue, list(problems)
        self.clear_options()
        errors = sum(p.severity == "error" for p in problems)
        self.border_title = f"Problems: {errors} errors, {len(problems) - errors} warnings" if problems else "Problems: none, the venue is valid"
        for p in problems:
            mark = ("E", "bold red") if p.severity == "error" else ("W", "bold yellow")
            self.add_option(Option(Text.assemble(mark, f" [{p.element}] {p.message}")))

    def on_option_list_option_selected(self, event: OptionList.OptionSelected) -> None:
        event.stop()
        if self._venue is None or not 0 <= event.option_index < len(self.problems):
            return
        problem = self.problems[event.option_index]
        self.post_message(self.ProblemPicked(problem, element_of(self._venue, problem)))
