"""Widgets of the authoring TUI: the map canvas, the validation panel and the inspector."""
