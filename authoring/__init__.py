"""Authoring toolkit for installers and venue managers: the Textual TUI, marker sheets, GeoJSON."""
