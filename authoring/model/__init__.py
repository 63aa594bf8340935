"""Editing state of the authoring TUI as pure Python (no Textual), so it is unit-testable.

* :mod:`authoring.model.geometry`: tape polylines, snapping a point onto the nearest tape,
  bearing and distance from a node.
* :mod:`authoring.model.edits`: pure edits ``Venue -> Venue`` (add, move, delete, split, ...).
* :mod:`authoring.model.session`: :class:`EditSession`, the open venue with undo/redo, the
  on-disk change guard, save and the autosave/recovery file.
"""
