"""Screens of the authoring TUI: the editor, the route preview, and the modal forms and questions."""
