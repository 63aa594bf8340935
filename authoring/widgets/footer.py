"""A footer that wraps its keys onto as many rows as the width needs, so every key shows with its label."""

from __future__ import annotations

import math

from textual import events
from textual.app import ComposeResult
from textual.widgets import Footer
from textual.widgets._footer import FooterKey

__all__ = ["KeyFooter", "footer_grid"]

KEY_CELLS = 9  # [cells] the widest "key label" pair ("spc pick") and the gap after it


def footer_grid(keys: int, width: int) -> tuple[int, int]:
    """(columns, rows) for ``keys`` keys in ``width`` cells: the fewest rows (at least 2) whose columns fit."""
    rows = 2
    while rows < keys and math.ceil(keys / rows) * KEY_CELLS > width:
        rows += 1
    return max(math.ceil(keys / rows), 1), rows


class KeyFooter(Footer):
    """Textual's footer laid out as a grid: two rows at 120 columns, three at 80."""

    def compose(self) -> ComposeResult:
        items = list(super().compose())  # recomposed whenever the bindings change: lay out again
        self._count = sum(isinstance(i, FooterKey) for i in items)
        self._layout(self.size.width or self.app.size.width)  # the footer spans the screen
        yield from items

    def on_resize(self, event: events.Resize) -> None:
        self._layout(event.size.width)

    def on_mount(self) -> None:
        self.call_after_refresh(lambda: self._layout(self.size.width))

    def _layout(self, width: int) -> None:
        count = getattr(self, "_count", 0) or len(self.query(FooterKey))
        if not count or not width:
            return
        columns, rows = footer_grid(count, width)
        self.styles.grid_size_columns = columns
        self.styles.height = rows
