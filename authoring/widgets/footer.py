"""A footer of two rows, so that every key of the editor shows at 120 columns."""

from __future__ import annotations

from textual.app import ComposeResult
from textual.widgets import Footer

__all__ = ["KeyFooter"]

COLUMNS = 13  # [keys] per footer row


class KeyFooter(Footer):
    """Textual's footer laid out as a grid of :data:`COLUMNS` keys per row (two rows in the CSS)."""

    def compose(self) -> ComposeResult:
        yield from super().compose()
        self.styles.grid_size_columns = COLUMNS
