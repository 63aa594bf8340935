"""Helpers to drive the authoring app in tests (the app comes from the CLI's factory)."""

from __future__ import annotations

import asyncio
from collections.abc import Awaitable, Callable
from pathlib import Path

from textual.widgets import Checkbox, Input, Select, TextArea

from authoring.app import AuthorApp, build_app

SIZE = (120, 40)  # [cells] fixed terminal size of every test


def drive(folder: Path, script: Callable[[AuthorApp, object], Awaitable[None]]) -> AuthorApp:
    """Build the app for ``folder`` with :func:`build_app` and run ``script(app, pilot)`` in it."""

    async def main() -> None:
        async with app.run_test(size=SIZE) as pilot:
            await pilot.pause()
            await script(app, pilot)

    app = build_app(folder)
    asyncio.run(main())
    return app


async def fill(app: AuthorApp, pilot, **values: object) -> None:
    """Type values into the open form (by field name) and press enter in its first text field."""
    screen = app.screen
    for name, value in values.items():
        widget = screen.query_one(f"#f-{name}")
        if isinstance(widget, Input):
            widget.value = str(value)
        elif isinstance(widget, (Select, Checkbox)):
            widget.value = value
        elif isinstance(widget, TextArea):
            widget.load_text(str(value))
    screen.query(Input).first().focus()
    await pilot.pause()
    await pilot.press("enter")
    await pilot.pause()


async def keys(pilot, *names: str) -> None:
    """Press keys one by one, letting the app settle after each."""
    for name in names:
        await pilot.press(name)
        await pilot.pause()
