"""The authoring TUI application: wires the editor, route preview and dialogs to one edit session.

:func:`build_app` is the one factory used by ``arianna author`` and by the tests.
"""

from __future__ import annotations

from pathlib import Path

from textual.app import App
from textual.binding import Binding

from authoring.model.session import EditSession, open_session
from authoring.screens.dialogs import ChoiceScreen
from authoring.screens.editor import EditorScreen
from authoring.screens.find import ElementCommands

__all__ = ["AuthorApp", "build_app"]


class AuthorApp(App):
    """``arianna author``: edit one venue folder."""

    CSS_PATH = "authoring.tcss"
    TITLE = "ARIANNA author"
    HORIZONTAL_BREAKPOINTS = [(0, "-narrow"), (100, "-wide")]  # class on each screen: 80 columns get narrower labels
    VERTICAL_BREAKPOINTS = [(0, "-short"), (32, "-tall")]  # 24 rows: form fields without blank lines between them
    BINDINGS = [Binding("ctrl+q", "quit", "quit", show=False, priority=True)]
    COMMANDS = App.COMMANDS | {ElementCommands}  # "/" or ctrl+p: jump to an element by name or id

    def __init__(self, session: EditSession) -> None:
        super().__init__()
        self.session = session

    def on_mount(self) -> None:
        self.session.report = lambda message: self.notify(message, severity="error", title="autosave failed",
                                                          timeout=30, markup=False)
        self.push_screen(EditorScreen(self.session))
        if self.session.is_new:
            self.notify(f"new venue: {self.session.folder.resolve()} (created on the first save, ctrl+s)", title="new venue", markup=False, timeout=8)
        if self.session.read_only is not None:
            self.notify(f"READ-ONLY: {self.session.folder} cannot be written ({self.session.read_only}). You can look "
                        "and try edits, but nothing can be saved or autosaved here: copy the folder to a writable "
                        "place to edit it.", severity="warning", title="read-only venue", timeout=60, markup=False)
        self._offer_recovery(self.session.abandoned_autosaves())

    def _offer_recovery(self, found: list) -> None:
        """Offer each abandoned autosave in turn, newest first."""
        if not found:
            return
        (path, recovered), rest = found[0], found[1:]
        more = f" ({len(rest)} more after this one)" if rest else ""
        self.push_screen(
            ChoiceScreen(
                "[b]An autosave from an editing session that did not end cleanly was found[/b]"
                f"{more}.\nIt has {len(recovered.nodes)} nodes, {len(recovered.edges)} tapes, "
                f"{len(recovered.landmarks)} landmarks and {len(recovered.pois)} POIs. Restore it (you can still "
                "undo), or discard it?",
                [("y", "Restore it"), ("n", "Discard it")],
            ),
            lambda choice: self._recover(path, recovered, choice, rest),
        )

    def _recover(self, path, recovered, choice: str | None, rest: list) -> None:
        if choice == "y":
            self.session.restore(recovered, path)
            self.notify("restored the autosave; save with ctrl+s", markup=False)
        else:
            self.session.discard_abandoned(path)
        if isinstance(self.screen, EditorScreen):
            self.screen.redraw()
        self._offer_recovery(rest)

    async def action_quit(self) -> None:
        """Quit through the editor, which asks when there are unsaved changes."""
        for screen in self.screen_stack:
            if isinstance(screen, EditorScreen):
                screen.action_quit_editor()
                return
        self.exit()


def build_app(folder: str | Path) -> AuthorApp:
    """Open (or start) the venue in ``folder`` and build the app; errors are raised before the TUI starts."""
    return AuthorApp(open_session(folder))
